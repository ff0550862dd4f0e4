# ctest install.cmake_consumer (cmake/HosmidInstall.cmake), run with cmake -P:
# installs the build's devel component to WORK_DIR/prefix, simulates a short record with
# the CLI, then configures, builds and runs examples/cmake-consumer against the prefix.
# Needs HOSMID_BUILD_DIR, HOSMID_SOURCE_DIR, WORK_DIR, HOSMID_CLI, CMAKE_CXX_COMPILER.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "failed (${code}): ${ARGN}\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --install ${HOSMID_BUILD_DIR} --prefix ${prefix} --component devel)
foreach(file include/hosmid/estimators/identify.h lib/cmake/hosmid/hosmidConfig.cmake
             lib/cmake/hosmid/hosmidConfigVersion.cmake lib/cmake/hosmid/hosmidTargets.cmake)
  if(NOT EXISTS ${prefix}/${file})
    message(FATAL_ERROR "not installed: ${prefix}/${file}")
  endif()
endforeach()

run(${HOSMID_CLI} simulate --output ${WORK_DIR}/record.csv --duration 3 --rate 1000 --noise 1e-6)
run(${CMAKE_COMMAND} -S ${HOSMID_SOURCE_DIR}/examples/cmake-consumer -B ${WORK_DIR}/build
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/identify_csv ${WORK_DIR}/record.csv)
message(STATUS "identify_csv:\n${out}")
if(NOT out MATCHES "^output-error: success" OR NOT out MATCHES "\n  Jy ")
  message(FATAL_ERROR "unexpected output of identify_csv:\n${out}")
endif()
