# bench/frames.cmake — issue 10, item 2: a 640x480 RGB-D frame from a producer plugin to two
# consumer plugins through the plugin host (hrc.frames/1), beside a bare memcpy of the frame.
# Run: build/bench/frames_bench [--frames N]   (figures: docs/performance.md, "Frames")
if(TARGET hrc_host)
  find_package(nlohmann_json 3.10 REQUIRED)
  set(_bfd ${CMAKE_CURRENT_BINARY_DIR}/frames-plugins)
  hrc_add_plugin(hrc_bench_camera SOURCES ${CMAKE_CURRENT_LIST_DIR}/frames/bench_camera.cc
                 OUTPUT_DIR ${_bfd} LIBS nlohmann_json::nlohmann_json NO_INSTALL)
  hrc_defaults(hrc_bench_camera)
  hrc_add_plugin(hrc_bench_consumer SOURCES ${CMAKE_CURRENT_LIST_DIR}/frames/bench_consumer.cc
                 OUTPUT_DIR ${_bfd} LIBS nlohmann_json::nlohmann_json NO_INSTALL)
  hrc_defaults(hrc_bench_consumer)
  add_executable(frames_bench ${CMAKE_CURRENT_LIST_DIR}/frames_bench.cc)
  hrc_defaults(frames_bench)
  target_include_directories(frames_bench PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(frames_bench PRIVATE hrc_host benchmark::benchmark)
  add_dependencies(frames_bench hrc_bench_camera hrc_bench_consumer)
  target_compile_definitions(frames_bench PRIVATE
    HRC_BENCH_CAMERA="$<TARGET_FILE:hrc_bench_camera>"
    HRC_BENCH_CONSUMER="$<TARGET_FILE:hrc_bench_consumer>")
endif()
