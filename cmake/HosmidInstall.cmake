# `cmake --install build --prefix P`: the libraries, their headers under
# P/include/hosmid/<layer>/ and the package hosmid (P/lib/cmake/hosmid/) that
# `find_package(hosmid)` loads: targets hosmid::core, hosmid::solvers, hosmid::estimators.
# The libraries are static, so their private dependencies (Ceres, NLopt, SUNDIALS, fmt,
# nlohmann_json) are link dependencies of the consumer: hosmidConfig.cmake finds them.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# A layer's internal/ folder (solvers/internal: headers that name Ceres types) is not
# installed: nothing public includes it.
foreach(layer core solvers estimators)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${layer}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hosmid/${layer}
          COMPONENT devel FILES_MATCHING PATTERN "*.h" PATTERN "internal" EXCLUDE)
endforeach()
install(TARGETS hosmid_core hosmid_solvers hosmid_estimators EXPORT hosmidTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT devel)
install(EXPORT hosmidTargets NAMESPACE hosmid:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hosmid
        COMPONENT devel)

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/hosmidConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/hosmidConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hosmid)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/hosmidConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/hosmidConfig.cmake
              ${PROJECT_BINARY_DIR}/cmake/hosmidConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hosmid COMPONENT devel)

# The package stays working: install to a prefix inside the build tree, then configure,
# build and run examples/cmake-consumer against it on a small simulated record.
if(HOSMID_BUILD_TESTS AND HOSMID_BUILD_EXPERIMENTS)
  set(consumer ${PROJECT_BINARY_DIR}/examples/cmake-consumer)
  add_test(NAME install.cmake_consumer
    COMMAND ${CMAKE_COMMAND}
      -DHOSMID_BUILD_DIR=${PROJECT_BINARY_DIR} -DHOSMID_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DWORK_DIR=${consumer} -DHOSMID_CLI=$<TARGET_FILE:hosmid>
      -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
      -P ${PROJECT_SOURCE_DIR}/cmake/TestCmakeConsumer.cmake)
  set_tests_properties(install.cmake_consumer PROPERTIES LABELS install TIMEOUT 600)
endif()
