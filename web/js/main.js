// The entry module, and the only one with effects at its top level: boots the console on this
// page (app.js) and hands the browser tests and the devtools console a handle on it
// (window.gpaConsole: the panels and the state).

import { ConsoleApp } from "./app.js";

const app = new ConsoleApp(document, window);
window.gpaConsole = app.handle();
