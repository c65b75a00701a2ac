# sim/robot/ — the HIRO-like humanoid of the table cell: hrc_sim_robot (the URDF model,
# forward kinematics and capsules, arm IK, joint trajectories). Pure library, no plugin;
# sim/table uses it. Figures and choices: sim/robot/README.md.
find_package(urdfdom REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(hrc_sim_robot STATIC robot_model.cc ik.cc trajectory.cc)
hrc_defaults(hrc_sim_robot)
hrc_export_folders(hrc_sim_robot sim/robot)
target_link_libraries(hrc_sim_robot PUBLIC hrc_api Eigen3::Eigen PRIVATE urdfdom::urdfdom_model)

hrc_test(robot_test SOURCES robot_test.cc LIBS hrc_sim_robot hrc_sim_draw TIMEOUT 120)
