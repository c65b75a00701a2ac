# sim/script/ — the script world (hrc.world/1): hrc_script (parse + match, pure)
# and the plugin sim_script.so built with the SDK's hrc_add_plugin().
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_library(hrc_script STATIC script.cc)
hrc_defaults(hrc_script)
hrc_export_folders(hrc_script sim/script)
target_link_libraries(hrc_script PUBLIC hrc_api yaml-cpp nlohmann_json::nlohmann_json)

hrc_add_plugin(sim_script SOURCES script_world.cc LIBS hrc_script)
hrc_defaults(sim_script)

hrc_test(script_test SOURCES script_test.cc LIBS hrc_script TIMEOUT 60)
