# sim/physics/ — hrc_sim_physics: a deterministic Bullet rigid-body world for the simulated
# table cell (README.md). Bullet stays private (pimpl): users compile only Eigen and hrc/status.hpp.
find_package(Bullet REQUIRED)   # CMake's FindBullet: BULLET_INCLUDE_DIRS, BULLET_LIBRARIES
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(hrc_sim_physics STATIC physics_world.cc snapshot.cc table_cell.cc)
hrc_defaults(hrc_sim_physics)
hrc_export_folders(hrc_sim_physics sim/physics)
target_include_directories(hrc_sim_physics SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_link_libraries(hrc_sim_physics PUBLIC hrc_api Eigen3::Eigen PRIVATE ${BULLET_LIBRARIES} hrc_sim_draw)

hrc_test(physics_test SOURCES physics_test.cc LIBS hrc_sim_physics TIMEOUT 120)
