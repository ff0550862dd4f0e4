# fuzz: libFuzzer targets (clang only; HOSMID_BUILD_FUZZERS=ON in the asan-ubsan preset, built and run by
# scripts/fuzz in build-asan/). Seeds in fuzz/corpus/<target>/.
hosmid_add_fuzzer(fuzz_recording_csv SOURCES fuzz_recording_csv.cc DEPS hosmid::core)
hosmid_add_fuzzer(fuzz_parameters_json SOURCES fuzz_parameters_json.cc DEPS hosmid::core)
hosmid_add_fuzzer(fuzz_estimator_options_json SOURCES fuzz_estimator_options_json.cc
  DEPS hosmid::estimators hosmid::solvers hosmid::core)
hosmid_add_fuzzer(fuzz_differentiator_options_json SOURCES fuzz_differentiator_options_json.cc
  DEPS hosmid::estimators hosmid::solvers hosmid::core)

# The CLI's sources without its main(): the real subcommands, parsed but not run.
file(GLOB HOSMID_FUZZ_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/experiments/hosmid/*.cc)
list(FILTER HOSMID_FUZZ_CLI_SOURCES EXCLUDE REGEX "/main\\.cc$")
hosmid_add_fuzzer(fuzz_cli SOURCES fuzz_cli.cc ${HOSMID_FUZZ_CLI_SOURCES}
  DEPS hosmid::estimators hosmid::solvers hosmid::core CLI11::CLI11 fmt::fmt
       nlohmann_json::nlohmann_json)
