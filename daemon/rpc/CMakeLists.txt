# daemon/rpc/ — hrc_rpc: hrcd's JSON-RPC 2.0 server on a Unix socket (against the abstract
# Backend of backend.h, which daemon/core implements), the pure request parser, and the
# blocking client that hrcctl, the tests and bench/api_bench use. Spec: docs/protocol.md.
add_library(hrc_rpc STATIC request.cc server.cc server_control.cc server_connection.cc
            server_requests.cc client.cc)
hrc_defaults(hrc_rpc)
target_include_directories(hrc_rpc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hrc_rpc PUBLIC hrc_api nlohmann_json::nlohmann_json Threads::Threads)

# hrcctl's socket commands (daemon/ctl/ctl_socket.cc) read hrcd.yaml for the socket path.
target_link_libraries(hrcctl PRIVATE hrc_rpc yaml-cpp)

hrc_test(rpc_request_test SOURCES request_test.cc LIBS hrc_rpc TIMEOUT 60)
hrc_test(rpc_server_test SOURCES server_test.cc LIBS hrc_rpc TIMEOUT 120)

hrc_fuzz(request_fuzz SOURCES request_fuzz.cc LIBS hrc_rpc)
