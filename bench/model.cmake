# bench/model.cmake — bench/model_bench: the task-model engine stepping the table model
# through 100,000 inputs of seeded sessions, beside a hand-written switch implementation
# of the same machine (bench/table_switch.h) in the same run; prints the ratio.
# model_switch_test checks that both give identical outputs and final states.
add_executable(model_bench ${CMAKE_CURRENT_SOURCE_DIR}/model_bench.cc)
hrc_defaults(model_bench)
target_include_directories(model_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(model_bench PRIVATE hrc_model benchmark::benchmark)
target_compile_definitions(model_bench PRIVATE HRC_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
hrc_test(model_switch_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/model_switch_test.cc
         LIBS hrc_model TIMEOUT 120)
if(TARGET model_switch_test)
  target_include_directories(model_switch_test PRIVATE ${PROJECT_SOURCE_DIR})
endif()
