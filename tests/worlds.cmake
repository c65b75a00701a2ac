# tests/worlds.cmake — issue 10, item 4: several worlds per cell. hrcd on the table cell
# with two worlds (the script world sim.script and tests/worlds/ticker_world.cc, a world
# that proposes an observation every period) run twice with one seed: identical canonical
# logs, both worlds' events in them, and a kill -9 restart that resumes both.
# The ticker lands in its own directory, so no other cell loads it.
if(TARGET hrcd AND TARGET sim_script AND TARGET hrc_core)
  hrc_add_plugin(hrc_test_ticker_world SOURCES ${CMAKE_CURRENT_LIST_DIR}/worlds/ticker_world.cc
                 OUTPUT_DIR ${PROJECT_BINARY_DIR}/tests/ticker-plugins NO_INSTALL)
  hrc_defaults(hrc_test_ticker_world)
  find_package(nlohmann_json 3.10 REQUIRED)
  target_link_libraries(hrc_test_ticker_world PRIVATE nlohmann_json::nlohmann_json)
  hrc_test(worlds_e2e_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/worlds_e2e_test.cc
           LIBS hrc_core TIMEOUT 300 LABELS e2e)
  target_include_directories(worlds_e2e_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(worlds_e2e_test hrcd hrcctl sim_script hrc_test_ticker_world)
  target_compile_definitions(worlds_e2e_test PRIVATE
    HRC_TICKER_DIR="${PROJECT_BINARY_DIR}/tests/ticker-plugins")
  if(TARGET hrc_speech)
    add_dependencies(worlds_e2e_test hrc_speech)
  endif()
endif()
