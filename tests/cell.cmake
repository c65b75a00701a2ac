# tests/cell.cmake — the cell description end to end (issue 10, item 5; docs/cell.md):
# hrcd records it in the run start, plugins take it from hrc.cell/1 (their config_dir does
# not exist), and replay --verify passes after the cell files are deleted or changed.
if(TARGET hrcd AND TARGET hrcctl AND TARGET sim_crusher AND TARGET hrc_allocation
   AND TARGET hrc_speech)
  hrc_test(cell_replay_e2e_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/cell_replay_e2e_test.cc
           LIBS hrc_core TIMEOUT 600 LABELS e2e)
  target_include_directories(cell_replay_e2e_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(cell_replay_e2e_test hrcd hrcctl sim_crusher hrc_allocation hrc_speech)
endif()
