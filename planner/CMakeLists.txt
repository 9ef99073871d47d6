# libgpa_planner: the paper as pure computation (no sockets, threads or files; time comes from the
# caller: planner/README.md, Contracts).
file(GLOB GPA_PLANNER_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/geometry/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/intent/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/map/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/planner/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/traj/*.cpp)
add_library(gpa_planner STATIC ${GPA_PLANNER_SOURCES})
target_include_directories(gpa_planner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_planner PUBLIC Eigen3::Eigen)

# The global map (OctoMap, fed through PCL's voxel grid) in a library of its own, so that PCL's
# and OctoMap's headers and flags reach only the files that use them.
file(GLOB GPA_GLOBAL_MAP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/map/global/*.cpp)
add_library(gpa_global_map STATIC ${GPA_GLOBAL_MAP_SOURCES})
target_link_libraries(gpa_global_map PUBLIC gpa_planner PRIVATE octomap octomath ${PCL_LIBRARIES})
target_include_directories(gpa_global_map SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})
target_compile_definitions(gpa_global_map PRIVATE ${PCL_DEFINITIONS})
