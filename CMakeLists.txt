# hrcd — a daemon for human-robot collaborative assembly cells.
# C is declared because PCL's CMake config (later, in plugins/perception) pulls
# VTK, whose targets need MPI's C target on Debian 12.
cmake_minimum_required(VERSION 3.25)
project(hrcd VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(HRC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HRC_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)
option(HRC_CORE_ONLY "Build only the core (api, store, daemon) and its tests" OFF)
set(HRC_SANITIZE "" CACHE STRING
    "Comma-separated sanitizers for every target, e.g. address,undefined")
option(HRC_FUZZ "Build libFuzzer targets (needs clang)" OFF)

include(cmake/hrc.cmake)
include(GNUInstallDirs)

if(HRC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(api)
add_subdirectory(store)
add_subdirectory(cell)
add_subdirectory(daemon)
if(NOT HRC_CORE_ONLY)
  add_subdirectory(plugins)
  add_subdirectory(sim)
  if(HRC_BUILD_TESTS)
    add_subdirectory(tests)
  endif()
  if(HRC_BUILD_BENCH)
    add_subdirectory(bench)
  endif()
endif()
