// The console's decisions that need no page: the HUD's and header's readings (hud.js), the link's
// health (link_health.js: the clock offset, the banner, the frame rate, the monitor's timers),
// the keyboard's actions (commands.js) and the event log's bound (events.js).

import { test, afterEach, mock } from "node:test";
import assert from "node:assert/strict";
import { hudFields, statusFields, frameAgeMs } from "../../web/js/hud.js";
import { clockOffsetMs, bannerState, RateWindow, LinkMonitor, STALE_MS } from "../../web/js/link_health.js";
import { shortcutAction, runCommand } from "../../web/js/commands.js";
import { appendEvent, MAX_EVENTS } from "../../web/js/events.js";
import { Store } from "../../web/js/store.js";

afterEach(() => mock.timers.reset());

const all = (...keys) => new Set(keys);

test("clockOffsetMs: the server read its clock half-way through the round trip", () => {
  // Sent at 1000 ms, answered at 1100 ms; the server's clock read 1 000 000 000 050 ms: 1e12 + 50
  // against the client's 1050 at the middle.
  assert.equal(clockOffsetMs(1000, 1100, "1000000000050000000"), 1e12 + 50 - 1050);
  assert.equal(clockOffsetMs(5000, 5000, 5000000000n), 0);
});

test("frameAgeMs: the client's clock less the capture time, on the server's clock", () => {
  // Captured at 2000 ms on the server, whose clock is 300 ms ahead; now 2450 ms on the client.
  assert.equal(frameAgeMs(2000000000n, 300, 2450), 150);
});

test("bannerState: link lost, stale data while running, no data yet, or hidden", () => {
  const running = { run_state: "running" };
  assert.deepEqual(bannerState({ open: false, vehicle: running, ageMs: 0 }), { text: "LINK LOST: reconnecting…", alert: true });
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 1234 }), { text: "STALE DATA: no vehicle state for 1.2 s", alert: true });
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: STALE_MS }), { text: "", alert: false }, "at the limit: not yet stale");
  assert.deepEqual(bannerState({ open: true, vehicle: { run_state: "paused" }, ageMs: 9000 }), { text: "", alert: false }, "a paused flight sends no state");
  assert.deepEqual(bannerState({ open: true, vehicle: null, ageMs: Infinity }), { text: "NO DATA: connected, waiting for the vehicle's state", alert: true });
  const lost = { connected: false, endpoint: "pupil:tcp://127.0.0.1:50020?surface=fpv" };
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 0, eyeTracker: lost }),
    { text: "EYE TRACKER LOST: pupil:tcp://127.0.0.1:50020?surface=fpv does not answer; the drone hovers until gaze returns", alert: true });
  assert.equal(bannerState({ open: false, vehicle: running, ageMs: 0, eyeTracker: lost }).text, "LINK LOST: reconnecting…", "the link first");
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 0, eyeTracker: { ...lost, connected: true } }), { text: "", alert: false });
  assert.equal(STALE_MS, 500);
});

test("bannerState: a real camera that is not ok is an alert naming it; simulated ones never", () => {
  const running = { run_state: "running" };
  const frozen = { source: "gst:videotestsrc", state: "frozen", reason: "the same image for 1.1 s" };
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 0, cameras: { depth: frozen, fpv: { source: "sim" } } }),
    { text: "DEPTH CAMERA FROZEN: the same image for 1.1 s; no replan maps it, the drone brakes and hovers", alert: true });
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 0,
    cameras: { depth: { source: "sim" }, fpv: { source: "v4l2:/dev/video0", state: "failed", reason: "cannot open v4l2:/dev/video0" } } }),
  { text: "FPV CAMERA FAILED: cannot open v4l2:/dev/video0", alert: true });
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 0, cameras: { depth: { source: "sim" }, fpv: { source: "sim" } } }),
    { text: "", alert: false });
  assert.deepEqual(bannerState({ open: true, vehicle: running, ageMs: 0, cameras: { depth: { ...frozen, state: "ok", reason: "" }, fpv: { source: "sim" } } }),
    { text: "", alert: false });
});

test("RateWindow counts the arrivals of the last second", () => {
  const w = new RateWindow(1000);
  for (const t of [0, 100, 500, 999, 1000]) w.push(t);
  assert.equal(w.count(1000), 4, "(0, 1000]");
  assert.equal(w.count(1600), 2, "(600, 1600]");
  assert.equal(w.count(5000), 0);
});

function fakeClient({ open = true, ping = null } = {}) {
  return {
    open,
    services: new Map(ping ? [["ping", { id: 1 }]] : []),
    calls: [],
    call(name, request, timeoutMs) {
      this.calls.push({ name, timeoutMs });
      return ping();
    },
  };
}

test("LinkMonitor: the banner and the frame rate ten times a second; dispose() stops it", () => {
  mock.timers.enable({ apis: ["setInterval"] });
  let now = 0;
  const store = new Store({ vehicle: null, lastStateWall: -Infinity, bannerText: "", bannerAlert: false, videoFps: 0, videoDropped: 0 });
  const client = fakeClient();
  const monitor = new LinkMonitor({ store, client: () => client, dropped: () => 3, now: () => now, wallNow: () => 0 });
  for (const t of [10, 20, 30]) {
    now = t;
    monitor.frame();
  }
  now = 100;
  mock.timers.tick(100);
  assert.equal(store.get().videoFps, 3);
  assert.equal(store.get().videoDropped, 3);
  assert.equal(store.get().bannerText, "NO DATA: connected, waiting for the vehicle's state");
  store.set({ vehicle: { run_state: "running" }, lastStateWall: 100 });
  now = 200;
  mock.timers.tick(100);
  assert.equal(store.get().bannerText, "");
  client.open = false;
  now = 300;
  mock.timers.tick(100);
  assert.equal(store.get().bannerText, "LINK LOST: reconnecting…");
  assert.equal(store.get().bannerAlert, true);
  monitor.dispose();
  client.open = true;
  now = 400;
  mock.timers.tick(1000);
  assert.equal(store.get().bannerText, "LINK LOST: reconnecting…", "no check after dispose()");
});

test("LinkMonitor: ping every 2 s sets the round trip and the clock offset, or clears the round trip", async () => {
  mock.timers.enable({ apis: ["setInterval"] });
  let wall = 10000;
  let answer = () => Promise.resolve({ server_time_ns: "20000000000" });
  const client = fakeClient({ ping: () => answer() });
  const store = new Store({ rttMs: null, clockOffsetMs: 0, vehicle: null, lastStateWall: 0 });
  const monitor = new LinkMonitor({ store, client: () => client, dropped: () => 0, now: () => 0, wallNow: () => (wall += 40) });
  mock.timers.tick(1999);
  assert.equal(client.calls.length, 0);
  mock.timers.tick(1);
  assert.deepEqual(client.calls, [{ name: "ping", timeoutMs: 3000 }]);
  await new Promise((r) => setImmediate(r));
  // Sent at 10040, answered at 10080: 40 ms; the server's 20000 ms against 10060 at the middle.
  assert.equal(store.get().rttMs, 40);
  assert.equal(store.get().clockOffsetMs, 20000 - 10060);
  answer = () => Promise.reject(new Error("ping: no answer within 3 s"));
  mock.timers.tick(2000);
  await new Promise((r) => setImmediate(r));
  assert.equal(store.get().rttMs, null);
  assert.equal(store.get().clockOffsetMs, 20000 - 10060, "the last offset is kept");
  monitor.dispose();
});

test("hudFields: only the readings of the changed keys, formatted as the HUD shows them", () => {
  const s = {
    vehicle: { speed: 1.234, desired_speed: 2, throttle: 0.5, mode: "hover", mode_reason: "no gaze", intent: "rc", perception_aware: false },
    metrics: { replan_rate: 9.96, passed: 3, total: 10, collisions: 1 },
    planStats: { esdf_ms: 1.25, intent_ms: 0.5, optimize_ms: 3, cpu_ms: 4.06, status: "planned" },
    frameStampNs: 1000000000n, clockOffsetMs: 0, rttMs: null, videoFps: 29, videoDropped: 2,
  };
  assert.deepEqual(hudFields(s, all("vehicle"), 0), {
    speed: "1.23 m/s", desired: "2.00 m/s", "throttle-now": "0.50", mode: "hover (no gaze)", intent: "rc, J_vis off",
  });
  assert.deepEqual(hudFields(s, all("metrics", "planStats"), 0), {
    replans: "10.0 Hz", course: "3 / 10 passed", contacts: "1", solve: "4.8 · CPU 4.1 ms (planned)", gaze: "–",
  });
  assert.equal(hudFields({ ...s, planStats: { ...s.planStats, cpu_ms: undefined } }, all("planStats"), 0).solve, "4.8 ms (planned)",
    "a server without the CPU time: the wall time alone");
  const gaze = { ...s.metrics, gaze_rate: 119.6, gaze_confidence: 0.946, gaze_age_ms: 19.4, gaze_state: "fixating" };
  assert.equal(hudFields({ ...s, metrics: gaze }, all("metrics"), 0).gaze, "120 Hz · conf 0.95 · age 19 ms · fixating");
  assert.equal(hudFields({ ...s, metrics: { ...gaze, gaze_rate: 0, gaze_confidence: null, gaze_age_ms: null, gaze_state: "lost" } },
    all("metrics"), 0).gaze, "0 Hz · lost", "no samples: no confidence, no age");
  assert.deepEqual(hudFields(s, all("frameStampNs", "rttMs", "videoFps"), 1042), { age: "42 ms", rtt: "–", fps: "29 fps, 2 dropped" });
  assert.deepEqual(hudFields({ ...s, rttMs: 17 }, all("rttMs"), 0), { rtt: "17 ms" });
  assert.deepEqual(hudFields(s, all("frameStampNs"), 900), { age: "0 ms" }, "a clock behind the capture: never negative");
  assert.equal(hudFields({ ...s, vehicle: { ...s.vehicle, mode: "flying" } }, all("vehicle"), 0).mode, "flying", "flying: no reason");
  assert.deepEqual(hudFields(s, all("token"), 0), {});
});

test("statusFields: the role, the gaze source, the recording light and the scenario line", () => {
  const role = (token, pilot) => statusFields({ token, pilot }, all("token")).role.text;
  assert.equal(role(null, false), "observer");
  assert.equal(role("t", false), "pilot token (not holding the role)");
  assert.equal(role("t", true), "pilot");
  assert.deepEqual(statusFields({ token: "t", pilot: true }, all("pilot"))["take-pilot"], { hidden: true });
  assert.deepEqual(statusFields({ status: { gaze_source: "tobii" } }, all("status"))["gaze-source"],
    { text: "gaze: tobii (eye tracker)", className: "badge hardware" });
  assert.deepEqual(statusFields({ status: { gaze_source: "mouse" } }, all("status"))["gaze-source"], { text: "gaze: mouse (fallback)", className: "badge" });
  assert.deepEqual(statusFields({ status: { gaze_source: "pupil", gaze: { connected: true } } }, all("status"))["gaze-source"],
    { text: "gaze: pupil (eye tracker, connected)", className: "badge hardware" });
  assert.deepEqual(statusFields({ status: { gaze_source: "pupil", gaze: { connected: false } } }, all("status"))["gaze-source"],
    { text: "gaze: pupil (eye tracker, lost)", className: "badge hardware lost" });
  assert.equal(statusFields({ status: { gaze_source: "pupil", gaze: { connected: true, validation: { accuracy_deg: 1.26 } } } },
    all("status"))["gaze-source"].text, "gaze: pupil (eye tracker, connected, 1.3°)", "with the newest validation's accuracy");
  assert.deepEqual(statusFields({ training: { running: true, phase: "trial" } }, all("training")).recording, { hidden: false });
  assert.deepEqual(statusFields({ training: { running: true, phase: "practice" } }, all("training")).recording, { hidden: true });
  assert.deepEqual(statusFields({ training: null }, all("training")).recording, { hidden: true });
  assert.equal(statusFields({ vehicle: { scenario: "racing", flight: 2, run_state: "running", t: 3.25 } }, all("vehicle")).scenario.text,
    "racing · flight 2 · running · t = 3.3 s");
  assert.deepEqual(statusFields({ linkText: "connected", linkClass: "ok" }, all("linkText")).link, { text: "connected", className: "badge ok" });
});

test("shortcutAction: the console's keys", () => {
  const cases = [
    [{ key: "R", shiftKey: true }, "reset"], [{ key: "r" }, null], [{ key: "R" }, null],
    [{ key: "Enter" }, "next"], [{ key: "Escape" }, "stop"],
    [{ key: "c" }, "camera"], [{ key: "C", shiftKey: true }, "camera"], [{ key: "g" }, "gaze"],
    [{ key: "b" }, "floor"], [{ key: "B" }, "floor"], [{ key: "p" }, "pilot"], [{ key: "?", shiftKey: true }, "help"],
    [{ key: "w" }, null], [{ key: " " }, null], [{ key: "ArrowUp" }, null], [{ key: "f" }, null],
  ];
  for (const [e, want] of cases) assert.equal(shortcutAction(e), want, JSON.stringify(e));
});

test("runCommand: the reply's message or the error goes to the log", async () => {
  const log = [];
  const say = (text, level = "") => log.push([text, level]);
  assert.deepEqual(await runCommand(async () => ({ message: "flight 3" }), say, "reset"), { message: "flight 3" });
  assert.equal(await runCommand(async () => { throw new Error("not the pilot"); }, say, "start"), null);
  assert.deepEqual(await runCommand(async () => ({}), say, "stop"), {});
  assert.deepEqual(log, [["reset: flight 3", ""], ["start: not the pilot", "bad"]]);
});

test("appendEvent: newest first, at most 200", () => {
  let events = [];
  for (let id = 1; id <= 205; ++id) events = appendEvent(events, { id, text: `e${id}`, level: "" });
  assert.equal(MAX_EVENTS, 200);
  assert.equal(events.length, 200);
  assert.equal(events[0].id, 205);
  assert.equal(events[199].id, 6);
});
