// The webcam gaze's pure parts (web/js/webcam_calibration.js, featuresOf in webcam_gaze.js, its
// HUD line in hud.js): ray angles against the oracle's own pinhole maths (tests/oracle), the
// validation's accuracy and precision on samples worked out by hand, the honest confidence, the
// sample windows, the features of a hand-built face mesh.

import { test } from "node:test";
import assert from "node:assert/strict";
import { rayAngleDeg, validationSummary, gazeConfidence, windowSamples, fitGazeMap, mapGaze, CALIBRATION_TARGETS,
  VALIDATION_TARGETS } from "../../web/js/webcam_calibration.js";
import { featuresOf, webcamResultText } from "../../web/js/webcam_gaze.js";
import { webcamReading, statusFields } from "../../web/js/hud.js";
import { pixelOf, rayAngleDeg as oracleAngle } from "../oracle/pupil_capture/fpv_angles.mjs";

const K = { width: 640, height: 480, K: [400, 0, 319.5, 0, 400, 239.5, 0, 0, 1] };

test("rayAngleDeg: the oracle's angle between pixel rays; 45° from the axis where x = fx", () => {
  for (const [a, b] of [[{ u: 0.1, v: 0.1 }, { u: 0.9, v: 0.9 }], [{ u: 0.5, v: 0.5 }, { u: 0.52, v: 0.5 }], [{ u: 0.3, v: 0.8 }, { u: 0.31, v: 0.7 }]]) {
    const truth = oracleAngle(K, pixelOf(K, a.u, a.v), pixelOf(K, b.u, b.v));
    assert.ok(Math.abs(rayAngleDeg(K, a, b) - truth) < 1e-9, `${JSON.stringify([a, b])}: ${rayAngleDeg(K, a, b)} vs ${truth}`);
  }
  // Pixel centre 319.5 + 400 = 719.5: u = 720 / 640.
  assert.ok(Math.abs(rayAngleDeg(K, { u: 0.5, v: 0.5 }, { u: 720 / 640, v: 0.5 }) - 45) < 1e-9);
});

test("validationSummary: accuracy from each target's mean sample, precision from successive samples, too few not looked at", () => {
  const t = [{ u: 0.5, v: 0.5 }, { u: 0.3, v: 0.3 }, { u: 0.7, v: 0.7 }];
  const gazes = [
    [{ u: 0.51, v: 0.5 }, { u: 0.53, v: 0.5 }, { u: 0.51, v: 0.5 }, { u: 0.53, v: 0.5 }],  // mean 0.52
    [{ u: 0.3, v: 0.3 }, { u: 0.3, v: 0.3 }, { u: 0.3, v: 0.3 }],                          // on the target
    [{ u: 0.7, v: 0.7 }, { u: 0.7, v: 0.7 }],                                              // two: too few
  ];
  const r = validationSummary(K, t, gazes);
  const e0 = rayAngleDeg(K, t[0], { u: 0.52, v: 0.5 });
  assert.ok(Math.abs(r.accuracy_deg - e0 / 2) < 1e-9, `accuracy ${r.accuracy_deg}, expected ${e0 / 2}`);
  const step = rayAngleDeg(K, { u: 0.51, v: 0.5 }, { u: 0.53, v: 0.5 });
  // Pairs: three of 0.02 at target 0, two of 0 at target 1.
  assert.ok(Math.abs(r.precision_deg - Math.sqrt((3 * step ** 2) / 5)) < 1e-6, `precision ${r.precision_deg}`);
  assert.equal(r.samples, 9);
  assert.equal(r.targets[2].error_deg, null, "two samples: not looked at");
  assert.deepEqual(validationSummary(K, t, [[], [], []]), { accuracy_deg: null, precision_deg: null, samples: 0,
    targets: t.map((x) => ({ ...x, error_deg: null, samples: 0 })) });
  assert.match(webcamResultText(r), /^validated: accuracy \d\.\d\d° · precision \d\.\d\d° · 2 of 3 targets$/);
  assert.equal(webcamResultText(null), "not calibrated");
});

test("gazeConfidence: the face score times 1 / (1 + (accuracy / 8°)²); nothing without a validation", () => {
  assert.equal(gazeConfidence(0.9, 0), 0.9);
  assert.ok(Math.abs(gazeConfidence(0.9, 8) - 0.45) < 1e-12);
  assert.ok(Math.abs(gazeConfidence(1, 4) - 0.8) < 1e-12);
  assert.equal(gazeConfidence(0.9, null), 0);
  assert.equal(gazeConfidence(0, 1), 0);
  assert.equal(gazeConfidence(NaN, 1), 0);
});

test("windowSamples: after the settle time, before the target leaves", () => {
  const samples = [0, 600, 700, 1000, 1999, 2000].map((ms) => ({ captureMs: 5000 + ms }));
  assert.deepEqual(windowSamples(samples, 5000, 2, 0.7).map((s) => s.captureMs - 5000), [700, 1000, 1999]);
});

test("fitGazeMap and mapGaze: a linear face recovered at the targets; too few targets refused; off the image clamped", () => {
  const face = ({ u, v }) => [0.3 * u, 0.2 * v, 0.28 * u + 0.01, 0.21 * v, 0.5 * u - 0.2, -0.4 * v, 0, 0.5, 0.5, 0.3];
  const windows = CALIBRATION_TARGETS.map((target) => ({ target, samples: [0, 1, 2, 3].map(() => ({ features: face(target) })) }));
  const model = fitGazeMap(windows);
  for (const t of VALIDATION_TARGETS) {
    const g = mapGaze(model, face(t));
    assert.ok(Math.abs(g.u - t.u) < 1e-3 && Math.abs(g.v - t.v) < 1e-3, `${JSON.stringify(t)} -> ${JSON.stringify(g)}`);
  }
  const off = mapGaze(model, face({ u: 1.4, v: -0.3 }));
  assert.deepEqual([off.u, off.v], [1, 0], "a look off the video is on its edge");
  assert.throws(() => fitGazeMap(windows.map((w, i) => (i < 4 ? w : { ...w, samples: w.samples.slice(0, 2) }))),
    /only 4 of 9 targets had 3 samples or more/);
});

// A face mesh of 478 points: eyes 60 px wide at y = 200, irises where asked, lids apart by `open`.
function mesh({ irisDx = 0, irisDy = 0, open = 15 } = {}) {
  const m = Array.from({ length: 478 }, () => [300, 250, 0]);
  const eye = (a, b, up, low, iris, x0) => {
    m[a] = [x0, 200, 0];
    m[b] = [x0 + 60, 200, 0];
    m[up] = [x0 + 30, 200 - open / 2, 0];
    m[low] = [x0 + 30, 200 + open / 2, 0];
    m[iris] = [x0 + 30 + irisDx, 200 + irisDy, 0];
  };
  eye(33, 133, 159, 145, 473, 200);  // the iris index is found by nearness, whichever eye it names
  eye(362, 263, 386, 374, 468, 340);
  return m;
}
const faceWith = (opts, score = 0.95) => ({ score, mesh: mesh(opts), box: [180, 120, 240, 260], rotation: { angle: { yaw: 0.1, pitch: -0.05, roll: 0.02 } } });

test("featuresOf: the irises over the eyes' widths, the head's angles, the face box; no face, eyes closed: none", () => {
  const { features, reason } = featuresOf(faceWith({ irisDx: 6, irisDy: -3 }), 640, 480);
  assert.equal(reason, null);
  const expected = [0.1, -0.05, 0.1, -0.05, 0.1, -0.05, 0.02, 300 / 640, 250 / 480, 240 / 640];
  features.forEach((f, i) => assert.ok(Math.abs(f - expected[i]) < 1e-12, `feature ${i}: ${f}, expected ${expected[i]}`));
  assert.deepEqual(featuresOf(faceWith({}, 0.3), 640, 480), { features: null, reason: "no face" }, "a low face score");
  assert.deepEqual(featuresOf(null, 640, 480), { features: null, reason: "no face" });
  assert.deepEqual(featuresOf(faceWith({ open: 4 }), 640, 480), { features: null, reason: "eyes closed" });
  assert.deepEqual(featuresOf({ ...faceWith({}), mesh: mesh().slice(0, 468) }, 640, 480), { features: null, reason: "no iris landmarks" });
});

test("the HUD's webcam line and the gaze-source badge", () => {
  const w = { state: "tracking", message: "", detectHz: 30, gazeHz: 29, confidence: 0.8567, latencyMs: 61.6, faceScore: 0.95 };
  assert.equal(webcamReading(w, { accuracy_deg: 2.345 }), "29 Hz · conf 0.86 · latency 62 ms · accuracy 2.3°");
  assert.equal(webcamReading({ ...w, state: "no face" }, null), "NO FACE: no gaze sent · detection 30 Hz");
  assert.equal(webcamReading({ ...w, state: "not calibrated" }, null), "not calibrated · face seen · detection 30 Hz");
  assert.equal(webcamReading({ ...w, state: "error", message: "no backend" }, null), "error: no backend");
  const badge = (src, calibration) => statusFields({ status: { gaze_source: src }, webcamCalibration: calibration }, new Set(["status"]))["gaze-source"];
  assert.deepEqual(badge("webcam", { accuracy_deg: 2.34 }), { text: "gaze: webcam (2.3°)", className: "badge webcam" });
  assert.deepEqual(badge("webcam", null), { text: "gaze: webcam", className: "badge webcam" });
  assert.deepEqual(badge("mouse", null), { text: "gaze: mouse (fallback)", className: "badge" });
});
