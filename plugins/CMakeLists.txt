# plugins/ — one shared library each, built against api/ only.
foreach(part speech allocation perception motion)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
