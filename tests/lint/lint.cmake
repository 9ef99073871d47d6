# Runs ESLint from the repository's root (the config's file patterns are relative to it).
# -DNODE=<node> -DROOT=<repository root>.
set(eslint ${ROOT}/tests/lint/node_modules/eslint/bin/eslint.js)
if(NOT EXISTS ${eslint})
  message(FATAL_ERROR "lint_js: ${ROOT}/tests/lint/node_modules is missing (ESLint is not installed): "
                      "run `npm ci --prefix tests/lint` in the repository's root first")
endif()
execute_process(
  COMMAND ${NODE} ${eslint} --max-warnings 0 --config tests/lint/eslint.config.mjs web/js tests/browser tests/web tests/oracle
  WORKING_DIRECTORY ${ROOT}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "lint_js: ESLint found problems (above), or could not run (exit status ${rc})")
endif()
