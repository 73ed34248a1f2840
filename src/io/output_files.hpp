#pragma once
// Output files are written atomically: to a temporary name, then renamed.
#include <functional>
#include <ostream>
#include <string>

namespace weft {

void write_file_atomic(const std::string& path, const std::string& content);
// The same, the content written by write(out) (large files: no string of it is formed).
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);
void make_directories(const std::string& path);  // throws InputError when it cannot

}  // namespace weft
