# Oracle tests: our code against independent peers (label `oracle`): a dense solve of the MINCO
# system, a KKT solve of the minimum-jerk QP, liblbfgs (Debian) for L-BFGS.
find_path(LBFGS_INCLUDE_DIR lbfgs.h REQUIRED)
find_library(LBFGS_LIBRARY lbfgs REQUIRED)
add_library(lbfgs_peer INTERFACE)
target_include_directories(lbfgs_peer INTERFACE ${LBFGS_INCLUDE_DIR})
target_link_libraries(lbfgs_peer INTERFACE ${LBFGS_LIBRARY})
gpa_add_tests(oracle gpa_server lbfgs_peer)

# Foxglove's own client library (npm @foxglove/ws-protocol over `ws`) against a real gpa-server:
# an independent implementation of foxglove.websocket.v1. Its packages: npm ci --prefix
# tests/oracle/foxglove_ws (tests/run does it). Serial: it measures the FPV stream's frame rate.
find_program(NODE node REQUIRED)
add_test(NAME foxglove_ws_protocol_oracle
         COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/foxglove_ws/oracle.mjs $<TARGET_FILE:gpa-server>)
set_tests_properties(foxglove_ws_protocol_oracle PROPERTIES LABELS oracle RUN_SERIAL TRUE TIMEOUT 120)

# The Pupil Core gaze source against an independent Pupil Capture stand-in (npm zeromq +
# @msgpack/msgpack: tests/oracle/pupil_capture/capture.mjs), flown by a real gpa-server with
# --gaze pupil:...; its packages: npm ci --prefix tests/oracle/pupil_capture (tests/run does it),
# the harness's from tests/oracle/foxglove_ws. Serial: it times the brake into a hover.
add_test(NAME pupil_gaze_flight_oracle
         COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/pupil_capture/flight.mjs $<TARGET_FILE:gpa-server>)
set_tests_properties(pupil_gaze_flight_oracle PROPERTIES LABELS oracle RUN_SERIAL TRUE TIMEOUT 300)

# Our MAVLink codec (hardware/mavlink) against node-mavlink 2.3.0 (npm, with its generated
# mavlink-mappings), both ways, for every message of the link, v2 and v1, signed and unsigned:
# tests/oracle/mavlink/codec.mjs drives mavlink_codec_peer (our codec behind JSON lines). Its
# packages: npm ci --prefix tests/oracle/mavlink (tests/run does it).
add_executable(mavlink_codec_peer mavlink_codec_peer.cpp)
target_link_libraries(mavlink_codec_peer PRIVATE gpa_mavlink nlohmann_json::nlohmann_json)
add_test(NAME mavlink_codec_oracle
         COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/mavlink/codec.mjs $<TARGET_FILE:mavlink_codec_peer>)
set_tests_properties(mavlink_codec_oracle PROPERTIES LABELS oracle TIMEOUT 120)

# gpa-server's flight-controller link (--vehicle mavlink:udpin://127.0.0.1:0) against an
# autopilot scripted on node-mavlink's own parser, serialiser and signing
# (tests/oracle/mavlink/autopilot.mjs), with the pilot through Foxglove's client (the harness of
# tests/oracle/foxglove_ws). Serial: it measures the setpoint stream's rate and the drone's speed.
add_test(NAME mavlink_autopilot_oracle
         COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/mavlink/autopilot.mjs $<TARGET_FILE:gpa-server>)
set_tests_properties(mavlink_autopilot_oracle PROPERTIES LABELS oracle RUN_SERIAL TRUE TIMEOUT 200)

# Our MCAP writer and reader (server/files/mcap) against @mcap/core 2.2.2 with @mcap/support's
# zstd and lz4 (npm), both ways: it reads what mcap_peer writes, indexed and streamed, and
# mcap_peer reads what its McapWriter writes; files cut short read to their last chunk
# (tests/oracle/mcap/files.mjs). Its packages: npm ci --prefix tests/oracle/mcap (tests/run).
add_executable(mcap_peer mcap_peer.cpp)
target_link_libraries(mcap_peer PRIVATE gpa_mcap nlohmann_json::nlohmann_json)
add_test(NAME mcap_files_oracle
         COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/mcap/files.mjs $<TARGET_FILE:mcap_peer>)
set_tests_properties(mcap_files_oracle PROPERTIES LABELS oracle TIMEOUT 120)

# gpa-server's flight recordings read by @mcap/core (tests/oracle/recording_oracle.cpp runs
# tests/oracle/mcap/recording.mjs on them): a racing flight flown through the API (then replayed by
# gpa-server --replay to Foxglove's client: tests/oracle/mcap/replay.mjs, and re-planned by
# gpa-plan replay), and a server killed mid-flight. Serial: real-time flights.
add_executable(recording_oracle recording_oracle.cpp)
gpa_test_uses_pch(recording_oracle)
target_link_libraries(recording_oracle PRIVATE gpa_test_common gpa_server nlohmann_json::nlohmann_json
  Boost::headers Threads::Threads)
target_compile_options(recording_oracle PRIVATE -Wno-maybe-uninitialized)  # (Beast's, as in tests/api)
target_compile_definitions(recording_oracle PRIVATE
  GPA_NODE="${NODE}" GPA_RECORDING_ORACLE="${CMAKE_CURRENT_SOURCE_DIR}/mcap/recording.mjs"
  GPA_REPLAY_ORACLE="${CMAKE_CURRENT_SOURCE_DIR}/mcap/replay.mjs"
  GPA_SERVER_EXE="$<TARGET_FILE:gpa-server>" GPA_MCAP_PEER="$<TARGET_FILE:mcap_peer>"
  GPA_PLAN_EXE="$<TARGET_FILE:gpa-plan>")
add_dependencies(recording_oracle gpa-server mcap_peer gpa-plan)
gtest_discover_tests(recording_oracle PROPERTIES LABELS oracle RUN_SERIAL TRUE TIMEOUT 300
  DISCOVERY_TIMEOUT 60)

# Our DBSCAN (planner/intent/dbscan) against scikit-learn's (Debian python3-sklearn, run by
# Debian's own python3, where apt installs it) on the points of noisy depth frames of the shipped
# scenarios, as Algorithm 1 samples them: tests/oracle/dbscan/sklearn_dbscan.py drives dbscan_peer.
add_executable(dbscan_peer dbscan_peer.cpp)
target_link_libraries(dbscan_peer PRIVATE gpa_server nlohmann_json::nlohmann_json)
find_program(DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME dbscan_sklearn_oracle
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/dbscan/sklearn_dbscan.py
                 $<TARGET_FILE:dbscan_peer> 3)
set_tests_properties(dbscan_sklearn_oracle PROPERTIES LABELS oracle TIMEOUT 300)
