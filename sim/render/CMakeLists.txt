# sim/render/ — hrc_sim_render: a deterministic CPU renderer of a simulated Kinect v1 RGB-D
# camera (colour, depth in mm, labels) over boxes, cylinders, capsules, spheres and planes,
# and the Kinect v1 noise model. Pure: links only Eigen. See README.md.
find_package(Eigen3 REQUIRED)

add_library(hrc_sim_render STATIC render.cc kinect_noise.cc example_scene.cc)
hrc_defaults(hrc_sim_render)
hrc_export_folders(hrc_sim_render sim/render)
target_link_libraries(hrc_sim_render PUBLIC Eigen3::Eigen PRIVATE hrc_sim_draw)
# The row loops are written branch-free for the vectoriser, which -O2 (RelWithDebInfo) runs
# only with its cheapest cost model; sqrt needs no errno branch and a float-to-int
# conversion may be speculated (no trapping FP exceptions). None of these changes a result
# bit: IEEE +, -, *, /, sqrt, min, max and conversions are the same in vector and scalar
# form, and FMA contraction stays off (README.md, "Determinism").
target_compile_options(hrc_sim_render PRIVATE -fno-math-errno -fno-trapping-math
                       $<$<NOT:$<CONFIG:Debug>>:-O3>)

hrc_test(render_test SOURCES render_test.cc LIBS hrc_sim_render TIMEOUT 120)
