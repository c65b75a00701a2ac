# daemon/ — hrcd and hrcctl: config, task-model engine, reducer, plugin host,
# socket server, replay. Each part is its own folder and library.
find_package(Threads REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)

# ctl first: the other parts add their hrcctl subcommands to its target.
add_subdirectory(ctl)
foreach(part model host frames rpc core)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
