// The replay's pure decisions (web/js/replay.js): the timeline's text, the banner of a paused,
// playing and ended replay (never an alert, and it takes the place of the stale-data banner: a
// paused recording sends no state), and the HUD's frame age of a replay.

import { test } from "node:test";
import assert from "node:assert/strict";
import { replayBanner, replayTimeText, SPEEDS } from "../../web/js/replay.js";
import { bannerState } from "../../web/js/link_health.js";
import { hudFields } from "../../web/js/hud.js";

const status = (over = {}) => ({
  file: "20261224-051530-racing-flight0.mcap", playing: false, ended: false, speed: 1,
  position_s: 12.345, duration_s: 50.5, note: "", ...over,
});

test("replayTimeText: position and length to a tenth of a second", () => {
  assert.equal(replayTimeText(status()), "12.3 s / 50.5 s");
  assert.equal(replayTimeText(status({ position_s: 0, duration_s: 7.74 })), "0.0 s / 7.7 s");
});

test("replayBanner: paused, playing at its speed, ended, and a recording cut short", () => {
  assert.equal(replayBanner(status()), "REPLAY PAUSED: 20261224-051530-racing-flight0.mcap, 12.3 of 50.5 s; nothing flies");
  assert.match(replayBanner(status({ playing: true, speed: 4 })), /^REPLAY PLAYING at 4x: /);
  assert.match(replayBanner(status({ ended: true, position_s: 50.5 })), /^REPLAY ENDED: .*50\.5 of 50\.5 s/);
  assert.match(replayBanner(status({ note: "the recording ends early: byte 123: cut short" })),
               /nothing flies — the recording ends early: byte 123: cut short$/);
  assert.deepEqual(SPEEDS, [0.25, 0.5, 1, 2, 4]);
});

test("bannerState: a replay's banner is no alert and replaces stale data, but not a lost link", () => {
  const vehicle = { run_state: "running" };
  const paused = bannerState({ open: true, vehicle, ageMs: 60000, replay: status() });
  assert.deepEqual(paused, { text: replayBanner(status()), alert: false });
  assert.equal(bannerState({ open: false, vehicle, ageMs: 0, replay: status() }).text, "LINK LOST: reconnecting…");
  assert.match(bannerState({ open: true, vehicle, ageMs: 60000 }).text, /^STALE DATA/);  // live: the alert
});

test("the HUD's frame age: recorded in a replay, measured live", () => {
  const s = { frameStampNs: 1000000000n, clockOffsetMs: 0, replay: status() };
  assert.equal(hudFields(s, new Set(["frameStampNs"]), 5000).age, "recorded");
  assert.match(hudFields({ ...s, replay: null }, new Set(["frameStampNs"]), 5000).age, /^\d+ ms$/);
});
