# sim/crusher/ — the crusher cell's world (hrc.world/1): hrc_crusher_sim (durations,
# schedule, resume; pure) and the plugin sim_crusher.so (id sim.crusher). It takes the cell
# from the host's description (hrc.cell/1, docs/cell.md) and parses it with hrc_cell.
find_package(nlohmann_json 3.10 REQUIRED)

add_library(hrc_crusher_sim STATIC crusher.cc)
hrc_defaults(hrc_crusher_sim)
hrc_export_folders(hrc_crusher_sim sim/crusher)
target_link_libraries(hrc_crusher_sim PUBLIC hrc_api hrc_cell nlohmann_json::nlohmann_json
                      PRIVATE hrc_sim_draw)

if(COMMAND hrc_add_plugin)
  hrc_add_plugin(sim_crusher SOURCES crusher_world.cc LIBS hrc_crusher_sim)
  hrc_defaults(sim_crusher)
endif()

hrc_test(crusher_sim_test SOURCES crusher_test.cc LIBS hrc_crusher_sim TIMEOUT 60)
