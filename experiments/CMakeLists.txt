# experiments: the hosmid command-line program and one thin binary per experiment.
file(GLOB HOSMID_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hosmid/*.cc)
hosmid_add_experiment(hosmid
  SOURCES ${HOSMID_CLI_SOURCES}
  DEPS hosmid::estimators hosmid::solvers hosmid::core CLI11::CLI11 fmt::fmt
       nlohmann_json::nlohmann_json)

# One experiment per experiments/exp_*.cc.
file(GLOB HOSMID_EXPERIMENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exp_*.cc)
foreach(source ${HOSMID_EXPERIMENT_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  hosmid_add_experiment(${name}
    SOURCES ${source}
    DEPS hosmid::estimators hosmid::solvers hosmid::core CLI11::CLI11 fmt::fmt
         nlohmann_json::nlohmann_json Threads::Threads)
endforeach()
