# bench/robot.cmake — sim/robot (hrc_sim_robot): forward kinematics of the whole tree, of the
# left grasp frame, and one left-arm IK per call, beside a hand-written forward kinematics
# of the same arm chain (fixed 4x4 products, no tree) in the same process; prints the ratio.
# Run: build-dir/bench/robot_bench [Google Benchmark flags]   (figures: sim/robot/README.md)
if(TARGET hrc_sim_robot)
  add_executable(robot_bench ${CMAKE_CURRENT_LIST_DIR}/robot_bench.cc)
  hrc_defaults(robot_bench)
  target_link_libraries(robot_bench PRIVATE hrc_sim_robot hrc_sim_draw benchmark::benchmark)
  target_compile_definitions(robot_bench PRIVATE
    HRC_ROBOT_URDF="${PROJECT_SOURCE_DIR}/config/robots/hiro.urdf")
endif()
