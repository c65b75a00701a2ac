# tests/crusher_manual.cmake — the crusher cell with a manual task_done from the socket in
# the middle of a run (issue 9, defect 15): the simulated worker's later presses keep the
# durations the seed gives.
if(TARGET hrcd AND TARGET hrcctl AND TARGET sim_crusher AND TARGET hrc_allocation
   AND TARGET hrc_speech)
  hrc_test(crusher_manual_e2e_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/crusher_manual_e2e_test.cc
           LIBS hrc_core TIMEOUT 600 LABELS e2e)
  add_dependencies(crusher_manual_e2e_test hrcd hrcctl sim_crusher hrc_allocation hrc_speech)
endif()
