# tests/streaming.cmake — streaming actions in virtual time (issue 10, item 3;
# docs/plugins.md "Streaming actions"): a real Core in process with the toy 30 Hz world
# (test.ticker) and the streaming perception plugin (test.ext) from daemon/host/testdata.
if(TARGET hrc_core AND TARGET hrc_test_plugin_ext AND TARGET hrc_test_plugin_ticker)
  find_package(nlohmann_json 3.10 REQUIRED)
  hrc_test(streaming_e2e_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/streaming_e2e_test.cc
           LIBS hrc_core TIMEOUT 300 LABELS e2e)
  target_include_directories(streaming_e2e_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(streaming_e2e_test hrc_test_plugin_ext hrc_test_plugin_ticker)
  target_compile_definitions(streaming_e2e_test PRIVATE
    HRC_TP_EXT="$<TARGET_FILE:hrc_test_plugin_ext>"
    HRC_TP_TICKER="$<TARGET_FILE:hrc_test_plugin_ticker>"
    HRC_STREAMING_MODEL="${CMAKE_CURRENT_LIST_DIR}/streaming/streaming.yaml")
endif()
