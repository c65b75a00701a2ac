# tests/arrows.cmake — `arrows`: no part includes a header across a line it may not cross
# (docs/architecture.md, "Parts and arrows"; the rules are in cmake/check_arrows.cmake).
add_test(NAME arrows
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
                 -P ${PROJECT_SOURCE_DIR}/cmake/check_arrows.cmake)
set_tests_properties(arrows PROPERTIES TIMEOUT 60)
