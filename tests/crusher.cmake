# tests/crusher.cmake — hrcd end to end on the crusher cell (config/cells/crusher.yaml)
# with the crusher world (sim/crusher) and the allocation plugin: each policy runs to the
# final state and verifies; the same seed twice gives the same final state.
if(TARGET hrcd AND TARGET hrcctl AND TARGET sim_crusher AND TARGET hrc_allocation
   AND TARGET hrc_speech)
  hrc_test(crusher_e2e_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/crusher_e2e_test.cc
           LIBS hrc_core hrc_alloc TIMEOUT 1200 LABELS e2e)
  add_dependencies(crusher_e2e_test hrcd hrcctl sim_crusher hrc_allocation hrc_speech)
endif()
