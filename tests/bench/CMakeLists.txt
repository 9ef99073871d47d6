# gpa-bench: Google Benchmark, run with --benchmark_format=json. Budgets: DESIGN.md §Budgets.
find_package(benchmark REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
add_executable(gpa-bench ${bench_sources})
target_include_directories(gpa-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(gpa-bench PRIVATE gpa_planner gpa_server benchmark::benchmark_main)
