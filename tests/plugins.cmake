# tests/plugins.cmake — plugin scenarios across api/, daemon/host/ and plugins/:
#  - plugin_skeleton_installed_sdk: `cmake --install` the SDK into a temp prefix, build
#    examples/plugin-skeleton against it with find_package(hrc), load the .so with the
#    real host (hrc-plugin-check) and run one action;
#  - plugins_speech_test: the speech plugin prints with virtual time and completes at it.
add_test(NAME plugin_skeleton_installed_sdk
  COMMAND ${CMAKE_COMMAND}
    -DHRC_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DHRC_SKELETON_DIR=${PROJECT_SOURCE_DIR}/examples/plugin-skeleton
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/plugin_skeleton_installed_sdk
    -DCHECK=$<TARGET_FILE:hrc-plugin-check>
    -DCXX=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_LIST_DIR}/plugins/skeleton_install.cmake)
set_tests_properties(plugin_skeleton_installed_sdk PROPERTIES TIMEOUT 180)

hrc_test(plugins_speech_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/plugins_speech_test.cc
         LIBS hrc_host TIMEOUT 30)
if(TARGET plugins_speech_test)
  add_dependencies(plugins_speech_test hrc_speech)
  target_compile_definitions(plugins_speech_test PRIVATE
    HRC_SPEECH_SO="$<TARGET_FILE:hrc_speech>")
endif()

# The built-in speech plugin exports only hrc_plugin_entry (hrc_add_plugin's version script).
add_test(NAME plugin_exports_only_entry_speech
  COMMAND ${CMAKE_COMMAND} -DFILE=$<TARGET_FILE:hrc_speech> -DNM=${CMAKE_NM}
          -P ${PROJECT_SOURCE_DIR}/daemon/host/testdata/check_exports.cmake)
set_tests_properties(plugin_exports_only_entry_speech PROPERTIES TIMEOUT 30)

# The same skeleton loaded by hrcd itself (not only by hrc-plugin-check).
if(TARGET hrcd AND TARGET hrcctl)
  set_tests_properties(plugin_skeleton_installed_sdk PROPERTIES FIXTURES_SETUP skeleton_so)
  add_test(NAME plugin_skeleton_loaded_by_hrcd
    COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/plugins/skeleton_in_hrcd.sh
      $<TARGET_FILE:hrcd> $<TARGET_FILE:hrcctl> ${PROJECT_BINARY_DIR}/hrc-plugins
      ${CMAKE_CURRENT_BINARY_DIR}/plugin_skeleton_installed_sdk/build ${PROJECT_SOURCE_DIR}
      ${CMAKE_CURRENT_BINARY_DIR}/plugin_skeleton_loaded_by_hrcd)
  set_tests_properties(plugin_skeleton_loaded_by_hrcd PROPERTIES TIMEOUT 60
    FIXTURES_REQUIRED skeleton_so)
endif()
