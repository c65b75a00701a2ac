# examples/plugin-skeleton — an hrcd plugin built OUTSIDE the hrcd tree, against the
# installed SDK. Copy this folder to start your own plugin (docs/plugins.md).
#
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/hrc/is/installed
#   cmake --build build
#   hrc-plugin-check build/skeleton.so --action skeleton.echo --args '{"x":1}'
cmake_minimum_required(VERSION 3.16)
project(hrc_plugin_skeleton VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# Provides target hrc::api and hrc_add_plugin() (same major version as hrcd: 0.x here).
find_package(hrc 0.1 REQUIRED)

# A MODULE library skeleton.so exporting only hrc_plugin_entry.
hrc_add_plugin(skeleton SOURCES skeleton.cc)
target_compile_options(skeleton PRIVATE -Wall -Wextra -Wpedantic -Werror)
