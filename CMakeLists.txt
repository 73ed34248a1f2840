cmake_minimum_required(VERSION 3.25)
project(weft VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
# sqrt without errno: lets the compiler keep it inline and vectorise the particle loops.
# No floating-point traps (weft never enables them; instability is caught by its own checks):
# lets the compiler evaluate both sides of a select, so the pair loops with their cases (a
# closing pair, a sliding one) vectorise. Neither flag changes a value.
add_compile_options(-fno-math-errno -fno-trapping-math)
# On by default: weft is built from source on the machine that runs it, and the wide vectors and
# FMA of -march=native make the step 15-25 % cheaper (docs/performance.md). Results then differ
# from a portable build at the rounding level; turn it off for a binary to copy elsewhere.
option(WEFT_NATIVE "Tune for the build machine (-march=native)" ON)
option(WEFT_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(WEFT_BUILD_TESTS "Build the test suite" ON)
option(WEFT_FUZZ "Build the libFuzzer target for the scenario parser (needs clang)" OFF)

find_package(OpenMP REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)  # weft render / weft plot

add_compile_options(-Wall -Wextra -Wpedantic)
if(WEFT_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native WEFT_HAS_MARCH_NATIVE)
  if(WEFT_HAS_MARCH_NATIVE)
    add_compile_options(-march=native)
  else()
    message(STATUS "weft: the compiler does not take -march=native; building for the generic target")
  endif()
endif()
if(WEFT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# What the build is made from (src/core/build_info.hpp: weft --version, summary.json): the commit
# checked out at configure time ("unknown" outside a git checkout), the build type and the flags.
# The configuration re-runs when the checkout's HEAD (or the branch it is on) moves.
set(WEFT_COMMIT "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD
                  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} RESULT_VARIABLE _weft_git_rc
                  OUTPUT_VARIABLE _weft_commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(_weft_git_rc EQUAL 0 AND NOT _weft_commit STREQUAL "")
    set(WEFT_COMMIT "${_weft_commit}")
    set(_weft_git_files HEAD packed-refs)
    execute_process(COMMAND ${GIT_EXECUTABLE} symbolic-ref -q HEAD WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                    OUTPUT_VARIABLE _weft_ref OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(NOT _weft_ref STREQUAL "")
      list(APPEND _weft_git_files "${_weft_ref}")
    endif()
    foreach(_f IN LISTS _weft_git_files)
      execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --git-path ${_f} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                      OUTPUT_VARIABLE _weft_path OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      get_filename_component(_weft_path "${_weft_path}" ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
      if(EXISTS "${_weft_path}")
        set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_weft_path}")
      endif()
    endforeach()
  endif()
endif()
string(TOUPPER "${CMAKE_BUILD_TYPE}" _weft_bt)
get_directory_property(_weft_options COMPILE_OPTIONS)
list(JOIN _weft_options " " _weft_options)
set(WEFT_BUILD_TYPE "${CMAKE_BUILD_TYPE}")
string(STRIP "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_weft_bt}} ${_weft_options} ${OpenMP_CXX_FLAGS}" WEFT_BUILD_FLAGS)
set(WEFT_COMPILER "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
configure_file(src/core/build_info.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.cpp @ONLY)

file(GLOB_RECURSE WEFT_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(weft_core STATIC ${WEFT_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.cpp)
target_include_directories(weft_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(weft_core PUBLIC OpenMP::OpenMP_CXX fmt::fmt nlohmann_json::nlohmann_json
                      tomlplusplus::tomlplusplus PkgConfig::CAIRO)
target_compile_definitions(weft_core PUBLIC WEFT_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

file(GLOB WEFT_APP_SOURCES CONFIGURE_DEPENDS apps/*.cpp)
add_executable(weft ${WEFT_APP_SOURCES})
target_link_libraries(weft PRIVATE weft_core CLI11::CLI11)

# What the machine gives two threads now (bench/machine_probe.cpp; bench/compare_lammps.sh prints it).
find_package(Threads REQUIRED)
add_executable(weft_machine_probe bench/machine_probe.cpp)
target_link_libraries(weft_machine_probe PRIVATE weft_core Threads::Threads)  # (started_cpus)

if(WEFT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB_RECURSE WEFT_TESTS CONFIGURE_DEPENDS tests/*.cpp)
  add_executable(weft_tests ${WEFT_TESTS})
  target_link_libraries(weft_tests PRIVATE weft_core GTest::gtest GTest::gtest_main)
  target_include_directories(weft_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)  # tests/support
  # tests of `weft sweep` run the real executable as child processes
  add_dependencies(weft_tests weft)
  target_compile_definitions(weft_tests PRIVATE WEFT_EXE="$<TARGET_FILE:weft>")
  include(GoogleTest)
  gtest_discover_tests(weft_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2")
  add_test(NAME cli_smoke COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/cli_smoke.sh $<TARGET_FILE:weft>)
  add_test(NAME bad_input_corpus COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/bad_inputs.sh $<TARGET_FILE:weft>)
  add_test(NAME kill_and_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/kill_resume.sh $<TARGET_FILE:weft>)
  add_test(NAME resume_refusals COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/resume_refusals.sh $<TARGET_FILE:weft>)
  add_test(NAME build_info COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/build_info.sh $<TARGET_FILE:weft>)
  add_test(NAME resume_extend COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/resume_extend.sh $<TARGET_FILE:weft>)
  add_test(NAME bench_checkpoint COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/bench_checkpoint.sh $<TARGET_FILE:weft>)
  add_test(NAME thread_binding COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/thread_binding.sh $<TARGET_FILE:weft>)
  add_test(NAME machine_probe COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/machine_probe.sh $<TARGET_FILE:weft_machine_probe>)
  add_test(NAME compare_lammps_script COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/compare_lammps.sh $<TARGET_FILE:weft>)
  add_test(NAME v50_replicas COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/v50_replicas.sh $<TARGET_FILE:weft>)
  add_test(NAME scaling_script COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli/scaling_script.sh $<TARGET_FILE:weft>)
  # The folders of src/ include only folders below them (ARCHITECTURE.md "Layers").
  add_test(NAME include_layers COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_layers.py ${CMAKE_CURRENT_SOURCE_DIR})
endif()

if(WEFT_FUZZ)
  add_executable(fuzz_scenario fuzz/fuzz_scenario.cpp)
  target_compile_options(fuzz_scenario PRIVATE -fsanitize=fuzzer,address)
  target_link_options(fuzz_scenario PRIVATE -fsanitize=fuzzer,address)
  target_link_libraries(fuzz_scenario PRIVATE weft_core)
endif()
