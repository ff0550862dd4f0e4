# bench: Google Benchmark binaries, one per bench/bench_*.cc, each smoke-run under ctest.
file(GLOB HOSMID_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cc)
foreach(source ${HOSMID_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  hosmid_add_benchmark(${name}
    SOURCES ${source}
    DEPS hosmid::estimators hosmid::solvers hosmid::core fmt::fmt)
endforeach()
