# tests/ — scenarios that cross modules. Each area has a tests/<area>.cmake.
file(GLOB _hrc_test_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT _hrc_test_parts)
foreach(part ${_hrc_test_parts})
  include(${part})
endforeach()
