// The flight controller's decisions that need no page (flight_controller.js: the panel's
// readings, its texts, its commands and who may use them, the memory of our mode during an
// arming) and its banners (link_health.js bannerState), on messages shaped as gpa-server's
// /vehicle/flight_controller sends them.

import { test, afterEach, mock } from "node:test";
import assert from "node:assert/strict";
import { fcFields, fcTexts, commandsFor, commandAccess, trackEngaged, flightControllerOf, COMMANDS, CONFIRM_MS, MAX_TEXTS }
  from "../../web/js/flight_controller.js";
import { bannerState, LinkMonitor } from "../../web/js/link_health.js";
import { Store } from "../../web/js/store.js";

afterEach(() => mock.timers.reset());

// A PX4 on the ground, disarmed, in POSCTL, its link up.
const px4 = Object.freeze({
  t: 12.5, transport: "udp 0.0.0.0:41234 -> 127.0.0.1:14540", connected: true, autopilot: "PX4", system_id: 1,
  heartbeat_age_s: 0.234, telemetry_age_s: 0.012, link_lost: false, armed: false, mode: "POSCTL", our_mode: "OFFBOARD",
  in_our_mode: false, steering: false, landed: "on ground", battery_v: 16.04, battery_percent: 87, setpoint_rate_hz: 50,
  setpoints_sent: 1234, frames_in: 5678, frames_out: 1300, bad_checksum: 2, signature_refused: 0, fence_clamps: 0, texts: [],
});
const running = { run_state: "running" };

test("fcFields: a disarmed PX4 in POSCTL on the ground", () => {
  assert.deepEqual(fcFields(px4), {
    "fc-autopilot": { text: "PX4 · system 1" },
    "fc-link": { text: "LINK OK", className: "fc-badge ok" },
    "fc-armed": { text: "DISARMED", className: "fc-badge" },
    "fc-mode": { text: "POSCTL", className: "fc-badge" },
    "fc-steer": { text: "planner does not steer", className: "fc-badge idle" },
    "fc-heartbeat": { text: "0.2 s ago" },
    "fc-telemetry": { text: "0.0 s ago" },
    "fc-landed": { text: "on ground" },
    "fc-battery": { text: "16.0 V · 87 %" },
    "fc-setpoints": { text: "50 Hz · 1234 sent" },
    "fc-frames": { text: "5678 in · 1300 out · 2 bad checksum" },
    "fc-transport": { text: "udp 0.0.0.0:41234 -> 127.0.0.1:14540" },
  });
});

test("fcFields: armed in our mode, the planner steers; the link's three states; no battery", () => {
  const steering = fcFields({ ...px4, armed: true, mode: "OFFBOARD", in_our_mode: true, steering: true, landed: "in air" });
  assert.deepEqual(steering["fc-armed"], { text: "ARMED", className: "fc-badge armed" });
  assert.deepEqual(steering["fc-mode"], { text: "OFFBOARD", className: "fc-badge ours" });
  assert.deepEqual(steering["fc-steer"], { text: "planner steers", className: "fc-badge ok" });
  assert.equal(steering["fc-landed"].text, "in air");
  const lost = fcFields({ ...px4, armed: true, link_lost: true, telemetry_age_s: 2.04 });
  assert.deepEqual(lost["fc-link"], { text: "LINK LOST", className: "fc-badge bad" });
  assert.deepEqual(lost["fc-armed"], { text: "ARMED", className: "fc-badge armed stale" }, "the last values heard, dimmed");
  assert.deepEqual(lost["fc-mode"], { text: "POSCTL", className: "fc-badge stale" });
  const never = fcFields({ ...px4, link_lost: true, heartbeat_age_s: null, telemetry_age_s: null, mode: "", connected: false });
  assert.deepEqual(never["fc-link"], { text: "NO TELEMETRY YET", className: "fc-badge" }, "before the first telemetry: not lost");
  assert.equal(never["fc-heartbeat"].text, "never");
  assert.equal(never["fc-telemetry"].text, "never");
  assert.equal(never["fc-mode"].text, "no mode yet", "no heartbeat: no mode");
  assert.equal(fcFields({ ...px4, signature_refused: 3, fence_clamps: 7 })["fc-frames"].text,
    "5678 in · 1300 out · 2 bad checksum · 3 refused (signature) · 7 fence clamps", "refusals and clamps when there are any");
  assert.equal(fcFields({ ...px4, battery_v: null, battery_percent: null })["fc-battery"].text, "–");
  assert.equal(fcFields({ ...px4, battery_percent: null })["fc-battery"].text, "16.0 V");
  assert.equal(fcFields({ ...px4, autopilot: "ArduPilot", system_id: 3 })["fc-autopilot"].text, "ArduPilot · system 3");
});

test("fcTexts: the newest first, at most five, coloured by MAVLink severity", () => {
  const texts = [
    { t: 1, severity: 6, text: "Ready for takeoff!" },
    { t: 2, severity: 4, text: "Preflight Fail: Accel uncalibrated" },
    { t: 3, severity: 2, text: "Failsafe enabled: no offboard" },
    { t: 4, severity: 0, text: "Emergency: battery empty" },
    { t: 5, severity: 5, text: "Takeoff detected" },
    { t: 6, severity: 7, text: "debug line" },
    { t: 7, severity: 3, text: "Arming denied" },
  ];
  assert.equal(MAX_TEXTS, 5);
  assert.deepEqual(fcTexts(texts), [
    { severity: "ERROR", text: "Arming denied", className: "bad" },
    { severity: "DEBUG", text: "debug line", className: "muted" },
    { severity: "NOTICE", text: "Takeoff detected", className: "" },
    { severity: "EMERGENCY", text: "Emergency: battery empty", className: "bad" },
    { severity: "CRITICAL", text: "Failsafe enabled: no offboard", className: "bad" },
  ]);
  assert.deepEqual(fcTexts(texts.slice(0, 2)).map((m) => [m.severity, m.className]), [["WARNING", "warn"], ["INFO", ""]]);
  assert.deepEqual(fcTexts([]), []);
  assert.deepEqual(fcTexts(undefined), []);
  assert.equal(fcTexts([{ t: 0, severity: 9, text: "?" }])[0].severity, "SEVERITY 9", "an unknown severity is named by its number");
});

test("commandsFor: offboard for PX4 and for an autopilot not known yet, guided for ArduPilot", () => {
  assert.deepEqual(commandsFor("PX4"), ["arm", "disarm", "offboard", "hold", "land"]);
  assert.deepEqual(commandsFor("unknown"), ["arm", "disarm", "offboard", "hold", "land"]);
  assert.deepEqual(commandsFor("generic"), ["arm", "disarm", "offboard", "hold", "land"]);
  assert.deepEqual(commandsFor("ArduPilot"), ["arm", "disarm", "guided", "hold", "land"]);
  for (const name of [...commandsFor("PX4"), "guided"]) {
    assert.ok(COMMANDS[name].label && COMMANDS[name].question.endsWith(".") && COMMANDS[name].confirm.startsWith("Confirm "), name);
  }
  assert.equal(COMMANDS.arm.question, "Arm the drone? The propellers will spin.");
  assert.equal(CONFIRM_MS, 10000);
});

test("commandAccess: the pilot only, and not while a command waits for its answer", () => {
  assert.deepEqual(commandAccess({ pilot: false, pending: null }),
    { disabled: true, title: "only the pilot commands the flight controller: take the pilot role (P)" });
  assert.deepEqual(commandAccess({ pilot: true, pending: "arm" }), { disabled: true, title: "waiting for the answer to arm" });
  assert.deepEqual(commandAccess({ pilot: true, pending: null }), { disabled: false, title: "" });
});

test("trackEngaged: set in our mode while armed, kept until disarmed, kept while the link is lost", () => {
  const armed = { ...px4, armed: true };
  const offboard = { ...armed, mode: "OFFBOARD", in_our_mode: true, steering: true };
  const posctl = { ...armed, mode: "POSCTL" };
  assert.equal(trackEngaged(false, px4), false, "disarmed");
  assert.equal(trackEngaged(false, armed), false, "armed in POSCTL: never in our mode yet");
  assert.equal(trackEngaged(false, offboard), true);
  assert.equal(trackEngaged(true, posctl), true, "left our mode: remembered");
  assert.equal(trackEngaged(true, offboard), true, "back in our mode");
  assert.equal(trackEngaged(true, { ...posctl, link_lost: true }), true, "link lost: armed and mode are old, kept");
  assert.equal(trackEngaged(false, { ...offboard, link_lost: true }), false, "link lost: not set from old values either");
  assert.equal(trackEngaged(true, px4), false, "disarmed: forgotten");
  assert.equal(trackEngaged(true, null), true);
});

test("flightControllerOf: the status's vehicle without its source; null for the simulator", () => {
  assert.equal(flightControllerOf({ vehicle: { source: "sim" } }), null);
  assert.equal(flightControllerOf({}), null);
  assert.equal(flightControllerOf(null), null);
  const rest = { ...px4 };
  delete rest.t;
  assert.deepEqual(flightControllerOf({ vehicle: { source: "mavlink", ...rest } }), rest);
});

test("bannerState: the flight controller's lost link, once telemetry had come", () => {
  const lost = { ...px4, armed: true, mode: "OFFBOARD", in_our_mode: true, link_lost: true, telemetry_age_s: 1.26 };
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 0, flightController: lost, engagedThisArming: true }),
    { text: "FLIGHT CONTROLLER LINK LOST: no telemetry for 1.3 s; the planner stops steering", alert: true });
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 0,
    flightController: { ...px4, link_lost: true, telemetry_age_s: null, heartbeat_age_s: null } }),
  { text: "", alert: false }, "no telemetry ever: the panel says so, no banner");
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 0, flightController: px4 }), { text: "", alert: false });
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 0, flightController: null }), { text: "", alert: false });
});

test("bannerState: the flight controller left our mode after it had been in it during this arming", () => {
  const posctl = { ...px4, armed: true, mode: "POSCTL" };
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 0, flightController: posctl, engagedThisArming: true }), {
    text: "FLIGHT CONTROLLER LEFT OFFBOARD: now POSCTL — the safety pilot or a failsafe has control; the planner does not steer",
    alert: true,
  });
  assert.equal(bannerState({ open: true, vehicle: running, ageMs: 0, flightController: posctl, engagedThisArming: false }).text, "",
    "armed in POSCTL before ever being in OFFBOARD: nothing left");
  assert.equal(bannerState({ open: true, vehicle: running, ageMs: 0, flightController: { ...posctl, armed: false }, engagedThisArming: true }).text, "",
    "disarmed");
  assert.equal(bannerState({ open: true, vehicle: running, ageMs: 0,
    flightController: { ...posctl, mode: "OFFBOARD", in_our_mode: true, steering: true }, engagedThisArming: true }).text, "", "back in OFFBOARD");
  const ardupilot = { ...posctl, autopilot: "ArduPilot", mode: "LOITER", our_mode: "GUIDED" };
  assert.equal(bannerState({ open: true, vehicle: running, ageMs: 0, flightController: ardupilot, engagedThisArming: true }).text,
    "FLIGHT CONTROLLER LEFT GUIDED: now LOITER — the safety pilot or a failsafe has control; the planner does not steer");
});

test("bannerState: precedence: the console's link, stale data, the flight controller's link, its mode, the eye tracker, the cameras", () => {
  const left = { ...px4, armed: true, mode: "POSCTL" };
  const lostLink = { ...left, link_lost: true, telemetry_age_s: 0.6 };
  const eyeTracker = { connected: false, endpoint: "pupil:tcp://127.0.0.1:50020" };
  const cameras = { depth: { source: "gst:x", state: "frozen", reason: "the same image for 1.1 s" }, fpv: { source: "sim" } };
  const all = { vehicle: running, ageMs: 0, eyeTracker, cameras, engagedThisArming: true };
  assert.match(bannerState({ ...all, open: false, flightController: lostLink }).text, /^LINK LOST: reconnecting/);
  assert.match(bannerState({ ...all, open: true, ageMs: 2000, flightController: lostLink }).text, /^STALE DATA/);
  assert.match(bannerState({ ...all, open: true, flightController: lostLink }).text, /^FLIGHT CONTROLLER LINK LOST/);
  assert.match(bannerState({ ...all, open: true, flightController: left }).text, /^FLIGHT CONTROLLER LEFT OFFBOARD/);
  assert.match(bannerState({ ...all, open: true, flightController: px4 }).text, /^EYE TRACKER LOST/);
  assert.match(bannerState({ ...all, open: true, eyeTracker: null, flightController: px4 }).text, /^DEPTH CAMERA FROZEN/);
});

test("LinkMonitor: the store's flight controller and its memory of our mode reach the banner", () => {
  mock.timers.enable({ apis: ["setInterval"] });
  const store = new Store({ vehicle: running, lastStateWall: 0, bannerText: "", bannerAlert: false, videoFps: 0, videoDropped: 0,
                            flightController: { ...px4, armed: true, mode: "POSCTL" }, fcEngaged: true });
  const client = { open: true, services: new Map() };
  const monitor = new LinkMonitor({ store, client: () => client, dropped: () => 0, now: () => 0, wallNow: () => 0 });
  mock.timers.tick(100);
  assert.match(store.get().bannerText, /^FLIGHT CONTROLLER LEFT OFFBOARD: now POSCTL/);
  store.set({ fcEngaged: false });
  mock.timers.tick(100);
  assert.equal(store.get().bannerText, "");
  store.set({ flightController: { ...px4, link_lost: true, telemetry_age_s: 0.7 } });
  mock.timers.tick(100);
  assert.equal(store.get().bannerText, "FLIGHT CONTROLLER LINK LOST: no telemetry for 0.7 s; the planner stops steering");
  assert.equal(store.get().bannerAlert, true);
  monitor.dispose();
});
