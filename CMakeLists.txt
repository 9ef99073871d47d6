cmake_minimum_required(VERSION 3.25)
# C is enabled as well as C++: PCL's VTK config (mapping issue) needs it.
project(gpa_console VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GPA_WERROR "Treat compiler warnings as errors (tests/run turns this on)" OFF)
option(GPA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GPA_BUILD_BENCH "Build gpa-bench (Google Benchmark)" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
if(GPA_WERROR)
  add_compile_options(-Werror)
endif()
if(GPA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

enable_testing()
add_subdirectory(planner)
add_subdirectory(server)
add_subdirectory(tests)
