# api/ — the installed surface: C plugin ABI, header-only C++ SDK, shared types.
# Installed as the CMake package "hrc" (component "sdk"): headers, target hrc::api,
# hrcConfig.cmake + version file, and hrc_add_plugin() with its version script.
add_library(hrc_api INTERFACE)
add_library(hrc::api ALIAS hrc_api)
set_target_properties(hrc_api PROPERTIES EXPORT_NAME api)
target_include_directories(hrc_api INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(hrc_api INTERFACE cxx_std_17)

# The ABI version, read from the header so there is one source of truth.
file(STRINGS include/hrc/plugin.h _hrc_abi REGEX "^#define HRC_ABI_(MAJOR|MINOR) ")
string(REGEX REPLACE ".*HRC_ABI_MAJOR ([0-9]+).*" "\\1" HRC_ABI_MAJOR "${_hrc_abi}")
string(REGEX REPLACE ".*HRC_ABI_MINOR ([0-9]+).*" "\\1" HRC_ABI_MINOR "${_hrc_abi}")

# In-tree plugins land in one directory, which config/hrcd.yaml can name.
set(HRC_PLUGIN_OUTPUT_DIR "${PROJECT_BINARY_DIR}/hrc-plugins" CACHE PATH
    "Where in-tree plugin .so files are built")
include(cmake/hrcPlugin.cmake)

include(CMakePackageConfigHelpers)
set(HRC_CMAKE_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/hrc")
install(DIRECTORY include/hrc DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}" COMPONENT sdk)
install(TARGETS hrc_api EXPORT hrcTargets COMPONENT sdk)
install(EXPORT hrcTargets NAMESPACE hrc:: DESTINATION "${HRC_CMAKE_INSTALL_DIR}"
        COMPONENT sdk)
configure_package_config_file(cmake/hrcConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/hrcConfig.cmake"
  INSTALL_DESTINATION "${HRC_CMAKE_INSTALL_DIR}")
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/hrcConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES
  "${CMAKE_CURRENT_BINARY_DIR}/hrcConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/hrcConfigVersion.cmake"
  cmake/hrcPlugin.cmake
  cmake/hrc_plugin.map
  DESTINATION "${HRC_CMAKE_INSTALL_DIR}" COMPONENT sdk)
