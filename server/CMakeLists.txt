# The server's folders say where their code runs (server/README.md):
#   onboard/  gpa-server, what runs on the drone: the runtime, the live session, the API, the app,
#             volunteer training, and the flight recorder with its ground-truth metrics;
#   offline/  the tools on the desk: gpa-plan (one planning problem) and gpa-eval (headless trials);
#   files/    the formats both read and write: map and depth files, gpa-plan's problem documents,
#             the planner config files, replan snapshots.
# Dependencies run one way: offline -> onboard -> files (and all of them -> hardware, planner).

# Map and depth files (OpenCV imgcodecs, PCL io, OctoMap, zlib) in a library of their own, so those
# headers and flags reach only map_files.cpp.
add_library(gpa_mapio STATIC files/map_files.cpp)
target_include_directories(gpa_mapio PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_mapio PUBLIC gpa_planner gpa_global_map
  PRIVATE opencv_core opencv_imgcodecs octomap octomath ${PCL_LIBRARIES} PkgConfig::Zlib)
target_include_directories(gpa_mapio SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})
target_compile_definitions(gpa_mapio PRIVATE ${PCL_DEFINITIONS})

# The problem documents, the planner config files and replan snapshots (nlohmann-json inside).
add_library(gpa_files STATIC files/problem_io.cpp files/optimizer_config_io.cpp files/replan_snapshot.cpp)
target_include_directories(gpa_files PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_files PUBLIC gpa_planner gpa_mapio PRIVATE gpa_json nlohmann_json::nlohmann_json)

# MCAP recordings (files/mcap/): our writer and checking reader, written from the MCAP
# specification (no MCAP library is packaged for Debian); libzstd and liblz4 compress the chunks,
# zlib's crc32 checks them.
add_library(gpa_mcap STATIC files/mcap/mcap_bytes.cpp files/mcap/mcap_writer.cpp files/mcap/mcap_reader.cpp)
target_include_directories(gpa_mcap PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_mcap PRIVATE PkgConfig::Zstd PkgConfig::Lz4 PkgConfig::Zlib)

# Volunteer training programs and the results store (onboard/training/): no Beast, nlohmann-json
# only in its .cpp; the session's report types are plain structs (headers only, no link to
# gpa_onboard).
add_library(gpa_training STATIC onboard/training/training.cpp)
target_include_directories(gpa_training PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_training PUBLIC gpa_planner gpa_hardware PRIVATE gpa_json nlohmann_json::nlohmann_json)

file(GLOB GPA_ONBOARD_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/onboard/runtime/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/onboard/record/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/onboard/api/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/onboard/session/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/onboard/app/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/onboard/replay/*.cpp)
add_library(gpa_onboard STATIC ${GPA_ONBOARD_SOURCES})
target_include_directories(gpa_onboard PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_onboard PUBLIC gpa_planner gpa_hardware gpa_camera gpa_mavlink gpa_files gpa_mapio gpa_training gpa_mcap
  PRIVATE gpa_pupil gpa_json nlohmann_json::nlohmann_json Boost::headers Threads::Threads spdlog::spdlog opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(gpa_onboard SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# The version a recording's metadata names: the project's and the commit it was configured at.
execute_process(COMMAND git describe --always --dirty WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE GPA_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
set_source_files_properties(onboard/app/recording_services.cpp PROPERTIES COMPILE_DEFINITIONS
  "GPA_VERSION=\"${PROJECT_VERSION} (${GPA_GIT_DESCRIBE})\"")

file(GLOB GPA_OFFLINE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/offline/plan/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/offline/eval/*.cpp)
add_library(gpa_offline STATIC ${GPA_OFFLINE_SOURCES})
target_include_directories(gpa_offline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_offline PUBLIC gpa_onboard gpa_files
  PRIVATE gpa_json nlohmann_json::nlohmann_json Threads::Threads)

# Everything above, for the tests.
add_library(gpa_server INTERFACE)
target_link_libraries(gpa_server INTERFACE gpa_offline gpa_onboard gpa_files gpa_mapio gpa_training gpa_mcap)

add_executable(gpa-plan offline/gpa_plan_main.cpp)
target_link_libraries(gpa-plan PRIVATE gpa_offline)

add_executable(gpa-server onboard/gpa_server_main.cpp)
target_link_libraries(gpa-server PRIVATE gpa_onboard gpa_pupil spdlog::spdlog)
# The console's default location; the environment variable GPA_WEB_DIR or --web-root override it.
target_compile_definitions(gpa-server PRIVATE GPA_WEB_DIR="${PROJECT_SOURCE_DIR}/web")

# The simulator as a MAVLink autopilot (hardware/mavlink/sim_autopilot.hpp): gpa-server's
# --vehicle mavlink:... flown without a flight controller.
add_executable(gpa-autopilot offline/gpa_autopilot_main.cpp)
target_link_libraries(gpa-autopilot PRIVATE gpa_mavlink gpa_hardware)

add_executable(gpa-eval offline/gpa_eval_main.cpp)
target_link_libraries(gpa-eval PRIVATE gpa_offline nlohmann_json::nlohmann_json)
