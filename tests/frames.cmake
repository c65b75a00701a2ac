# tests/frames.cmake — hrc.frames/1 end to end (issue 10, item 2; docs/plugins.md "Frames"):
# a real Core in process with the toy camera world (test.camera) and the toy consumer
# (test.watcher) of tests/frames/, in their own plugin directory.
if(TARGET hrc_core)
  find_package(nlohmann_json 3.10 REQUIRED)
  set(_fd ${PROJECT_BINARY_DIR}/tests/frames-plugins)
  hrc_add_plugin(hrc_test_camera_world SOURCES ${CMAKE_CURRENT_LIST_DIR}/frames/camera_world.cc
                 OUTPUT_DIR ${_fd} LIBS nlohmann_json::nlohmann_json NO_INSTALL)
  hrc_defaults(hrc_test_camera_world)
  target_include_directories(hrc_test_camera_world PRIVATE ${PROJECT_SOURCE_DIR})
  hrc_add_plugin(hrc_test_watcher SOURCES ${CMAKE_CURRENT_LIST_DIR}/frames/watcher_plugin.cc
                 OUTPUT_DIR ${_fd} LIBS nlohmann_json::nlohmann_json NO_INSTALL)
  hrc_defaults(hrc_test_watcher)
  target_include_directories(hrc_test_watcher PRIVATE ${PROJECT_SOURCE_DIR})
  hrc_test(frames_e2e_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/frames_e2e_test.cc
           LIBS hrc_core hrc_host TIMEOUT 300 LABELS e2e)
  target_include_directories(frames_e2e_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(frames_e2e_test hrc_test_camera_world hrc_test_watcher)
  target_compile_definitions(frames_e2e_test PRIVATE
    HRC_TP_CAMERA="$<TARGET_FILE:hrc_test_camera_world>"
    HRC_TP_WATCHER="$<TARGET_FILE:hrc_test_watcher>"
    HRC_FRAMES_MODEL="${CMAKE_CURRENT_LIST_DIR}/frames/frames.yaml"
    HRC_FRAMES_RT_MODEL="${CMAKE_CURRENT_LIST_DIR}/frames/frames_rt.yaml")
endif()
