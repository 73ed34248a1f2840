#pragma once
// Checkpoints: the complete state of a run (simulation arrays, counters and the run driver's
// own state) in one binary file, written atomically. Restoring it continues the run bit for bit
// with the same thread count.
//
// The file: checkpoint_magic (8 bytes), the payload, then an 8-byte checksum of the payload
// (checkpoint_checksum, BinaryWriter::sealed), so a damaged file is refused before anything of
// it is used. The payload's first field is the run's resolved scenario (put_str), which
// read_checkpoint_scenario reads on its own.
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
  // The bytes with the checksum of all but the first `header` of them appended.
  std::string sealed(std::size_t header) const;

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
  // Checks the trailing checksum over the bytes from here to it (BinaryWriter::sealed) and drops
  // it from the data; fails naming the damage where it does not match.
  void check_seal();
  [[noreturn]] void fail(const std::string& why) const;

 private:
  void need(std::size_t n) const {
    if (pos_ + n > d_.size()) fail("file is truncated");
  }
  std::string d_, name_;
  std::size_t pos_ = 0;
};

// 2: no per-bar energies; 3: no per-bar damage (BondTable::damage_of); 4: no checksum
inline constexpr char checkpoint_magic[8] = {'W', 'E', 'F', 'T', 'C', 'K', 'P', '6'};

// 64-bit checksum: 8-byte words (then the tail bytes) folded in by xor, multiply by the FNV
// prime and xorshift, each step a bijection of the state, so any change within one word always
// changes the result and others do with probability 1 - 2^-64.
std::uint64_t checkpoint_checksum(const char* data, std::size_t n);

// The resolved scenario (TOML text) stored in the checkpoint at `path`, after checking its
// signature and checksum; throws InputError (not a usable checkpoint) otherwise.
// Opens a checkpoint for reading: its bytes, the signature and format checked and the checksum
// verified, the reader placed after the signature; `missing` is the sentence for a file that
// cannot be opened.
BinaryReader open_checkpoint(const std::string& path, const std::string& missing);
std::string read_checkpoint_scenario(const std::string& path);

}  // namespace weft
