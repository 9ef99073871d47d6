# gpa-bench: Google Benchmark, run with --benchmark_format=json. Budgets: tests/README.md.
find_package(benchmark REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
add_executable(gpa-bench ${bench_sources})
target_include_directories(gpa-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(gpa-bench PRIVATE gpa_planner gpa_server dynamicedt3d benchmark::benchmark_main Boost::headers Threads::Threads)
# BM_ReplanRecorded's replan snapshots (tests/bench/data/README.md).
target_compile_definitions(gpa-bench PRIVATE GPA_BENCH_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
# GCC 12's false -Wmaybe-uninitialized in Beast's parsers (see tests/api/CMakeLists.txt), inlined
# into the FPV stream benchmark's viewers.
set_source_files_properties(bench_fpv_stream.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

# gpa-bench-check: the budgets of tests/README.md (Benchmark budgets), read from gpa-bench's JSON
# reports; tests/bench/run runs each group's benchmarks with their in-run references and checks them.
add_executable(gpa-bench-check check_budgets.cpp)
target_link_libraries(gpa-bench-check PRIVATE nlohmann_json::nlohmann_json)

# One ctest test per group (label `bench`, run alone): same-run comparisons gate; the absolute
# budgets are printed and gate only in `tests/bench/run --strict`.
foreach(group minco map intent render stream record replan)
  add_test(NAME ${group}_budgets COMMAND ${PROJECT_SOURCE_DIR}/tests/bench/run --build ${CMAKE_BINARY_DIR} ${group})
  set_tests_properties(${group}_budgets PROPERTIES LABELS bench RUN_SERIAL TRUE TIMEOUT 600)
endforeach()

# gpa-bench-check's own test on hand-written reports (label `unit`).
add_executable(test_check_budgets test_check_budgets.cpp)
gpa_test_uses_pch(test_check_budgets)
target_link_libraries(test_check_budgets PRIVATE GTest::gtest GTest::gtest_main)
target_compile_definitions(test_check_budgets PRIVATE GPA_BENCH_CHECK="$<TARGET_FILE:gpa-bench-check>")
add_dependencies(test_check_budgets gpa-bench-check)
gtest_discover_tests(test_check_budgets PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
