// The console in a real browser (label browser): Debian's Chromium, driven by playwright-core,
// against gpa-server on an ephemeral loopback port. The tests run in order on one server and
// one browser, as a person would use them: open the console as a new user, show the eye tracker's
// surface markers (found in a screenshot by AprilTag's detector, gpa-find-tags), fly as the pilot
// (keyboard throttle, mouse gaze), look at the 3D view (and its floor toggle), then run a
// volunteer's training program (a practice run and a recorded trial of racing) and read its
// result in the table; last, stop a console with its dispose(). Screenshots go to $GPA_ARTIFACTS.

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { startServer, launchBrowser, openPage, until, shot, lookAtNextElement, artifacts, required } from "./harness.mjs";
import { startCapture } from "../oracle/pupil_capture/capture.mjs";
import { pixelOf, rayAngleDeg } from "../oracle/pupil_capture/fpv_angles.mjs";

let server, browser;
const pages = [];

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
});

after(async () => {
  if (browser) await browser.close();
  if (server) {
    const code = await server.stop();
    assert.equal(code, 0, "gpa-server exits cleanly on SIGTERM");
  }
  console.log(`screenshots and the server's log: ${artifacts}`);
});

const hudNumber = (page, id) => page.$eval(`#${id}`, (e) => parseFloat(e.textContent));
// Whether the drone hovers with its attitude still: the runtime's mode is hover and the vehicle's
// attitude turns by less than 0.2 degrees over 0.3 s of the flight's clock.
async function hoversStill(page) {
  const vehicle = () => page.evaluate(() => window.gpaConsole.state.vehicle);
  const a = await vehicle();
  if (a?.mode !== "hover") return false;
  let b = a;
  for (const t0 = Date.now(); b.t < a.t + 0.3 && Date.now() - t0 < 2000;) {
    await new Promise((r) => setTimeout(r, 50));
    b = await vehicle();
  }
  const dot = Math.abs(a.q.x * b.q.x + a.q.y * b.q.y + a.q.z * b.q.z + a.q.w * b.q.w);
  const turned = (2 * Math.acos(Math.min(1, dot)) * 180) / Math.PI;
  return b.mode === "hover" && b.t >= a.t + 0.3 && turned < 0.2;
}
const fpvState = (page) => page.evaluate(() => ({ frames: window.gpaConsole.fpv.frames, stamp: String(window.gpaConsole.fpv.imageStampNs) }));

function noErrors(watch, what) {
  assert.deepEqual(watch.errors, [], `${what}: no console or page error`);
  assert.deepEqual(watch.offMachine, [], `${what}: no request off the machine`);
}

test("opened as a new user: no page error, nothing off the machine, the FPV and 3D canvases are live", async () => {
  const { page, watch } = await openPage(browser, `${server.url}/`);
  pages.push({ page, watch, what: "observer" });
  await until("FPV frames", async () => (await fpvState(page)).frames >= 10, 20000);
  const a = await fpvState(page);
  await page.waitForTimeout(1000);
  const b = await fpvState(page);
  assert.ok(b.frames > a.frames, `the FPV canvas shows new frames (${a.frames} then ${b.frames})`);
  assert.ok(BigInt(b.stamp) > BigInt(a.stamp), "with newer capture times");
  const pixels = await page.$eval("#fpv", (c) => {
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let lit = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] + d[i + 1] + d[i + 2] > 60) lit += 1;
    return lit / (d.length / 4);
  });
  assert.ok(pixels > 0.5, `the FPV canvas holds the rendered scene (${(pixels * 100).toFixed(0)} % lit pixels)`);
  await until("the 3D view's scene", () => page.evaluate(() => window.gpaConsole.scene.entities.has("course")), 10000);
  const scene = await page.evaluate(() => ({ renders: window.gpaConsole.scene.renders, drawn: window.gpaConsole.scene.drawnFraction() }));
  assert.ok(scene.renders >= 2, `the 3D view draws (${scene.renders} renders)`);
  assert.ok(scene.drawn > 0.01, `the 3D view shows the scene (${(scene.drawn * 100).toFixed(1)} % of its pixels)`);
  assert.equal(await page.$eval("#role", (e) => e.textContent), "observer");
  assert.ok(await page.$eval("#banner", (e) => e.hidden), "no stale-data or link-lost banner");
  await shot(page, "01-observer");
  noErrors(watch, "the observer's page");
  assert.ok(watch.requests.some((u) => u.includes("node_modules/three/")), "three.js is served by gpa-server");
  assert.ok(watch.requests.some((u) => u.includes("node_modules/uplot/")), "uPlot is served by gpa-server");
});

test("the surface markers: AprilTag's detector finds tags 0-3 at the video's corners", async () => {
  const { page } = pages[0];
  await page.check('[data-layer="markers"]');
  await until("the four markers drawn", () => page.evaluate(() => window.gpaConsole.fpv.markerBoxes.length === 4), 5000);
  const boxes = await page.evaluate(() => window.gpaConsole.fpv.markerBoxes);
  const file = `${artifacts}/01b-fpv-markers.png`;
  await page.locator("#fpv").screenshot({ path: file });
  // Screenshot pixels per canvas pixel (the canvas is scaled to its panel; device scale 1).
  const scale = await page.$eval("#fpv", (c) => c.getBoundingClientRect().width / c.width);
  const found = execFileSync(required("GPA_FIND_TAGS"), [file], { encoding: "utf8" })
    .split("\n").filter(Boolean).map((line) => JSON.parse(line));
  assert.deepEqual(found.map((t) => t.id).sort(), [0, 1, 2, 3], `the detector found ${JSON.stringify(found)}`);
  const { width, height } = await page.$eval("#fpv", (c) => ({ width: c.width, height: c.height }));
  const expectedCorner = [[0, 0], [width, 0], [width, height], [0, height]];
  for (const tag of found) {
    assert.equal(tag.hamming, 0, `tag ${tag.id} read without bit errors`);
    const box = boxes.find((b) => b.id === tag.id);
    const module = box.side / 12;
    // The detector's quad is the black border: two modules inside the marker's square.
    const xs = tag.corners.map((c) => c[0] / scale), ys = tag.corners.map((c) => c[1] / scale);
    const tol = 1.5 / scale + 1;
    assert.ok(Math.abs(Math.min(...xs) - (box.x + 2 * module)) < tol && Math.abs(Math.max(...xs) - (box.x + 10 * module)) < tol &&
              Math.abs(Math.min(...ys) - (box.y + 2 * module)) < tol && Math.abs(Math.max(...ys) - (box.y + 10 * module)) < tol,
              `tag ${tag.id}: the border's corners ${JSON.stringify(tag.corners)} (screenshot px) against the box ${JSON.stringify(box)}`);
    // ... and it sits in its corner of the video.
    const [cx, cy] = expectedCorner[tag.id];
    assert.ok(Math.abs(box.x + box.side / 2 - cx) <= box.side / 2 + 1 && Math.abs(box.y + box.side / 2 - cy) <= box.side / 2 + 1,
              `tag ${tag.id} is in its corner (${cx}, ${cy}): ${JSON.stringify(box)}`);
  }
  await page.uncheck('[data-layer="markers"]');
  await until("the markers gone", () => page.evaluate(() => window.gpaConsole.fpv.markerBoxes.length === 0), 5000);
});

let pilot;  // the pilot's page, used by the tests below

test("the pilot: keys raise the throttle and the HUD speed rises", async () => {
  const { page, watch } = await openPage(browser, `${server.url}/?token=${server.token}`);
  pilot = { page, watch };
  pages.push({ page, watch, what: "pilot" });
  await until("the pilot role", async () => (await page.$eval("#role", (e) => e.textContent)) === "pilot", 10000);
  await until("the FPV's next-gate marker", () => page.evaluate(() => window.gpaConsole.fpv.nextMarker !== null), 10000);
  const eye = await lookAtNextElement(page);
  assert.equal(await hudNumber(page, "speed"), 0, "the drone hovers at first");
  for (let i = 0; i < 15; ++i) await page.keyboard.press("w");
  assert.equal(await page.$eval("#throttle-value", (e) => e.textContent), "0.75", "15 presses of W: throttle 0.75");
  await until("the HUD's desired speed", async () => (await hudNumber(page, "desired")) > 1.4, 5000);
  await until("the HUD's speed above 0.8 m/s", async () => (await hudNumber(page, "speed")) > 0.8, 20000);
  await shot(page, "02-pilot-flying");
  await eye.stop();
  await page.keyboard.press(" ");
  assert.equal(await page.$eval("#throttle-value", (e) => e.textContent), "0.00", "Space: throttle to zero");
  await until("the drone to slow down", async () => (await hudNumber(page, "speed")) < 0.3, 20000);
  noErrors(watch, "the pilot's page");
});

test("mouse gaze moves the overlay and the plan", async () => {
  const { page } = pilot;
  await page.keyboard.press("Shift+R");  // a fresh flight, at the start
  await until("the flight's reset", () => page.evaluate(() => window.gpaConsole.state.vehicle?.t < 1), 10000);
  const canvas = await page.$("#fpv");
  const box = await canvas.boundingBox();
  // The annotations of a gaze held at (u, v): the fixation ring (36 px circle) and the plan's local
  // target (the orange 16 px circle) in image pixels.
  // The drone hovers, planless (throttle zero), until the fixation filter has taken the new look:
  // the ring is then where the mouse was pressed, as the drone has not turned. Only then does the
  // throttle rise, so the first plan is made for this look and not for the one before it (the
  // filter keeps an old fixation until a new one holds, and a plan towards it would turn the drone,
  // and with it the held look, away from the pressed pixel).
  // The ring near image column `near` (any ring when null) and the target, as the FPV draws them.
  const annotations = (near) => page.evaluate((x) => {
    const a = window.gpaConsole.fpv.annotations;
    const ring = a?.circles.find((c) => c.diameter === 36 && (x === null || Math.abs(c.position.x - x) < 40));
    const target = a?.circles.find((c) => c.diameter === 16);
    return { ring: ring?.position ?? null, target: target?.position ?? null };
  }, near);
  const lookAt = async (u, v, name) => {
    // The look is held on its world direction (look.js): pressed while the braking drone still
    // pitches, the ring would drift from the pressed pixel as the camera levels.
    await until("the drone to hover with its attitude still", () => hoversStill(page), 20000, 0);
    await page.mouse.move(box.x + u * box.width, box.y + v * box.height);
    await page.mouse.down();
    try {
      const { ring } = await until(`a fixation at u = ${u}`, async () => {
        const seen = await annotations(u * 640);
        return seen.ring && !seen.target ? seen : null;
      }, 10000, 20);
      for (let i = 0; i < 8; ++i) await page.keyboard.press("w");  // a slow 0.4: the target stays near
      const { target } = await until(`a plan for the look at u = ${u}`, async () => {
        const seen = await annotations(null);
        return seen.ring && seen.target ? seen : null;
      }, 10000, 20);
      // The HUD's gaze reading: the console's 60 Hz stream as the server counts it.
      const reading = await until("the HUD's gaze reading", async () => {
        const text = await page.$eval("#gaze", (e) => e.textContent);
        const m = text.match(/^(\d+) Hz · conf 1\.00 · age \d+ ms · (fixating|shifting)$/);
        return m && Number(m[1]) >= 30 && Number(m[1]) <= 70 ? text : null;
      }, 5000, 100);
      await shot(page, name);
      return { ring, target, reading };
    } finally {
      await page.keyboard.press(" ");
      await page.mouse.up();
    }
  };
  const left = await lookAt(0.3, 0.5, "03-gaze-left");
  const right = await lookAt(0.7, 0.5, "04-gaze-right");
  console.log(`the HUD's gaze while looking: ${left.reading}; ${right.reading}`);
  assert.ok(Math.abs(left.ring.x - 0.3 * 640) < 40, `the fixation ring follows the mouse on the left (${left.ring.x.toFixed(0)} px)`);
  assert.ok(Math.abs(right.ring.x - 0.7 * 640) < 40, `and on the right (${right.ring.x.toFixed(0)} px)`);
  assert.ok(left.target.x < 320 && right.target.x > 320 && right.target.x - left.target.x > 100,
    `the plan's local target moves with the gaze (${left.target.x.toFixed(0)} px, then ${right.target.x.toFixed(0)} px)`);
  await until("the drone to stop", async () => (await hudNumber(page, "speed")) < 0.2, 20000);
});

test("the 3D view shows the map, the course, the paths and the drone, in orbit and chase cameras", async () => {
  const { page } = pilot;
  const content = await until("mapped voxels and paths", () => page.evaluate(() => {
    const s = window.gpaConsole.scene;
    const count = (id) => {
      let n = 0;
      s.entities.get(id)?.traverse((o) => (n += o.isInstancedMesh ? o.count : o.isLine ? 1 : 0));
      return n;
    };
    const c = { voxels: s.mapEntity?.cubes?.length ?? 0, course: count("course"), paths: count("paths"), drone: s.drone.visible, frustum: s.frustum !== null };
    return c.voxels > 0 && c.course > 0 && c.paths > 0 ? c : null;
  }), 15000);
  assert.equal(content.course, 10, "racing's ten rings");
  assert.ok(content.drone && content.frustum, "the drone with its camera frustum");
  // The map's voxels: the floor's left out until B (or the box) shows them; each height its own
  // colour, lighter the higher (viridis).
  const mapNow = () => page.evaluate(() => {
    const s = window.gpaConsole.scene;
    const mesh = s.entities.get("map")?.children.find((o) => o.isInstancedMesh) ?? null;
    const byHeight = new Map();  // centre z (mm) -> the colours drawn at it
    for (let i = 0; mesh && i < mesh.count; ++i) {
      const z = Math.round(mesh.instanceMatrix.array[16 * i + 14] * 1000);
      if (!byHeight.has(z)) byHeight.set(z, new Set());
      byHeight.get(z).add(mesh.instanceColor.array.slice(3 * i, 3 * i + 3).join());
    }
    const heights = [...byHeight.keys()].sort((a, b) => a - b);
    const lum = (z) => {
      const [r, g, b] = [...byHeight.get(z)][0].split(",").map(Number);
      return 0.2126 * r + 0.7152 * g + 0.0722 * b;
    };
    return {
      received: s.mapEntity?.cubes?.length ?? 0, drawn: mesh?.count ?? 0, floor: s.mapStyle?.floor ?? 0,
      heights: heights.length,
      oneColourEach: heights.every((z) => byHeight.get(z).size === 1),
      lighterHigher: heights.every((z, k) => k === 0 || lum(z) > lum(heights[k - 1])),
      box: document.querySelector("[data-scene=floor]").checked, showFloor: window.gpaConsole.state.showFloor,
      renders: s.renders,
    };
  });
  // A software-GL view draws at most 4 times a second: wait for two more draws.
  const drawn = (renders) => until("the 3D view to draw", () => page.evaluate((n) => window.gpaConsole.scene.renders > n + 1, renders), 5000);
  const hidden = await until("the map's floor voxels", async () => {
    const m = await mapNow();
    return m.floor > 0 ? m : null;
  }, 15000);
  assert.ok(!hidden.box && !hidden.showFloor, "the floor is hidden at first");
  assert.equal(hidden.drawn, hidden.received - hidden.floor, `the floor's ${hidden.floor} of ${hidden.received} voxels are left out`);
  assert.ok(hidden.oneColourEach && hidden.lighterHigher, `coloured by height (${hidden.heights} heights drawn)`);
  await page.keyboard.press("b");
  const shown = await mapNow();
  assert.ok(shown.box && shown.showFloor, "B shows the floor (and ticks its box)");
  assert.equal(shown.drawn, shown.received, `with the floor: all ${shown.received} voxels`);
  assert.ok(shown.heights >= 2 && shown.oneColourEach && shown.lighterHigher, `the floor's layers too, by height (${shown.heights} heights)`);
  await drawn(shown.renders);
  await page.locator("#scene").screenshot({ path: `${artifacts}/05b-3d-orbit-floor.png` });
  await page.locator("[data-scene=floor]").click();
  await page.evaluate(() => document.activeElement.blur());  // the keys below are the console's, not the box's
  const again = await mapNow();
  assert.ok(!again.box && !again.showFloor, "the box hides it again");
  assert.equal(again.drawn, again.received - again.floor);
  await drawn(again.renders);
  const orbit = await page.evaluate(() => window.gpaConsole.scene.drawnFraction());
  await page.locator("#scene").screenshot({ path: `${artifacts}/05-3d-orbit.png` });
  await page.keyboard.press("c");
  assert.equal(await page.evaluate(() => window.gpaConsole.scene.mode), "chase");
  await page.waitForTimeout(1500);
  const chase = await page.evaluate(() => window.gpaConsole.scene.drawnFraction());
  await page.locator("#scene").screenshot({ path: `${artifacts}/06-3d-chase.png` });
  assert.ok(orbit > 0.01 && chase > 0.01, `both cameras show the scene (${(orbit * 100).toFixed(1)} %, ${(chase * 100).toFixed(1)} %)`);
  await page.keyboard.press("c");
  assert.equal(await page.evaluate(() => window.gpaConsole.scene.mode), "orbit");
});

// Flies the current run: looks at the next element and holds the throttle at 0.5 (0.95 m/s, a
// trainee's pace) until the training status says the run is over.
async function flyRun(page, field) {
  const done = await page.evaluate((f) => window.gpaConsole.state.training?.[f] ?? 0, field);
  await page.keyboard.press("Enter");  // the next run
  await until("the run to start", () => page.evaluate(() => window.gpaConsole.state.training?.running === true), 10000);
  const eye = await lookAtNextElement(page);
  for (let i = 0; i < 10; ++i) await page.keyboard.press("w");
  try {
    await until(`the run to end (${field})`, () => page.evaluate(([f, n]) => {
      const s = window.gpaConsole.state.training;
      return s && !s.running && s[f] === n + 1;
    }, [field, done]), 150000, 500);
  } finally {
    await eye.stop();
    await page.keyboard.press(" ");
  }
  return eye.looks;
}

test("a volunteer flies a practice run and a recorded trial of racing and sees the results in the table", async () => {
  const { page, watch } = pilot;
  const form = page.locator("#training-form");
  await form.locator("[name=volunteer]").fill("V01");
  await form.locator("[name=scenario]").selectOption("racing");
  await form.locator("[name=intent]").selectOption("gaze");
  await form.locator("[name=practice]").fill("1");
  await form.locator("[name=trials]").fill("1");
  await form.locator("[name=time_limit_s]").fill("60");
  await page.locator("#training-begin").click();
  assert.match(await page.$eval("#training-message", (e) => e.textContent), /consent/, "no program without the volunteer's consent");
  await form.locator("[name=consent]").check();
  await page.locator("#training-begin").click();
  await until("the program", () => page.evaluate(() => window.gpaConsole.state.training?.active === true), 10000);
  assert.match(await page.$eval("#training-what", (e) => e.textContent), /V01 · racing .*60 s limit.* next: practice 1 of 1/);

  const practiceLooks = await flyRun(page, "practice_done");
  assert.ok(practiceLooks.total > 50, `the trainee looked ${practiceLooks.total} times`);
  const practiceRow = await until("the practice run in the table", () => page.$$eval("#results tbody tr", (rows) =>
    rows.map((r) => [...r.cells].map((c) => c.textContent)).find((c) => c[0] === "V01 practice 1")), 10000);
  await shot(page, "07-practice-result");
  // The run ends by itself: at the goal, or at its time limit (a scripted trainee does not fly as
  // well as a person).
  assert.ok(["finished", "time limit"].includes(practiceRow[1]), `the practice run ended by itself: ${practiceRow.join(" | ")}`);
  assert.ok(await page.$eval("#recording", (e) => e.hidden), "a practice run is not a recorded trial");

  await page.keyboard.press("Enter");
  await until("the recorded trial", () => page.evaluate(() => window.gpaConsole.state.training?.running === true), 10000);
  assert.ok(!(await page.$eval("#recording", (e) => e.hidden)), "the recording indicator is on during a trial");
  const eye = await lookAtNextElement(page);
  for (let i = 0; i < 10; ++i) await page.keyboard.press("w");
  try {
    await until("the trial to end", () => page.evaluate(() => {
      const s = window.gpaConsole.state.training;
      return s && !s.running && s.trials_done === 1;
    }), 150000, 500);
  } finally {
    await eye.stop();
    await page.keyboard.press(" ");
  }
  const trialRow = await until("the trial in the table", () => page.$$eval("#results tbody tr", (rows) =>
    rows.map((r) => [...r.cells].map((c) => c.textContent)).find((c) => c[0] === "V01 trial 1")), 10000);
  await shot(page, "08-trial-result");
  assert.ok(["finished", "time limit"].includes(trialRow[1]), `the trial ended by itself: ${trialRow.join(" | ")}`);
  // The table shows what the server measured (training_results, from the ground truth).
  const rows = (await page.evaluate(() => window.gpaConsole.client().call("training_results", { volunteer: "V01" }))).rows;
  const trial = rows.find((r) => r.phase === "trial" && r.index === 1);
  assert.ok(trial, "the trial's row on the server");
  assert.equal(trialRow[2], `${trial.passed}/${trial.total}`, "the table's S is the server's");
  assert.equal(trial.total, 10, "racing's ten rings");
  // The trainee flew it (how many rings a scripted mouse gaze gets through varies from run to run:
  // 0 to 5 of 10 here, where the simulated eye of the live test passes all ten).
  assert.ok(trial.max_speed_mps > 0.5, `the drone flew (up to ${trial.max_speed_mps.toFixed(2)} m/s)`);
  console.log(`trial: ${trial.passed} of ${trial.total} rings, end ${trial.end}, ${trial.collisions} collisions`);
  assert.equal(trialRow[4], trial.finish_time_s === null ? "–" : `${trial.finish_time_s.toFixed(1)} s`, "its finish time");
  assert.equal(trialRow[5], String(trial.collisions), "its collisions");
  assert.ok(trial.sim_time_s <= 60 + 1e-6, `within the 60 s limit (${trial.sim_time_s} s)`);
  // Its flight recording: named by the row, offered in the table, downloaded whole once closed.
  assert.match(trial.recording, /^\d{8}-\d{6}-racing-flight\d+\.mcap$/, `the row names its recording (${trial.recording})`);
  assert.equal(trialRow[7], "mcap", "the table offers the recording");
  const listed = await until("the trial's recording closed", async () => {
    const r = await page.evaluate(() => window.gpaConsole.client().call("recordings", {}));
    return r.recordings.find((x) => x.file === trial.recording && x.complete);
  }, 20000, 250);
  const recordingHref = await page.$eval("#results tbody tr:first-child td:last-child a", (a) => a.href);
  const mcap = await page.request.get(recordingHref);
  assert.equal(mcap.status(), 200);
  const body = await mcap.body();
  assert.equal(body.length, listed.bytes, "the download is the whole file the server listed");
  assert.deepEqual([...body.subarray(0, 8)], [0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a], "an MCAP file");
  assert.ok(listed.channels["/input/gaze"].written > 100, "with the trainee's gaze in it");
  assert.ok(await page.evaluate(() => window.gpaConsole.state.training.complete), "the program is complete");
  const summary = await page.$$eval("#summary tbody tr", (trs) => trs.map((r) => [...r.cells].map((c) => c.textContent)));
  const v01 = summary.find((r) => r[0] === "V01");
  assert.ok(v01, "the volunteer's summary row");
  assert.equal(v01[1], "1", "one recorded trial in the summary (the practice is not counted)");

  // The CSV export, as the link downloads it.
  const href = await page.$eval("#csv-volunteer", (a) => a.href);
  const csv = await page.request.get(href);
  assert.equal(csv.status(), 200);
  assert.match(csv.headers()["content-type"], /^text\/csv/);
  const lines = (await csv.text()).trim().split(/\r?\n/);
  assert.equal(lines.length, 3, "a header and the two runs");
  assert.ok(lines[1].includes("practice") && lines[2].includes("trial"), "the practice run, then the trial");
  noErrors(watch, "the pilot's page");
});

test("dispose() stops a console: its link, its drawing loops and its listeners", async () => {
  const { page } = pages.find((p) => p.what === "observer");
  const probe = () => page.evaluate(() => {
    const g = window.gpaConsole;
    return { renders: g.scene.renders, received: g.fpv.received, open: g.client().open, mode: g.state.cameraMode };
  });
  const live = await probe();
  assert.ok(live.open, "the observer's link is up before");
  await page.evaluate(() => window.gpaConsole.dispose());
  await page.waitForTimeout(300);  // the socket's closing handshake
  const stopped = await probe();
  await page.keyboard.press("c");
  await page.waitForTimeout(1500);
  const later = await probe();
  assert.equal(stopped.open, false, "the link is closed");
  assert.equal(later.open, false, "and not reopened");
  assert.equal(later.received, stopped.received, "no frame arrives after it");
  assert.equal(later.renders, stopped.renders, "the 3D view no longer draws");
  assert.equal(later.mode, live.mode, "the keys no longer reach it");
});

test("with an eye tracker: the pilot starts and stops Pupil Capture's calibration, validates it on the video and reads its accuracy", async () => {
  // The Pupil Capture stand-in of the oracle tests is the eye; it looks 0.01 of the panel's width
  // to the right of each target the console shows (window.gpaConsole.state.validationTarget).
  const capture = await startCapture();
  const tracked = await startServer({ token: "eye-token", logName: "gpa-server-pupil.log",
                                      extra: ["--gaze", `pupil:tcp://127.0.0.1:${capture.remotePort}?surface=fpv`] });
  const { page, watch } = await openPage(browser, `${tracked.url}/?token=eye-token`);
  try {
    await until("the validation button", () => page.$eval("#btn-validate", (b) => !b.hidden), 15000);
    assert.match(await page.$eval("#gaze-source", (e) => e.textContent), /^gaze: pupil \(eye tracker, connected\)$/);
    assert.equal(await page.$eval("#validation-result", (e) => e.textContent), "not validated");
    // Pupil Capture's own calibration, through Pupil Remote: the stand-in is told "C", then "c".
    await page.click("#btn-tracker-calibrate");
    await until("the calibration to start", async () => capture.calibrating &&
      (await page.$eval("#btn-tracker-calibrate", (b) => b.textContent)) === "Stop Pupil Capture's calibration", 10000);
    await page.click("#btn-tracker-calibrate");
    await until("the calibration to stop", async () => !capture.calibrating &&
      (await page.$eval("#btn-tracker-calibrate", (b) => b.textContent)) === "Calibrate in Pupil Capture", 10000);
    assert.deepEqual(capture.requests.filter((r) => r === "C" || r === "c"), ["C", "c"], "Pupil Remote was told C, then c");
    let looking = true;
    const shown = new Set();
    const eye = (async () => {
      while (looking) {
        const t = await page.evaluate(() => window.gpaConsole.state.validationTarget).catch(() => null);
        capture.look = t ? { x: t.u + 0.01, y: 1 - t.v } : null;
        if (t) shown.add(t.index);
        await new Promise((r) => setTimeout(r, 20));
      }
    })();
    await page.click("#btn-validate");
    await until("the fifth target", () => page.evaluate(() => window.gpaConsole.state.validationTarget?.index === 4), 15000);
    await shot(page, "09-eye-tracker-validation");
    const text = await until("the validation's result", async () => {
      const t = await page.$eval("#validation-result", (e) => e.textContent);
      return t.startsWith("validated: ") ? t : null;
    }, 30000, 200);
    looking = false;
    await eye;
    assert.equal(shown.size, 9, `the console showed ${shown.size} of the nine targets`);
    // The truth: the mean angle of the offsets, from the FPV calibration's K (pixel centres).
    const k = await page.evaluate(() => window.gpaConsole.fpv.calibration);
    let truth = 0;
    for (const v of [0.1, 0.5, 0.9]) {
      for (const u of [0.1, 0.5, 0.9]) truth += rayAngleDeg(k, pixelOf(k, u, v), pixelOf(k, u + 0.01, v)) / 9;
    }
    const m = text.match(/^validated: accuracy (\d+\.\d+)° · precision (\d+\.\d+)° · 9 of 9 targets$/);
    assert.ok(m, `the result line: ${text}`);
    assert.ok(Math.abs(Number(m[1]) - truth) < 0.02, `accuracy ${m[1]}°, the offsets' mean angle ${truth.toFixed(3)}°`);
    assert.equal(Number(m[2]), 0, "a steady eye: precision 0");
    await until("the badge's accuracy", async () =>
      (await page.$eval("#gaze-source", (e) => e.textContent)) === `gaze: pupil (eye tracker, connected, ${Number(m[1]).toFixed(1)}°)`, 10000);
    console.log(`eye tracker validation: ${text} (truth ${truth.toFixed(3)}°)`);
    noErrors(watch, "the eye tracker pilot's page");
  } finally {
    await page.close();
    assert.equal(await tracked.stop(), 0, "the eye tracker's gpa-server exits cleanly");
    await capture.close();
  }
});

test("every page stayed free of errors and off-machine requests", () => {
  for (const { watch, what } of pages) noErrors(watch, what);
});
