cmake_minimum_required(VERSION 3.25)
project(hosmid VERSION 0.1.0 LANGUAGES CXX)

# hosmid: identification of gimbaled gyroscopes with higher-order sliding-mode
# differentiators (Brown & Shtessel, AIAA 2011-6395) and beyond. See README.md.

option(HOSMID_WERROR "Treat compiler warnings as errors" ON)
option(HOSMID_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HOSMID_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
option(HOSMID_BUILD_EXPERIMENTS "Build the experiment binaries and the hosmid CLI" ON)
option(HOSMID_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HOSMID_BUILD_FUZZERS "Build the libFuzzer targets of fuzz/ (clang++ only; scripts/fuzz)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(NLopt REQUIRED)
find_package(SUNDIALS REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

include(cmake/HosmidHelpers.cmake)

# The fuzz build (scripts/fuzz, build-fuzz/): every target instrumented for libFuzzer's
# coverage and checked by ASan and UBSan, a UB report fatal.
if(HOSMID_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HOSMID_BUILD_FUZZERS needs clang++ (libFuzzer): see scripts/fuzz")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Enabled before any subdirectory so that every add_test (benchmark and experiment
# smoke runs included) is registered.
if(HOSMID_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

add_subdirectory(core)
add_subdirectory(solvers)
add_subdirectory(estimators)
if(HOSMID_BUILD_EXPERIMENTS)
  add_subdirectory(experiments)
endif()
if(HOSMID_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(HOSMID_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(HOSMID_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
