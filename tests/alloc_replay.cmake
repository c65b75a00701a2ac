# tests/alloc_replay.cmake — replay's pure re-run of allocation.allocate on a hand-built log
# fragment: the allocation library and the core together (docs/architecture.md, "Restart
# and replay").
if(TARGET hrcd AND TARGET hrc_alloc)
  hrc_test(alloc_replay_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/alloc_replay_test.cc
           LIBS hrc_alloc hrc_core TIMEOUT 60)
endif()
