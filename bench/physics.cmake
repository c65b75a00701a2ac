# bench/physics.cmake — sim/physics: CPU ms per simulated second of the table cell's scene
# (30 bodies, 20 of them kinematic and moving) through PhysicsWorld, at 240 Hz and 1 kHz,
# beside the same scene stepped by bare Bullet calls in the same process; prints the ratio.
# Run: build-dir/bench/physics_bench [--seconds N]   (figures: sim/physics/README.md)
if(TARGET hrc_sim_physics)
  find_package(Bullet REQUIRED)
  add_executable(physics_bench ${CMAKE_CURRENT_LIST_DIR}/physics_bench.cc)
  hrc_defaults(physics_bench)
  target_include_directories(physics_bench SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
  target_link_libraries(physics_bench PRIVATE hrc_sim_physics ${BULLET_LIBRARIES}
                        benchmark::benchmark)
endif()
