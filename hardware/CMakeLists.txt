# libgpa_json: reading parsed JSON field by field, with the field's path in every error
# (json/field_reader.hpp). Its header includes nlohmann-json's forward declarations only.
add_library(gpa_json STATIC ${CMAKE_CURRENT_SOURCE_DIR}/json/field_reader.cpp)
target_include_directories(gpa_json PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_json PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)

# libgpa_hardware: everything that touches the world, behind the interfaces of link/
# (hardware/README.md). sim/ is the embedded CPU simulator. Depends on the planner's types only
# (geometry, intent, traj); never on server/.
file(GLOB hardware_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/link/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
add_library(gpa_hardware STATIC ${hardware_sources})
target_include_directories(gpa_hardware PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_hardware PUBLIC gpa_planner PRIVATE gpa_json nlohmann_json::nlohmann_json)
# The scenarios' default location (sim/scenario.cpp); the environment variable GPA_ASSETS_DIR
# overrides it at run time.
target_compile_definitions(gpa_hardware PRIVATE GPA_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")

# libgpa_pupil: the Pupil Core network API client (pupil/): Pupil Remote and the data socket over
# ZeroMQ (Debian's libzmq3-dev and cppzmq-dev), the gaze messages read from MessagePack through
# nlohmann-json and the FieldReader, and the surface's AprilTag markers (libapriltag-dev).
# ZeroMQ's and AprilTag's headers stay in its .cpp files.
file(GLOB pupil_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pupil/*.cpp)
add_library(gpa_pupil STATIC ${pupil_sources})
target_include_directories(gpa_pupil PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_pupil PRIVATE cppzmq apriltag::apriltag gpa_json nlohmann_json::nlohmann_json Threads::Threads)

# libgpa_camera: real cameras (camera/): rig files, V4L2 devices and GStreamer pipelines through
# OpenCV's videoio (Debian's libopencv-videoio-dev; GStreamer's elements from
# gstreamer1.0-plugins-base and whatever the pipeline names), their frames' health and the link's
# camera interfaces over them. OpenCV's headers stay in its .cpp files.
file(GLOB camera_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/camera/*.cpp)
add_library(gpa_camera STATIC ${camera_sources})
target_include_directories(gpa_camera PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(gpa_camera SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(gpa_camera PUBLIC gpa_hardware PRIVATE opencv_core opencv_videoio PkgConfig::GStreamer gpa_json nlohmann_json::nlohmann_json Threads::Threads)

# libgpa_mavlink: the MAVLink 2 link to a flight controller (mavlink/): the messages, the codec
# (v2 and v1 frames, CRC_EXTRA derived from each message's definition), signing (SHA-256 from
# OpenSSL's libcrypto, Debian's libssl-dev) and the resynchronising stream parser; every .cpp of
# the folder, the vehicle over them included.
file(GLOB mavlink_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mavlink/*.cpp)
add_library(gpa_mavlink STATIC ${mavlink_sources})
target_include_directories(gpa_mavlink PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gpa_mavlink PUBLIC gpa_hardware PRIVATE OpenSSL::Crypto Boost::headers Threads::Threads)
