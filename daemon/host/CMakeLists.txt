# daemon/host/ — the plugin host (lib hrc_host): dlopen, checks, worker pool, watchdog.
add_library(hrc_host plugin_host.cc plugin_host_load.cc plugin_host_dispatch.cc
            plugin_host_services.cc plugin_host_frames.cc frames.cc
            world_thread.cc)
hrc_defaults(hrc_host)
# frames.cc: XXH3 content hashes of camera frames (libxxhash-dev, docs/plugins.md "Frames").
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
target_include_directories(hrc_host PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hrc_host
  PUBLIC hrc_api nlohmann_json::nlohmann_json
  PRIVATE hrc_cell OpenSSL::Crypto Threads::Threads PkgConfig::XXHASH ${CMAKE_DL_LIBS})

# hrc-plugin-check FILE... : load plugins with the real host, list them, run one action.
add_executable(hrc-plugin-check plugin_check.cc)
hrc_defaults(hrc-plugin-check)
target_link_libraries(hrc-plugin-check PRIVATE hrc_host CLI11::CLI11)
# Installed with the daemon and with the SDK component (a plugin author's first tool).
install(TARGETS hrc-plugin-check RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT sdk)

if(HRC_BUILD_TESTS)
  # Test plugins: built here (not in plugins/) so HRC_CORE_ONLY builds still test the
  # host. They land in testdata/, never in the in-tree plugin directory.
  set(_td ${CMAKE_CURRENT_BINARY_DIR}/testdata)
  foreach(p a b)
    hrc_add_plugin(hrc_test_plugin_${p} SOURCES testdata/test_plugin.cc OUTPUT_DIR ${_td}
                   LIBS nlohmann_json::nlohmann_json
                   NO_INSTALL)
    hrc_defaults(hrc_test_plugin_${p})
    target_compile_definitions(hrc_test_plugin_${p} PRIVATE TP_PREFIX="${p}")
  endforeach()
  hrc_add_plugin(hrc_test_plugin_abi2 SOURCES testdata/abi2_plugin.c OUTPUT_DIR ${_td}
                 NO_INSTALL)
  hrc_defaults(hrc_test_plugin_abi2)
  set_target_properties(hrc_test_plugin_abi2 PROPERTIES C_STANDARD 11 C_EXTENSIONS OFF)
  # test.faulty (speech.say, motion.hold_tabletop; config mode ok|throw|fail|never) for the
  # hrcd fault scenarios of tests/plugin_faults.cmake: in a directory of its own, so hrcd can
  # load it beside the in-tree plugins without test.a/test.b.
  hrc_add_plugin(hrc_test_plugin_faulty SOURCES testdata/faulty_plugin.cc
                 OUTPUT_DIR ${_td}/faulty NO_INSTALL)
  hrc_defaults(hrc_test_plugin_faulty)
  hrc_add_plugin(hrc_test_plugin_world SOURCES testdata/world_plugin.cc OUTPUT_DIR ${_td}
                 LIBS nlohmann_json::nlohmann_json
                 NO_INSTALL)
  hrc_defaults(hrc_test_plugin_world)

  # ABI 1.1 (docs/plugins.md, "ABI 1.1"): a binary with the frozen 1.0 layout (its own
  # structs, not hrc/plugin.h), a 1.1 plugin with extensions, instances, init/deinit and
  # streaming actions, and a toy 30 Hz world for the streaming scenario in tests/.
  hrc_add_plugin(hrc_test_plugin_abi10 SOURCES testdata/abi10_plugin.c OUTPUT_DIR ${_td}
                 NO_INSTALL)
  hrc_defaults(hrc_test_plugin_abi10)
  set_target_properties(hrc_test_plugin_abi10 PROPERTIES C_STANDARD 11 C_EXTENSIONS OFF)
  hrc_add_plugin(hrc_test_plugin_ext SOURCES testdata/ext_plugin.cc OUTPUT_DIR ${_td}
                 LIBS nlohmann_json::nlohmann_json NO_INSTALL)
  hrc_defaults(hrc_test_plugin_ext)
  hrc_add_plugin(hrc_test_plugin_ticker SOURCES testdata/tick_world.cc OUTPUT_DIR ${_td}
                 LIBS nlohmann_json::nlohmann_json NO_INSTALL)
  hrc_defaults(hrc_test_plugin_ticker)

  hrc_test(frames_test SOURCES frames_test.cc LIBS hrc_host TIMEOUT 60)
  hrc_test(plugin_host_test SOURCES plugin_host_test.cc LIBS hrc_host TIMEOUT 60)
  add_dependencies(plugin_host_test hrc_test_plugin_a hrc_test_plugin_b hrc_test_plugin_abi2
                   hrc_test_plugin_world hrc_test_plugin_abi10 hrc_test_plugin_ext)
  target_compile_definitions(plugin_host_test PRIVATE
    HRC_TP_A="$<TARGET_FILE:hrc_test_plugin_a>"
    HRC_TP_B="$<TARGET_FILE:hrc_test_plugin_b>"
    HRC_TP_ABI2="$<TARGET_FILE:hrc_test_plugin_abi2>"
    HRC_TP_WORLD="$<TARGET_FILE:hrc_test_plugin_world>"
    HRC_TP_ABI10="$<TARGET_FILE:hrc_test_plugin_abi10>"
    HRC_TP_EXT="$<TARGET_FILE:hrc_test_plugin_ext>")

  # hrc_add_plugin's version script: only hrc_plugin_entry is exported.
  foreach(p a world ext)
    add_test(NAME plugin_exports_only_entry_${p}
      COMMAND ${CMAKE_COMMAND} -DFILE=$<TARGET_FILE:hrc_test_plugin_${p}> -DNM=${CMAKE_NM}
              -P ${CMAKE_CURRENT_SOURCE_DIR}/testdata/check_exports.cmake)
    set_tests_properties(plugin_exports_only_entry_${p} PROPERTIES TIMEOUT 30)
  endforeach()

  # The ABI headers compile as C11 (pedantic, warnings as errors) and as C++17 and C++20
  # (STYLE.md: CLAP's habit). The C++ tests also exercise the SDK's trampolines.
  add_executable(abi_headers_c11 abi_headers_c11_test.c)
  hrc_defaults(abi_headers_c11)
  set_target_properties(abi_headers_c11 PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON
                        C_EXTENSIONS OFF)
  target_link_libraries(abi_headers_c11 PRIVATE hrc_api)
  target_include_directories(abi_headers_c11 PRIVATE ${PROJECT_SOURCE_DIR}/api)
  add_test(NAME abi_headers_c11 COMMAND abi_headers_c11)
  set_tests_properties(abi_headers_c11 PROPERTIES TIMEOUT 30)
  foreach(std 17 20)
    hrc_test(abi_headers_cxx${std} SOURCES abi_headers_cxx_test.cc LIBS hrc_api TIMEOUT 30)
    set_target_properties(abi_headers_cxx${std} PROPERTIES CXX_STANDARD ${std}
                          CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
    target_include_directories(abi_headers_cxx${std} PRIVATE ${PROJECT_SOURCE_DIR}/api)
  endforeach()
endif()
