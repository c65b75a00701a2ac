# bench/store.cmake — issue 2: appends/s per fsync policy against a bare
# write+fdatasync loop at the same batch sizes; replay against a bare
# sequential read with the same CRCs. Figures: docs/performance.md, "Store (issue 2)".
# Run: build/bench/store_bench   (HRC_BENCH_DIR=DIR picks the disk; default /tmp)
add_executable(store_bench ${CMAKE_CURRENT_SOURCE_DIR}/store_bench.cc)
hrc_defaults(store_bench)
target_link_libraries(store_bench PRIVATE hrc_store benchmark::benchmark)
