find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers (finite differences, oracles) live in tests/common.
add_library(gpa_test_common INTERFACE)
target_include_directories(gpa_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gpa_test_common INTERFACE gpa_planner GTest::gtest GTest::gtest_main)

# One precompiled header for every test executable (GoogleTest, Eigen, the standard headers most
# tests include): parsed once per build, not once per test file, which takes a test file's
# compile time to about a quarter (tests/README.md, Build time).
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/test_pch.cpp CONTENT "// the precompiled header's own translation unit\n")
add_library(gpa_test_pch OBJECT ${CMAKE_CURRENT_BINARY_DIR}/test_pch.cpp)
target_link_libraries(gpa_test_pch PRIVATE GTest::gtest Eigen3::Eigen)
target_precompile_headers(gpa_test_pch PRIVATE <gtest/gtest.h> <Eigen/Dense> <Eigen/Geometry> <cmath> <random> <string>
  <vector>)
function(gpa_test_uses_pch target)
  target_precompile_headers(${target} REUSE_FROM gpa_test_pch)
endfunction()

# One executable per file; every TEST becomes its own ctest test with the directory's label.
# Called from a subdirectory: CMAKE_CURRENT_SOURCE_DIR is the caller's.
function(gpa_add_tests label)
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
  foreach(src ${test_sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    gpa_test_uses_pch(${name})
    target_link_libraries(${name} PRIVATE gpa_test_common ${ARGN})
    gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

add_subdirectory(unit)
# Style (label `style`): the C++ sources as .clang-format formats them, and ESLint over the
# JavaScript (tests/lint); the console's modules that need no browser (tests/web, label `unit`).
# None of them is C++, so the sanitizer build leaves them out.
if(NOT GPA_SANITIZE)
  add_test(NAME format_cpp COMMAND ${PROJECT_SOURCE_DIR}/tests/check-format)
  set_tests_properties(format_cpp PROPERTIES LABELS style TIMEOUT 120)
  add_subdirectory(lint)
  add_subdirectory(web)
endif()
add_subdirectory(api)
option(GPA_BUILD_ORACLE "Build the oracle tests (label oracle)" ON)
if(GPA_BUILD_ORACLE)
  add_subdirectory(oracle)
endif()
option(GPA_BUILD_BROWSER_TESTS "Register the browser tests (label browser)" ON)
if(GPA_BUILD_BROWSER_TESTS)
  add_subdirectory(browser)
endif()
if(GPA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
