# Helper functions: one per artifact kind (library, test, benchmark, experiment).

# Warnings on every hosmid target; -Werror unless HOSMID_WERROR is OFF.
function(hosmid_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
    -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual -Wnull-dereference
    -Wdouble-promotion -Wimplicit-fallthrough)
  if(HOSMID_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
    # GCC 12's -Wmaybe-uninitialized misfires on the destructor of a std::map member of an
    # option-struct temporary inlined at -O2 (libstdc++'s _Rb_tree header): kept as a
    # warning, not an error.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      target_compile_options(${target} PRIVATE -Wno-error=maybe-uninitialized)
    endif()
  endif()
  if(HOSMID_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
  target_compile_features(${target} PUBLIC cxx_std_20)
endfunction()

# hosmid_add_library(<layer> SOURCES ... ) -> target hosmid_<layer>, alias hosmid::<layer>.
function(hosmid_add_library layer)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(hosmid_${layer} STATIC ${ARG_SOURCES})
  add_library(hosmid::${layer} ALIAS hosmid_${layer})
  # Headers include each other rooted at the repository ("core/recording.h"); installed
  # under include/hosmid/<layer>/, both "core/recording.h" and <hosmid/core/recording.h>
  # resolve (cmake/HosmidInstall.cmake).
  target_include_directories(hosmid_${layer} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:include> $<INSTALL_INTERFACE:include/hosmid>)
  set_target_properties(hosmid_${layer} PROPERTIES EXPORT_NAME ${layer})
  target_link_libraries(hosmid_${layer} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  hosmid_set_warnings(hosmid_${layer})
  # Position-independent, so that the Python module (python/) and consumers' shared
  # libraries can link the static libraries. Without semantic interposition GCC still
  # inlines and specializes calls within a library as it does for executables.
  set_target_properties(hosmid_${layer} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(hosmid_${layer} PRIVATE -fno-semantic-interposition)
  endif()
endfunction()

# hosmid_add_test(<name> SOURCES ... DEPS ...) -> one GoogleTest binary, tests discovered.
function(hosmid_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
  hosmid_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "HOSMID_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# hosmid_add_benchmark(<name> SOURCES ...) -> build/bin/<name>, smoke-run under ctest
# with a tiny minimum time so that it cannot rot.
function(hosmid_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark)
  hosmid_set_warnings(${name})
  if(HOSMID_BUILD_TESTS)
    add_test(NAME smoke.${name}
      COMMAND ${name} --benchmark_min_time=0.001 --benchmark_filter=.
              --benchmark_repetitions=1)
    set_tests_properties(smoke.${name} PROPERTIES LABELS smoke TIMEOUT 300)
  endif()
endfunction()

# hosmid_add_experiment(<name> SOURCES ...) -> build/bin/<name>.
function(hosmid_add_experiment name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  hosmid_set_warnings(${name})
endfunction()

# hosmid_add_fuzzer(<name> SOURCES ... DEPS ...) -> build-asan/bin/<name>, a libFuzzer
# binary (HOSMID_BUILD_FUZZERS, the asan-ubsan preset; scripts/fuzz runs it on
# fuzz/corpus/<name>/). Its own sources are coverage-instrumented.
function(hosmid_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  hosmid_set_warnings(${name})
endfunction()

# hosmid_fuzz_coverage(<source>...): with HOSMID_BUILD_FUZZERS, these sources of the
# current directory's library are instrumented for libFuzzer's coverage (the code that
# parses outside input, which the fuzz targets of fuzz/ explore). The numerical code is
# not: the coverage callbacks would slow the sanitizer tree's unit tests for nothing.
function(hosmid_fuzz_coverage)
  if(HOSMID_BUILD_FUZZERS)
    set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
  endif()
endfunction()
