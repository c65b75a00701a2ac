# bench/api.cmake — socket API throughput and latency against Redis (issue 4), the status
# p99 under a control flood and the request parser's cost (issue 9).
# Run: build/bench/api_bench   (figures: docs/performance.md, "Socket API (issue 4)")
add_executable(api_bench ${CMAKE_CURRENT_LIST_DIR}/api_bench.cc)
hrc_defaults(api_bench)
target_link_libraries(api_bench PRIVATE hrc_rpc benchmark::benchmark)
