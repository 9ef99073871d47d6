// The console's wiring: one foxglove.websocket.v1 connection to gpa-server (the page's own host),
// the panels (FPV, 3D, HUD, plots, training, events), the pilot's inputs and the keyboard
// shortcuts. Opened with ?token=<pilot token> (or after P and the token) it flies; without, it
// watches. Everything it loads comes from the server that served it.

import { FoxgloveClient } from "./protocol.js";
import { FpvView, frameAgeMs } from "./fpv_view.js";
import { SceneView } from "./scene_view.js";
import { Plots } from "./plots.js";
import { PilotInputs, CalibrationDialog } from "./inputs.js";
import { TrainingPanel } from "./training.js";

const STALE_MS = 500;
const $ = (id) => document.getElementById(id);

const TOPICS = ["/fpv/image", "/fpv/annotations", "/fpv/calibration", "/tf", "/tf_static", "/vehicle/state", "/scene", "/plan/stats",
  "/session/metrics", "/session/events", "/training/status"];
const CLIENT_CHANNELS = [
  { topic: "/operator/gaze", schemaName: "gpa.GazeInput" },
  { topic: "/operator/throttle", schemaName: "gpa.ThrottleInput" },
  { topic: "/operator/sticks", schemaName: "gpa.SticksInput" },
];

const params = new URLSearchParams(location.search);
let token = params.get("token") ?? sessionStorage.getItem("gpa-console.token");

const state = {
  vehicle: null,
  lastStateWall: -Infinity,
  clockOffsetMs: 0,     // server clock - client clock (from ping), ms
  rttMs: null,
  pilot: false,
  intent: "gaze",
  fpsWindow: [],        // wall times of the frames of the last second
  status: null,
  training: null,
};

const fpv = new FpvView($("fpv"));
const scene = new SceneView($("scene"));
const plots = new Plots($("plots"));
const inputs = new PilotInputs();
const calibration = new CalibrationDialog($("calibration"), inputs);

function wsUrl() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  return `${scheme}://${location.host}/${token ? "?token=" + encodeURIComponent(token) : ""}`;
}

let client = makeClient();
const training = new TrainingPanel(client, {
  onMessage: (text, bad) => event(`training: ${text}`, bad ? "bad" : ""),
  onStatus: (s) => {
    state.training = s;
    $("recording").hidden = !(s.running && s.phase === "trial");
  },
});

function makeClient() {
  const c = new FoxgloveClient(wsUrl(), { topics: TOPICS, clientChannels: token ? CLIENT_CHANNELS : [] });
  c.addEventListener("open", () => setLink("connected", "ok"));
  c.addEventListener("close", (e) => setLink(`link lost: retrying in ${(e.detail.retryInMs / 1000).toFixed(1)} s`, "bad"));
  c.addEventListener("serverInfo", (e) => {
    if (e.detail.sessionChanged) {
      event("the server restarted (a new session): state reloaded", "warn");
      resetView();
    }
  });
  c.addEventListener("services", () => loadState());
  c.addEventListener("status", (e) => event(e.detail.message, e.detail.level >= 2 ? "bad" : "warn"));
  c.addEventListener("error", (e) => event(e.detail.message, "bad"));
  c.addEventListener("message", (e) => onMessage(e.detail));
  c.connect();
  return c;
}

function resetView() {
  scene.clear();
  plots.strips.forEach((s) => s.clear());
  $("events").replaceChildren();
}

async function loadState() {
  await refreshStatus();
  if (client.services.has("training_status")) await training.refresh();
}

async function refreshStatus() {
  if (!client.services.has("status")) return;
  try {
    const s = await client.call("status");
    state.status = s;
    training.setScenarios(s.scenarios ?? [], s.scenario);
    state.pilot = token !== null && s.pilot !== null && s.pilot === s.you;
    showRole();
    const src = s.gaze_source ?? "none";
    const hardware = src !== "none" && src !== "mouse";
    $("gaze-source").textContent = `gaze: ${src}${hardware ? " (eye tracker)" : ""}`;
    $("gaze-source").className = "badge" + (hardware ? " hardware" : "");
  } catch (err) {
    /* the link went down: the banner says so */
  }
}

function showRole() {
  $("role").textContent = state.pilot ? "pilot" : token ? "pilot token (not holding the role)" : "observer";
  $("role").className = "badge" + (state.pilot ? " pilot" : "");
  $("pilot-controls").hidden = !token;
  $("fpv-hint").hidden = !!token;
  $("take-pilot").hidden = state.pilot;
}

function event(text, level = "") {
  const li = document.createElement("li");
  li.textContent = text;
  if (level) li.className = level;
  $("events").prepend(li);
  while ($("events").children.length > 200) $("events").lastChild.remove();
}

function setLink(text, cls) {
  $("link").textContent = text;
  $("link").className = `badge ${cls}`;
}

function onMessage({ topic, stampNs, payload }) {
  switch (topic) {
    case "/fpv/image":
      fpv.showImage(payload, stampNs);
      state.fpsWindow.push(performance.now());
      $("age").textContent = `${Math.max(0, frameAgeMs(stampNs, state.clockOffsetMs)).toFixed(0)} ms`;
      break;
    case "/fpv/annotations":
      fpv.showAnnotations(payload);
      break;
    case "/fpv/calibration":
      if (!fpv.calibration || fpv.calibration.K.join() !== payload.K.join()) {
        fpv.calibration = payload;
        if (fpv.bodyFromCamera) scene.setCamera(payload, fpv.bodyFromCamera);
      }
      break;
    case "/tf":
    case "/tf_static":
      for (const t of payload.transforms ?? [payload]) onTransform(t);
      break;
    case "/vehicle/state":
      onVehicle(payload);
      break;
    case "/scene":
      scene.update(payload);
      for (const e of payload.entities ?? []) if (e.id === "course") fpv.nextElement = nextFromMetadata(e.metadata);
      break;
    case "/plan/stats": {
      plots.planStats(payload);
      const total = (payload.esdf_ms ?? 0) + (payload.intent_ms ?? 0) + (payload.optimize_ms ?? 0);
      $("solve").textContent = `${total.toFixed(1)} ms (${payload.status})`;
      break;
    }
    case "/session/metrics":
      $("replans").textContent = `${payload.replan_rate.toFixed(1)} Hz`;
      $("course").textContent = `${payload.passed} / ${payload.total} passed`;
      $("contacts").textContent = String(payload.collisions);
      break;
    case "/session/events":
      event(`${payload.t.toFixed(1)} s  ${payload.kind}: ${payload.message}`, payload.kind === "collision" ? "bad" : "");
      if (payload.kind === "pilot" || payload.kind === "session") refreshStatus();
      break;
    case "/training/status":
      training.showStatus(payload);
      break;
    default:
      break;
  }
}

function onTransform(t) {
  const tf = { translation: t.translation, rotation: t.rotation };
  if (t.parent_frame_id === "world" && t.child_frame_id === "body") {
    fpv.worldFromBody = tf;
    fpv.dirty = true;
    scene.setPose(tf);
  } else if (t.parent_frame_id === "body" && t.child_frame_id === "fpv") {
    const first = !fpv.bodyFromCamera;
    fpv.bodyFromCamera = tf;
    if (first && fpv.calibration) scene.setCamera(fpv.calibration, tf);
  }
}

// The course entity's metadata names the element to take next and its centre.
function nextFromMetadata(metadata) {
  const m = Object.fromEntries((metadata ?? []).map((kv) => [kv.key, kv.value]));
  if (!m.next_center) return null;
  const [x, y, z] = m.next_center.split(",").map(Number);
  return [x, y, z].every(Number.isFinite) ? { id: m.next_id ?? "next", center: { x, y, z } } : null;
}

function onVehicle(s) {
  state.vehicle = s;
  state.lastStateWall = performance.now();
  state.intent = s.intent ?? "gaze";
  plots.vehicleState(s);
  $("speed").textContent = `${s.speed.toFixed(2)} m/s`;
  $("desired").textContent = `${s.desired_speed.toFixed(2)} m/s`;
  $("throttle-now").textContent = s.throttle.toFixed(2);
  $("mode").textContent = s.mode + (s.mode === "flying" || !s.mode_reason ? "" : ` (${s.mode_reason})`);
  $("intent").textContent = `${s.intent ?? "gaze"}${s.perception_aware === false ? ", J_vis off" : ""}`;
  $("scenario").textContent = `${s.scenario} · flight ${s.flight} · ${s.run_state} · t = ${s.t.toFixed(1)} s`;
}

// ---- The pilot's inputs ---------------------------------------------------------------------

inputs.addEventListener("throttle", (e) => {
  $("throttle").value = e.detail.value;
  $("throttle-value").textContent = e.detail.value.toFixed(2);
  $("throttle-source").textContent = e.detail.source === "console" ? "" : `(${e.detail.source})`;
});
inputs.addEventListener("gamepad", (e) => {
  $("radio").textContent = e.detail.connected ? `radio: ${e.detail.id}` : "no radio";
  event(e.detail.connected ? `radio connected: ${e.detail.id}` : "radio disconnected: throttle to zero", e.detail.connected ? "" : "warn");
});
$("throttle").addEventListener("input", (e) => inputs.setThrottle(Number(e.target.value), "console"));
$("btn-calibrate").addEventListener("click", () => calibration.open());

// Mouse gaze. Pressed on the video, the mouse looks there; with "hold the look" (the default) the
// look is kept on its direction in the world while the drone turns, as an eye holds a fixation
// (the vestibulo-ocular reflex), so the cursor need not chase a gate the drone turns towards.
// Without the camera's calibration and pose yet, or unticked, it is the cursor's pixel.
const canvas = $("fpv");
let lookDirection = null;  // world direction of the look (held)
function look(e) {
  const p = fpv.eventPosition(e);
  lookDirection = $("hold-look").checked ? fpv.worldDirectionAt(p.x, p.y) : null;
  inputs.gaze = { u: p.u, v: p.v };
  fpv.pointer = { x: p.x, y: p.y };
  fpv.dirty = true;
}
canvas.addEventListener("pointerdown", (e) => {
  if (!token) return;
  canvas.setPointerCapture(e.pointerId);
  look(e);
});
canvas.addEventListener("pointermove", (e) => inputs.gaze && look(e));
const release = () => {
  inputs.gaze = null;
  lookDirection = null;
  fpv.pointer = null;
  fpv.dirty = true;
};
canvas.addEventListener("pointerup", release);
canvas.addEventListener("pointercancel", release);

// The held look's pixel now (from the newest pose).
function heldGaze() {
  if (!lookDirection) return inputs.gaze;
  const p = fpv.pixelOfDirection(lookDirection);
  if (!p) return inputs.gaze;
  fpv.pointer = p;
  fpv.dirty = true;
  return { u: p.x / canvas.width, v: p.y / canvas.height };
}

// The runtime brakes on inputs older than 300 ms: the gaze goes out at 60 Hz while pressed, the
// throttle at 20 Hz always, the sticks at 50 Hz in an RC-only flight.
setInterval(() => {
  if (!inputs.gaze) return;
  const g = heldGaze();
  client.publish("/operator/gaze", { u: g.u, v: g.v, confidence: 1, t: performance.now() / 1000, source: "mouse" });
}, 1000 / 60);
setInterval(() => token && client.publish("/operator/throttle", { value: inputs.throttle, t: performance.now() / 1000 }), 50);
setInterval(() => token && state.intent === "rc" && client.publish("/operator/sticks", inputs.sticks()), 20);

// ---- Commands and shortcuts -------------------------------------------------------------------

async function command(name, request = {}) {
  try {
    const r = await client.call(name, request);
    if (r?.message) event(`${name}: ${r.message}`);
    return r;
  } catch (err) {
    event(`${name}: ${err.message}`, "bad");
    return null;
  }
}

async function takePilot() {
  if (!token) {
    token = prompt("Pilot token (printed by gpa-server at its start):")?.trim() || null;
    if (!token) return;
    sessionStorage.setItem("gpa-console.token", token);
    client.close();  // reconnect with the token: the client channels are advertised at connect
    client = makeClient();
    training.client = client;
    showRole();
    return;
  }
  const r = await command("take_pilot", { token });
  if (r) refreshStatus();
}

$("take-pilot").addEventListener("click", takePilot);
$("btn-start").addEventListener("click", () => command("start"));
$("btn-stop").addEventListener("click", () => command("stop"));
$("btn-reset").addEventListener("click", () => command("reset"));
$("btn-help").addEventListener("click", () => $("help").showModal());
document.querySelectorAll("[data-layer]").forEach((box) =>
  box.addEventListener("change", () => {
    fpv.layers[box.dataset.layer] = box.checked;
    fpv.dirty = true;
  }));
document.querySelectorAll("input[name=camera]").forEach((r) => r.addEventListener("change", () => scene.setMode(r.value)));
document.querySelectorAll("[data-tab]").forEach((tab) =>
  tab.addEventListener("click", () => {
    document.querySelectorAll("[data-tab]").forEach((t) => t.setAttribute("aria-selected", String(t === tab)));
    document.querySelectorAll("[data-tabpanel]").forEach((p) => (p.hidden = p.dataset.tabpanel !== tab.dataset.tab));
  }));

function typing(e) {
  const t = e.target;
  return t instanceof HTMLInputElement && t.type !== "range" && t.type !== "checkbox" && t.type !== "radio" ||
    t instanceof HTMLSelectElement || t instanceof HTMLTextAreaElement;
}

window.addEventListener("keydown", (e) => {
  if (typing(e) || document.querySelector("dialog[open]")) return;
  if (e.key === "R" && e.shiftKey) {  // before the sticks' R (climb)
    command("reset");
    return e.preventDefault();
  }
  if (token && inputs.key(e, true)) return e.preventDefault();
  if (e.key === "Enter") training.next();
  else if (e.key === "Escape") command("stop");
  else if (e.key === "c" || e.key === "C") {
    const mode = scene.mode === "orbit" ? "chase" : "orbit";
    scene.setMode(mode);
    document.querySelector(`input[name=camera][value=${mode}]`).checked = true;
  } else if (e.key === "g" || e.key === "G") {
    const box = document.querySelector("[data-layer=gaze]");
    box.checked = !box.checked;
    box.dispatchEvent(new Event("change"));
  } else if (e.key === "p" || e.key === "P") takePilot();
  else if (e.key === "?") $("help").showModal();
  else return;
  e.preventDefault();
});
window.addEventListener("keyup", (e) => token && inputs.key(e, false));
window.addEventListener("blur", () => Object.keys(inputs.keySticks).forEach((k) => (inputs.keySticks[k] = 0)));

// ---- Link health: ping (RTT and clock offset), the loud banner, the video rate ---------------

setInterval(async () => {
  if (!client.open || !client.services.has("ping")) return;
  const t0 = Date.now();
  try {
    const r = await client.call("ping", {}, 3000);
    const t1 = Date.now();
    state.rttMs = t1 - t0;
    // The server's clock at the middle of the round trip (NTP's estimate).
    state.clockOffsetMs = Number(BigInt(r.server_time_ns) / 1000000n) - (t0 + t1) / 2;
    $("rtt").textContent = `${state.rttMs} ms`;
  } catch {
    $("rtt").textContent = "–";
  }
}, 2000);

setInterval(() => {
  const banner = $("banner");
  const now = performance.now();
  const open = client.open;
  const ageMs = now - state.lastStateWall;
  const stale = open && state.vehicle !== null && ageMs > STALE_MS && state.vehicle.run_state === "running";
  const never = open && state.vehicle === null && ageMs > STALE_MS;
  banner.hidden = open && !stale && !never;
  if (!open) banner.textContent = "LINK LOST: reconnecting…";
  else if (stale) banner.textContent = `STALE DATA: no vehicle state for ${(ageMs / 1000).toFixed(1)} s`;
  else if (never) banner.textContent = "NO DATA: connected, waiting for the vehicle's state";
  banner.className = stale || !open || never ? "alert" : "";
  while (state.fpsWindow.length && state.fpsWindow[0] < now - 1000) state.fpsWindow.shift();
  $("fps").textContent = `${state.fpsWindow.length} fps, ${fpv.dropped} dropped`;
}, 100);

setInterval(refreshStatus, 3000);
showRole();

// For the browser tests and for people at the devtools console: the panels' state.
window.gpaConsole = { client: () => client, fpv, scene, plots, inputs, training, state };
