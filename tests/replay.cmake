# tests/replay.cmake — replay re-runs pure plugins through the ABI (issue 10, item 6;
# docs/architecture.md "Restart and replay", docs/plugins.md "Re-runnable actions"):
#  - replay_rerun_test: PluginRerunner on hand-made run starts with the what-if plugin
#    (hash check, missing file, --plugin, routes), and FirstJsonDifference;
#  - replay_e2e_test: a recorded crusher run replayed with --verify through the recorded
#    allocation .so, a what-if with another build, and a changed .so refused.
# The what-if plugin shares the allocation plugin's id, so it lands in its own directory,
# never in the in-tree plugin directory.
if(TARGET hrc_core AND TARGET hrcd)
  find_package(nlohmann_json 3.10 REQUIRED)
  hrc_add_plugin(hrc_test_whatif_allocation SOURCES ${CMAKE_CURRENT_LIST_DIR}/replay/whatif_plugin.cc
                 LIBS nlohmann_json::nlohmann_json
                 OUTPUT_DIR ${PROJECT_BINARY_DIR}/tests/replay-plugins NO_INSTALL)
  hrc_defaults(hrc_test_whatif_allocation)
  hrc_test(replay_rerun_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/replay_rerun_test.cc
           LIBS hrc_core TIMEOUT 120)
  if(TARGET replay_rerun_test)
    target_include_directories(replay_rerun_test PRIVATE ${PROJECT_SOURCE_DIR})
    add_dependencies(replay_rerun_test hrc_test_whatif_allocation)
    target_compile_definitions(replay_rerun_test PRIVATE
      HRC_WHATIF_SO="$<TARGET_FILE:hrc_test_whatif_allocation>")
  endif()
  if(TARGET hrcctl AND TARGET sim_crusher AND TARGET hrc_allocation AND TARGET hrc_speech)
    hrc_test(replay_e2e_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/replay_e2e_test.cc
             LIBS hrc_core TIMEOUT 600 LABELS e2e)
    if(TARGET replay_e2e_test)
      target_include_directories(replay_e2e_test PRIVATE ${PROJECT_SOURCE_DIR})
      add_dependencies(replay_e2e_test hrcd hrcctl sim_crusher hrc_allocation hrc_speech
                       hrc_test_whatif_allocation)
      target_compile_definitions(replay_e2e_test PRIVATE
        HRC_WHATIF_SO="$<TARGET_FILE:hrc_test_whatif_allocation>")
    endif()
  endif()
endif()
