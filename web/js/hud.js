// The flight HUD (root: #hud, a grid of readings, the webcam's among them in webcam mode) and the header's status badges (root: the
// header: link, role, gaze source, the trial's recording light, the scenario line), both drawn
// from the store. What each shows is a pure function of the state (hudFields, statusFields).

// The client clock minus a frame's capture time (ms), with the server clock's offset (from ping):
// stampNs is the capture time in ns since the epoch (a BigInt), nowMs the client's clock.
export function frameAgeMs(stampNs, clockOffsetMs, nowMs) {
  return nowMs - clockOffsetMs - Number(stampNs / 1000000n);
}

// The gaze's readings from /session/metrics: samples a second, their mean confidence, the
// replans' median gaze age and the fixation filter's state ("–" in an rc flight).
export function gazeReading(m) {
  if (typeof m.gaze_rate !== "number") return "–";
  const parts = [`${m.gaze_rate.toFixed(0)} Hz`];
  if (typeof m.gaze_confidence === "number") parts.push(`conf ${m.gaze_confidence.toFixed(2)}`);
  if (typeof m.gaze_age_ms === "number") parts.push(`age ${m.gaze_age_ms.toFixed(0)} ms`);
  if (m.gaze_state) parts.push(m.gaze_state);
  return parts.join(" · ");
}

// The webcam gaze's reading (webcam_gaze.js: the store's webcam and webcamCalibration): its
// state, and while it tracks the gaze samples a second, the newest confidence, the median latency
// from a frame's capture to its publication and the validated accuracy.
export function webcamReading(w, calibration) {
  const accuracy = typeof calibration?.accuracy_deg === "number" ? `accuracy ${calibration.accuracy_deg.toFixed(1)}°` : "not calibrated";
  const detection = `detection ${w.detectHz} Hz`;
  switch (w.state) {
    case "tracking": {
      const parts = [`${w.gazeHz} Hz`];
      if (typeof w.confidence === "number") parts.push(`conf ${w.confidence.toFixed(2)}`);
      if (typeof w.latencyMs === "number") parts.push(`latency ${w.latencyMs.toFixed(0)} ms`);
      parts.push(accuracy);
      return parts.join(" · ");
    }
    case "no face":
    case "eyes closed":
    case "no iris landmarks":
      return `${w.state.toUpperCase()}: no gaze sent · ${detection}`;
    case "not calibrated":
    case "calibrating":
      return `${w.state} · face seen · ${detection}`;
    case "error":
      return `error: ${w.message}`;
    default:
      return w.state;
  }
}

// The HUD's readings (element id -> text) that depend on the changed keys of the state.
export function hudFields(s, changed, nowMs) {
  const out = {};
  if (changed.has("vehicle") && s.vehicle) {
    const v = s.vehicle;
    out.speed = `${v.speed.toFixed(2)} m/s`;
    out.desired = `${v.desired_speed.toFixed(2)} m/s`;
    out["throttle-now"] = v.throttle.toFixed(2);
    out.mode = v.mode + (v.mode === "flying" || !v.mode_reason ? "" : ` (${v.mode_reason})`);
    out.intent = `${v.intent ?? "gaze"}${v.perception_aware === false ? ", J_vis off" : ""}`;
  }
  if (changed.has("metrics") && s.metrics) {
    out.replans = `${s.metrics.replan_rate.toFixed(1)} Hz`;
    out.course = `${s.metrics.passed} / ${s.metrics.total} passed`;
    out.contacts = String(s.metrics.collisions);
    out.gaze = gazeReading(s.metrics);
  }
  if (changed.has("planStats") && s.planStats) {
    const p = s.planStats;
    const total = (p.esdf_ms ?? 0) + (p.intent_ms ?? 0) + (p.optimize_ms ?? 0);
    // Wall time, and the planner's own CPU time, which a busy machine does not inflate.
    const times = typeof p.cpu_ms === "number" ? `${total.toFixed(1)} · CPU ${p.cpu_ms.toFixed(1)}` : total.toFixed(1);
    out.solve = `${times} ms (${p.status})`;
  }
  if (changed.has("frameStampNs") && s.frameStampNs !== null) {
    // A replay's frames were captured when it was recorded: their age says nothing of the link.
    out.age = s.replay ? "recorded" : `${Math.max(0, frameAgeMs(s.frameStampNs, s.clockOffsetMs, nowMs)).toFixed(0)} ms`;
  }
  if (changed.has("rttMs")) out.rtt = s.rttMs === null ? "–" : `${s.rttMs} ms`;
  if (changed.has("videoFps") || changed.has("videoDropped")) out.fps = `${s.videoFps} fps, ${s.videoDropped} dropped`;
  if ((changed.has("webcam") || changed.has("webcamCalibration")) && s.webcam) out.webcam = webcamReading(s.webcam, s.webcamCalibration);
  return out;
}

const HUD_KEYS = ["vehicle", "metrics", "planStats", "frameStampNs", "rttMs", "videoFps", "videoDropped", "webcam", "webcamCalibration",
  "gazeMode", "status"];

export class HudView {
  constructor(root, store, { now = () => Date.now() } = {}) {
    this.root = root;
    this.now = now;
    this.unsubscribe = store.subscribe((s, changed) => this.show(s, changed), HUD_KEYS);
    this.show(store.get(), new Set(HUD_KEYS));
  }

  show(s, changed) {
    for (const [id, text] of Object.entries(hudFields(s, changed, this.now()))) {
      const el = this.root.querySelector(`#${id}`);
      if (el.textContent !== text) {
        el.textContent = text;
        el.title = text;  // the whole reading, which its cell may cut short
      }
    }
    if (changed.has("gazeMode") || changed.has("status")) {
      this.root.querySelector("#webcam-hud").hidden = !(s.gazeMode === "webcam" && !s.status?.gaze);
    }
  }

  dispose() {
    this.unsubscribe();
  }
}

// The header's badges: element id -> {text, className, hidden} (only what the changed keys touch).
export function statusFields(s, changed) {
  const out = {};
  if (changed.has("linkText") || changed.has("linkClass")) out.link = { text: s.linkText, className: `badge ${s.linkClass}` };
  if (changed.has("token") || changed.has("pilot")) {
    out.role = {
      text: s.pilot ? "pilot" : s.token ? "pilot token (not holding the role)" : "observer",
      className: "badge" + (s.pilot ? " pilot" : ""),
    };
    out["take-pilot"] = { hidden: s.pilot };
  }
  if ((changed.has("status") || changed.has("webcamCalibration")) && s.status) {
    const src = s.status.gaze_source ?? "none";
    const tracker = s.status.gaze;  // the server's eye tracker, when it is the gaze source
    const hardware = src !== "none" && src !== "mouse" && src !== "webcam";
    const accuracy = tracker?.validation?.accuracy_deg;
    const state = tracker ? (tracker.connected ? ", connected" : ", lost") + (typeof accuracy === "number" ? `, ${accuracy.toFixed(1)}°` : "") : "";
    const webcamAccuracy = s.webcamCalibration?.accuracy_deg;
    const note = hardware ? ` (eye tracker${state})` : src === "mouse" ? " (fallback)"
      : src === "webcam" ? (typeof webcamAccuracy === "number" ? ` (${webcamAccuracy.toFixed(1)}°)` : "") : "";
    out["gaze-source"] = {
      text: `gaze: ${src}${note}`,
      className: "badge" + (hardware ? " hardware" : "") + (src === "webcam" ? " webcam" : "") + (tracker && !tracker.connected ? " lost" : ""),
    };
  }
  if (changed.has("training")) out.recording = { hidden: !(s.training?.running && s.training.phase === "trial") };
  if (changed.has("vehicle") && s.vehicle) {
    const v = s.vehicle;
    out.scenario = { text: `${v.scenario} · flight ${v.flight} · ${v.run_state} · t = ${v.t.toFixed(1)} s` };
  }
  return out;
}

const STATUS_KEYS = ["linkText", "linkClass", "token", "pilot", "status", "training", "vehicle", "webcamCalibration"];

export class StatusBar {
  constructor(root, store) {
    this.root = root;
    this.unsubscribe = store.subscribe((s, changed) => this.show(s, changed), STATUS_KEYS);
    this.show(store.get(), new Set(["linkText", "linkClass", "token", "pilot"]));
  }

  show(s, changed) {
    for (const [id, f] of Object.entries(statusFields(s, changed))) {
      const el = this.root.querySelector(`#${id}`);
      if (f.text !== undefined) el.textContent = f.text;
      if (f.className !== undefined) el.className = f.className;
      if (f.hidden !== undefined) el.hidden = f.hidden;
    }
  }

  dispose() {
    this.unsubscribe();
  }
}
