# python: the Python package hosmid (docs/python.md) — the pybind11 module _hosmid and
# the pure-Python layer hosmid/__init__.py, assembled in build/python/hosmid/ so that
# `PYTHONPATH=build/python /usr/bin/python3 -c "import hosmid"` works; tests under ctest.
set(HOSMID_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/hosmid)

include(GNUInstallDirs)
# NO_EXTRAS: no LTO or stripping (the static libraries are not LTO objects; link fast).
pybind11_add_module(hosmid_python MODULE NO_EXTRAS
  module.cc conversions.cc keywords.cc recording_bindings.cc pipeline_bindings.cc)
set_target_properties(hosmid_python PROPERTIES
  OUTPUT_NAME _hosmid
  LIBRARY_OUTPUT_DIRECTORY ${HOSMID_PYTHON_PACKAGE_DIR})
target_link_libraries(hosmid_python PRIVATE hosmid::estimators hosmid::solvers hosmid::core fmt::fmt)
# pybind11's and Python's headers are system headers (pybind11 marks them so): the
# project's warnings and -Werror apply to our sources only.
hosmid_set_warnings(hosmid_python)
configure_file(hosmid/__init__.py ${HOSMID_PYTHON_PACKAGE_DIR}/__init__.py COPYONLY)

# Installed into <prefix>/lib/pythonX.Y/site-packages/hosmid by default.
set(HOSMID_PYTHON_INSTALL_DIR
  "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
  CACHE STRING "Where `cmake --install` puts the Python package hosmid (relative to the prefix)")
install(TARGETS hosmid_python LIBRARY DESTINATION ${HOSMID_PYTHON_INSTALL_DIR}/hosmid COMPONENT python)
install(FILES hosmid/__init__.py DESTINATION ${HOSMID_PYTHON_INSTALL_DIR}/hosmid COMPONENT python)

if(HOSMID_BUILD_TESTS)
  # The CLI comparisons run build/bin/hosmid; pytest from Debian's python3-pytest.
  add_test(NAME python.tests
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.tests PROPERTIES
    LABELS python TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;HOSMID_BIN=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};PYTHONDONTWRITEBYTECODE=1")
  # The worked example, when matplotlib is there (python3-matplotlib).
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import matplotlib"
    RESULT_VARIABLE HOSMID_NO_MATPLOTLIB OUTPUT_QUIET ERROR_QUIET)
  if(HOSMID_NO_MATPLOTLIB EQUAL 0)
    add_test(NAME python.example.identify_and_plot
      COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/identify_and_plot.py
              --out ${PROJECT_BINARY_DIR}/examples/python)
    set_tests_properties(python.example.identify_and_plot PROPERTIES
      LABELS python TIMEOUT 300
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
  else()
    message(STATUS "hosmid: matplotlib not importable by ${Python3_EXECUTABLE}: "
                   "examples/python/identify_and_plot.py is not run by ctest")
  endif()
endif()
