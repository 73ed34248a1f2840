#!/usr/bin/env bash
# The unit tests built with AddressSanitizer and UndefinedBehaviorSanitizer (CI runs this after
# the main suite). Long end-to-end impacts are left to the optimised build. The sweep tests run
# the sanitized `weft` as child processes (WEFT_EXE is build-asan/weft): ASAN_OPTIONS and
# UBSAN_OPTIONS reach them through the environment, a sanitizer error aborts the child, and the
# test then fails on the failed run, with the report in that run's run.log. LeakSanitizer skips
# what scripts/lsan_suppressions.txt names (fontconfig's caches, kept to the end of a run).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DWEFT_SANITIZE=ON >/dev/null
cmake --build build-asan -j"$(nproc)" --target weft_tests weft
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan_suppressions.txt:print_suppressions=0"
OMP_NUM_THREADS=2 ./build-asan/weft_tests --gtest_filter='-Impact.*:StopRule.An*:StopRule.Normal*:Determinism.*:*Vtk*:*Render*:Layers.StackKeepsTheLayersApartUnderPressure:*Validation*'
bash tests/cli/bad_inputs.sh build-asan/weft
bash tests/cli/resume_refusals.sh build-asan/weft
