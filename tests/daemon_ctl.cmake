# tests/daemon_ctl.cmake — hrcctl against a running hrcd (issue 4): every socket method
# round-trips through the real built hrcctl, on the table cell with the script world.
if(TARGET hrcd AND TARGET hrcctl AND TARGET sim_script AND TARGET hrc_speech)
  find_package(nlohmann_json 3.10 REQUIRED)
  hrc_test(daemon_ctl_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/daemon_ctl_test.cc
           LIBS nlohmann_json::nlohmann_json TIMEOUT 300 LABELS e2e)
  target_include_directories(daemon_ctl_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(daemon_ctl_test hrcd hrcctl sim_script hrc_speech)
endif()
