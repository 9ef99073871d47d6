# libgpa_server and the executables: the JSON problem format (plan/), map and depth files
# (mapio/), the onboard runtime (runtime/), trials and metrics (eval/), the foxglove.websocket.v1
# codec and the Beast server (api/), the live flight (session/), volunteer training (training/),
# gpa-server's wiring of them (app/), and gpa-plan, gpa-eval and gpa-server.

# Files on disk (OpenCV imgcodecs, PCL io, OctoMap) in a library of their own, so those headers
# and flags reach only map_files.cpp.
file(GLOB GPA_MAPIO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mapio/*.cpp)
add_library(gpa_mapio STATIC ${GPA_MAPIO_SOURCES})
target_include_directories(gpa_mapio PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_mapio PUBLIC gpa_planner gpa_global_map
  PRIVATE opencv_core opencv_imgcodecs octomap octomath ${PCL_LIBRARIES})
target_include_directories(gpa_mapio SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})
target_compile_definitions(gpa_mapio PRIVATE ${PCL_DEFINITIONS})

# Volunteer training programs and the results store (training/): no Beast, nlohmann-json only in
# its .cpp; the session's report types are plain structs (headers only, no link to gpa_server).
add_library(gpa_training STATIC training/training.cpp)
target_include_directories(gpa_training PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_training PUBLIC gpa_planner gpa_hardware PRIVATE gpa_json nlohmann_json::nlohmann_json)

file(GLOB GPA_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/plan/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/runtime/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/eval/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/api/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/session/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
add_library(gpa_server STATIC ${GPA_SERVER_SOURCES})
target_include_directories(gpa_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_server PUBLIC gpa_planner gpa_hardware gpa_mapio gpa_training
  PRIVATE gpa_json nlohmann_json::nlohmann_json Boost::headers Threads::Threads spdlog::spdlog opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(gpa_server SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

add_executable(gpa-plan gpa_plan_main.cpp)
target_link_libraries(gpa-plan PRIVATE gpa_server)

add_executable(gpa-server gpa_server_main.cpp)
target_link_libraries(gpa-server PRIVATE gpa_server spdlog::spdlog)
# The console's default location; the environment variable GPA_WEB_DIR or --web-root override it.
target_compile_definitions(gpa-server PRIVATE GPA_WEB_DIR="${PROJECT_SOURCE_DIR}/web")

add_executable(gpa-eval gpa_eval_main.cpp)
target_link_libraries(gpa-eval PRIVATE gpa_server nlohmann_json::nlohmann_json)
