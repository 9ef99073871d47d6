// The webcam gaze in a real browser (label browser): Debian's Chromium with its fake camera
// (--use-fake-ui-for-media-stream --use-fake-device-for-media-stream), against gpa-server. In
// order: the face model loads from gpa-server alone and Chromium's default fake picture (no face)
// gives "no face" and no /operator/gaze at all; the calibration runs to its end on synthetic
// features (the webcam's documented feature-source hook: a known linear map of where the
// synthetic eye looks, 0.02 of the width right of each validation target) and shows the accuracy
// of that offset; the webcam's gaze then reaches the server as source "webcam" and stops with
// the face; last, a second browser whose fake camera plays a face photo (Human's own warm-up
// sample, as an MJPEG file) detects the face with the real model, calibrates on it and publishes.
// Screenshots go to $GPA_ARTIFACTS.

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import fs from "node:fs";
import path from "node:path";
import { startServer, launchBrowser, openPage, until, shot, artifacts, required } from "./harness.mjs";
import { pixelOf, rayAngleDeg } from "../oracle/pupil_capture/fpv_angles.mjs";

const FAKE_CAMERA = ["--use-fake-ui-for-media-stream", "--use-fake-device-for-media-stream"];
const MODEL_LOAD_MS = 180000;  // the face model's first load and compile on SwiftShader, on a busy machine
let server, browser, page, watch;

before(async () => {
  server = await startServer({ logName: "gpa-server-webcam.log" });
  browser = await launchBrowser({ extraArgs: FAKE_CAMERA });
});

after(async () => {
  if (browser) await browser.close();
  if (server) assert.equal(await server.stop(), 0, "gpa-server exits cleanly on SIGTERM");
  console.log(`screenshots and the server's log: ${artifacts}`);
});

const text = (p, sel) => p.$eval(sel, (e) => e.textContent);
const webcam = (p) => p.evaluate(() => ({ ...window.gpaConsole.state.webcam, published: window.gpaConsole.webcam.published }));
// The status service, asked from the page. On SwiftShader the face model's detections (and, in
// the first minutes, its shaders' compilation) hold the page's main thread for a second or more
// each, so an answer may miss the console's 10 s timeout on a busy machine (a shared CI machine
// once missed it for a whole minute): asked again (null until then) rather than failing on the
// page's load.
const status = (p) => p.evaluate(() => window.gpaConsole.client().call("status")).catch(() => null);
const statusSoon = (p) => until("the status service's answer", () => status(p), 180000, 500);

// Every request went to the server itself (its host and port), none elsewhere.
function onlyTheServer(w, what) {
  const host = new URL(server.url).host;
  const elsewhere = w.requests.filter((u) => !u.startsWith("data:") && !u.startsWith("blob:") && new URL(u).host !== host);
  assert.deepEqual(elsewhere, [], `${what}: every request to ${host}`);
  assert.deepEqual(w.offMachine, [], `${what}: nothing off the machine`);
  assert.deepEqual(w.errors, [], `${what}: no console or page error`);
}

test("the fake camera's picture has no face: the model loads from gpa-server, the console says no face and sends no gaze", async () => {
  ({ page, watch } = await openPage(browser, `${server.url}/?token=${server.token}`));
  await until("the pilot role", async () => (await text(page, "#role")) === "pilot", 15000);
  assert.ok(!(await page.$eval("#gaze-mode", (e) => e.hidden)), "the gaze mode is offered without an eye tracker");
  assert.ok(await page.$eval("#webcam-row", (e) => e.hidden), "mouse mode first: no webcam row");
  await page.check("[name=gaze-mode][value=webcam]");
  await until("the model's first result", async () => (await webcam(page)).detectHz > 0 || (await webcam(page)).state === "error",
    MODEL_LOAD_MS, 500);
  await page.waitForTimeout(4000);
  const w = await webcam(page);
  assert.equal(w.state, "no face", `the state: ${JSON.stringify(w)}`);
  assert.ok(w.detectHz >= 1, `the model runs (${w.detectHz} results in the last second)`);
  assert.equal(w.published, 0, "no gaze sample was handed out");
  assert.match(await text(page, "#webcam"), /^NO FACE: no gaze sent · detection \d+ Hz$/);
  assert.equal(await text(page, "#webcam-state"), "no face");
  await shot(page, "w01-webcam-no-face");
  const s = await statusSoon(page);
  assert.equal(s.gaze_source, "none", "the server never had a gaze sample");
  const gazeRate = await page.evaluate(() => window.gpaConsole.state.metrics?.gaze_rate ?? 0);
  assert.equal(gazeRate, 0, "the server's gaze rate is 0");
  const models = watch.requests.filter((u) => u.includes("/node_modules/@vladmandic/human/")).map((u) => new URL(u).pathname);
  for (const f of ["dist/human.esm.js", "models/blazeface.json", "models/blazeface.bin", "models/facemesh.json", "models/facemesh.bin",
    "models/iris.json", "models/iris.bin"]) {
    assert.ok(models.includes(`/node_modules/@vladmandic/human/${f}`), `${f} came from gpa-server (${models.join(", ")})`);
  }
  assert.deepEqual(models.filter((m) => /emotion|faceres|movenet|hand|antispoof|liveness|centernet/.test(m)), [], "no other model");
  console.log(`no face: ${JSON.stringify(w)}; requests for Human: ${models.length}`);
  onlyTheServer(watch, "the webcam pilot's page");
});

test("the calibration runs to its end on synthetic features and shows the accuracy of the known offset", async () => {
  // The synthetic face: 10 features, a fixed linear map of where the eye looks (the target on
  // show; 0.02 of the width to its right during the validation; the middle otherwise).
  await page.evaluate(() => {
    const g = window.gpaConsole;
    const M = [[0.3, 0.02, -0.1], [-0.05, 0.25, 0.03], [0.28, -0.03, -0.12], [0.04, 0.22, 0.01], [0.5, 0.1, -0.2],
      [0.05, -0.6, 0.3], [0.02, 0.01, 0], [-0.1, 0.03, 0.5], [0.01, 0.08, 0.4], [0.01, -0.02, 0.3]];
    g.webcam.stop();
    g.synthetic = { look: null, face: true };
    g.webcam.useFeatureSource(() => {
      const s = g.state;
      const t = s.validationTarget;
      const look = g.synthetic.look ?? (t ? { u: t.u + (s.webcamPhase === "validation" ? 0.02 : 0), v: t.v } : { u: 0.5, v: 0.5 });
      if (!g.synthetic.face) return null;
      return { features: M.map(([a, b, c]) => a * look.u + b * look.v + c), faceScore: 0.9, captureMs: performance.now() };
    });
    g.webcam.start();
  });
  await until("the synthetic face", async () => (await webcam(page)).state === "not calibrated", 5000);
  assert.equal(await text(page, "#webcam-result"), "not calibrated");
  const shown = new Set();
  let watching = true;
  const watcher = (async () => {
    while (watching) {
      const t = await page.evaluate(() => window.gpaConsole.state.validationTarget).catch(() => null);
      if (t) shown.add(`${t.u},${t.v}`);
      await new Promise((r) => setTimeout(r, 100));
    }
  })();
  await page.click("#btn-webcam-calibrate");
  await until("the fifth calibration target", () => page.evaluate(() => window.gpaConsole.state.validationTarget?.index === 4), 20000);
  await shot(page, "w02-webcam-calibration-target");
  const result = await until("the calibration's result", async () => {
    const r = await text(page, "#webcam-result");
    return r.startsWith("validated: ") ? r : null;
  }, 60000, 200);
  watching = false;
  await watcher;
  assert.equal(shown.size, 14, `the console showed the 9 calibration and 5 validation targets (${[...shown].join(" ")})`);
  const k = await page.evaluate(() => window.gpaConsole.fpv.calibration);
  const targets = [[0.3, 0.3], [0.7, 0.3], [0.5, 0.55], [0.3, 0.75], [0.7, 0.75]];
  const truth = targets.reduce((s, [u, v]) => s + rayAngleDeg(k, pixelOf(k, u, v), pixelOf(k, u + 0.02, v)), 0) / targets.length;
  const m = result.match(/^validated: accuracy (\d+\.\d+)° · precision (\d+\.\d+)° · 5 of 5 targets$/);
  assert.ok(m, `the result line: ${result}`);
  assert.ok(Math.abs(Number(m[1]) - truth) < 0.02, `accuracy ${m[1]}°, the offset's mean angle ${truth.toFixed(3)}°`);
  assert.equal(Number(m[2]), 0, "a steady synthetic eye: precision 0");
  await shot(page, "w03-webcam-calibrated");
  console.log(`synthetic calibration: ${result} (truth ${truth.toFixed(3)}°)`);
});

test("calibrated, the webcam's gaze reaches the server as source webcam, and stops with the face", async () => {
  await page.evaluate(() => { window.gpaConsole.synthetic.look = { u: 0.6, v: 0.4 }; });
  await until("the tracking state", async () => (await webcam(page)).state === "tracking", 5000);
  await until("the server's gaze source", async () => (await status(page))?.gaze_source === "webcam", 60000, 500);
  const metrics = await until("the server's gaze rate", () => page.evaluate(() => {
    const m = window.gpaConsole.state.metrics;
    return m && m.gaze_rate > 10 ? m : null;
  }), 15000, 500);
  const accuracy = await page.evaluate(() => window.gpaConsole.state.webcamCalibration.accuracy_deg);
  const confidence = 0.9 / (1 + (accuracy / 8) ** 2);
  assert.ok(Math.abs(metrics.gaze_confidence - confidence) < 1e-3, `the server's mean confidence ${metrics.gaze_confidence}, expected ${confidence}`);
  await until("the badge", async () => (await text(page, "#gaze-source")) === `gaze: webcam (${accuracy.toFixed(1)}°)`, 10000);
  assert.match(await text(page, "#webcam"), /^\d+ Hz · conf 0\.\d\d · latency \d+ ms · accuracy \d\.\d°$/);
  const hz = (await webcam(page)).gazeHz;
  assert.ok(hz > 10 && hz <= 35, `one detection loop at the source's 30 Hz: ${hz} gaze samples a second`);
  await shot(page, "w04-webcam-tracking");
  console.log(`webcam gaze: server rate ${metrics.gaze_rate} Hz, confidence ${metrics.gaze_confidence}; HUD ${await text(page, "#webcam")}`);

  await page.evaluate(() => { window.gpaConsole.synthetic.face = false; });
  await until("no face", async () => (await webcam(page)).state === "no face", 5000);
  const before1 = (await webcam(page)).published;
  await page.waitForTimeout(1500);
  assert.equal((await webcam(page)).published, before1, "no face: nothing handed out");
  await until("the server's gaze rate at 0", () => page.evaluate(() => window.gpaConsole.state.metrics?.gaze_rate === 0), 10000, 500);

  await page.check("[name=gaze-mode][value=mouse]");
  await until("the webcam off", async () => (await webcam(page)).state === "off", 5000);
  assert.ok(await page.$eval("#webcam-row", (e) => e.hidden), "mouse mode: no webcam row");
  onlyTheServer(watch, "the webcam pilot's page");
  await page.close();
});

// Human's own warm-up picture of a face (a 256 x 256 JPEG in its source), as an MJPEG file.
function faceVideo() {
  const sample = fs.readFileSync(path.join(required("GPA_WEB_ROOT"), "node_modules/@vladmandic/human/src/sample.ts"), "utf8");
  const m = sample.match(/export const face: string = `([\s\S]*?)`/);
  assert.ok(m, "Human's sample face");
  const jpeg = Buffer.from(m[1].replace(/\s/g, "").replace(/^data:image\/jpeg;base64,/, ""), "base64");
  assert.deepEqual([...jpeg.subarray(0, 2)], [0xff, 0xd8], "a JPEG");
  const file = path.join(artifacts, "webcam-face.mjpeg");
  fs.writeFileSync(file, Buffer.concat(Array(30).fill(jpeg)));
  return file;
}

test("a face on the fake camera: the model finds it and its iris, and once calibrated its gaze is published", async () => {
  const faceBrowser = await launchBrowser({ extraArgs: [...FAKE_CAMERA, `--use-file-for-fake-video-capture=${faceVideo()}`] });
  try {
    const opened = await openPage(faceBrowser, `${server.url}/?token=${server.token}`);
    const p = opened.page;
    await until("the pilot role", async () => (await text(p, "#role")) === "pilot", 15000);
    await p.check("[name=gaze-mode][value=webcam]");
    await until("the face", async () => ["not calibrated", "error"].includes((await webcam(p)).state), MODEL_LOAD_MS, 500);
    await p.waitForTimeout(2000);
    const w = await webcam(p);
    assert.equal(w.state, "not calibrated", `a face is seen: ${JSON.stringify(w)}`);
    assert.ok(w.faceScore >= 0.5, `its score ${w.faceScore}`);
    assert.match(await text(p, "#webcam"), /^not calibrated · face seen · detection \d+ Hz$/);
    await shot(p, "w05-webcam-face");
    const sample = await p.evaluate(() => window.gpaConsole.webcam.lastSample);
    assert.equal(sample.features.length, 10, "ten features");
    assert.ok(sample.features.every(Number.isFinite), `finite features: ${sample.features}`);
    assert.ok(sample.features.slice(0, 4).every((x) => Math.abs(x) < 0.5), `the irises inside their eyes: ${sample.features.slice(0, 4)}`);
    assert.equal((await webcam(p)).published, 0, "not calibrated: no gaze handed out");
    // A still photo cannot look at the targets (its features stay put: the calibration would find
    // too few samples at SwiftShader's rate, or a map to the middle): the test installs a map
    // instead, fitted on the photo's features nudged along the iris features, and a validation of
    // 3°; the real model's detections of the photo then go out as the webcam's gaze.
    await p.evaluate(async () => {
      const { fitRidge } = await import("/js/ridge.js");
      const f = window.gpaConsole.webcam.lastSample.features;
      const X = [], Y = [];
      for (let i = 0; i < 12; ++i) {
        const du = ((i % 4) - 1.5) * 0.02, dv = (Math.floor(i / 4) - 1) * 0.02;
        X.push(f.map((x, j) => x + (j === 0 || j === 2 ? du : j === 1 || j === 3 ? dv : 0.001 * ((i * 7 + j) % 5))));
        Y.push([0.5 + 5 * du, 0.5 + 5 * dv]);
      }
      const validation = { accuracy_deg: 3, precision_deg: 0.5, samples: 25, targets: [...Array(5)].map(() => ({ u: 0.5, v: 0.5, error_deg: 3, samples: 5 })) };
      window.gpaConsole.webcam.setCalibration(fitRidge(X, Y), validation);
    });
    await until("the gaze handed out", async () => (await webcam(p)).published > 3, 20000);
    await until("the tracking state", async () => (await webcam(p)).state === "tracking", 10000);
    await until("the server's gaze source", async () => (await status(p))?.gaze_source === "webcam", 60000, 500);
    console.log(`a face from the fake camera: ${JSON.stringify(await webcam(p))}; HUD ${await text(p, "#webcam")}`);
    await shot(p, "w06-webcam-face-calibrated");
    onlyTheServer(opened.watch, "the face camera's page");
  } finally {
    await faceBrowser.close();
  }
});
