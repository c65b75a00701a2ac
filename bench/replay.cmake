# bench/replay.cmake — issue 4: `hrcctl replay --verify` speed over a 1,000,000-record
# daemon log (durability none) beside the bare fold of the same inputs.
# Run: build/bench/replay_bench   (figures: docs/performance.md, "Socket API (issue 4)")
if(TARGET hrc_core)
  add_executable(replay_bench ${CMAKE_CURRENT_LIST_DIR}/replay_bench.cc)
  hrc_defaults(replay_bench)
  target_include_directories(replay_bench PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(replay_bench PRIVATE hrc_core benchmark::benchmark)
  target_compile_definitions(replay_bench PRIVATE
    HRC_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
endif()
