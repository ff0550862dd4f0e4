# estimators: the Estimator interface, one file pair per strategy, the registry.
file(GLOB HOSMID_ESTIMATORS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
hosmid_add_library(estimators
  SOURCES ${HOSMID_ESTIMATORS_SOURCES}
  PUBLIC_DEPS hosmid::solvers hosmid::core
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json)
# What the fuzz targets parse (fuzz/): the estimator options JSON and the option tables,
# the --fix / --bound constraints, the registry's names, the differentiator request rules.
hosmid_fuzz_coverage(estimator_options.cc strategy_options.cc parameter_constraints.cc
                     registry.cc differentiator_request.cc)
