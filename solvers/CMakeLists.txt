# solvers: the only layer that includes Ceres, NLopt or SUNDIALS headers. RAII
# wrappers; the third-party libraries are linked PRIVATE.
file(GLOB HOSMID_SOLVERS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
hosmid_add_library(solvers
  SOURCES ${HOSMID_SOLVERS_SOURCES}
  PUBLIC_DEPS hosmid::core
  PRIVATE_DEPS Ceres::ceres NLopt::nlopt SUNDIALS::cvodes_shared
               SUNDIALS::nvecserial_shared
               SUNDIALS::sunnonlinsolfixedpoint_shared fmt::fmt)
