// The webcam gaze: the operator's gaze estimated from the laptop's webcam, for volunteers without
// an eye tracker. The webcam's frames (getUserMedia) go through Human (npm @vladmandic/human: the
// BlazeFace detector, the face mesh and the iris model only, on TensorFlow.js' WebGL backend),
// loaded with its models from this server (/node_modules/@vladmandic/human/...), never from
// another origin: every path Human would otherwise take from a CDN is set here. The wasm backend
// is not used: its wasm files are not in the package, so no WebGL means no webcam gaze (the state
// says so).
//
// Per frame (one detection at a time, at the camera's rate or as fast as detection goes), the
// features (featuresOf): for each eye, the iris centre from the middle of the eye's corners,
// along and across the corner-to-corner line, both over the eye's width; the head's yaw, pitch and
// roll (Human's face.rotation.angle, radians); the face box's centre (over the frame's width and
// height) and its width over the frame's width. 10 numbers.
//
// No face, a face score under MIN_FACE_SCORE, or an eye closed (lid-to-lid over width under
// MIN_EYE_OPENING): the state is "no face" and no gaze is published, not a guess. With a face and
// a calibration (webcam_calibration.js: a ridge map and its validation), each frame's gaze
// {u, v, confidence, t} goes to the "gaze" listeners, confidence = gazeConfidence(face score,
// validated accuracy): the face score times 1 / (1 + (accuracy / 8°)²). The runtime reads a
// confidence under 0.6 as gaze lost: with a face score of 0.9 the validated accuracy must be under
// about 5.7° of the FPV camera's field of view for the drone to fly on the webcam. t is the
// frame's capture time (performance.now() s). No gaze while calibrating.
//
// Every frame's result goes to the "sample" listeners: {captureMs, features (null: no face),
// faceScore}. The store's webcam holds the state and the readings: state ("off", "starting",
// "loading the face model", "waiting for a frame", "no face", "eyes closed", "not calibrated",
// "calibrating", "tracking", "error"), message,
// detectHz (results a second), gazeHz (gaze samples a second), confidence, latencyMs (from the
// frame's capture to its gaze's publication, the median over the last second).
//
// Test hook: useFeatureSource(fn) replaces the camera and Human before start(): fn() is called
// about 30 times a second and returns {features (10 numbers), faceScore, captureMs} or null (no
// face); it may return a promise.

import { gazeConfidence, mapGaze } from "./webcam_calibration.js";
import { validationText } from "./gaze_validation.js";

export const MIN_FACE_SCORE = 0.5;
export const MIN_EYE_OPENING = 0.12;
export const FEATURE_NAMES = ["right iris along", "right iris across", "left iris along", "left iris across",
  "yaw", "pitch", "roll", "face x", "face y", "face width"];
const MODELS = "/node_modules/@vladmandic/human/models/";
const WASM = "/node_modules/@vladmandic/human/wasm-not-shipped/";  // never fetched: the wasm backend is not used

// Human's configuration: the face detector, mesh and iris only, every path on this server.
export function humanConfig(origin) {
  return {
    backend: "webgl",
    modelBasePath: new URL(MODELS, origin).href,
    wasmPath: new URL(WASM, origin).href,
    debug: false,
    async: true,
    warmup: "none",
    cacheModels: false,
    cacheSensitivity: 0,  // every frame is detected afresh (no cached result for a still picture)
    filter: { enabled: false },
    gesture: { enabled: false },
    face: {
      enabled: true,
      detector: { modelPath: "blazeface.json", rotation: false, maxDetected: 1, minConfidence: 0.3, return: false },
      mesh: { enabled: true, modelPath: "facemesh.json" },
      iris: { enabled: true, modelPath: "iris.json" },
      attention: { enabled: false },
      emotion: { enabled: false },
      description: { enabled: false },
      antispoof: { enabled: false },
      liveness: { enabled: false },
    },
    body: { enabled: false },
    hand: { enabled: false },
    object: { enabled: false },
    segmentation: { enabled: false },
  };
}

// Mesh indices (MediaPipe's face mesh with the iris model's 10 points after the 468).
const EYES = [
  { corners: [33, 133], lids: [159, 145] },   // the subject's right eye (the image's left)
  { corners: [362, 263], lids: [386, 374] },  // the subject's left eye
];
const IRIS_CENTRES = [468, 473];

// The feature vector of one of Human's faces (see the header), or null with the reason.
export function featuresOf(face, frameWidth, frameHeight) {
  if (!face || !(face.score >= MIN_FACE_SCORE)) return { features: null, reason: "no face" };
  const mesh = face.mesh;
  if (!mesh || mesh.length < 478) return { features: null, reason: "no iris landmarks" };
  const eyes = [];
  for (const eye of EYES) {
    const [a, b] = eye.corners.map((i) => mesh[i]);
    const ex = b[0] - a[0], ey = b[1] - a[1];
    const w2 = ex * ex + ey * ey;
    if (!(w2 > 1)) return { features: null, reason: "no face" };
    const w = Math.sqrt(w2);
    const [up, low] = eye.lids.map((i) => mesh[i]);
    if (Math.hypot(up[0] - low[0], up[1] - low[1]) / w < MIN_EYE_OPENING) return { features: null, reason: "eyes closed" };
    const mx = (a[0] + b[0]) / 2, my = (a[1] + b[1]) / 2;
    // The iris of this eye: the iris centre nearer the middle of its corners.
    const iris = IRIS_CENTRES.map((i) => mesh[i]).sort((p, q) => Math.hypot(p[0] - mx, p[1] - my) - Math.hypot(q[0] - mx, q[1] - my))[0];
    const dx = iris[0] - mx, dy = iris[1] - my;
    eyes.push((dx * ex + dy * ey) / w2, (ex * dy - ey * dx) / w2);
  }
  const angle = face.rotation?.angle ?? {};
  const [bx, by, bw, bh] = face.box;
  const features = [...eyes, angle.yaw ?? 0, angle.pitch ?? 0, angle.roll ?? 0,
    (bx + bw / 2) / frameWidth, (by + bh / 2) / frameHeight, bw / frameWidth];
  if (!features.every(Number.isFinite)) return { features: null, reason: "no face" };
  return { features, reason: null };
}

const median = (xs) => {
  if (!xs.length) return null;
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.floor(s.length / 2)];
};

export class WebcamGaze extends EventTarget {
  // video: the <video> element the camera plays in (its preview); store: the console's store.
  constructor(video, store, { origin = location.origin } = {}) {
    super();
    this.video = video;
    this.store = store;
    this.origin = origin;
    this.source = null;      // the test hook's feature source
    this.human = null;
    this.stream = null;
    this.active = false;
    this.calibrating = false;
    this.model = null;       // the ridge map (webcam_calibration.js) or null
    this.validation = null;  // its validation
    this.recent = [];        // [{atMs, gaze, latencyMs}] over the last second
    this.lastShown = 0;
    this.published = 0;      // gaze samples handed to the "gaze" listeners
    this.lastSample = null;  // the newest frame's {captureMs, features, faceScore, reason}
    this.runs = 0;           // detection loops started
  }

  useFeatureSource(fn) {
    if (typeof fn !== "function") throw new TypeError("useFeatureSource: the source is not a function");
    this.source = fn;
  }

  setState(patch) {
    this.store.update((s) => ({ webcam: { ...s.webcam, ...patch } }));
  }

  async start() {
    if (this.active) return;
    this.active = true;
    try {
      if (!this.source) {
        this.setState({ state: "starting", message: "asking for the webcam" });
        if (!navigator.mediaDevices?.getUserMedia) throw new Error("this browser gives no camera (getUserMedia; it needs http://127.0.0.1 or https)");
        this.stream = await navigator.mediaDevices.getUserMedia({ video: { width: 640, height: 480 }, audio: false });
        if (!this.active) return this.releaseCamera();
        this.video.srcObject = this.stream;
        await this.video.play();
        this.setState({ state: "loading the face model", message: "" });
        await this.loadHuman();
        if (!this.active) return this.releaseCamera();
      }
      this.setState({ state: "waiting for a frame", message: "" });
      this.loop();
    } catch (err) {
      this.active = false;
      this.releaseCamera();
      this.setState({ state: "error", message: err.message });
    }
  }

  async loadHuman() {
    if (this.human) return;
    const { Human } = await import("@vladmandic/human");
    const human = new Human(humanConfig(this.origin));
    await human.load();
    const backend = human.tf.getBackend();
    if (backend !== "webgl") {
      throw new Error(`no backend for the face model: WebGL is not available here (TensorFlow.js has ${backend || "none"}; the wasm backend's files are not shipped)`);
    }
    this.human = human;
  }

  async nextFrame() {
    if (this.source) return { captureMs: null, wait: new Promise((r) => setTimeout(r, 33)) };
    if (this.video.requestVideoFrameCallback) {
      return new Promise((resolve) => this.video.requestVideoFrameCallback((now, meta) => resolve({ captureMs: meta.captureTime ?? now })));
    }
    await new Promise((r) => setTimeout(r, 33));
    return { captureMs: performance.now() };
  }

  async loop() {
    const run = ++this.runs;  // a stop() and start() while a detection is pending: the old loop ends
    while (this.active && run === this.runs) {
      try {
        const frame = await this.nextFrame();
        if (frame.wait) await frame.wait;
        if (!this.active || run !== this.runs) return;
        const sample = await this.detect(frame.captureMs);
        if (!this.active || run !== this.runs) return;
        this.onSample(sample);
      } catch (err) {
        this.active = false;
        this.releaseCamera();
        this.setState({ state: "error", message: `the face model failed: ${err.message}` });
        return;
      }
    }
  }

  // One frame's {captureMs, features, faceScore, reason}.
  async detect(captureMs) {
    if (this.source) {
      const s = await this.source();
      return s ? { captureMs: s.captureMs ?? performance.now(), features: s.features, faceScore: s.faceScore, reason: null }
        : { captureMs: performance.now(), features: null, faceScore: 0, reason: "no face" };
    }
    const t = captureMs ?? performance.now();
    const result = await this.human.detect(this.video);
    const face = result.face?.[0] ?? null;
    const { features, reason } = featuresOf(face, this.video.videoWidth, this.video.videoHeight);
    return { captureMs: t, features, faceScore: face?.score ?? 0, reason };
  }

  onSample(sample) {
    const nowMs = performance.now();
    this.lastSample = sample;
    this.dispatchEvent(new CustomEvent("sample", { detail: sample }));
    let gaze = null, latencyMs = null;
    if (sample.features && this.model && !this.calibrating) {
      const confidence = gazeConfidence(sample.faceScore, this.validation?.accuracy_deg);
      const g = mapGaze(this.model, sample.features);
      gaze = { u: g.u, v: g.v, confidence, t: sample.captureMs / 1000 };
      this.dispatchEvent(new CustomEvent("gaze", { detail: gaze }));
      this.published += 1;
      latencyMs = performance.now() - sample.captureMs;
    }
    this.recent.push({ atMs: nowMs, gaze, latencyMs });
    while (this.recent.length && this.recent[0].atMs < nowMs - 1000) this.recent.shift();
    if (nowMs - this.lastShown < 200 && !!gaze === !!this.lastGaze) return;
    this.lastShown = nowMs;
    this.lastGaze = gaze;
    const gazes = this.recent.filter((r) => r.gaze);
    const state = !sample.features ? (sample.reason ?? "no face") : this.calibrating ? "calibrating" : this.model ? "tracking" : "not calibrated";
    this.setState({
      state,
      message: "",
      detectHz: this.recent.length,
      gazeHz: gazes.length,
      confidence: gaze ? gaze.confidence : null,
      latencyMs: median(gazes.map((r) => r.latencyMs)),
      faceScore: sample.features ? sample.faceScore : null,
    });
  }

  // The calibration's ridge map (null: none) and its validation (webcam_calibration.js).
  setCalibration(model, validation) {
    this.model = model;
    this.validation = validation;
    this.store.set({ webcamCalibration: validation });
  }

  releaseCamera() {
    for (const track of this.stream?.getTracks() ?? []) track.stop();
    this.stream = null;
    this.video.srcObject = null;
  }

  stop() {
    this.active = false;
    this.runs += 1;
    this.releaseCamera();
    this.recent = [];
    this.setState({ state: "off", message: "", detectHz: 0, gazeHz: 0, confidence: null, latencyMs: null, faceScore: null });
  }

  dispose() {
    this.stop();
  }
}

// The webcam's controls among the pilot's (root: #pilot-controls): the gaze mode (mouse or
// webcam; not offered when the server's gaze comes from an eye tracker), the camera's preview and
// state line, the calibration's button and its result. Webcam mode starts the camera, mouse mode
// stops it (the store's gazeMode).
export class WebcamControls {
  constructor(root, store, webcam) {
    this.root = root;
    this.store = store;
    this.webcam = webcam;
    this.el = (sel) => root.querySelector(sel);
    this.webcamMode = false;
    this.listeners = new AbortController();
    for (const radio of root.querySelectorAll("[name=gaze-mode]")) {
      radio.addEventListener("change", () => radio.checked && store.set({ gazeMode: radio.value }), { signal: this.listeners.signal });
    }
    this.unsubscribe = store.subscribe((s) => this.fromState(s), ["status", "token", "gazeMode", "webcam", "webcamCalibration"]);
    this.fromState(store.get());
  }

  fromState(s) {
    const tracker = !!s.status?.gaze;
    const webcamMode = s.gazeMode === "webcam" && !tracker;
    this.el("#gaze-mode").hidden = tracker;
    this.el("#webcam-row").hidden = !webcamMode;
    for (const radio of this.root.querySelectorAll("[name=gaze-mode]")) radio.checked = radio.value === (webcamMode ? "webcam" : "mouse");
    if (webcamMode !== this.webcamMode) {  // on a change of mode only: an error stays until the pilot picks again
      this.webcamMode = webcamMode;
      if (webcamMode) this.webcam.start();
      else this.webcam.stop();
    }
    const w = s.webcam;
    const line = this.el("#webcam-state");
    line.textContent = w.message ? `${w.state}: ${w.message}` : w.state;
    line.className = w.state === "error" || w.state === "no face" || w.state === "eyes closed" ? "bad" : w.state === "tracking" ? "" : "muted";
    this.el("#webcam-result").textContent = webcamResultText(s.webcamCalibration);
  }

  dispose() {
    this.listeners.abort();
    this.unsubscribe();
  }
}

// The calibration's line: "validated: accuracy 2.10° · precision 0.80° · 5 of 5 targets".
export function webcamResultText(r) {
  return r ? `validated: ${validationText(r)}` : "not calibrated";
}
