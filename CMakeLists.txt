cmake_minimum_required(VERSION 3.25)
project(hosmid VERSION 0.1.0 LANGUAGES CXX)

# hosmid: identification of gimbaled gyroscopes with higher-order sliding-mode
# differentiators (Brown & Shtessel, AIAA 2011-6395) and beyond. See README.md.

option(HOSMID_WERROR "Treat compiler warnings as errors" ON)
option(HOSMID_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HOSMID_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
option(HOSMID_BUILD_EXPERIMENTS "Build the experiment binaries and the hosmid CLI" ON)
option(HOSMID_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HOSMID_BUILD_PYTHON "Build the Python module hosmid into build/python (when Python 3, NumPy and pybind11 are found)" ON)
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
# MPI (optional): the experiment binaries run under `mpirun -np N` (docs/experiments.md).
find_package(MPI COMPONENTS CXX QUIET)
option(HOSMID_WITH_MPI "Build the experiments with MPI (Open MPI: libopenmpi-dev)" ${MPI_CXX_FOUND})
if(HOSMID_WITH_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "HOSMID_WITH_MPI is ON but no MPI C++ library was found "
                      "(install libopenmpi-dev, or configure with -DHOSMID_WITH_MPI=OFF)")
endif()

include(cmake/HosmidHelpers.cmake)

# The Python module (python/, docs/python.md) against Debian's /usr/bin/python3 unless
# told otherwise: the first python3 on PATH may lack NumPy and the development headers.
if(HOSMID_BUILD_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python of the hosmid module")
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG)
  endif()
  if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(STATUS "hosmid: the Python module is not built: needs Python 3 with its headers and "
                   "NumPy, and pybind11 (Debian: python3-dev python3-numpy pybind11-dev)")
    set(HOSMID_BUILD_PYTHON OFF)
  endif()
endif()

# The fuzz targets (fuzz/, scripts/fuzz) live in the sanitizer tree (the asan-ubsan preset,
# build-asan/): every hosmid target is checked by ASan and UBSan there (HOSMID_SANITIZE),
# and the sources that parse outside input — the CSV and JSON readers, the option tables,
# the CLI — are instrumented for libFuzzer's coverage (hosmid_fuzz_coverage in
# cmake/HosmidHelpers.cmake), so the unit tests of that tree run at the sanitizers' speed
# and one clang build serves both.
if(HOSMID_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HOSMID_BUILD_FUZZERS needs clang++ (libFuzzer): use the asan-ubsan "
                        "preset, see scripts/fuzz")
  endif()
  if(NOT HOSMID_SANITIZE)
    message(FATAL_ERROR "HOSMID_BUILD_FUZZERS needs HOSMID_SANITIZE (the asan-ubsan preset)")
  endif()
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
if(HOSMID_BUILD_PYTHON)
  add_subdirectory(python)
endif()
include(cmake/HosmidInstall.cmake)
if(HOSMID_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
