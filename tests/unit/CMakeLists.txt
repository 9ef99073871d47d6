# Unit tests: analytic ground truth and finite-difference checks (label `unit`).
gpa_add_tests(unit gpa_server)
target_compile_definitions(test_plan_config PRIVATE GPA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
foreach(t test_gpa_plan test_gpa_plan_map test_gpa_plan_intent)
  target_compile_definitions(${t} PRIVATE GPA_PLAN_EXE="$<TARGET_FILE:gpa-plan>")
  add_dependencies(${t} gpa-plan)
  target_link_libraries(${t} PRIVATE nlohmann_json::nlohmann_json)
endforeach()
target_compile_definitions(test_gpa_eval PRIVATE GPA_EVAL_EXE="$<TARGET_FILE:gpa-eval>"
                                               GPA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_gpa_eval gpa-eval gpa-plan)
target_compile_definitions(test_gpa_eval PRIVATE GPA_PLAN_EXE="$<TARGET_FILE:gpa-plan>")
target_link_libraries(test_gpa_eval PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(test_gpa_eval_experiment PRIVATE GPA_EVAL_EXE="$<TARGET_FILE:gpa-eval>")
add_dependencies(test_gpa_eval_experiment gpa-eval)
target_link_libraries(test_gpa_eval_experiment PRIVATE nlohmann_json::nlohmann_json)
target_link_libraries(test_foxglove_protocol PRIVATE nlohmann_json::nlohmann_json)
target_link_libraries(test_session_messages PRIVATE nlohmann_json::nlohmann_json)
# Independent readers and writers for the map tests: OctoMap's own OcTree reads our .bt export,
# OpenCV writes and reads the depth PNGs directly.
target_link_libraries(test_global_map PRIVATE octomap octomath)
target_include_directories(test_global_map SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(test_map_files PRIVATE opencv_core opencv_imgcodecs)
target_include_directories(test_map_files SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(test_session_flight PRIVATE nlohmann_json::nlohmann_json)
target_link_libraries(test_field_reader PRIVATE gpa_json nlohmann_json::nlohmann_json)
# AprilTag's own detector finds the surface markers (tests/unit/test_pupil.cpp).
target_link_libraries(test_pupil PRIVATE gpa_pupil apriltag::apriltag nlohmann_json::nlohmann_json)
# The MAVLink codec, signing and stream parser (hardware/mavlink).
target_link_libraries(test_mavlink_codec PRIVATE gpa_mavlink)
target_link_libraries(test_mcap PRIVATE gpa_mcap)
