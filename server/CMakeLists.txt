# libgpa_server and the executables. Now: the JSON problem format (plan/) and gpa-plan; the
# runtime, the API and gpa-server follow.
file(GLOB GPA_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/plan/*.cpp)
add_library(gpa_server STATIC ${GPA_SERVER_SOURCES})
target_include_directories(gpa_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_server PUBLIC gpa_planner PRIVATE nlohmann_json::nlohmann_json)

add_executable(gpa-plan gpa_plan_main.cpp)
target_link_libraries(gpa-plan PRIVATE gpa_server)
