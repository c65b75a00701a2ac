# plugins/allocation/ — issue 5: the allocation library hrc_alloc (capability,
# workload, durations, policies, exact reference, simulator, charts) and, once the
# SDK exists, the hrc.allocation/1 plugin. std + nlohmann_json + yaml-cpp only.
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(hrc_alloc STATIC
  adapter.cc capability.cc cell.cc charts.cc decide.cc duration.cc exact.cc greedy_rule.cc
  instance.cc instance_file.cc planner.cc sim.cc workload.cc)
hrc_defaults(hrc_alloc)
hrc_export_folders(hrc_alloc plugins/allocation)
target_link_libraries(hrc_alloc PUBLIC hrc_api hrc_cell nlohmann_json::nlohmann_json yaml-cpp)

# The plugin (ABI SDK: api/include/hrc/plugin.hpp), built like any out-of-tree plugin.
if(COMMAND hrc_add_plugin)
  hrc_add_plugin(hrc_allocation SOURCES allocation_plugin.cc LIBS hrc_alloc)
  hrc_defaults(hrc_allocation)
endif()

# hrc-alloc: the offline allocation commands (run INSTANCE, capability, allocate, gantt,
# workload, why, summary; docs/allocation.md). Plugin code stays out of hrcctl: hrc-alloc
# reads a daemon's log by running hrcctl (log dump, replay --until, status).
find_package(CLI11 REQUIRED)
add_executable(hrc-alloc hrc_alloc_main.cc)
hrc_defaults(hrc-alloc)
target_link_libraries(hrc-alloc PRIVATE hrc_alloc CLI11::CLI11)
install(TARGETS hrc-alloc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

set(_alloc_tests)
foreach(t adapter capability workload decide planner sim instance_file incumbent)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}_test.cc)
    list(APPEND _alloc_tests ${t}_test.cc)
  endif()
endforeach()
if(_alloc_tests)
  hrc_test(alloc_test SOURCES ${_alloc_tests} LIBS hrc_alloc TIMEOUT 120)
endif()
if(TARGET hrc_allocation)
  hrc_test(alloc_plugin_test SOURCES allocation_plugin_test.cc LIBS hrc_alloc ${CMAKE_DL_LIBS}
           TIMEOUT 60)
  if(TARGET alloc_plugin_test)
    add_dependencies(alloc_plugin_test hrc_allocation)
    target_compile_definitions(alloc_plugin_test PRIVATE
      HRC_ALLOCATION_SO="$<TARGET_FILE:hrc_allocation>")
  endif()
endif()
