# bench/render.cmake — the simulated Kinect v1 renderer (sim/render/README.md): ms per frame
# of Render and Render + ApplyKinectNoise over a table-cell scene at 640x480 and 320x240,
# beside a brute-force per-pixel ray-vs-every-primitive loop over the same scene.
# Run: build-dir/bench/render_bench [--frames N]   (figures: sim/render/README.md)
if(TARGET hrc_sim_render)
  add_executable(render_bench ${CMAKE_CURRENT_LIST_DIR}/render_bench.cc)
  hrc_defaults(render_bench)
  target_link_libraries(render_bench PRIVATE hrc_sim_render benchmark::benchmark)
  # The baseline loop gets the optimisation level the library has (sim/render/CMakeLists.txt).
  target_compile_options(render_bench PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3>)
endif()
