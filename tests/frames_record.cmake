# tests/frames_record.cmake — frame recording end to end (issue 10, item 2; docs/log-format.md
# "Frame segments"): a real Core with the toy camera world and consumer of tests/frames/
# (built by tests/frames.cmake, included before this file) and `record_frames:` in the cell.
if(TARGET hrc_core AND TARGET hrc_frames AND TARGET hrc_test_camera_world)
  hrc_test(frames_record_e2e_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/frames_record_e2e_test.cc
           LIBS hrc_core hrc_host hrc_frames TIMEOUT 300 LABELS e2e)
  target_include_directories(frames_record_e2e_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(frames_record_e2e_test hrc_test_camera_world hrc_test_watcher)
  target_compile_definitions(frames_record_e2e_test PRIVATE
    HRC_TP_CAMERA="$<TARGET_FILE:hrc_test_camera_world>"
    HRC_TP_WATCHER="$<TARGET_FILE:hrc_test_watcher>"
    HRC_FRAMES_MODEL="${CMAKE_CURRENT_LIST_DIR}/frames/frames.yaml")
endif()
