#pragma once
// Checkpoints: the complete state of a run (simulation arrays, counters and the run driver's
// own state) in one binary file, written atomically. Restoring it continues the run bit for bit
// with the same thread count.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace weft {

class BinaryWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const char*>(&v);
    buf_.append(p, sizeof(T));
  }
  template <class T>
  void put_vec(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    buf_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void put_str(const std::string& s) {
    put<std::uint64_t>(s.size());
    buf_.append(s);
  }
  const std::string& bytes() const { return buf_; }

 private:
  std::string buf_;
};

class BinaryReader {
 public:
  BinaryReader(std::string data, std::string name) : d_(std::move(data)), name_(std::move(name)) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, d_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  void get_vec(std::vector<T>& v, std::size_t expected_size) {
    const auto n = get<std::uint64_t>();
    if (n != expected_size) fail("array size does not match the scenario");
    need(n * sizeof(T));
    v.resize(n);
    std::memcpy(v.data(), d_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
  }
  std::string get_str() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s = d_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  bool at_end() const { return pos_ == d_.size(); }
  [[noreturn]] void fail(const std::string& why) const;

 private:
  void need(std::size_t n) const {
    if (pos_ + n > d_.size()) fail("file is truncated");
  }
  std::string d_, name_;
  std::size_t pos_ = 0;
};

// 2: no per-bar energies; 3: no per-bar damage (BondTable::damage_of)
inline constexpr char checkpoint_magic[8] = {'W', 'E', 'F', 'T', 'C', 'K', 'P', '4'};

}  // namespace weft
