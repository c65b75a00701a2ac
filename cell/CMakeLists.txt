# cell/ — the cell description (lib hrc_cell, docs/cell.md): agents, objects, locations,
# tasks (the one parser of tasks.yaml), robots (URDF bytes and hash), scene primitives and
# cameras; its YAML loaders and canonical JSON form. Depends on api/ (hrc/status.hpp),
# yaml-cpp and nlohmann_json only, so the daemon, plugins (statically) and worlds all link it.
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(hrc_cell STATIC cell.cc cell_json.cc sha256.cc)
hrc_defaults(hrc_cell)
hrc_export_folders(hrc_cell cell)
target_link_libraries(hrc_cell PUBLIC hrc_api nlohmann_json::nlohmann_json PRIVATE yaml-cpp)

hrc_test(cell_test SOURCES cell_test.cc LIBS hrc_cell TIMEOUT 60)
