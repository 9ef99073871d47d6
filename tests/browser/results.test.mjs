// The experiments page (web/results.html) in Debian's Chromium (label browser), on what gpa-eval
// writes: two smoke runs of `gpa-eval experiment` (speed: paired arms, ours against the B-spline
// baseline; racing: gaze against RC; two seeds, trials cut at 4 s) into the folder gpa-server
// serves (--experiments-dir). As a researcher would read it: the console's header links the page;
// the page lists both runs, newest first and chosen; its table has a column per arm with the
// 95 % intervals, the difference of the two, and the paper's result, a row per
// metric of data.json; every plot loads; choosing the other run shows it. Screenshots go to
// $GPA_ARTIFACTS.

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { startServer, launchBrowser, openPage, until, shot, required } from "./harness.mjs";

let dir, server, browser, viewer;
const data = {};

before(async () => {
  dir = fs.mkdtempSync(path.join(os.tmpdir(), "gpa-browser-experiments-"));
  for (const name of ["speed", "racing"]) {  // racing written last: the newest
    execFileSync(required("GPA_EVAL"), ["experiment", name, "--seeds", "2", "--time-limit", "4", "--jobs", "2", "--quiet",
                                         "--out", path.join(dir, `${name}-smoke`)], { stdio: "ignore", timeout: 120000 });
    data[name] = JSON.parse(fs.readFileSync(path.join(dir, `${name}-smoke`, "data.json"), "utf8"));
    await new Promise((r) => setTimeout(r, 20));
  }
  server = await startServer({ logName: "gpa-server-experiments.log", extra: ["--experiments-dir", dir] });
  browser = await launchBrowser();
});

after(async () => {
  await browser?.close();
  await server?.stop();
  if (dir) fs.rmSync(dir, { recursive: true, force: true });
});

// A mean as the page prints it (three significant digits; none: a dash), written here again.
const shown = (x) => (x === null || x === undefined ? "–" : String(Number(x.toPrecision(3))));

const table = (page) => page.evaluate(() => ({
  head: [...document.querySelectorAll("#exp-metrics thead th")].map((th) => th.textContent),
  rows: [...document.querySelectorAll("#exp-metrics tbody tr")].map((tr) => [...tr.children].map((td) => td.textContent)),
  title: document.querySelector("#exp-title").textContent,
  budget: document.querySelector("#exp-budget").textContent,
  plots: [...document.querySelectorAll("#exp-plots img")].map((img) => ({ src: img.src, complete: img.complete, width: img.naturalWidth })),
}));

test("the console's header links the experiments page", async () => {
  const { page, watch } = await openPage(browser, `${server.url}/`);
  const href = await page.$eval("#experiments-link", (a) => a.getAttribute("href"));
  assert.equal(href, "results.html");
  assert.deepEqual(watch.errors, [], "no page errors");
  await page.close();
});

test("the page lists both runs and shows the newest: metrics with intervals, the paper, the plots", async () => {
  viewer = await openPage(browser, `${server.url}/results.html`);
  const { page, watch } = viewer;
  await until("the list", () => page.evaluate(() => window.gpaResults?.loaded && window.gpaResults.selected), 15000);
  const names = await page.$$eval("#experiment-list button", (bs) => bs.map((b) => b.dataset.name));
  assert.deepEqual(names, ["racing-smoke", "speed-smoke"]);
  const t = await until("the plots loaded", async () => {
    const x = await table(page);
    return x.plots.length > 0 && x.plots.every((p) => p.complete) ? x : null;
  }, 10000);
  const racing = data.racing;
  assert.equal(t.title, racing.title);
  // The difference: Welch's (gaze and the RC pilot are different operators, not paired by seed).
  assert.ok(racing.metrics.some((m) => m.difference), "racing has differences");
  assert.deepEqual(t.head, ["metric", ...racing.arms.map((a) => a.label), "difference", "paper"]);
  assert.equal(t.rows.length, racing.metrics.length);
  for (const [k, m] of racing.metrics.entries()) {
    assert.equal(t.rows[k][0], m.unit ? `${m.metric} (${m.unit})` : m.metric);
    assert.equal(t.rows[k].at(-1), m.paper);
    for (const [j, arm] of racing.arms.entries()) {
      const a = m.arms.find((x) => x.arm === arm.label);
      if (a === undefined) continue;
      assert.ok(t.rows[k][1 + j].startsWith(shown(a.mean)), `${m.metric}, ${arm.label}: ${t.rows[k][1 + j]}`);
      if (a.low !== undefined && a.low !== null) assert.match(t.rows[k][1 + j], /\[.+, .+\]$/);
    }
    if (m.difference) assert.ok(t.rows[k][3].startsWith(shown(m.difference.mean)), t.rows[k][3]);
  }
  assert.match(t.budget, /^Operator error budget \(every arm\): direction 1° wandering/);
  const svgs = fs.readdirSync(path.join(dir, "racing-smoke")).filter((f) => f.endsWith(".svg"));
  assert.equal(t.plots.length, svgs.length);
  for (const p of t.plots) assert.ok(p.width > 0, `${p.src} was drawn`);
  assert.deepEqual(watch.errors, [], "no page errors");
  assert.deepEqual(watch.offMachine, [], "nothing off the machine");
  await shot(page, "results-01-racing", { fullPage: true });
});

test("choosing the other run shows it", async () => {
  const { page, watch } = viewer;
  await page.click('#experiment-list button[data-name="speed-smoke"]');
  const t = await until("the speed run", async () => {
    const x = await table(page);
    return x.title === data.speed.title && x.plots.every((p) => p.complete) ? x : null;
  }, 10000);
  assert.equal(new URL(page.url()).hash, "#speed-smoke");
  assert.deepEqual(t.head, ["metric", ...data.speed.arms.map((a) => a.label), "difference", "paper"]);
  assert.equal(t.rows.length, data.speed.metrics.length);
  assert.ok(t.rows.some((r) => r[0] === "speed error (RMS) (m/s)"), JSON.stringify(t.rows));
  for (const p of t.plots) assert.ok(p.width > 0, `${p.src} was drawn`);
  assert.ok(t.plots.some((p) => p.src.endsWith("speed-speed.svg")), "the speed profiles");
  assert.equal(await page.$eval('#experiment-list button[data-name="speed-smoke"]', (b) => b.getAttribute("aria-current")), "true");
  assert.deepEqual(watch.errors, [], "no page errors");
  await shot(page, "results-02-speed", { fullPage: true });
});
