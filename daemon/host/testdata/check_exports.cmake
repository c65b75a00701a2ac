# daemon/host/testdata/check_exports.cmake — run with cmake -P: the plugin file FILE
# exports exactly one defined dynamic symbol, hrc_plugin_entry (plus the version node
# HRC_PLUGIN_1 of api/cmake/hrc_plugin.map). Guards hrc_add_plugin's version script.
if(NOT DEFINED FILE OR NOT DEFINED NM)
  message(FATAL_ERROR "check_exports.cmake needs -DFILE= and -DNM=")
endif()
execute_process(COMMAND "${NM}" -D --defined-only "${FILE}" RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} failed on ${FILE}: ${err}")
endif()
string(REPLACE "\n" ";" lines "${out}")
set(entry FALSE)
foreach(line ${lines})
  if(line MATCHES " hrc_plugin_entry@@HRC_PLUGIN_1$")
    set(entry TRUE)
  elseif(NOT line MATCHES " A HRC_PLUGIN_1$" AND NOT line STREQUAL "")
    message(FATAL_ERROR "${FILE} exports more than hrc_plugin_entry: '${line}'")
  endif()
endforeach()
if(NOT entry)
  message(FATAL_ERROR "${FILE} does not export hrc_plugin_entry@@HRC_PLUGIN_1:\n${out}")
endif()
