# tests/plugins/skeleton_install.cmake — run with cmake -P by tests/plugins.cmake.
# Installs the SDK component of the hrcd build into a fresh prefix, builds the out-of-tree
# skeleton against that prefix only, and runs one action through the real plugin host.
foreach(v HRC_BUILD_DIR HRC_SKELETON_DIR WORK_DIR CHECK CXX)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "plugin_skeleton_test.cmake needs -D${v}=")
  endif()
endforeach()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(run_out "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
run("install the SDK" ${CMAKE_COMMAND} --install "${HRC_BUILD_DIR}" --prefix "${prefix}"
    --component sdk)
foreach(f bin/hrc-plugin-check include/hrc/plugin.h include/hrc/plugin.hpp lib/cmake/hrc/hrcConfig.cmake
          lib/cmake/hrc/hrcConfigVersion.cmake lib/cmake/hrc/hrcPlugin.cmake
          lib/cmake/hrc/hrc_plugin.map)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "the installed SDK lacks ${f}")
  endif()
endforeach()

run("configure the skeleton" ${CMAKE_COMMAND} -S "${HRC_SKELETON_DIR}" -B "${WORK_DIR}/build"
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_BUILD_TYPE=Release)
file(STRINGS "${WORK_DIR}/build/CMakeCache.txt" hrc_dir REGEX "^hrc_DIR:")
string(FIND "${hrc_dir}" "${prefix}" at)
if(NOT at GREATER -1)
  message(FATAL_ERROR "the skeleton found hrc outside the temp prefix: ${hrc_dir}")
endif()
run("build the skeleton" ${CMAKE_COMMAND} --build "${WORK_DIR}/build" -j2)

# hrc_add_plugin installs to lib/hrcd/plugins, the directory hrcd scans by default.
run("install the skeleton" ${CMAKE_COMMAND} --install "${WORK_DIR}/build" --prefix "${prefix}")
set(so "${prefix}/lib/hrcd/plugins/skeleton.so")
if(NOT EXISTS "${so}")
  message(FATAL_ERROR "the skeleton did not install to lib/hrcd/plugins (hrcd's default)")
endif()
# The installed hrc-plugin-check (the SDK's), not the build tree's.
run("load the skeleton and run skeleton.echo" "${prefix}/bin/hrc-plugin-check" "${so}"
    --action skeleton.echo
    --args "{\"x\":1}" --config "{\"greeting\":\"hi\"}")
foreach(want "\"id\": \"example.skeleton\"" "completion 1.0 example.skeleton ok"
             "{\"config\":{\"greeting\":\"hi\"},\"echo\":{\"x\":1}}")
  string(FIND "${run_out}" "${want}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "hrc-plugin-check output lacks '${want}':\n${run_out}")
  endif()
endforeach()
message(STATUS "skeleton built against ${prefix} and answered:\n${run_out}")
