// The experiments page's entry module (results.html), the only one with effects at its top
// level: boots the page (results_page.js) and hands the browser tests a handle on it
// (window.gpaResults).

import { ResultsPage } from "./results_page.js";

const page = new ResultsPage(document, window);
window.gpaResults = page.handle();
