# libgpa_hardware: everything that touches the world, behind the interfaces of link/
# (hardware/README.md).
# sim/ is the embedded CPU simulator. Depends on the planner's types only (geometry, intent,
# traj); never on server/.
file(GLOB hardware_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/link/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
add_library(gpa_hardware STATIC ${hardware_sources})
target_include_directories(gpa_hardware PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_hardware PUBLIC gpa_planner PRIVATE nlohmann_json::nlohmann_json)
# The scenarios' default location (sim/scenario.cpp); the environment variable GPA_ASSETS_DIR
# overrides it at run time.
target_compile_definitions(gpa_hardware PRIVATE GPA_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
