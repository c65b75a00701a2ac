# sim/table/ — the physical table cell (issue 11): the person (person.h), the scene that puts
# the robot (sim/robot), the physics (sim/physics) and the camera (sim/render) together
# (table_scene.h), and later the hrc.world/1 plugin sim.table. Design: sim/table/README.md.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(hrc_sim_table STATIC person.cc table_scene.cc robot_driver.cc)
hrc_defaults(hrc_sim_table)
hrc_export_folders(hrc_sim_table sim/table)
target_link_libraries(hrc_sim_table PUBLIC Eigen3::Eigen hrc_api hrc_sim_physics hrc_sim_robot
                      hrc_sim_render PRIVATE hrc_sim_draw)

hrc_test(person_test SOURCES person_test.cc LIBS hrc_sim_table TIMEOUT 60)
hrc_test(table_scene_test SOURCES table_scene_test.cc LIBS hrc_sim_table TIMEOUT 120)
hrc_test(robot_driver_test SOURCES robot_driver_test.cc LIBS hrc_sim_table TIMEOUT 120)
