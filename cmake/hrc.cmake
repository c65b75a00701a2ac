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
