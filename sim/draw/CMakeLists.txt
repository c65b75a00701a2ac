# sim/draw/ — keyed random draws shared by the simulated worlds (header only).
add_library(hrc_sim_draw INTERFACE)
hrc_export_folders(hrc_sim_draw sim/draw)
hrc_test(draw_test SOURCES draw_test.cc LIBS hrc_sim_draw TIMEOUT 30)
