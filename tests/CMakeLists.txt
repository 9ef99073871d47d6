find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers (finite differences, oracles) live in tests/common.
add_library(gpa_test_common INTERFACE)
target_include_directories(gpa_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gpa_test_common INTERFACE gpa_planner GTest::gtest GTest::gtest_main)

# One executable per file; every TEST becomes its own ctest test with the directory's label.
# Called from a subdirectory: CMAKE_CURRENT_SOURCE_DIR is the caller's.
function(gpa_add_tests label)
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
  foreach(src ${test_sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE gpa_test_common ${ARGN})
    gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

add_subdirectory(unit)
add_subdirectory(web)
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
