# tests: mirrors the source tree; one GoogleTest binary per layer.
file(GLOB HOSMID_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cc)
foreach(layer core solvers estimators experiments)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_test.cc)
  if(sources)
    hosmid_add_test(hosmid_${layer}_tests
      SOURCES ${sources} ${HOSMID_TEST_SUPPORT}
      DEPS hosmid::estimators hosmid::solvers hosmid::core fmt::fmt)
    target_compile_definitions(hosmid_${layer}_tests PRIVATE
      HOSMID_BINARY_DIR="${CMAKE_BINARY_DIR}" HOSMID_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endforeach()

# The CLI tests run the real build/bin/hosmid.
if(TARGET hosmid_experiments_tests AND TARGET hosmid)
  add_dependencies(hosmid_experiments_tests hosmid)
endif()
