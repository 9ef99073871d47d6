cmake_minimum_required(VERSION 3.25)
# C is enabled as well as C++: PCL's VTK config needs it (PCL: planner/map/global, server/files).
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
# LLVM's lld links each of the ~45 executables in well under a second where GNU ld takes about
# five (tests/README.md, Build time); GNU ld remains when lld is not installed.
find_program(GPA_LLD ld.lld)
if(GPA_LLD)
  add_link_options(-fuse-ld=lld)
endif()
if(GPA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)  # Beast and Asio, header-only (Boost.System too, in 1.74)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(spdlog 1.10 REQUIRED)  # gpa-server's log
find_package(octomap 1.9 REQUIRED)
find_package(dynamicEDT3D 1.9 REQUIRED)  # the ESDF's reference in gpa-bench only
find_package(cppzmq 4.7 REQUIRED)  # the Pupil Core client (hardware/pupil)
find_package(apriltag 3 REQUIRED)  # its surface markers, and their detection in the tests
find_package(OpenSSL REQUIRED)  # MAVLink signing's SHA-256 (hardware/mavlink)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GStreamer REQUIRED IMPORTED_TARGET gstreamer-1.0)  # real cameras: checks a pipeline
# MCAP recordings' chunk compression and CRC (server/files/mcap)
pkg_check_modules(Zstd REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(Lz4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(Zlib REQUIRED IMPORTED_TARGET zlib)
# PCL without VTK (we use no visualisation); its targets are linked only by the libraries that
# need them (planner/map/global, server/files), so its flags stay out of every other file.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
find_package(PCL 1.13 REQUIRED COMPONENTS common io filters)

enable_testing()
add_subdirectory(planner)
add_subdirectory(hardware)
add_subdirectory(server)
add_subdirectory(tests)
