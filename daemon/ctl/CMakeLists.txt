# hrcctl — the command-line client. Each part of hrcd contributes its
# subcommands in a ctl_<part>.cc here (registered with HRC_CTL_COMMANDS) and
# links its library to this target from its own CMakeLists.txt:
#   target_link_libraries(hrcctl PRIVATE hrc_store)
add_executable(hrcctl hrcctl.cc)
hrc_defaults(hrcctl)
target_link_libraries(hrcctl PRIVATE hrc_api CLI11::CLI11)
target_include_directories(hrcctl PRIVATE ${PROJECT_SOURCE_DIR})
foreach(part log model socket replay alloc)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ctl_${part}.cc)
    target_sources(hrcctl PRIVATE ctl_${part}.cc)
  endif()
endforeach()
install(TARGETS hrcctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
