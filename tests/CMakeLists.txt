# tests: mirrors the source tree; one GoogleTest binary per layer.
file(GLOB HOSMID_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cc)
foreach(layer core solvers estimators experiments)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_test.cc)
  if(layer STREQUAL "experiments" AND NOT TARGET hosmid_experiment_support)
    list(FILTER sources EXCLUDE REGEX "/(trials|study)_test\\.cc$")
  endif()
  if(sources)
    hosmid_add_test(hosmid_${layer}_tests
      SOURCES ${sources} ${HOSMID_TEST_SUPPORT}
      DEPS hosmid::estimators hosmid::solvers hosmid::core fmt::fmt)
    target_compile_definitions(hosmid_${layer}_tests PRIVATE
      HOSMID_BINARY_DIR="${CMAKE_BINARY_DIR}" HOSMID_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endforeach()

# The CLI tests run the real build/bin/hosmid; trials_test and study_test use experiments/support.
if(TARGET hosmid_experiments_tests AND TARGET hosmid)
  add_dependencies(hosmid_experiments_tests hosmid)
endif()
if(TARGET hosmid_experiments_tests AND TARGET hosmid_experiment_support)
  target_link_libraries(hosmid_experiments_tests PRIVATE hosmid_experiment_support)
endif()

# Smoke tests of the experiment binaries: each runs with --quick into
# build/smoke/<name>/ and must produce its JSON, CSV, Markdown and PNG outputs.
if(HOSMID_BUILD_EXPERIMENTS)
  set(expected_exp_paper_tables tables.md table1.csv table2.csv trials.csv table1_bars.png
      table2_bars.png)
  set(expected_exp_differentiator errors.md errors.csv series_noiseless.csv series_noisy.csv
      derivatives_noiseless.png derivatives_noisy.png error_history.png)
  set(expected_exp_differentiator_held_out held_out.md records.csv windows.csv windows.png)
  set(expected_exp_model_validation deviations.md deviations.csv trajectories_noiseless.csv
      validation_noiseless.png validation_noisy.png)
  set(expected_exp_noise_sweep summary.md summary.csv trials.csv rmse_vs_noise.csv
      rmse_vs_noise.png efficiency.png)
  set(expected_exp_validation validation.md summary.csv trials.csv ranking.csv ranking.png)
  set(expected_exp_excitation_design excitation_design.md summary.csv trials.csv
      record_length.csv paper_pipeline.csv series.csv torques_responses.png crlb_bars.png
      rmse_bars.png)
  set(expected_exp_order_sweep order_sweep.md derivatives.csv parameters.csv order_sweep.csv
      order_sweep.png)
  set(expected_exp_disturbance summary.md summary.csv trials.csv honesty.csv honesty.png)
  foreach(name IN LISTS HOSMID_EXPERIMENT_NAMES)
    # Commas: a ';' list would be split into separate arguments by add_test.
    string(REPLACE ";" "," expected "${expected_${name}}")
    add_test(NAME smoke.${name}
      COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:${name}> -DNAME=${name}
              -DOUT=${CMAKE_BINARY_DIR}/smoke/${name} -DEXPECTED=${expected}
              -P ${CMAKE_CURRENT_SOURCE_DIR}/experiments/check_experiment.cmake)
    set_tests_properties(smoke.${name} PROPERTIES LABELS smoke TIMEOUT 300)
  endforeach()

  # Trials across processes (experiments/support/trials.h) on the quick noise sweep: an
  # interrupted run resumed, and (with MPI and a launcher) 2 ranks against 1 process.
  find_program(HOSMID_PYTHON3 NAMES python3)
  if(HOSMID_PYTHON3 AND TARGET exp_noise_sweep)
    set(trial_runs ${HOSMID_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/experiments/trial_runs_test.py)
    set(launcher "")
    if(HOSMID_WITH_MPI AND MPIEXEC_EXECUTABLE)
      set(launcher ${MPIEXEC_EXECUTABLE})
      add_test(NAME experiments.mpi_equals_single_process
        COMMAND ${trial_runs} mpi $<TARGET_FILE:exp_noise_sweep>
                ${CMAKE_BINARY_DIR}/trial_runs/mpi ${MPIEXEC_EXECUTABLE})
      set_tests_properties(experiments.mpi_equals_single_process PROPERTIES TIMEOUT 300)
    endif()
    add_test(NAME experiments.resume_after_kill
      COMMAND ${trial_runs} resume $<TARGET_FILE:exp_noise_sweep>
              ${CMAKE_BINARY_DIR}/trial_runs/resume ${launcher})
    set_tests_properties(experiments.resume_after_kill PROPERTIES TIMEOUT 300)
  endif()
endif()

# tests/solvers/ceres_logging_test.cc solves through solvers/internal/ceres_logging.h, the
# solvers-internal header that includes Ceres (and reads glog's flags).
if(TARGET hosmid_solvers_tests)
  target_link_libraries(hosmid_solvers_tests PRIVATE Ceres::ceres)
endif()

# The tree's structural rules (docs/architecture.md, "Rules the tree keeps"): source
# files ≤ 650 lines, functions ≤ 150 lines outside tests/, no estimator name compared or
# made outside the registry.
find_program(HOSMID_RULES_PYTHON3 NAMES python3)
if(HOSMID_RULES_PYTHON3)
  add_test(NAME source.rules
    COMMAND ${HOSMID_RULES_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_source_rules.py ${PROJECT_SOURCE_DIR})
  set_tests_properties(source.rules PROPERTIES TIMEOUT 120)
endif()
