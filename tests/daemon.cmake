# tests/daemon.cmake — end-to-end scenarios of hrcd on the table cell with the
# script world: a whole sequence, kill -9 at seeded random moments with
# restarts, replay --verify, a what-if model, and an altered derived record.
if(TARGET hrcd AND TARGET sim_script)
  hrc_test(daemon_e2e_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/daemon_e2e_test.cc
           LIBS hrc_core TIMEOUT 300 LABELS e2e)
  add_dependencies(daemon_e2e_test hrcd hrcctl sim_script)
  if(TARGET hrc_speech)
    add_dependencies(daemon_e2e_test hrc_speech)
  endif()
endif()
