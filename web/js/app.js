// The console: one foxglove.websocket.v1 connection to gpa-server (the page's own host), the
// store, and the views, each handed its root in the page: the header (StatusBar, CommandBar), the
// banner, FPV, 3D, the HUD and the pilot's controls, the plots, the flight controller (with one),
// the training and events tabs.
// Opened with a pilot token (?token=..., or after P and the token) it flies; without, it watches.
// The server's messages go to the store (state the views draw) or straight to the view that
// draws them (video frames, annotations, scene updates, transforms). dispose() stops everything
// it started: the connection, its timers, every view's loops and listeners.

import { FoxgloveClient } from "./protocol.js";
import { Store } from "./store.js";
import { FpvView } from "./fpv_view.js";
import { SceneView } from "./scene_view.js";
import { Plots } from "./plots.js";
import { PilotInputs, CalibrationDialog, PilotControls, PilotStreams } from "./inputs.js";
import { TrainingPanel } from "./training.js";
import { MouseGaze } from "./mouse_gaze.js";
import { HudView, StatusBar } from "./hud.js";
import { LinkMonitor, BannerView } from "./link_health.js";
import { EventLog, Tabs, appendEvent } from "./events.js";
import { CommandBar, Shortcuts, runCommand } from "./commands.js";
import { GazeValidationFlow } from "./gaze_validation.js";
import { WebcamGaze, WebcamControls } from "./webcam_gaze.js";
import { WebcamCalibrationFlow } from "./webcam_calibration.js";
import { FlightControllerPanel, flightControllerOf, trackEngaged } from "./flight_controller.js";
import { ReplayBar } from "./replay.js";

const TOPICS = ["/fpv/image", "/fpv/annotations", "/fpv/calibration", "/tf", "/tf_static", "/vehicle/state", "/scene", "/plan/stats",
  "/session/metrics", "/session/events", "/training/status", "/vehicle/flight_controller", "/replay/status"];
const CLIENT_CHANNELS = [
  { topic: "/operator/gaze", schemaName: "gpa.GazeInput" },
  { topic: "/operator/throttle", schemaName: "gpa.ThrottleInput" },
  { topic: "/operator/sticks", schemaName: "gpa.SticksInput" },
];
const TOKEN_KEY = "gpa-console.token";
const STATUS_EVERY_MS = 3000;

// The state the views draw (store.js). Times are performance.now() ms unless named otherwise.
export function initialState(token) {
  return {
    token,                     // the pilot token, or null (an observer)
    pilot: false,              // whether this console holds the pilot role
    linkText: "connecting…",   // the link badge
    linkClass: "",
    status: null,              // the status service's reply
    vehicle: null,             // the newest /vehicle/state
    lastStateWall: -Infinity,  // when it arrived
    intent: "gaze",            // the flight's intent ("gaze" or "rc")
    metrics: null,             // the newest /session/metrics
    planStats: null,           // the newest /plan/stats
    frameStampNs: null,        // the newest video frame's capture time (ns, BigInt)
    clockOffsetMs: 0,          // server clock - client clock (from ping), ms
    rttMs: null,               // the last ping's round trip (null: it failed or none yet)
    videoFps: 0,               // video frames in the last second
    videoDropped: 0,           // frames the FPV dropped (replaced before they were decoded)
    bannerText: "",            // the stale-data / link-lost banner ("" when hidden)
    bannerAlert: false,
    training: null,            // the newest training status
    nextElement: null,         // the course element to take next: {id, center}
    events: [],                // the event log, newest first: {id, text, level}
    holdLook: true,            // the mouse gaze holds its look while the drone turns
    fpvLayers: { gaze: true, topology: true, trajectory: true, next: true, markers: false },
    cameraMode: "orbit",       // the 3D view's camera: "orbit" or "chase"
    showFloor: false,          // the 3D view draws the map's floor voxels
    validationTarget: null,    // the eye tracker validation's target on show: {index, u, v, count}
    validation: null,          // this console's newest validation result
    gazeMode: "mouse",         // the pilot's gaze without an eye tracker: "mouse" or "webcam"
    webcam: { state: "off", message: "", detectHz: 0, gazeHz: 0, confidence: null, latencyMs: null, faceScore: null },
    webcamCalibration: null,   // the webcam's newest calibration's validation (webcam_calibration.js)
    webcamPhase: null,         // the webcam calibration's step on show: "calibration", "validation" or null
    flightController: null,    // the newest /vehicle/flight_controller (or the status's vehicle); null: the simulator
    fcEngaged: false,          // the flight controller was in our mode during this arming (flight_controller.js)
    replay: null,              // the newest /replay/status: a recorded flight played back (replay.js); null: live
  };
}

// The course entity's metadata names the element to take next and its centre.
export function nextFromMetadata(metadata) {
  const m = Object.fromEntries((metadata ?? []).map((kv) => [kv.key, kv.value]));
  if (!m.next_center) return null;
  const [x, y, z] = m.next_center.split(",").map(Number);
  return [x, y, z].every(Number.isFinite) ? { id: m.next_id ?? "next", center: { x, y, z } } : null;
}

export class ConsoleApp {
  // doc: the page's document; win: its window (location, sessionStorage, prompt, keyboard).
  constructor(doc, win) {
    this.doc = doc;
    this.win = win;
    const token = new URLSearchParams(win.location.search).get("token") ?? win.sessionStorage.getItem(TOKEN_KEY);
    const store = new Store(initialState(token));
    this.store = store;
    this.nextEventId = 1;
    this.replaySeekPending = false;  // a paused replay to be shown as it stands (seekToShowReplay)
    const $ = (selector) => {
      const el = doc.querySelector(selector);
      if (!el) throw new Error(`the page has no ${selector}`);
      return el;
    };

    this.fpv = new FpvView($("#fpv-panel"), store);
    this.scene = new SceneView($("#scene-panel"), store);
    this.plots = new Plots($("#plots"), store);
    this.inputs = new PilotInputs();
    this.calibration = new CalibrationDialog($("#calibration"), this.inputs);
    this.client = this.connect();
    this.training = new TrainingPanel($("[data-tabpanel=training]"), {
      call: (name, request) => this.client.call(name, request),
      onMessage: (text, bad) => this.log(`training: ${text}`, bad ? "bad" : ""),
      onStatus: (s) => store.set({ training: s }),
    });
    this.mouseGaze = new MouseGaze(this.fpv.canvas, { fpv: this.fpv, inputs: this.inputs, store });
    this.monitor = new LinkMonitor({ store, client: () => this.client, dropped: () => this.fpv.dropped });
    this.validation = new GazeValidationFlow($("#pilot-controls"), store, {
      call: (name, request) => this.client.call(name, request),
      log: (text, level) => this.log(text, level ?? ""),
    });
    this.webcam = new WebcamGaze($("#webcam-video"), store);
    this.webcamCalibration = new WebcamCalibrationFlow($("#pilot-controls"), store, {
      webcam: this.webcam,
      calibration: () => this.fpv.calibration,
      log: (text, level) => this.log(text, level ?? ""),
    });
    // The webcam's gaze goes out as it comes (at the model's rate), while webcam mode is on and
    // this console is the pilot; an eye tracker on the server takes the place of both.
    const webcamGazes = () => store.get().gazeMode === "webcam" && !store.get().status?.gaze;
    this.webcam.addEventListener("gaze", (e) => {
      if (store.get().pilot && webcamGazes()) this.client.publish("/operator/gaze", { ...e.detail, source: "webcam" });
    });
    this.flightController = new FlightControllerPanel($("#fc-panel"), store, {
      call: (name, request) => this.client.call(name, request),
      log: (text, level) => this.log(text, level ?? ""),
    });
    const help = $("#help");
    const actions = {
      reset: () => this.command("reset"),
      start: () => this.command("start"),
      stop: () => this.command("stop"),
      next: () => this.training.next(),
      camera: () => store.update((s) => ({ cameraMode: s.cameraMode === "orbit" ? "chase" : "orbit" })),
      gaze: () => store.update((s) => ({ fpvLayers: { ...s.fpvLayers, gaze: !s.fpvLayers.gaze } })),
      floor: () => store.update((s) => ({ showFloor: !s.showFloor })),
      pilot: () => this.takePilot(),
      help: () => help.showModal(),
    };
    this.views = [
      this.fpv, this.scene, this.plots, this.calibration, this.training, this.mouseGaze, this.validation,
      this.webcamCalibration, this.flightController, new WebcamControls($("#pilot-controls"), store, this.webcam), this.webcam,
      new ReplayBar($("#replay-bar"), store, { call: (name, request) => this.client.call(name, request),
                                                 log: (text, level) => this.log(text, level ?? "") }),
      new StatusBar($("header"), store),
      new CommandBar($("header"), actions),
      new BannerView($("#banner"), store),
      new HudView($("#hud"), store),
      new PilotControls($("#pilot-controls"), store, this.inputs, this.calibration),
      new EventLog($("#events"), store),
      new Tabs($("#side-panel")),
      new Shortcuts(win, { inputs: this.inputs, store, actions }),
      // The mouse is the gaze unless the server has an eye tracker (it would refuse the mouse) or
      // the pilot chose the webcam.
      new PilotStreams({ store, inputs: this.inputs, gaze: () => (store.get().status?.gaze || webcamGazes() ? null : this.mouseGaze.current()),
                         publish: (t, p) => this.client.publish(t, p) }),
      this.monitor,
      this.inputs,
    ];
    this.inputs.addEventListener("gamepad", (e) => {
      this.log(e.detail.connected ? `radio connected: ${e.detail.id}` : "radio disconnected: throttle to zero", e.detail.connected ? "" : "warn");
    });
    this.statusTimer = setInterval(() => this.refreshStatus(), STATUS_EVERY_MS);
  }

  dispose() {
    clearInterval(this.statusTimer);
    this.client.close();
    for (const v of this.views) v.dispose();
  }

  connect() {
    const token = this.store.get().token;
    const scheme = this.win.location.protocol === "https:" ? "wss" : "ws";
    const url = `${scheme}://${this.win.location.host}/${token ? "?token=" + encodeURIComponent(token) : ""}`;
    const c = new FoxgloveClient(url, { topics: TOPICS, clientChannels: token ? CLIENT_CHANNELS : [] });
    c.addEventListener("open", () => this.store.set({ linkText: "connected", linkClass: "ok" }));
    c.addEventListener("close", (e) => this.store.set({ linkText: `link lost: retrying in ${(e.detail.retryInMs / 1000).toFixed(1)} s`, linkClass: "bad" }));
    c.addEventListener("serverInfo", (e) => {
      if (e.detail.sessionChanged) {
        this.log("the server restarted (a new session): state reloaded", "warn");
        this.resetView();
      }
    });
    c.addEventListener("services", () => {
      this.loadState();
      this.seekToShowReplay();
    });
    c.addEventListener("status", (e) => this.log(e.detail.message, e.detail.level >= 2 ? "bad" : "warn"));
    c.addEventListener("error", (e) => this.log(e.detail.message, "bad"));
    c.addEventListener("message", (e) => this.onMessage(e.detail));
    c.connect();
    return c;
  }

  log(text, level = "") {
    const event = { id: this.nextEventId++, text, level };
    this.store.update((s) => ({ events: appendEvent(s.events, event) }));
  }

  command(name, request = {}) {
    return runCommand((n, r) => this.client.call(n, r), (text, level) => this.log(text, level), name, request);
  }

  resetView() {
    this.scene.clear();
    this.plots.clear();
    this.store.set({ events: [] });
  }

  async loadState() {
    await this.refreshStatus();
    if (this.client.services.has("training_status")) await this.training.refresh();
  }

  async refreshStatus() {
    if (!this.client.services.has("status")) return;
    try {
      const s = await this.client.call("status");
      this.training.setScenarios(s.scenarios ?? [], s.scenario);
      const token = this.store.get().token;
      this.store.set({ status: s, pilot: token !== null && s.pilot !== null && s.pilot === s.you });
      this.showFlightController(flightControllerOf(s));
    } catch {
      /* the link went down: the banner says so */
    }
  }

  // The flight controller's newest state (null: the vehicle is the simulator).
  showFlightController(fc) {
    this.store.update((s) => ({ flightController: fc, fcEngaged: fc ? trackEngaged(s.fcEngaged, fc) : false }));
  }

  async takePilot() {
    if (!this.store.get().token) {
      const token = this.win.prompt("Pilot token (printed by gpa-server at its start):")?.trim() || null;
      if (!token) return;
      this.win.sessionStorage.setItem(TOKEN_KEY, token);
      this.store.set({ token });
      this.client.close();  // reconnect with the token: the client channels are advertised at connect
      this.client = this.connect();
      return;
    }
    const r = await this.command("take_pilot", { token: this.store.get().token });
    if (r) this.refreshStatus();
  }

  onMessage({ topic, stampNs, payload }) {
    switch (topic) {
      case "/fpv/image":
        this.fpv.showImage(payload, stampNs);
        this.monitor.frame();
        this.store.set({ frameStampNs: stampNs });
        break;
      case "/fpv/annotations":
        this.fpv.showAnnotations(payload);
        break;
      case "/fpv/calibration":
        if (!this.fpv.calibration || this.fpv.calibration.K.join() !== payload.K.join()) {
          this.fpv.calibration = payload;
          if (this.fpv.bodyFromCamera) this.scene.setCamera(payload, this.fpv.bodyFromCamera);
        }
        break;
      case "/tf":
      case "/tf_static":
        for (const t of payload.transforms ?? [payload]) this.onTransform(t);
        break;
      case "/vehicle/state":
        this.store.set({ vehicle: payload, lastStateWall: performance.now(), intent: payload.intent ?? "gaze" });
        break;
      case "/scene": {
        this.scene.update(payload);
        const course = (payload.entities ?? []).find((e) => e.id === "course");
        if (course) this.store.set({ nextElement: nextFromMetadata(course.metadata) });
        break;
      }
      case "/plan/stats":
        this.store.set({ planStats: payload });
        break;
      case "/session/metrics":
        this.store.set({ metrics: payload });
        break;
      case "/session/events":
        this.log(`${payload.t.toFixed(1)} s  ${payload.kind}: ${payload.message}`, payload.kind === "collision" ? "bad" : "");
        if (payload.kind === "pilot" || payload.kind === "session") this.refreshStatus();
        break;
      case "/training/status":
        if (this.client.services.has("training_status")) this.training.showStatus(payload);  // (not in a replay)
        break;
      case "/vehicle/flight_controller":
        this.showFlightController(payload);
        break;
      case "/replay/status":
        this.onReplayStatus(payload);
        break;
      default:
        break;
    }
  }

  // A replay: its controls instead of the pilot's and the session's (nothing flies); the first
  // status of a connection asks for the flight as it stands at the position (a seek there hands
  // each channel's newest message over), so a paused replay shows it too.
  onReplayStatus(status) {
    const first = this.store.get().replay === null;
    this.store.set({ replay: status });
    this.win.document.body.classList.add("replay");
    if (first) this.win.document.querySelector("[data-tab=events]")?.click();  // (no training in a replay)
    if (first && !status.playing) this.replaySeekPending = true;
    this.seekToShowReplay();
  }

  // The seek that shows a paused replay as it stands, once its services are known.
  seekToShowReplay() {
    const r = this.store.get().replay;
    if (!this.replaySeekPending || !r || !this.client.services.has("replay_seek")) return;
    this.replaySeekPending = false;
    this.client.call("replay_seek", { position_s: r.position_s }).catch((e) => this.log(`replay_seek: ${e.message}`, "bad"));
  }

  onTransform(t) {
    const tf = { translation: t.translation, rotation: t.rotation };
    if (t.parent_frame_id === "world" && t.child_frame_id === "body") {
      this.fpv.worldFromBody = tf;
      this.fpv.dirty = true;
      this.scene.setPose(tf);
    } else if (t.parent_frame_id === "body" && t.child_frame_id === "fpv") {
      const first = !this.fpv.bodyFromCamera;
      this.fpv.bodyFromCamera = tf;
      if (first && this.fpv.calibration) this.scene.setCamera(this.fpv.calibration, tf);
    }
  }

  // For the browser tests and for people at the devtools console: the panels, the state, and
  // dispose() to stop the console.
  handle() {
    const app = this;
    return {
      client: () => app.client,
      fpv: app.fpv,
      scene: app.scene,
      plots: app.plots,
      inputs: app.inputs,
      training: app.training,
      webcam: app.webcam,
      store: app.store,
      dispose: () => app.dispose(),
      get state() {
        return app.store.get();
      },
    };
  }
}
