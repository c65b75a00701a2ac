# tests/store_diskfull.cmake — issue 9, defect 7: hrcd whose data directory fills up at a
# segment roll goes read-only and keeps serving reads (a small tmpfs mounted by the test:
# needs root, skips with a message otherwise).
if(TARGET hrcd AND TARGET hrc_store)
  hrc_test(store_diskfull_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/store_diskfull_test.cc
           LIBS hrc_store nlohmann_json::nlohmann_json TIMEOUT 300 LABELS e2e)
  target_include_directories(store_diskfull_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(store_diskfull_test hrcd)
endif()
