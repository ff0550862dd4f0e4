# core: the model, recordings, excitations, noise, differentiators, the differentiated
# dataset, metrics. No solver library headers here (docs/conventions.md §7 layering).
file(GLOB HOSMID_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cc)
hosmid_add_library(core
  SOURCES ${HOSMID_CORE_SOURCES}
  PUBLIC_DEPS Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS nlohmann_json::nlohmann_json fmt::fmt)
# What the fuzz targets parse (fuzz/): the recording CSV and parameters JSON readers and
# the differentiator options and their JSON.
hosmid_fuzz_coverage(recording.cc file_checks.cc parameters.cc differentiator_options.cc
                     options_visitor.cc options_json.cc)
