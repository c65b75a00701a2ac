# sim/ — the simulated world, exposed to the daemon as hrc.world/1 plugins.
foreach(part draw script crusher render robot physics table world)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
