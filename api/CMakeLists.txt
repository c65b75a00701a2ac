# api/ — the installed surface: C plugin ABI, header-only C++ SDK, shared types.
add_library(hrc_api INTERFACE)
add_library(hrc::api ALIAS hrc_api)
target_include_directories(hrc_api INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(hrc_api INTERFACE cxx_std_17)
