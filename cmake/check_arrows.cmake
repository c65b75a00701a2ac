# cmake/check_arrows.cmake — fails when a part of hrcd includes a header across a line it
# may not cross (docs/architecture.md, "Parts and arrows"). Run by ctest as `arrows`:
#   cmake -DROOT=<source dir> -P cmake/check_arrows.cmake
#
# Each rule names a folder and the include prefixes its files may use ("hrc/" is the
# installed API). System headers (<...>) are not checked. A known crossing that a later
# issue removes is listed in _known with its reason; a new crossing fails, naming the
# file, the line and the rule. The CMake files are checked too: no daemon target
# (hrcd, hrcctl, the daemon's libraries) compiles or links code of plugins/ or sim/.
if(NOT DEFINED ROOT)
  message(FATAL_ERROR "usage: cmake -DROOT=<source dir> -P check_arrows.cmake")
endif()

# folder | allowed include prefixes (comma-separated)
set(_rules
  "api/include|hrc/"
  "store|hrc/,store/"
  "cell|hrc/,cell/"
  "daemon/model|hrc/,cell/,daemon/model/"
  "daemon/host|hrc/,cell/,daemon/host/,abi_golden_offsets.h"
  "daemon/rpc|hrc/,daemon/rpc/"
  "daemon/frames|hrc/,store/,daemon/frames/,daemon/host/frames.h"
  "daemon/core|hrc/,store/,cell/,daemon/"
  "daemon/ctl|hrc/,store/,cell/,daemon/"
  "plugins/speech|hrc/,cell/,plugins/speech/"
  "plugins/allocation|hrc/,cell/,plugins/allocation/"
  "sim/script|hrc/,cell/,sim/script/"
  "sim/crusher|hrc/,cell/,sim/crusher/,sim/draw/"
  "sim/draw|hrc/,sim/draw/"
  "sim/render|hrc/,sim/draw/,sim/render/"
  "sim/robot|hrc/,sim/draw/,sim/robot/"
  "sim/physics|hrc/,sim/draw/,sim/physics/"
  "sim/table|hrc/,cell/,sim/table/,sim/draw/,sim/render/,sim/robot/,sim/physics/"
  "examples|hrc/"
)

# file | include prefix | why it is still allowed
set(_known
)

set(_violations "")
set(_checked 0)
foreach(rule IN LISTS _rules)
  string(REPLACE "|" ";" _parts "${rule}")
  list(GET _parts 0 _dir)
  list(GET _parts 1 _allowed)
  string(REPLACE "," ";" _allowed "${_allowed}")
  file(GLOB_RECURSE _files RELATIVE "${ROOT}"
       "${ROOT}/${_dir}/*.h" "${ROOT}/${_dir}/*.hpp" "${ROOT}/${_dir}/*.c" "${ROOT}/${_dir}/*.cc")
  foreach(f IN LISTS _files)
    math(EXPR _checked "${_checked} + 1")
    file(STRINGS "${ROOT}/${f}" _lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
    foreach(line IN LISTS _lines)
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]+)\".*" "\\1" inc "${line}")
      set(_ok FALSE)
      foreach(prefix IN LISTS _allowed)
        string(FIND "${inc}" "${prefix}" _at)
        if(_at EQUAL 0)
          set(_ok TRUE)
        endif()
      endforeach()
      if(NOT _ok)
        foreach(k IN LISTS _known)
          string(REPLACE "|" ";" _kp "${k}")
          list(GET _kp 0 _kfile)
          list(GET _kp 1 _kprefix)
          string(FIND "${inc}" "${_kprefix}" _at)
          if(f STREQUAL _kfile AND _at EQUAL 0)
            set(_ok TRUE)
          endif()
        endforeach()
      endif()
      if(NOT _ok)
        string(JOIN ", " _allowed_text ${_allowed})
        list(APPEND _violations "${f}: #include \"${inc}\" — ${_dir}/ may include only ${_allowed_text}")
      endif()
    endforeach()
  endforeach()
endforeach()

# Every part under plugins/ and sim/ has a rule above: a new folder without one fails here
# instead of going unchecked.
foreach(_top plugins sim)
  file(GLOB _subs RELATIVE "${ROOT}" "${ROOT}/${_top}/*")
  foreach(_sub IN LISTS _subs)
    if(IS_DIRECTORY "${ROOT}/${_sub}")
      file(GLOB_RECURSE _src "${ROOT}/${_sub}/*.h" "${ROOT}/${_sub}/*.cc")
      set(_has FALSE)
      foreach(rule IN LISTS _rules)
        if(rule MATCHES "^${_sub}\\|")
          set(_has TRUE)
        endif()
      endforeach()
      if(_src AND NOT _has)
        list(APPEND _violations "${_sub}/: no rule in cmake/check_arrows.cmake (add the folder and the include prefixes it may use)")
      endif()
    endif()
  endforeach()
endforeach()

# Heavy libraries stay behind the plugin and sim lines: no file of the core (api, store,
# cell, daemon) includes an OpenCV, PCL, Bullet, FCL, libccd, OMPL or urdfdom header, and no
# CMake file of the core looks those packages up, so the core builds without them.
set(_heavy_headers "opencv2/" "opencv/" "pcl/" "btBulletDynamicsCommon.h" "btBulletCollisionCommon.h"
    "BulletCollision/" "BulletDynamics/" "LinearMath/" "bullet/" "fcl/" "ccd/" "ompl/"
    "urdf_parser/" "urdf_model/")
foreach(_dir api store cell daemon)
  file(GLOB_RECURSE _files RELATIVE "${ROOT}"
       "${ROOT}/${_dir}/*.h" "${ROOT}/${_dir}/*.hpp" "${ROOT}/${_dir}/*.c" "${ROOT}/${_dir}/*.cc")
  foreach(f IN LISTS _files)
    file(STRINGS "${ROOT}/${f}" _lines REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]")
    foreach(line IN LISTS _lines)
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*[<\"]([^>\"]+)[>\"].*" "\\1" inc "${line}")
      foreach(h IN LISTS _heavy_headers)
        string(FIND "${inc}" "${h}" _at)
        if(_at EQUAL 0)
          list(APPEND _violations "${f}: #include <${inc}> — a heavy library's header in the core (${_dir}/), which belongs in plugins/ or sim/")
        endif()
      endforeach()
    endforeach()
  endforeach()
  file(GLOB_RECURSE _core_cmake RELATIVE "${ROOT}" "${ROOT}/${_dir}/*CMakeLists.txt" "${ROOT}/${_dir}/*.cmake")
  foreach(f IN LISTS _core_cmake)
    file(STRINGS "${ROOT}/${f}" _finds REGEX "find_package\\([ \t]*(OpenCV|PCL|Bullet|fcl|ccd|ompl|urdfdom)")
    foreach(line IN LISTS _finds)
      list(APPEND _violations "${f}: ${line} — the core does not look up heavy libraries (plugins/ and sim/ do)")
    endforeach()
  endforeach()
endforeach()

# Link arrows: no daemon target compiles or links plugin code (hrcctl re-runs a plugin
# through the recorded .so, docs/architecture.md "Restart and replay"). A CMake file under
# plugins/ or sim/ may not add sources or libraries to a daemon target, and a CMake file
# under daemon/ may not link a library that plugins/ or sim/ define.
set(_daemon_targets hrcd hrcctl hrc_core hrc_host hrc_rpc hrc_model hrc_store hrc_api hrc_frames)
file(GLOB_RECURSE _part_cmake RELATIVE "${ROOT}"
     "${ROOT}/plugins/*CMakeLists.txt" "${ROOT}/plugins/*.cmake"
     "${ROOT}/sim/*CMakeLists.txt" "${ROOT}/sim/*.cmake")
set(_part_libs "")
foreach(f IN LISTS _part_cmake)
  math(EXPR _checked "${_checked} + 1")
  file(READ "${ROOT}/${f}" _text)
  string(REGEX MATCHALL "(add_library|hrc_add_plugin)\\([ \t\n]*[A-Za-z0-9_]+" _defs "${_text}")
  foreach(d IN LISTS _defs)
    string(REGEX REPLACE ".*\\([ \t\n]*" "" _lib "${d}")
    list(APPEND _part_libs "${_lib}")
  endforeach()
  # Nor link the daemon's libraries (a plugin, a world or their tests that needs the core
  # is a cross-module scenario, in tests/).
  string(REGEX MATCHALL "[ \t\n(]hrc_(core|host|rpc|model|frames|store)[ \t\n)]" _daemon_libs "${_text}")
  foreach(u IN LISTS _daemon_libs)
    string(STRIP "${u}" u)
    string(REGEX REPLACE "[()]" "" u "${u}")
    list(APPEND _violations "${f}: links ${u} — plugins/ and sim/ link no library of the daemon (a test that needs the core belongs in tests/)")
  endforeach()
  string(REGEX MATCHALL "target_(sources|link_libraries)\\([ \t\n]*[A-Za-z0-9_]+" _uses "${_text}")
  foreach(u IN LISTS _uses)
    string(REGEX REPLACE ".*\\([ \t\n]*" "" _tgt "${u}")
    list(FIND _daemon_targets "${_tgt}" _at)
    if(NOT _at EQUAL -1)
      list(APPEND _violations "${f}: ${u}... — plugins/ and sim/ may not add sources or libraries to the daemon's target ${_tgt}")
    endif()
  endforeach()
endforeach()
file(GLOB_RECURSE _daemon_cmake RELATIVE "${ROOT}"
     "${ROOT}/daemon/*CMakeLists.txt" "${ROOT}/daemon/*.cmake")
foreach(f IN LISTS _daemon_cmake)
  math(EXPR _checked "${_checked} + 1")
  file(READ "${ROOT}/${f}" _text)
  string(REGEX MATCHALL "target_link_libraries\\([^)]*\\)" _links "${_text}")
  foreach(l IN LISTS _links)
    foreach(lib IN LISTS _part_libs)
      if(l MATCHES "[ \t\n]${lib}[ \t\n)]")
        list(APPEND _violations "${f}: links ${lib} — the daemon links no library of plugins/ or sim/")
      endif()
    endforeach()
  endforeach()
endforeach()

if(_checked EQUAL 0)
  message(FATAL_ERROR "arrows: no source files found under ${ROOT}")
endif()
if(_violations)
  list(LENGTH _violations _n)
  string(REPLACE ";" "\n  " _text "${_violations}")
  message(FATAL_ERROR "arrows: ${_n} include(s) or link(s) cross a line (docs/architecture.md, "
                      "\"Parts and arrows\"):\n  ${_text}")
endif()
message(STATUS "arrows: ${_checked} files, every include and link within its part's arrows")
