# bench/alloc.cmake — issue 5: allocation makespan against the exact optimum and a lower
# bound, per policy, over the crusher instance and the seeded generator families.
# Run: build/bench/alloc_bench [--quick] [--filter SUBSTR] [--json FILE] [--instances DIR]
# Figures: docs/performance.md, "Allocation (issue 5)".
if(TARGET hrc_alloc)
  add_executable(alloc_bench ${CMAKE_CURRENT_SOURCE_DIR}/alloc_bench.cc)
  hrc_defaults(alloc_bench)
  target_link_libraries(alloc_bench PRIVATE hrc_alloc)
  target_compile_definitions(alloc_bench PRIVATE HRC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
