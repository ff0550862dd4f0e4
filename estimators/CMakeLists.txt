# estimators: the Estimator interface, one file pair per strategy, the registry.
file(GLOB HOSMID_ESTIMATORS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
hosmid_add_library(estimators
  SOURCES ${HOSMID_ESTIMATORS_SOURCES}
  PUBLIC_DEPS hosmid::solvers hosmid::core
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json)
