// libFuzzer target for the scenario parser (build with clang: cmake -DWEFT_FUZZ=ON
// -DCMAKE_CXX_COMPILER=clang++; run ./build-fuzz/fuzz_scenario -max_total_time=60). Any input must
// parse or raise InputError; sanitizers catch memory errors. The test suite runs a bounded
// random-mutation fuzz of the same entry point (tests/test_robustness.cpp).
#include <cstddef>
#include <cstdint>
#include <string>

#include "io/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    weft::scenario_from_string(std::string(reinterpret_cast<const char*>(data), size), "fuzz.toml");
  } catch (const weft::InputError&) {
  }
  return 0;
}
