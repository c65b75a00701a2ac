# store/ — hrc_store: the append-only event log (issue 2; format in docs/log-format.md).
find_package(Threads REQUIRED)

add_library(hrc_store STATIC
  crc32c.cc
  file_system.cc
  record.cc
  recovery.cc
  scan.cc
  segment.cc
  snapshot.cc
  store.cc
  writer.cc)
hrc_defaults(hrc_store)
hrc_export_folders(hrc_store store)
target_link_libraries(hrc_store PUBLIC hrc_api Threads::Threads)

# Tests (issue 2, tests 1-12; each test's number is in its name or comment).
# crash_loop_test fork+execs store_crash_child, which appends with policy
# `always` and prints each acknowledged seq; the test kill -9s it.
if(HRC_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/crash_child.cc)
  add_executable(store_crash_child crash_child.cc)
  hrc_defaults(store_crash_child)
  target_link_libraries(store_crash_child PRIVATE hrc_store)
endif()
foreach(t crc32c record segment recovery writer power_loss snapshot crash_loop hrcctl_log
          scan)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}_test.cc)
    continue()
  endif()
  set(_srcs ${t}_test.cc)
  if(NOT t STREQUAL "crc32c" AND NOT t STREQUAL "record")
    list(APPEND _srcs test_util.cc)
  endif()
  hrc_test(store_${t}_test SOURCES ${_srcs} LIBS hrc_store TIMEOUT 300)
endforeach()
if(TARGET store_crash_loop_test AND TARGET store_crash_child)
  add_dependencies(store_crash_loop_test store_crash_child)
  set_tests_properties(store_crash_loop_test PROPERTIES ENVIRONMENT
    "HRC_SOURCE_DIR=${PROJECT_SOURCE_DIR};HRC_BINARY_DIR=${PROJECT_BINARY_DIR};HRC_CRASH_CHILD=$<TARGET_FILE:store_crash_child>")
endif()
if(TARGET store_hrcctl_log_test)
  add_dependencies(store_hrcctl_log_test hrcctl)  # daemon/ctl is always configured
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/record_fuzz.cc)
  hrc_fuzz(record_fuzz SOURCES record_fuzz.cc LIBS hrc_store)
endif()
