// The link's health: ping (the round trip and the server clock's offset, every 2 s), the video's
// frame rate, and the loud banner of a lost link, stale data, a flight controller's lost link or
// left mode, a lost eye tracker or a failing camera (checked 10 times a second).
// LinkMonitor writes the store's rttMs, clockOffsetMs, videoFps, videoDropped, bannerText and
// bannerAlert; BannerView (root: #banner) shows the banner. The decisions are pure functions.

import { replayBanner } from "./replay.js";

export const STALE_MS = 500;  // no vehicle state for this long while running: stale data
const PING_EVERY_MS = 2000;
const PING_TIMEOUT_MS = 3000;
const CHECK_EVERY_MS = 100;

// The server clock minus the client's (ms), NTP's estimate: the server read its clock at the
// middle of the round trip from t0 to t1 (client ms since the epoch); serverTimeNs: its reading
// (ns since the epoch, a string or a BigInt, as the ping service sends it).
export function clockOffsetMs(t0, t1, serverTimeNs) {
  return Number(BigInt(serverTimeNs) / 1000000n) - (t0 + t1) / 2;
}

// The banner's text ("" when hidden) and whether it is the alert style. open: the link is up;
// vehicle: the newest vehicle state (null before the first); ageMs: since it arrived; eyeTracker:
// the status service's gaze (the server's eye tracker, when it is the gaze source); cameras: the
// status service's cameras ({depth, fpv}: {source: "sim"} or a real camera's {state, reason});
// flightController: the newest /vehicle/flight_controller (null without one), and
// engagedThisArming: whether it was in our mode during this arming (flight_controller.js);
// replay: the newest /replay/status when a recording plays (then the banner says so, no alert).
// Precedence: the console's own link and data first (what it shows is old otherwise), then the
// flight controller's link, then the flight controller leaving our mode (someone else flies it),
// then the gaze and the cameras the planner needs.
export function bannerState({ open, vehicle, ageMs, staleMs = STALE_MS, eyeTracker = null, cameras = null,
                              flightController = null, engagedThisArming = false, replay = null }) {
  if (!open) return { text: "LINK LOST: reconnecting…", alert: true };
  if (replay) return { text: replayBanner(replay), alert: false };  // a recording: nothing is live
  if (vehicle !== null && ageMs > staleMs && vehicle.run_state === "running") {
    return { text: `STALE DATA: no vehicle state for ${(ageMs / 1000).toFixed(1)} s`, alert: true };
  }
  const fc = flightController;
  if (fc && fc.link_lost && typeof fc.telemetry_age_s === "number") {  // lost after telemetry had come
    return { text: `FLIGHT CONTROLLER LINK LOST: no telemetry for ${fc.telemetry_age_s.toFixed(1)} s; the planner stops steering`, alert: true };
  }
  if (fc && !fc.link_lost && fc.armed && !fc.in_our_mode && engagedThisArming) {
    return { text: `FLIGHT CONTROLLER LEFT ${fc.our_mode}: now ${fc.mode || "no mode"} — the safety pilot or a failsafe has control; ` +
      "the planner does not steer", alert: true };
  }
  if (eyeTracker && !eyeTracker.connected) {
    return { text: `EYE TRACKER LOST: ${eyeTracker.endpoint} does not answer; the drone hovers until gaze returns`, alert: true };
  }
  for (const role of ["depth", "fpv"]) {
    const c = cameras?.[role];
    if (c && c.source !== "sim" && c.state !== "ok") {
      const what = role === "depth" ? "DEPTH CAMERA" : "FPV CAMERA";
      const effect = role === "depth" ? "; no replan maps it, the drone brakes and hovers" : "";
      return { text: `${what} ${c.state.toUpperCase()}: ${c.reason}${effect}`, alert: true };
    }
  }
  if (vehicle === null && ageMs > staleMs) return { text: "NO DATA: connected, waiting for the vehicle's state", alert: true };
  return { text: "", alert: false };
}

// Arrival times (ms) of the last windowMs: count(now) is how many arrived in (now - windowMs, now].
export class RateWindow {
  constructor(windowMs = 1000) {
    this.windowMs = windowMs;
    this.times = [];
  }

  push(t) {
    this.times.push(t);
  }

  count(now) {
    while (this.times.length && this.times[0] <= now - this.windowMs) this.times.shift();
    return this.times.length;
  }
}

// client(): the connection now (it is replaced when the console reconnects with a token);
// dropped(): the FPV's dropped frames; now(): a monotonic clock in ms; wallNow(): ms since the
// epoch (the ping's clock).
export class LinkMonitor {
  constructor({ store, client, dropped, now = () => performance.now(), wallNow = () => Date.now() }) {
    this.store = store;
    this.client = client;
    this.dropped = dropped;
    this.now = now;
    this.wallNow = wallNow;
    this.frames = new RateWindow(1000);
    this.timers = [
      setInterval(() => this.ping(), PING_EVERY_MS),
      setInterval(() => this.check(), CHECK_EVERY_MS),
    ];
  }

  // A video frame arrived.
  frame() {
    this.frames.push(this.now());
  }

  async ping() {
    const client = this.client();
    if (!client.open || !client.services.has("ping")) return;
    const t0 = this.wallNow();
    try {
      const r = await client.call("ping", {}, PING_TIMEOUT_MS);
      const t1 = this.wallNow();
      this.store.set({ rttMs: t1 - t0, clockOffsetMs: clockOffsetMs(t0, t1, r.server_time_ns) });
    } catch {
      this.store.set({ rttMs: null });
    }
  }

  check() {
    const now = this.now();
    const s = this.store.get();
    const banner = bannerState({ open: this.client().open, vehicle: s.vehicle, ageMs: now - s.lastStateWall,
                                 eyeTracker: s.status?.gaze ?? null, cameras: s.status?.cameras ?? null,
                                 flightController: s.flightController ?? null, engagedThisArming: !!s.fcEngaged,
                                 replay: s.replay });
    this.store.set({ bannerText: banner.text, bannerAlert: banner.alert, videoFps: this.frames.count(now), videoDropped: this.dropped() });
  }

  dispose() {
    this.timers.forEach(clearInterval);
  }
}

export class BannerView {
  constructor(root, store) {
    this.root = root;
    this.unsubscribe = store.subscribe((s) => this.show(s), ["bannerText", "bannerAlert"]);
    this.show(store.get());
  }

  show(s) {
    this.root.hidden = !s.bannerText;
    if (s.bannerText) this.root.textContent = s.bannerText;
    this.root.className = s.bannerAlert ? "alert" : "";
  }

  dispose() {
    this.unsubscribe();
  }
}
