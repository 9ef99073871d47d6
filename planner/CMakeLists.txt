# libgpa_planner: the paper as pure computation (no sockets, threads, files or clocks).
file(GLOB GPA_PLANNER_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/traj/*.cpp)
add_library(gpa_planner STATIC ${GPA_PLANNER_SOURCES})
target_include_directories(gpa_planner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_planner PUBLIC Eigen3::Eigen)
