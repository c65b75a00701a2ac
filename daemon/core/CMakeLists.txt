# daemon/core/ — hrc_core (events, config, the core loop, replay, the rpc Backend)
# and the hrcd binary.
set(_core_sources events.cc config.cc cell_record.cc)
set(_core_libs hrc_api hrc_cell nlohmann_json::nlohmann_json yaml-cpp spdlog::spdlog
    Threads::Threads)
set(_core_full FALSE)
if(TARGET hrc_store AND TARGET hrc_model AND TARGET hrc_host AND TARGET hrc_rpc)
  set(_core_full TRUE)
  list(APPEND _core_sources core.cc core_open.cc core_world.cc core_backend.cc replay.cc
       rerun.cc core_frames.cc)
  list(APPEND _core_libs hrc_store hrc_model hrc_host hrc_rpc hrc_frames)
endif()

add_library(hrc_core ${_core_sources})
hrc_defaults(hrc_core)
target_include_directories(hrc_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hrc_core PUBLIC ${_core_libs})
target_compile_definitions(hrc_core PUBLIC HRCD_VERSION="${PROJECT_VERSION}")
# One plugin path: the daemon's default plugin_dirs is where hrc_add_plugin installs
# (api/cmake/hrcPlugin.cmake: lib/hrcd/plugins under the prefix). config.cc only, so no
# other file's command line changes.
set_property(SOURCE config.cc APPEND PROPERTY COMPILE_DEFINITIONS
             HRCD_DEFAULT_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/lib/hrcd/plugins")

hrc_test(core_events_test SOURCES events_test.cc LIBS hrc_core TIMEOUT 60)
hrc_test(core_config_test SOURCES config_test.cc cell_record_test.cc LIBS hrc_core TIMEOUT 60)
hrc_fuzz(config_fuzz SOURCES config_fuzz.cc LIBS hrc_core)

if(_core_full)
  add_executable(hrcd hrcd.cc)
  hrc_defaults(hrcd)
  target_link_libraries(hrcd PRIVATE hrc_core CLI11::CLI11)
  install(TARGETS hrcd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  target_link_libraries(hrcctl PRIVATE hrc_core)
endif()
if(NOT _core_full AND TARGET hrcctl)
  # ctl_replay.cc needs the whole core; leave it out until every part exists.
  get_target_property(_ctl_srcs hrcctl SOURCES)
  list(FILTER _ctl_srcs EXCLUDE REGEX "ctl_replay\\.cc$")
  set_target_properties(hrcctl PROPERTIES SOURCES "${_ctl_srcs}")
endif()
