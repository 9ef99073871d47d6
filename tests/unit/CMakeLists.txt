# Unit tests: analytic ground truth and finite-difference checks (label `unit`).
gpa_add_tests(unit gpa_server)
target_compile_definitions(test_plan_config PRIVATE GPA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_definitions(test_gpa_plan PRIVATE GPA_PLAN_EXE="$<TARGET_FILE:gpa-plan>")
add_dependencies(test_gpa_plan gpa-plan)
target_link_libraries(test_gpa_plan PRIVATE nlohmann_json::nlohmann_json)
