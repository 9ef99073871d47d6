# ESLint over the console (web/js) and its JavaScript tests (tests/browser, tests/web), label
# style. ESLint comes from npm into tests/lint/node_modules (npm ci --prefix tests/lint, pinned by
# package-lock.json); the test fails, saying so, when it is not there. It runs ESLint's own
# script rather than npx, which would fetch a missing package from the registry.
find_program(NODE node REQUIRED)
get_filename_component(repository_root ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
add_test(NAME lint_js COMMAND ${CMAKE_COMMAND} -DNODE=${NODE} -DROOT=${repository_root} -P ${CMAKE_CURRENT_SOURCE_DIR}/lint.cmake)
set_tests_properties(lint_js PROPERTIES LABELS style TIMEOUT 120)
