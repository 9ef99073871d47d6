# API tests (label `api`): gpa-server's HTTP and foxglove.websocket.v1 in process, on an ephemeral
# loopback port, driven by a Beast client.
gpa_add_tests(api gpa_server)
target_link_libraries(test_api_server PRIVATE nlohmann_json::nlohmann_json Boost::headers Threads::Threads)
