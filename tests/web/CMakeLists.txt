# The console's modules that need no browser (web/js: the protocol client against a fake
# WebSocket, geometry, the store, the look maths, the map's colours, the HUD's and the link's
# decisions), by node's own test runner: one ctest test per *.test.mjs file, label unit.
find_program(NODE node REQUIRED)
file(GLOB web_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.test.mjs)
foreach(file ${web_tests})
  get_filename_component(name ${file} NAME)
  string(REGEX REPLACE "\\.test\\.mjs$" "" name ${name})
  add_test(NAME web_${name} COMMAND ${NODE} --test ${file})
  set_tests_properties(web_${name} PROPERTIES LABELS unit TIMEOUT 60)
endforeach()
