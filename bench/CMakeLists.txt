# bench/ — Google Benchmark programs; each prints its in-process baseline and
# the ratio. Each area has a bench/<area>.cmake. Figures: docs/performance.md.
find_package(benchmark REQUIRED)
file(GLOB _hrc_bench_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT _hrc_bench_parts)
foreach(part ${_hrc_bench_parts})
  include(${part})
endforeach()
