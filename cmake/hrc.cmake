# Shared build rules for hrcd's own targets.
#
# hrc_defaults(TARGET): warnings as errors, no FP contraction (the fold and the
# allocation library must give the same bits on every machine: docs/architecture.md,
# "Determinism in the build"), and the sanitizers chosen by HRC_SANITIZE.
#
# hrc_test(NAME SOURCES a.cc b.cc LIBS x y [TIMEOUT s] [LABELS l]): one
# GoogleTest binary registered with CTest, with a timeout on every test.

if(HRC_SANITIZE)
  string(REPLACE "," ";" _hrc_sans "${HRC_SANITIZE}")
  set(HRC_SANITIZE_FLAGS "-fsanitize=${HRC_SANITIZE}" -fno-omit-frame-pointer
      -fno-sanitize-recover=all)
  add_compile_options(${HRC_SANITIZE_FLAGS})
  add_link_options(${HRC_SANITIZE_FLAGS})
endif()

function(hrc_defaults target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Werror -ffp-contract=off)
endfunction()

# hrc_export_folders(target folder...): the target's own sources and its users include the
# named folders by their paths from the repository root ("cell/cell.h",
# "plugins/allocation/adapter.h") and nothing else of the repository: each folder is linked
# into an include root of the target's own in the build tree, and the target exports that
# root instead of the repository's. So a plugin or a world that links only these libraries
# cannot include a daemon header at all (docs/architecture.md, "Parts and arrows"; the
# `arrows` test checks every include besides).
function(hrc_export_folders target)
  set(root ${PROJECT_BINARY_DIR}/include-roots/${target})
  foreach(f ${ARGN})
    get_filename_component(parent ${root}/${f} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    if(NOT EXISTS ${root}/${f})
      file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${f} ${root}/${f} SYMBOLIC)
    endif()
  endforeach()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE $<BUILD_INTERFACE:${root}>)
  else()
    target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${root}>)
  endif()
endfunction()

function(hrc_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT HRC_BUILD_TESTS)
    return()
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${name} ${T_SOURCES})
  hrc_defaults(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT}
    ENVIRONMENT "HRC_SOURCE_DIR=${PROJECT_SOURCE_DIR};HRC_BINARY_DIR=${PROJECT_BINARY_DIR}")
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()

# hrc_fuzz(NAME SOURCES ... LIBS ... CORPUS dir): a libFuzzer target, built only
# with HRC_FUZZ=ON under clang. scripts/test runs each over its corpus.
function(hrc_fuzz name)
  cmake_parse_arguments(F "" "CORPUS" "SOURCES;LIBS" ${ARGN})
  if(NOT HRC_FUZZ)
    return()
  endif()
  add_executable(${name} ${F_SOURCES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
endfunction()

if(HRC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HRC_FUZZ=ON needs clang: configure with "
            "-DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Instrument every library the fuzz targets link; only the targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
