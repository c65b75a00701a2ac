# tests/core_hardening.cmake — issue 9, defects 1, 2, 3, 9 and 13 of the core: a real Core in
# process on a tiny model, and the real hrcd (socket replies, exit code, data dir).
if(TARGET hrc_core AND TARGET hrcd AND TARGET hrcctl)
  find_package(nlohmann_json 3.10 REQUIRED)
  hrc_test(core_hardening_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/core_hardening_test.cc
           LIBS hrc_core TIMEOUT 300 LABELS e2e)
  target_include_directories(core_hardening_test PRIVATE ${PROJECT_SOURCE_DIR})
  add_dependencies(core_hardening_test hrcd hrcctl)
  if(TARGET hrc_test_plugin_abi2)
    add_dependencies(core_hardening_test hrc_test_plugin_abi2)
    target_compile_definitions(core_hardening_test PRIVATE
      HRC_TP_ABI2="$<TARGET_FILE:hrc_test_plugin_abi2>")
  endif()
endif()
