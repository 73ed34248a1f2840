#pragma once
// Bad input: reported as one sentence, exit code 2. In core/ because every layer that checks what
// it is given throws it: presets (geometry), derived scenario values (spec), the parser (io), the
// run driver.
#include <stdexcept>

namespace weft {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace weft
