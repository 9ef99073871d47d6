// ESLint for the console and its JavaScript tests, run from the repository's root:
//   npx --prefix tests/lint eslint --config tests/lint/eslint.config.mjs web/js tests/browser tests/web tests/oracle
// web/js runs in the browser; tests/web and tests/oracle run in Node; tests/browser runs in Node, and the functions
// it hands to page.evaluate run in the page, so it sees both sets of globals.

import js from "@eslint/js";
import globals from "globals";

export default [
  { ignores: ["**/node_modules/**"] },
  js.configs.recommended,
  {
    files: ["**/*.js", "**/*.mjs"],
    languageOptions: { ecmaVersion: 2024, sourceType: "module" },
    rules: {
      "no-unused-vars": ["error", { args: "after-used", caughtErrors: "none" }],
      eqeqeq: ["error", "always"],
      "prefer-const": "error",
      "no-var": "error",
      "no-shadow": "error",
      "no-implicit-globals": "error",
      "no-console": "off",
    },
  },
  { files: ["web/js/**"], languageOptions: { globals: globals.browser } },
  { files: ["tests/web/**", "tests/oracle/**"], languageOptions: { globals: globals.node } },
  { files: ["tests/browser/**"], languageOptions: { globals: { ...globals.node, ...globals.browser } } },
];
