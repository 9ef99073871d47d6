# API tests (label `api`): gpa-server's HTTP and foxglove.websocket.v1 in process, on an ephemeral
# loopback port, driven by a Beast client.
gpa_add_tests(api gpa_server)
target_link_libraries(test_api_server PRIVATE nlohmann_json::nlohmann_json Boost::headers Threads::Threads)
# GCC 12 at -O2 with the sanitizers reports a false -Wmaybe-uninitialized inside Beast's HTTP
# response parser (boost/beast/http/impl/basic_parser.hpp, a boost::optional content length),
# inlined into this file; only this file parses responses.
set_source_files_properties(test_api_server.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
