# tests/alloc_ctl.cmake — hrcctl's allocation reports (why, allocation summary, gantt)
# against a running hrcd on the crusher cell, by --socket alone (issue 5).
if(TARGET hrcd AND TARGET hrcctl AND TARGET hrc_allocation AND TARGET sim_crusher)
  add_test(NAME alloc_reports_against_a_running_daemon
    COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/alloc/ctl_socket.sh
      $<TARGET_FILE:hrcd> $<TARGET_FILE:hrcctl> ${PROJECT_BINARY_DIR}/hrc-plugins
      ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/alloc_reports_against_a_running_daemon)
  set_tests_properties(alloc_reports_against_a_running_daemon PROPERTIES TIMEOUT 120
    LABELS e2e)
endif()
