# The console in a real browser (label browser): node's test runner drives Debian's
# /usr/bin/chromium through playwright-core (tests/browser/package.json; npm ci --prefix
# tests/browser, which tests/run does) against gpa-server, serving web/ (its libraries: npm ci
# --prefix web). Serial: it flies in real time, and a loaded machine would change the flight.
find_program(NODE node REQUIRED)
# AprilTag's detector over a screenshot (the surface markers' test).
add_executable(gpa-find-tags find_tags.cpp)
target_link_libraries(gpa-find-tags PRIVATE apriltag::apriltag opencv_core opencv_imgcodecs)
target_include_directories(gpa-find-tags SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_test(NAME browser_console COMMAND ${NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/console.test.mjs)
set_tests_properties(browser_console PROPERTIES LABELS browser RUN_SERIAL TRUE TIMEOUT 900
  ENVIRONMENT "GPA_SERVER=$<TARGET_FILE:gpa-server>;GPA_FIND_TAGS=$<TARGET_FILE:gpa-find-tags>;GPA_WEB_ROOT=${PROJECT_SOURCE_DIR}/web;GPA_ARTIFACTS=${CMAKE_BINARY_DIR}/browser-artifacts;PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1")
# The webcam gaze: Chromium's fake camera, the face model served by gpa-server (web/node_modules).
add_test(NAME browser_webcam COMMAND ${NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/webcam.test.mjs)
set_tests_properties(browser_webcam PROPERTIES LABELS browser RUN_SERIAL TRUE TIMEOUT 900
  ENVIRONMENT "GPA_SERVER=$<TARGET_FILE:gpa-server>;GPA_WEB_ROOT=${PROJECT_SOURCE_DIR}/web;GPA_ARTIFACTS=${CMAKE_BINARY_DIR}/browser-artifacts;PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1")
# The flight controller's panel and banners: gpa-server flying gpa-autopilot (the simulator as a
# PX4-like autopilot over MAVLink on loopback UDP), armed, switched and taken over from the console.
add_test(NAME browser_flight_controller COMMAND ${NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/flight_controller.test.mjs)
set_tests_properties(browser_flight_controller PROPERTIES LABELS browser RUN_SERIAL TRUE TIMEOUT 600
  ENVIRONMENT "GPA_SERVER=$<TARGET_FILE:gpa-server>;GPA_AUTOPILOT=$<TARGET_FILE:gpa-autopilot>;GPA_WEB_ROOT=${PROJECT_SOURCE_DIR}/web;GPA_ARTIFACTS=${CMAKE_BINARY_DIR}/browser-artifacts;PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1")
# A recorded flight replayed in the console: gpa-server --replay FILE, the timeline's seek, play
# and speed, the views following.
add_test(NAME browser_replay COMMAND ${NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/replay.test.mjs)
set_tests_properties(browser_replay PROPERTIES LABELS browser RUN_SERIAL TRUE TIMEOUT 300
  ENVIRONMENT "GPA_SERVER=$<TARGET_FILE:gpa-server>;GPA_WEB_ROOT=${PROJECT_SOURCE_DIR}/web;GPA_ARTIFACTS=${CMAKE_BINARY_DIR}/browser-artifacts;PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1")
# The experiments page on two smoke runs of gpa-eval experiment.
add_test(NAME browser_results COMMAND ${NODE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/results.test.mjs)
set_tests_properties(browser_results PROPERTIES LABELS browser RUN_SERIAL TRUE TIMEOUT 300
  ENVIRONMENT "GPA_SERVER=$<TARGET_FILE:gpa-server>;GPA_EVAL=$<TARGET_FILE:gpa-eval>;GPA_WEB_ROOT=${PROJECT_SOURCE_DIR}/web;GPA_ARTIFACTS=${CMAKE_BINARY_DIR}/browser-artifacts;PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1")
