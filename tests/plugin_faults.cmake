# tests/plugin_faults.cmake — hrcd end to end with a misbehaving plugin (test.faulty,
# daemon/host/testdata/faulty_plugin.cc) on the table cell with the script world: a
# speech plugin that throws, one that never answers, an action that is never answered,
# and an abort while a message is unanswered (issue 9, defects 11 and 12).
if(TARGET hrcd AND TARGET sim_script AND TARGET hrc_test_plugin_faulty)
  hrc_test(plugin_faults_e2e_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/plugin_faults_e2e_test.cc
           LIBS hrc_core TIMEOUT 300 LABELS e2e)
  add_dependencies(plugin_faults_e2e_test hrcd hrcctl sim_script hrc_test_plugin_faulty)
  if(TARGET hrc_speech)
    add_dependencies(plugin_faults_e2e_test hrc_speech)
  endif()
  target_compile_definitions(plugin_faults_e2e_test PRIVATE
    HRC_FAULTY_DIR="$<TARGET_FILE_DIR:hrc_test_plugin_faulty>")
endif()
