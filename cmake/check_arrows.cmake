# cmake/check_arrows.cmake — fails when a part of hrcd includes a header across a line it
# may not cross (docs/architecture.md, "Parts and arrows"). Run by ctest as `arrows`:
#   cmake -DROOT=<source dir> -P cmake/check_arrows.cmake
#
# Each rule names a folder and the include prefixes its files may use ("hrc/" is the
# installed API). System headers (<...>) are not checked. A known crossing that a later
# issue removes is listed in _known with its reason; a new crossing fails, naming the
# file, the line and the rule.
if(NOT DEFINED ROOT)
  message(FATAL_ERROR "usage: cmake -DROOT=<source dir> -P check_arrows.cmake")
endif()

# folder | allowed include prefixes (comma-separated)
set(_rules
  "api/include|hrc/"
  "store|hrc/,store/"
  "daemon/model|hrc/,daemon/model/"
  "daemon/host|hrc/,daemon/host/,abi_golden_offsets.h"
  "daemon/rpc|hrc/,daemon/rpc/"
  "daemon/core|hrc/,store/,daemon/"
  "daemon/ctl|hrc/,store/,daemon/"
  "plugins/speech|hrc/,plugins/speech/"
  "plugins/allocation|hrc/,plugins/allocation/"
  "sim/script|hrc/,sim/script/"
  "sim/crusher|hrc/,sim/crusher/"
  "examples|hrc/"
)

# file | include prefix | why it is still allowed
set(_known
  "daemon/ctl/ctl_alloc.cc|plugins/allocation/|hrcctl's allocation reports link the allocator, the cell part of issue 10 replaces it"
  "sim/crusher/crusher.h|plugins/allocation/cell.h|the cell description lives in the allocation plugin until the cell part (issue 10)"
  "sim/crusher/crusher_world.cc|plugins/allocation/cell.h|as crusher.h (issue 10)"
  "plugins/allocation/alloc_replay_test.cc|daemon/core/|a cross-module replay test that belongs in tests/"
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

if(_checked EQUAL 0)
  message(FATAL_ERROR "arrows: no source files found under ${ROOT}")
endif()
if(_violations)
  list(LENGTH _violations _n)
  string(REPLACE ";" "\n  " _text "${_violations}")
  message(FATAL_ERROR "arrows: ${_n} include(s) cross a line (docs/architecture.md, "
                      "\"Parts and arrows\"):\n  ${_text}")
endif()
message(STATUS "arrows: ${_checked} files, every include within its part's arrows")
