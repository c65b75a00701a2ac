# tests/arrows.cmake — `arrows`: no part includes a header across a line it may not cross
# (docs/architecture.md, "Parts and arrows"; the rules are in cmake/check_arrows.cmake).
add_test(NAME arrows
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
                 -P ${PROJECT_SOURCE_DIR}/cmake/check_arrows.cmake)
set_tests_properties(arrows PROPERTIES TIMEOUT 60)

# The compiler enforces the arrows too: a source linked like a plugin (hrc_api, hrc_cell)
# compiles (arrows_compiler_ok), and the same source including a daemon header does not,
# because no library a plugin links exports the repository root (arrows_compiler_refuses:
# the build of its probe must fail on that very include). Both probes are built only by
# these tests (EXCLUDE_FROM_ALL).
if(TARGET hrc_cell)
  foreach(_probe ok cross)
    add_library(arrows_probe_${_probe} OBJECT EXCLUDE_FROM_ALL
                ${PROJECT_SOURCE_DIR}/tests/arrows/probe_plugin.cc)
    target_link_libraries(arrows_probe_${_probe} PRIVATE hrc_api hrc_cell)
  endforeach()
  target_compile_definitions(arrows_probe_cross PRIVATE ARROWS_PROBE_CROSS)
  add_test(NAME arrows_compiler_ok
           COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target arrows_probe_ok)
  add_test(NAME arrows_compiler_refuses
           COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target arrows_probe_cross)
  set_tests_properties(arrows_compiler_ok arrows_compiler_refuses PROPERTIES TIMEOUT 300
                       RUN_SERIAL TRUE)
  set_tests_properties(arrows_compiler_refuses PROPERTIES
                       PASS_REGULAR_EXPRESSION "daemon/host/frames.h: No such file or directory")
endif()
