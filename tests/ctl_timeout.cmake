# tests/ctl_timeout.cmake — hrcctl never waits for ever (issue 9, defect 14): the built hrcctl
# against a socket that accepts and never answers, and a daemon that stops answering while
# `events --follow` waits; each must end with exit 3 and say why.
if(TARGET hrcctl)
  hrc_test(ctl_timeout_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/ctl_timeout_test.cc
           LIBS nlohmann_json::nlohmann_json Threads::Threads TIMEOUT 120)
  target_include_directories(ctl_timeout_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(ctl_timeout_test hrcctl)
endif()
