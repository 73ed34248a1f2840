#include "io/checkpoint.hpp"

#include <fmt/format.h>

#include <array>
#include <fstream>
#include <sstream>

#include "core/input_error.hpp"

namespace weft {

void BinaryReader::fail(const std::string& why) const {
  throw InputError(name_ + ": not a usable weft checkpoint (" + why + ")");
}

std::uint64_t checkpoint_checksum(const char* data, std::size_t n) {
  constexpr std::uint64_t kPrime = 0x100000001b3ULL;
  std::uint64_t h = 0xcbf29ce484222325ULL ^ static_cast<std::uint64_t>(n);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, data + i, 8);
    h = (h ^ w) * kPrime;
    h ^= h >> 29;
  }
  for (; i < n; ++i) {
    h = (h ^ static_cast<unsigned char>(data[i])) * kPrime;
    h ^= h >> 29;
  }
  return h;
}

std::string BinaryWriter::sealed(std::size_t header) const {
  std::string out = buf_;
  const std::uint64_t sum = header <= buf_.size() ? checkpoint_checksum(buf_.data() + header, buf_.size() - header) : 0;
  out.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  return out;
}

void BinaryReader::check_seal() {
  if (d_.size() < pos_ + sizeof(std::uint64_t)) fail("file is truncated");
  const std::size_t end = d_.size() - sizeof(std::uint64_t);
  std::uint64_t stored;
  std::memcpy(&stored, d_.data() + end, sizeof stored);
  if (checkpoint_checksum(d_.data() + pos_, end - pos_) != stored)
    fail(fmt::format("its checksum does not match: the file is damaged or cut short ({} bytes); run the scenario again",
                     d_.size()));
  d_.resize(end);
}

BinaryReader open_checkpoint(const std::string& path, const std::string& missing) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: {}", path, missing));
  std::stringstream ss;
  ss << in.rdbuf();
  BinaryReader r(ss.str(), path);
  const auto magic = r.get<std::array<char, 8>>();
  if (std::string(magic.data(), 7) == std::string(checkpoint_magic, 7) && magic[7] != checkpoint_magic[7])
    r.fail(fmt::format("a checkpoint of another weft version (format {}, this one reads {}): run the scenario again",
                       magic[7], checkpoint_magic[7]));
  if (std::string(magic.data(), 8) != std::string(checkpoint_magic, 8)) r.fail("wrong file signature");
  r.check_seal();  // a damaged file is refused before any of it is used
  return r;
}

std::string read_checkpoint_scenario(const std::string& path) {
  return open_checkpoint(path, "cannot open the checkpoint").get_str();
}

}  // namespace weft
