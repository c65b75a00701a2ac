# plugins/allocation/ — issue 5: the allocation library hrc_alloc (capability,
# workload, durations, policies, exact reference, simulator, charts) and, once the
# SDK exists, the hrc.allocation/1 plugin. std + nlohmann_json + yaml-cpp only.
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(hrc_alloc STATIC
  capability.cc cell.cc charts.cc decide.cc duration.cc exact.cc greedy_rule.cc
  instance.cc planner.cc sim.cc workload.cc)
hrc_defaults(hrc_alloc)
target_include_directories(hrc_alloc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hrc_alloc PUBLIC hrc_api nlohmann_json::nlohmann_json yaml-cpp)

if(TARGET hrcctl)
  target_link_libraries(hrcctl PRIVATE hrc_alloc)
endif()

hrc_test(alloc_test
  SOURCES capability_test.cc workload_test.cc decide_test.cc planner_test.cc sim_test.cc
  LIBS hrc_alloc TIMEOUT 120)
