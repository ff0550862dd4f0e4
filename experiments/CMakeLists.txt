# experiments: the hosmid command-line program and one thin binary per experiment.
file(GLOB HOSMID_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hosmid/*.cc)
hosmid_add_experiment(hosmid
  SOURCES ${HOSMID_CLI_SOURCES}
  DEPS hosmid::estimators hosmid::solvers hosmid::core CLI11::CLI11 fmt::fmt
       nlohmann_json::nlohmann_json)

# Shared experiment code (experiments/support/): the common contract (--out, --quick,
# --seeds, --threads, --resume, --progress), trials over MPI ranks and threads,
# JSON/CSV/Markdown/gnuplot output, the pipelines.
# The git revision is baked in at configure time as a fallback for the run-time one.
execute_process(COMMAND git rev-parse HEAD
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  OUTPUT_VARIABLE HOSMID_CONFIGURE_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_QUIET)
if(NOT HOSMID_CONFIGURE_GIT_REVISION)
  set(HOSMID_CONFIGURE_GIT_REVISION unknown)
endif()
file(GLOB HOSMID_EXPERIMENT_SUPPORT_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cc)
add_library(hosmid_experiment_support STATIC ${HOSMID_EXPERIMENT_SUPPORT_SOURCES})
target_include_directories(hosmid_experiment_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hosmid_experiment_support
  PUBLIC hosmid::estimators hosmid::solvers hosmid::core CLI11::CLI11 fmt::fmt
         nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(hosmid_experiment_support PRIVATE
  HOSMID_EXPERIMENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HOSMID_CONFIGURE_GIT_REVISION="${HOSMID_CONFIGURE_GIT_REVISION}")
hosmid_set_warnings(hosmid_experiment_support)
# MPI only inside support/cluster.cc (HOSMID_WITH_MPI=1 there; a single rank without it).
if(HOSMID_WITH_MPI)
  target_link_libraries(hosmid_experiment_support PRIVATE MPI::MPI_CXX)
  target_compile_definitions(hosmid_experiment_support PRIVATE HOSMID_WITH_MPI=1)
endif()

# One experiment per experiments/exp_*.cc; exp_<name>_support.cc, where there is one, holds
# helpers of experiment <name> alone (its report, its signals) and is built into it.
file(GLOB HOSMID_EXPERIMENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exp_*.cc)
list(FILTER HOSMID_EXPERIMENT_SOURCES EXCLUDE REGEX "_support\\.cc$")
set(HOSMID_EXPERIMENT_NAMES "" CACHE INTERNAL "experiment binaries")
foreach(source ${HOSMID_EXPERIMENT_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  set(helpers "")
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}_support.cc)
    set(helpers ${CMAKE_CURRENT_SOURCE_DIR}/${name}_support.cc)
  endif()
  hosmid_add_experiment(${name}
    SOURCES ${source} ${helpers}
    DEPS hosmid_experiment_support hosmid::estimators hosmid::solvers hosmid::core
         CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)
  list(APPEND names ${name})
endforeach()
set(HOSMID_EXPERIMENT_NAMES "${names}" CACHE INTERNAL "experiment binaries")
