# daemon/frames/ — frame recording (lib hrc_frames): the `record_frames:` of a cell written
# into DATA_DIR/frames as a store log of its own, read back by `hrcctl frames`
# (docs/log-format.md, "Frame segments"). No OpenCV or PCL here: PNG export (libpng) lives in
# hrcctl's ctl_frames.cc only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HRC_FRAMES_XXHASH REQUIRED IMPORTED_TARGET libxxhash)

add_library(hrc_frames STATIC frame_record.cc recorder.cc frames_log.cc ring_recorder.cc)
hrc_defaults(hrc_frames)
target_include_directories(hrc_frames PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hrc_frames
  PUBLIC hrc_api hrc_store hrc_host nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE PkgConfig::HRC_FRAMES_XXHASH)

hrc_test(frames_recorder_test SOURCES recorder_test.cc LIBS hrc_frames TIMEOUT 120)
hrc_test(frames_ring_recorder_test SOURCES ring_recorder_test.cc LIBS hrc_frames TIMEOUT 120)

# `hrcctl frames` (daemon/ctl/ctl_frames.cc): hrcctl is configured before this folder, so
# its source and libraries are added here (daemon/ctl/CMakeLists.txt).
if(TARGET hrcctl AND EXISTS ${PROJECT_SOURCE_DIR}/daemon/ctl/ctl_frames.cc)
  find_package(PNG REQUIRED)
  target_sources(hrcctl PRIVATE ${PROJECT_SOURCE_DIR}/daemon/ctl/ctl_frames.cc)
  target_link_libraries(hrcctl PRIVATE hrc_frames PNG::PNG)
  # The hrcctl test: record frames, export them with the built hrcctl, read the PNGs back.
  hrc_test(ctl_frames_test SOURCES ${PROJECT_SOURCE_DIR}/daemon/ctl/ctl_frames_test.cc
           LIBS hrc_frames PNG::PNG TIMEOUT 120)
  if(TARGET ctl_frames_test)
    add_dependencies(ctl_frames_test hrcctl)
  endif()
endif()
