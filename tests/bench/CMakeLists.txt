# gpa-bench: Google Benchmark, run with --benchmark_format=json. Budgets: DESIGN.md §Budgets.
find_package(benchmark REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
add_executable(gpa-bench ${bench_sources})
target_include_directories(gpa-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(gpa-bench PRIVATE gpa_planner gpa_server dynamicedt3d benchmark::benchmark_main Boost::headers Threads::Threads)
# GCC 12's false -Wmaybe-uninitialized in Beast's parsers (see tests/api/CMakeLists.txt), inlined
# into the FPV stream benchmark's viewers.
set_source_files_properties(bench_fpv_stream.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

# gpa-bench-check: the MINCO and ESDF budgets of DESIGN.md, read from a gpa-bench JSON report.
add_executable(gpa-bench-check check_budgets.cpp)
target_link_libraries(gpa-bench-check PRIVATE nlohmann_json::nlohmann_json)

# The budgets as a ctest test (label `bench`, run alone): five repetitions, medians checked.
add_test(NAME minco_budgets
  COMMAND sh -c "$<TARGET_FILE:gpa-bench> --benchmark_filter=BM_Minco --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_out=minco-bench.json --benchmark_out_format=json > /dev/null && $<TARGET_FILE:gpa-bench-check> minco-bench.json"
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(minco_budgets PROPERTIES LABELS bench RUN_SERIAL TRUE TIMEOUT 300)
# The map's budgets in one run (issue 3): the ESDF refresh against DynamicEDT3D and brute force,
# depth fusion against naive marching.
add_test(NAME map_budgets
  COMMAND sh -c "$<TARGET_FILE:gpa-bench> --benchmark_filter='BM_EsdfRefresh|BM_DynamicEdt3dReference|BM_DepthFusion$|BM_DepthFusionNaive' --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_out=map-bench.json --benchmark_out_format=json > /dev/null && $<TARGET_FILE:gpa-bench-check> map-bench.json"
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(map_budgets PROPERTIES LABELS bench RUN_SERIAL TRUE TIMEOUT 600)
# Algorithm 1 (issue 4): five 640 x 480 scenes, each within 1 ms.
add_test(NAME intent_budgets
  COMMAND sh -c "$<TARGET_FILE:gpa-bench> --benchmark_filter=BM_TopologicalPath --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_out=intent-bench.json --benchmark_out_format=json > /dev/null && $<TARGET_FILE:gpa-bench-check> intent-bench.json"
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(intent_budgets PROPERTIES LABELS bench RUN_SERIAL TRUE TIMEOUT 300)
# The simulator's renderers (issue 5): a depth + FPV frame pair on two threads well inside 33 ms.
add_test(NAME render_budgets
  COMMAND sh -c "$<TARGET_FILE:gpa-bench> --benchmark_filter=BM_RenderFrames/2 --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_out=render-bench.json --benchmark_out_format=json > /dev/null && $<TARGET_FILE:gpa-bench-check> render-bench.json"
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(render_budgets PROPERTIES LABELS bench RUN_SERIAL TRUE TIMEOUT 300)
# gpa-server's FPV stream (issue 6): JPEG to 8 viewers within one core at 30 fps.
add_test(NAME stream_budgets
  COMMAND sh -c "$<TARGET_FILE:gpa-bench> --benchmark_filter=BM_FpvStream/8 --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_out=stream-bench.json --benchmark_out_format=json > /dev/null && $<TARGET_FILE:gpa-bench-check> stream-bench.json"
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(stream_budgets PROPERTIES LABELS bench RUN_SERIAL TRUE TIMEOUT 300)
