# bench/frames_record.cmake — issue 10, item 2 (recording half): recording a 640x480 RGB-D
# frame into the frames log beside a bare memcpy of the frame, in the same process.
# Run: build/bench/frames_record_bench [--frames N]   (figures: docs/performance.md, "Frames")
if(TARGET hrc_frames)
  add_executable(frames_record_bench ${CMAKE_CURRENT_LIST_DIR}/frames_record_bench.cc)
  hrc_defaults(frames_record_bench)
  target_link_libraries(frames_record_bench PRIVATE hrc_frames)
endif()
