# daemon/model — the task-model engine (lib hrc_model): YAML models -> precompiled
# tables; the pure Step; canonical state encoding + SHA-256; JSON and DOT export.
# Linked by the core, hrcctl, the tests and bench/model_bench; never by plugins or sim.
add_library(hrc_model STATIC
  yaml_tree.cc
  expr.cc
  loader.cc
  loader_decls.cc
  loader_states.cc
  loader_ops.cc
  loader_checks.cc
  step.cc
  export.cc
  explore.cc)
hrc_defaults(hrc_model)
target_include_directories(hrc_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hrc_model
  PUBLIC hrc_api nlohmann_json::nlohmann_json
  PRIVATE hrc_cell yaml-cpp OpenSSL::Crypto)

target_link_libraries(hrcctl PRIVATE hrc_model)

hrc_test(model_test SOURCES model_test.cc LIBS hrc_model TIMEOUT 120)
hrc_test(model_table_test SOURCES table_test.cc LIBS hrc_model TIMEOUT 120)
hrc_test(model_crusher_test SOURCES crusher_test.cc LIBS hrc_model yaml-cpp TIMEOUT 120)
hrc_test(model_broken_test SOURCES broken_test.cc LIBS hrc_model TIMEOUT 120)
hrc_test(model_now_test SOURCES now_test.cc LIBS hrc_model TIMEOUT 120)

hrc_fuzz(model_fuzz SOURCES model_fuzz.cc LIBS hrc_model)
