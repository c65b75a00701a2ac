# hrcPlugin.cmake — hrc_add_plugin(), shipped in the installed hrc CMake package and
# used in-tree too, so built-in and out-of-tree plugins are built the same way.
#
# hrc_add_plugin(NAME SOURCES a.cc ... [LIBS x y] [OUTPUT_DIR dir] [NO_INSTALL])
#   Builds NAME as a MODULE library "NAME.so" (no "lib" prefix) linked to hrc::api,
#   with hidden visibility and the version script hrc_plugin.map, so that
#   `hrc_plugin_entry` is the only exported symbol. After linking it removes the
#   group/other write bits (the host refuses such files: docs/plugins.md).
#   OUTPUT_DIR: where the .so lands in the build tree (default: HRC_PLUGIN_OUTPUT_DIR
#   if set, else the current binary dir). Unless NO_INSTALL, installs it to
#   HRC_PLUGIN_INSTALL_DIR (default: lib/hrcd/plugins under the install prefix: the
#   directory hrcd built with that prefix scans by default, /usr/lib/hrcd/plugins for
#   /usr; docs/plugins.md, "Configuring it").
include_guard(GLOBAL)

set(HRC_PLUGIN_VERSION_SCRIPT "${CMAKE_CURRENT_LIST_DIR}/hrc_plugin.map"
    CACHE INTERNAL "hrcd plugin linker version script")

function(hrc_add_plugin name)
  cmake_parse_arguments(P "NO_INSTALL" "OUTPUT_DIR" "SOURCES;LIBS" ${ARGN})
  if(NOT P_SOURCES)
    message(FATAL_ERROR "hrc_add_plugin(${name}): SOURCES is required")
  endif()
  add_library(${name} MODULE ${P_SOURCES})
  target_link_libraries(${name} PRIVATE hrc::api ${P_LIBS})
  set_target_properties(${name} PROPERTIES
    PREFIX ""
    C_VISIBILITY_PRESET hidden
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LINK_DEPENDS "${HRC_PLUGIN_VERSION_SCRIPT}")
  target_link_options(${name} PRIVATE "LINKER:--version-script=${HRC_PLUGIN_VERSION_SCRIPT}")
  if(P_OUTPUT_DIR)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${P_OUTPUT_DIR}")
  elseif(HRC_PLUGIN_OUTPUT_DIR)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${HRC_PLUGIN_OUTPUT_DIR}")
  endif()
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND chmod go-w "$<TARGET_FILE:${name}>"
    VERBATIM)
  if(NOT P_NO_INSTALL)
    if(NOT HRC_PLUGIN_INSTALL_DIR)
      # Not CMAKE_INSTALL_LIBDIR (lib64, lib/<multiarch>): one path, the daemon's default.
      set(HRC_PLUGIN_INSTALL_DIR "lib/hrcd/plugins")
    endif()
    install(TARGETS ${name} LIBRARY DESTINATION "${HRC_PLUGIN_INSTALL_DIR}"
            PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                        WORLD_READ WORLD_EXECUTE)
  endif()
endfunction()
