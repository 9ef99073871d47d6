// The webcam gaze's calibration and validation: the pure maths (targets, sample windows, angles
// in the FPV camera's field of view, accuracy and precision, the honest confidence; no DOM,
// importable from Node) and the flow on the FPV panel (WebcamCalibrationFlow).
//
// The flow: nine calibration targets (a 3 x 3 grid at 0.1 / 0.5 / 0.9 of the image) shown one
// after another on the FPV panel through the store's validationTarget (the ring the FPV view draws
// for the eye tracker's validation too), DWELL_S each; the webcam's feature vectors after the
// first SETTLE_S of each target (the eye's travel and the pilot's reaction) are that target's
// samples. A ridge map (ridge.js) from features to (u, v) is fitted on all of them; then five
// validation targets at other points go the same way, their samples mapped through the new map,
// and the accuracy (the mean over the targets of the angle between the target's ray and the ray
// of its samples' mean) and the precision (the RMS of the angles between successive samples of a
// target, pooled) are given in degrees of the FPV camera's field of view, from its intrinsics
// (the rays through the pixel centres u W - 0.5, v H - 0.5). A target with fewer than
// MIN_SAMPLES samples (no face, eyes closed) is not looked at. No webcam gaze is published
// while the flow runs; the map and its validation are handed to the webcam at the end.

import { fitRidge, predictRidge } from "./ridge.js";
import { validationText } from "./gaze_validation.js";

export const DWELL_S = 2.0;
export const SETTLE_S = 0.7;
export const MIN_SAMPLES = 3;
export const CALIBRATION_TARGETS = [0.1, 0.5, 0.9].flatMap((v) => [0.1, 0.5, 0.9].map((u) => ({ u, v })));
export const VALIDATION_TARGETS = [{ u: 0.3, v: 0.3 }, { u: 0.7, v: 0.3 }, { u: 0.5, v: 0.55 }, { u: 0.3, v: 0.75 }, { u: 0.7, v: 0.75 }];
// The validated accuracy at which the confidence is halved (gazeConfidence).
export const HALF_CONFIDENCE_DEG = 8;

// The unit ray of a normalised image point through a foxglove.CameraCalibration's K.
function ray(calibration, u, v) {
  const [fx, , cx, , fy, cy] = calibration.K;
  const r = [(u * calibration.width - 0.5 - cx) / fx, (v * calibration.height - 0.5 - cy) / fy, 1];
  const n = Math.hypot(...r);
  return r.map((c) => c / n);
}

// The angle (degrees) between the FPV camera's rays through two normalised image points.
export function rayAngleDeg(calibration, a, b) {
  const ra = ray(calibration, a.u, a.v), rb = ray(calibration, b.u, b.v);
  const dot = ra[0] * rb[0] + ra[1] * rb[1] + ra[2] * rb[2];
  return (Math.acos(Math.min(1, Math.max(-1, dot))) * 180) / Math.PI;
}

// The samples of one target's window: those at least settleS after it showed and before it left.
export function windowSamples(samples, shownMs, dwellS = DWELL_S, settleS = SETTLE_S) {
  return samples.filter((s) => s.captureMs >= shownMs + settleS * 1000 && s.captureMs < shownMs + dwellS * 1000);
}

// targets: [{u, v}]; gazes: per target the gaze samples [{u, v}] in time order. The result has
// the shape of the eye tracker validation's (gaze_validation.js validationText): accuracy_deg,
// precision_deg (null without two successive samples), samples, targets [{u, v, error_deg
// (null: not looked at), samples}].
export function validationSummary(calibration, targets, gazes, minSamples = MIN_SAMPLES) {
  let errorSum = 0, looked = 0, squares = 0, pairs = 0, samples = 0;
  const rows = targets.map((t, i) => {
    const g = gazes[i] ?? [];
    samples += g.length;
    if (g.length < minSamples) return { u: t.u, v: t.v, error_deg: null, samples: g.length };
    const mean = { u: g.reduce((s, p) => s + p.u, 0) / g.length, v: g.reduce((s, p) => s + p.v, 0) / g.length };
    const error = rayAngleDeg(calibration, t, mean);
    errorSum += error;
    looked += 1;
    for (let k = 1; k < g.length; ++k) {
      squares += rayAngleDeg(calibration, g[k - 1], g[k]) ** 2;
      pairs += 1;
    }
    return { u: t.u, v: t.v, error_deg: error, samples: g.length };
  });
  return {
    accuracy_deg: looked ? errorSum / looked : null,
    precision_deg: pairs ? Math.sqrt(squares / pairs) : null,
    samples,
    targets: rows,
  };
}

// The confidence of one webcam gaze sample: Human's face score (0..1, the detector's and the
// mesh's) times 1 / (1 + (accuracy / HALF_CONFIDENCE_DEG)²), accuracy the calibration's validated
// accuracy in degrees (no validation, or no target looked at: 0, nothing is published).
export function gazeConfidence(faceScore, accuracyDeg) {
  if (!(faceScore > 0) || typeof accuracyDeg !== "number" || !Number.isFinite(accuracyDeg)) return 0;
  return Math.min(1, faceScore) / (1 + (accuracyDeg / HALF_CONFIDENCE_DEG) ** 2);
}

// The ridge map from the calibration's windows: features [[...]] and the targets they belong to.
export function fitGazeMap(windows) {
  const X = [], Y = [];
  for (const w of windows) {
    for (const s of w.samples) {
      X.push(s.features);
      Y.push([w.target.u, w.target.v]);
    }
  }
  const looked = windows.filter((w) => w.samples.length >= MIN_SAMPLES).length;
  if (looked < 6) throw new Error(`only ${looked} of ${windows.length} targets had ${MIN_SAMPLES} samples or more (a face, eyes open): calibrate again`);
  return fitRidge(X, Y);
}

// The gaze {u, v} (clamped to the image: a look off the video is on its edge, which the runtime
// reads as off the image) of a feature vector through a fitted map.
export function mapGaze(model, features) {
  const [u, v] = predictRidge(model, features);
  return { u: Math.min(1, Math.max(0, u)), v: Math.min(1, Math.max(0, v)), rawU: u, rawV: v };
}

const sleep = (ms, signal) => new Promise((resolve) => {
  const timer = setTimeout(resolve, ms);
  signal.addEventListener("abort", () => { clearTimeout(timer); resolve(); }, { once: true });
});

// The flow (root: the pilot's controls, with #btn-webcam-calibrate and #webcam-progress). webcam:
// the WebcamGaze (its samples as events, setCalibration); camera(): the FPV calibration or null.
// The store's webcamPhase says which step runs ("calibration", "validation", null).
export class WebcamCalibrationFlow {
  constructor(root, store, { webcam, calibration, log }) {
    this.root = root;
    this.store = store;
    this.webcam = webcam;
    this.fpvCalibration = calibration;
    this.log = log;
    this.running = null;
    this.button = root.querySelector("#btn-webcam-calibrate");
    this.progress = root.querySelector("#webcam-progress");
    this.listeners = new AbortController();
    this.button.addEventListener("click", () => (this.running ? this.cancel() : this.run()), { signal: this.listeners.signal });
  }

  // Shows the targets in turn; resolves with the windows [{target, shownMs, samples}].
  async collect(targets, phase, signal) {
    const samples = [];
    const onSample = (e) => { if (e.detail.features) samples.push(e.detail); };
    this.webcam.addEventListener("sample", onSample);
    const windows = [];
    try {
      for (const [index, target] of targets.entries()) {
        if (signal.aborted) return null;
        const shownMs = performance.now();
        this.store.set({ webcamPhase: phase, validationTarget: { index, u: target.u, v: target.v, count: targets.length } });
        this.progress.textContent = `${phase}: target ${index + 1} of ${targets.length}: look at the ring`;
        await sleep(DWELL_S * 1000, signal);
        windows.push({ target, shownMs, samples: windowSamples(samples, shownMs) });
      }
    } finally {
      this.webcam.removeEventListener("sample", onSample);
    }
    return signal.aborted ? null : windows;
  }

  async run() {
    const running = new AbortController();
    this.running = running;
    this.button.textContent = "Cancel calibration";
    this.webcam.calibrating = true;
    try {
      const fpv = this.fpvCalibration();
      if (!fpv) throw new Error("the FPV camera's calibration has not arrived yet");
      const calibration = await this.collect(CALIBRATION_TARGETS, "calibration", running.signal);
      if (!calibration) return;
      const model = fitGazeMap(calibration);
      const validation = await this.collect(VALIDATION_TARGETS, "validation", running.signal);
      if (!validation) return;
      const gazes = validation.map((w) => w.samples.map((s) => mapGaze(model, s.features)));
      const r = validationSummary(fpv, VALIDATION_TARGETS, gazes);
      r.lambda = model.lambda;
      r.calibration_samples = model.samples;
      this.webcam.setCalibration(typeof r.accuracy_deg === "number" ? model : null, r);
      this.progress.textContent = typeof r.accuracy_deg === "number" ? "" : "no validation target was looked at: calibrate again";
      this.log(`webcam calibration: ${validationText(r)} (${model.samples} calibration samples, λ ${model.lambda})`,
        typeof r.accuracy_deg === "number" ? "" : "bad");
    } catch (err) {
      this.progress.textContent = `calibration failed: ${err.message}`;
      this.log(`webcam calibration failed: ${err.message}`, "bad");
    } finally {
      this.running = null;
      this.webcam.calibrating = false;
      this.button.textContent = "Calibrate webcam…";
      this.store.set({ validationTarget: null, webcamPhase: null });
    }
  }

  cancel() {
    this.running?.abort();
    this.progress.textContent = "calibration cancelled";
    this.log("webcam calibration cancelled", "warn");
  }

  dispose() {
    this.running?.abort();
    this.listeners.abort();
  }
}
