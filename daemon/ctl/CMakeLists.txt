# hrcctl — the command-line client. Each part of hrcd contributes its
# subcommands in a ctl_<part>.cc here (registered with HRC_CTL_COMMANDS) and
# links its library to this target from its own CMakeLists.txt:
#   target_link_libraries(hrcctl PRIVATE hrc_store)
add_executable(hrcctl hrcctl.cc)
hrc_defaults(hrcctl)
target_link_libraries(hrcctl PRIVATE hrc_api CLI11::CLI11)
target_include_directories(hrcctl PRIVATE ${PROJECT_SOURCE_DIR})
# hrcctl links no plugin code: the allocation commands are hrc-alloc's
# (plugins/allocation/hrc_alloc_main.cc).
foreach(part log model socket replay)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ctl_${part}.cc)
    target_sources(hrcctl PRIVATE ctl_${part}.cc)
  endif()
endforeach()
target_sources(hrcctl PRIVATE state_text.cc)
target_link_libraries(hrcctl PRIVATE nlohmann_json::nlohmann_json)
# store/ is configured before daemon/, so the store's link line lives here.
if(TARGET hrc_store AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ctl_log.cc)
  target_link_libraries(hrcctl PRIVATE hrc_store nlohmann_json::nlohmann_json)
endif()
install(TARGETS hrcctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# `hrcctl model` end to end (runs the built hrcctl from $HRC_BINARY_DIR/daemon/ctl).
hrc_test(ctl_model_test SOURCES ctl_model_test.cc LIBS CLI11::CLI11 TIMEOUT 60)
if(TARGET ctl_model_test)
  target_include_directories(ctl_model_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(ctl_model_test hrcctl)
endif()
# The text forms of replies (state, plugins, status), without a daemon.
hrc_test(state_text_test SOURCES state_text_test.cc state_text.cc
         LIBS nlohmann_json::nlohmann_json TIMEOUT 30)
if(TARGET state_text_test)
  target_include_directories(state_text_test PRIVATE ${PROJECT_SOURCE_DIR})
endif()
