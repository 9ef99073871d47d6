# API tests (label `api`): gpa-server's HTTP and foxglove.websocket.v1 in process, on an ephemeral
# loopback port, driven by Beast clients (tests/common/ws_client.hpp, foxglove_client.hpp).
# test_gpa_server_live runs gpa-server in real time and measures rates: label `live` (API tests
# in real time; one label, as gtest_discover_tests cannot give a list), run alone (RUN_SERIAL),
# and not under the sanitizers (tests/run), whose slowdown is not the server's.
foreach(name test_api_server test_gpa_server test_gpa_server_training test_gpa_server_experiments
             test_gpa_server_live test_gpa_server_replay)
  add_executable(${name} ${name}.cpp)
  gpa_test_uses_pch(${name})
  target_link_libraries(${name} PRIVATE gpa_test_common gpa_server nlohmann_json::nlohmann_json Boost::headers Threads::Threads)
  # GCC 12 at -O2 with the sanitizers reports a false -Wmaybe-uninitialized inside Beast's HTTP
  # response parser (boost/beast/http/impl/basic_parser.hpp, a boost::optional content length),
  # inlined into the tests' clients.
  target_compile_options(${name} PRIVATE -Wno-maybe-uninitialized)
endforeach()
gtest_discover_tests(test_api_server PROPERTIES LABELS api DISCOVERY_TIMEOUT 60)
gtest_discover_tests(test_gpa_server PROPERTIES LABELS api DISCOVERY_TIMEOUT 60)
gtest_discover_tests(test_gpa_server_training PROPERTIES LABELS api DISCOVERY_TIMEOUT 60)
# The experiments service reads what gpa-eval experiment writes: the test runs two smoke runs.
target_compile_definitions(test_gpa_server_experiments PRIVATE GPA_EVAL_EXE="$<TARGET_FILE:gpa-eval>")
add_dependencies(test_gpa_server_experiments gpa-eval)
gtest_discover_tests(test_gpa_server_experiments PROPERTIES LABELS api DISCOVERY_TIMEOUT 60)
target_link_libraries(test_gpa_server_live PRIVATE opencv_core opencv_imgcodecs)
target_compile_definitions(test_gpa_server_live PRIVATE GPA_PLAN_EXE="$<TARGET_FILE:gpa-plan>")
add_dependencies(test_gpa_server_live gpa-plan)
target_include_directories(test_gpa_server_live SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
gtest_discover_tests(test_gpa_server_live PROPERTIES LABELS live RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60)
# gpa-server --replay: a recording played back in real time (at 4x), label `live`.
gtest_discover_tests(test_gpa_server_replay PROPERTIES LABELS live RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60)
# Real camera streams from GStreamer's test sources (videotestsrc): real time, label `live`.
add_executable(test_camera_streams test_camera_streams.cpp)
target_link_libraries(test_camera_streams PRIVATE gpa_test_common gpa_camera Threads::Threads)
gtest_discover_tests(test_camera_streams PROPERTIES LABELS live RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60)
# The MAVLink vehicle link against the simulator-autopilot on loopback UDP, in real time: label
# `live`, run alone.
add_executable(test_mavlink_link test_mavlink_link.cpp)
target_link_libraries(test_mavlink_link PRIVATE gpa_test_common gpa_mavlink Threads::Threads)
# GCC 12 with the sanitizers reports a false -Wmaybe-uninitialized copying an empty
# std::optional<Geofence> (its Eigen vectors) in MavlinkVehicleConfig's copy.
target_compile_options(test_mavlink_link PRIVATE -Wno-maybe-uninitialized)
gtest_discover_tests(test_mavlink_link PROPERTIES LABELS live RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60)
# gpa-server flying the simulator-autopilot over MAVLink (hardware/mavlink) with the network
# pilot: real time, label `live`, run alone.
add_executable(test_gpa_server_mavlink test_gpa_server_mavlink.cpp)
gpa_test_uses_pch(test_gpa_server_mavlink)
target_link_libraries(test_gpa_server_mavlink PRIVATE gpa_test_common gpa_server nlohmann_json::nlohmann_json Boost::headers Threads::Threads)
target_compile_options(test_gpa_server_mavlink PRIVATE -Wno-maybe-uninitialized)
gtest_discover_tests(test_gpa_server_mavlink PROPERTIES LABELS live RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60)
