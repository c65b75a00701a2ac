# tests/alloc_cli.cmake — hrc-alloc (plugins/allocation/hrc_alloc_main.cc, docs/allocation.md):
#  - alloc_reports_against_a_running_daemon: why, summary and gantt against a running hrcd on
#    the crusher cell, by --socket alone, equal to --data-dir (the log read through hrcctl);
#  - alloc_run_instance_file: `hrc-alloc run` on the example instance file prints every
#    policy's makespan and the Gantt chart; a malformed file's error names the line and field.
if(TARGET hrcd AND TARGET hrcctl AND TARGET hrc-alloc AND TARGET hrc_allocation
   AND TARGET sim_crusher)
  add_test(NAME alloc_reports_against_a_running_daemon
    COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/alloc/reports_socket.sh
      $<TARGET_FILE:hrcd> $<TARGET_FILE:hrcctl> $<TARGET_FILE:hrc-alloc>
      ${PROJECT_BINARY_DIR}/hrc-plugins ${PROJECT_SOURCE_DIR}
      ${CMAKE_CURRENT_BINARY_DIR}/alloc_reports_against_a_running_daemon)
  set_tests_properties(alloc_reports_against_a_running_daemon PROPERTIES TIMEOUT 180
    LABELS e2e)
endif()
if(TARGET hrc-alloc)
  add_test(NAME alloc_run_instance_file
    COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/alloc/run_instance.sh $<TARGET_FILE:hrc-alloc>
      ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/alloc_run_instance_file)
  set_tests_properties(alloc_run_instance_file PROPERTIES TIMEOUT 60)
endif()
