# bench/restart.cmake — issue 9, defect 2: Core::Open (hrcd's restart) on a daemon log of
# 10k, 100k and 1M records beside store::Verify (`hrcctl log verify`) of the same log.
# Run: build/bench/restart_bench   (figures: docs/performance.md, "Restart")
if(TARGET hrc_core AND TARGET hrc_host)
  add_executable(restart_bench ${CMAKE_CURRENT_LIST_DIR}/restart_bench.cc)
  hrc_defaults(restart_bench)
  target_include_directories(restart_bench PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(restart_bench PRIVATE hrc_core benchmark::benchmark)
  target_compile_definitions(restart_bench PRIVATE
    HRC_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
endif()
