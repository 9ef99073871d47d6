// A recorded flight replayed in the console (label browser): a gpa-server runs racing for a few
// seconds with a pilot's throttle (no gaze: the drone hovers) and records it; a second one serves
// the recording (--replay FILE --replay-paused) to the console in Debian's Chromium. In order, as
// someone reviewing a flight would: the timeline shows, the banner says it is a paused replay and
// nothing flies, the pilot's and session's controls are gone; the slider seeks and the HUD, the
// FPV frame and the 3D view show the flight as it stood there (their times within a state period
// of the position); play at 4x runs the position on to the end; the speed select sets the speed.
// Screenshots go to $GPA_ARTIFACTS.

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { startServer, launchBrowser, openPage, until, shot } from "./harness.mjs";

const RECORD_S = 6;
let recordDir, replayServer, browser, viewer;

before(async () => {
  recordDir = fs.mkdtempSync(path.join(os.tmpdir(), "gpa-browser-replay-"));
  // The flight to replay: recorded from its start until the server stops.
  const flying = await startServer({ token: "rec-token", logName: "gpa-server-recorded.log",
                                     extra: ["--record-dir", recordDir] });
  browser = await launchBrowser();
  const pilot = await openPage(browser, `${flying.url}/?token=${flying.token}`);
  await until("the pilot's console", () => pilot.page.evaluate(() => window.gpaConsole?.state.pilot === true), 15000);
  for (let i = 0; i < 12; ++i) await pilot.page.keyboard.press("w");  // throttle up
  await new Promise((r) => setTimeout(r, RECORD_S * 1000));
  await pilot.page.close();
  await flying.stop();
  const files = fs.readdirSync(recordDir).filter((f) => f.endsWith(".mcap"));
  assert.equal(files.length, 1, `one recording (${files.join(", ")})`);
  replayServer = await startServer({ logName: "gpa-server-replay.log",
                                     extra: ["--replay", path.join(recordDir, files[0]), "--replay-paused"] });
  viewer = await openPage(browser, `${replayServer.url}/`);
});

after(async () => {
  await browser?.close();
  await replayServer?.stop();
  if (recordDir) fs.rmSync(recordDir, { recursive: true, force: true });
});

const state = (page) => page.evaluate(() => {
  const s = window.gpaConsole.state;
  return { replay: s.replay, t: s.vehicle?.t ?? null, frameNs: s.frameStampNs === null ? null : String(s.frameStampNs),
           banner: s.bannerText };
});

test("the replay shows as a paused recording, with its timeline and without the pilot's controls", async () => {
  const { page, watch } = viewer;
  await until("the replay's status", async () => (await state(page)).replay, 10000);
  assert.ok(await page.$eval("#replay-bar", (e) => !e.hidden), "the timeline shows");
  const s = await state(page);
  assert.match(s.banner, /^REPLAY PAUSED: .*\.mcap, 0\.0 of \d+\.\d s; nothing flies/, s.banner);
  assert.ok(s.replay.duration_s > RECORD_S - 1.5, `the recording's length: ${s.replay.duration_s} s`);
  for (const id of ["#take-pilot", "#btn-start", "#btn-stop", "#btn-reset"]) {
    assert.ok(!(await page.$eval(id, (e) => e.checkVisibility())), `${id} is hidden in a replay`);
  }
  assert.deepEqual(watch.errors, [], "no page errors");
  assert.deepEqual(watch.offMachine, [], "nothing off the machine");
  await shot(page, "replay-01-paused");
});

test("the timeline seeks: the HUD, the FPV frame and the 3D view follow", async () => {
  const { page } = viewer;
  const { replay } = await state(page);
  for (const fraction of [0.7, 0.3]) {
    const target = Math.round(replay.duration_s * fraction * 100) / 100;
    await page.$eval("#replay-position", (el, v) => {
      el.value = String(v);
      el.dispatchEvent(new Event("input"));
      el.dispatchEvent(new Event("change"));
    }, target);
    const start = BigInt(replay.start_ns);
    const at = await until(`the views at ${target} s`, async () => {
      const s = await state(page);
      const frameS = s.frameNs === null ? null : Number(BigInt(s.frameNs) - start) / 1e9;
      return Math.abs(s.replay.position_s - target) < 1e-3 && s.t !== null && frameS !== null &&
             Math.abs(frameS - target) < 0.1 ? { ...s, frameS } : null;
    }, 5000);
    assert.ok(!at.replay.playing, "still paused after the seek");
    assert.match(await page.$eval("#replay-time", (e) => e.textContent), new RegExp(`^${target.toFixed(1)} s / `));
    // The state's own clock (simulation time since the flight began) runs with the recording's.
    console.log(`seek to ${target} s: state t ${at.t} s, frame at ${at.frameS.toFixed(3)} s`);
    const view = await page.evaluate(() => {
      const d = window.gpaConsole.scene.drone;
      return { visible: d.visible, at: [d.position.x, d.position.y, d.position.z], p: window.gpaConsole.state.vehicle.p };
    });
    assert.ok(view.visible, "the 3D view shows the drone");
    const off = Math.hypot(view.at[0] - view.p.x, view.at[1] - view.p.y, view.at[2] - view.p.z);
    assert.ok(off < 0.05, `the 3D drone stands where the state says (${off.toFixed(3)} m apart)`);
    await shot(page, `replay-02-seek-${Math.round(fraction * 100)}`);
  }
});

test("play at 4x runs on to the end, and the speed select sets the speed", async () => {
  const { page } = viewer;
  await page.selectOption("#replay-speed", "4");
  await until("speed 4x", async () => (await state(page)).replay.speed === 4, 3000);
  const from = (await state(page)).replay.position_s;
  await page.click("#replay-play");
  await until("playing", async () => (await state(page)).replay.playing, 3000);
  assert.equal(await page.$eval("#replay-play", (e) => e.textContent), "Pause");
  const ended = await until("the end, told by the banner", async () => {
    const s = await state(page);
    return s.replay.ended && /^REPLAY ENDED/.test(s.banner) ? s : null;
  }, 10000, 100);
  assert.ok(ended.replay.position_s > from, "the position ran on");
  assert.equal(await page.$eval("#replay-play", (e) => e.textContent), "Play");
  await shot(page, "replay-03-ended");
});
