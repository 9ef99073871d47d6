// The flight controller's panel in a real browser (label browser): gpa-autopilot (the simulator as
// a PX4-like autopilot, MAVLink 2 on an ephemeral loopback UDP port, driven through its standard
// input) flown by gpa-server --vehicle mavlink:udpout://..., and the console in Debian's Chromium.
// In order, as a pilot would: the panel shows the disarmed PX4 in POSCTL; an observer's buttons
// are disabled; a confirmation not given is not sent; the pilot arms (the autopilot itself reports
// armed) and switches to OFFBOARD (the planner steers); a safety pilot's takeover (POSCTL) and a
// cut link each raise their banner within 3 s; a command over the cut link fails with the server's
// reason in the result line. Last, an ArduPilot-like autopilot: Guided in place of Offboard.
// Screenshots go to $GPA_ARTIFACTS.

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import fs from "node:fs";
import path from "node:path";
import { startServer, launchBrowser, openPage, until, shot, artifacts, required } from "./harness.mjs";

const BANNER_MS = 3000;  // the banners' deadline after the autopilot's change
let autopilot, server, browser, pilot, observer;

// gpa-autopilot on 127.0.0.1, port 0; resolves once it prints its port. command(line) writes to its
// standard input; status() asks for its JSON status line; stop() quits it (SIGKILL after 5 s).
async function startAutopilot({ extra = [], logName = "gpa-autopilot.log" } = {}) {
  const proc = spawn(required("GPA_AUTOPILOT"), ["--mavlink", "udpin://127.0.0.1:0", "--scenario", "racing", ...extra],
    { stdio: ["pipe", "pipe", "pipe"] });
  const log = fs.createWriteStream(path.join(artifacts, logName));
  proc.stderr.pipe(log);
  const lines = [];
  const waiters = [];
  let partial = "";
  proc.stdout.on("data", (d) => {
    log.write(d);
    partial += d;
    const parts = partial.split("\n");
    partial = parts.pop();
    for (const line of parts) {
      lines.push(line);
      const i = waiters.findIndex((w) => w.match(line));
      if (i >= 0) waiters.splice(i, 1)[0].resolve(line);
    }
  });
  const exited = new Promise((r) => proc.on("exit", (code, signal) => r(code ?? signal)));
  const nextLine = (what, match, timeoutMs) => new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`gpa-autopilot: no ${what} within ${timeoutMs / 1000} s: ${lines.join(" | ")}`)), timeoutMs);
    waiters.push({ match, resolve: (line) => { clearTimeout(timer); resolve(line); } });
    exited.then((code) => reject(new Error(`gpa-autopilot exited (${code}): ${lines.join(" | ")}`)));
  });
  const portLine = lines.find((l) => /^mavlink port \d+$/.test(l)) ?? await nextLine("port", (l) => /^mavlink port \d+$/.test(l), 15000);
  const command = (line) => proc.stdin.write(`${line}\n`);
  return {
    port: Number(portLine.match(/\d+$/)[0]),
    lines,
    command,
    async status() {
      const reply = nextLine("status", (l) => l.startsWith("{"), 5000);
      command("status");
      return JSON.parse(await reply);
    },
    async stop() {
      if (proc.exitCode !== null || proc.signalCode !== null) return exited;
      command("quit");
      const timer = setTimeout(() => proc.kill("SIGKILL"), 5000);
      const code = await exited;
      clearTimeout(timer);
      return code;
    },
  };
}

before(async () => {
  autopilot = await startAutopilot();
  server = await startServer({ token: "fc-token", logName: "gpa-server-flight-controller.log",
                               extra: ["--vehicle", `mavlink:udpout://127.0.0.1:${autopilot.port}`] });
  browser = await launchBrowser();
});

after(async () => {
  if (browser) await browser.close();
  if (server) assert.equal(await server.stop(), 0, "gpa-server exits cleanly on SIGTERM");
  if (autopilot) assert.equal(await autopilot.stop(), 0, "gpa-autopilot quits cleanly");
  console.log(`screenshots and the logs: ${artifacts}`);
});

const text = (page, sel) => page.$eval(sel, (e) => e.textContent);
const visible = (page, sel) => page.$eval(sel, (e) => e.checkVisibility());
const banner = (page) => page.$eval("#banner", (e) => (e.hidden ? "" : e.textContent));
// The panel's readings the test looks at, in one evaluation.
const panel = (page) => page.evaluate(() => {
  const t = (id) => document.getElementById(id).textContent;
  const c = (id) => document.getElementById(id).className;
  return { shown: document.getElementById("fc-panel").checkVisibility(), autopilot: t("fc-autopilot"), link: t("fc-link"),
           armed: t("fc-armed"), mode: t("fc-mode"), modeClass: c("fc-mode"), steer: t("fc-steer"), landed: t("fc-landed"),
           result: t("fc-result"), resultClass: c("fc-result") };
});

function noErrors(watch, what) {
  assert.deepEqual(watch.errors, [], `${what}: no console or page error`);
  assert.deepEqual(watch.offMachine, [], `${what}: no request off the machine`);
}

// Clicks a command's button and confirms it; resolves with the result line once answered.
async function confirmed(page, name, question) {
  await page.click(`[data-fc-command=${name}]`);
  assert.ok(await visible(page, "#fc-confirm"), `${name}: the confirmation shows`);
  assert.ok(!(await visible(page, "#fc-commands")), `${name}: in place of the buttons`);
  assert.match(await text(page, "#fc-question"), question);
  await page.click("#fc-confirm-yes");
  return until(`${name}'s answer`, async () => {
    const p = await panel(page);
    return p.resultClass === "ok" || p.resultClass === "bad" ? p : null;
  }, 15000);
}

test("the panel shows the autopilot: PX4, disarmed, POSCTL, its link up; no banner", async () => {
  pilot = await openPage(browser, `${server.url}/?token=${server.token}`);
  await until("the pilot role", async () => (await text(pilot.page, "#role")) === "pilot", 15000);
  const p = await until("the panel with PX4's telemetry", async () => {
    const q = await panel(pilot.page);
    return q.shown && q.autopilot.startsWith("PX4") && q.link === "LINK OK" ? q : null;
  }, 20000);
  assert.equal(p.armed, "DISARMED");
  assert.equal(p.mode, "POSCTL");
  assert.ok(!p.modeClass.includes("ours"), "POSCTL is not our mode");
  assert.equal(p.steer, "planner does not steer");
  assert.equal(p.landed, "on ground");
  assert.match(await text(pilot.page, "#fc-transport"), new RegExp(`127\\.0\\.0\\.1:${autopilot.port}`), "the transport names the autopilot's port");
  assert.equal(await banner(pilot.page), "", "no banner");
  await until("the HUD's mode to say why the planner does not steer", async () =>
    (await text(pilot.page, "#mode")) === "hover (the flight controller is disarmed: the planner does not steer)", 5000);
  const offered = await pilot.page.$$eval("[data-fc-command]", (bs) => bs.filter((b) => b.checkVisibility()).map((b) => [b.textContent, b.disabled]));
  assert.deepEqual(offered, [["Arm", false], ["Disarm", false], ["Offboard", false], ["Hold", false], ["Land", false]],
    "PX4: Offboard, not Guided; all enabled for the pilot");
  const status = await pilot.page.evaluate(() => window.gpaConsole.client().call("status"));
  assert.equal(status.vehicle.source, "mavlink", "the status service's vehicle");
  assert.equal(status.vehicle.autopilot, "PX4");
  await shot(pilot.page, "fc01-pilot-disarmed");
});

test("an observer sees the panel with its buttons disabled, and why", async () => {
  observer = await openPage(browser, `${server.url}/`);
  await until("the observer's panel", async () => (await panel(observer.page)).armed === "DISARMED", 20000);
  const buttons = await observer.page.$$eval("[data-fc-command]", (bs) => bs.filter((b) => b.checkVisibility()).map((b) => ({ disabled: b.disabled, title: b.title })));
  assert.equal(buttons.length, 5);
  for (const b of buttons) {
    assert.ok(b.disabled, "disabled for an observer");
    assert.equal(b.title, "only the pilot commands the flight controller: take the pilot role (P)");
  }
  await shot(observer.page, "fc02-observer");
});

test("a command not confirmed within 10 s, or cancelled, is not sent", async () => {
  const { page } = pilot;
  const received = (await autopilot.status()).commands_received;
  await page.click("[data-fc-command=hold]");
  assert.match(await text(page, "#fc-question"), /^Hold\?/);
  await until("the confirmation's time-out", async () => !(await visible(page, "#fc-confirm")), 12000, 200);
  assert.ok(await visible(page, "#fc-commands"), "the buttons are back");
  assert.equal(await text(page, "#fc-result"), "hold: not sent: no confirmation within 10 s");
  await page.click("[data-fc-command=land]");
  await page.click("#fc-confirm-no");
  assert.equal(await text(page, "#fc-result"), "land: cancelled, not sent");
  assert.equal((await autopilot.status()).commands_received, received, "the autopilot received no command");
});

test("the pilot arms after the confirmation: accepted, ARMED, and the autopilot is armed", async () => {
  const { page } = pilot;
  await page.click("[data-fc-command=arm]");
  await shot(page, "fc03-confirm-arm");
  await page.click("#fc-confirm-no");
  const p = await confirmed(page, "arm", /^Arm the drone\? The propellers will spin\.$/);
  assert.equal(p.resultClass, "ok", `arm: ${p.result}`);
  assert.match(p.result, /^arm: accepted$/);
  await until("ARMED in the panel", async () => (await panel(page)).armed === "ARMED", 5000);
  assert.equal((await autopilot.status()).armed, true, "the autopilot reports armed");
  await until("ARMED in the observer's panel", async () => (await panel(observer.page)).armed === "ARMED", 5000);
});

test("the pilot switches to OFFBOARD: the planner steers", async () => {
  const { page } = pilot;
  const p = await confirmed(page, "offboard", /^Switch to OFFBOARD\?/);
  assert.equal(p.resultClass, "ok", `offboard: ${p.result}`);
  assert.match(p.result, /^offboard: accepted$/);
  const q = await until("OFFBOARD and the planner steering", async () => {
    const r = await panel(page);
    return r.mode === "OFFBOARD" && r.steer === "planner steers" ? r : null;
  }, 5000);
  assert.ok(q.modeClass.includes("ours"), "OFFBOARD is highlighted as our mode");
  assert.equal((await autopilot.status()).mode, "OFFBOARD", "the autopilot is in OFFBOARD");
  assert.equal(await banner(page), "");
  console.log(`OFFBOARD: the HUD's mode: ${await text(page, "#mode")}`);
  await shot(page, "fc04-offboard-steering");
});

test("a safety pilot's takeover: the banner says the flight controller left OFFBOARD within 3 s", async () => {
  const { page } = pilot;
  const t0 = Date.now();
  autopilot.command("takeover");
  const text0 = await until("the LEFT OFFBOARD banner", async () => {
    const b = await banner(page);
    return b.startsWith("FLIGHT CONTROLLER LEFT OFFBOARD") ? b : null;
  }, BANNER_MS, 50);
  console.log(`takeover: the banner after ${Date.now() - t0} ms: ${text0}`);
  assert.equal(text0, "FLIGHT CONTROLLER LEFT OFFBOARD: now POSCTL — the safety pilot or a failsafe has control; the planner does not steer");
  const p = await panel(page);
  assert.equal(p.mode, "POSCTL");
  assert.equal(p.steer, "planner does not steer");
  assert.equal(p.armed, "ARMED");
  await until("the HUD's mode to say why", async () =>
    (await text(page, "#mode")) === "hover (the flight controller is in POSCTL, not OFFBOARD: the planner does not steer)", 5000);
  await until("the observer's banner", async () => (await banner(observer.page)).startsWith("FLIGHT CONTROLLER LEFT OFFBOARD"), BANNER_MS);
  await shot(page, "fc05-left-offboard");
});

test("a cut link: the banner says LINK LOST within 3 s; a command then fails with the reason", async () => {
  const { page } = pilot;
  const t0 = Date.now();
  autopilot.command("cut");
  const text0 = await until("the LINK LOST banner", async () => {
    const b = await banner(page);
    return b.startsWith("FLIGHT CONTROLLER LINK LOST") ? b : null;
  }, BANNER_MS, 50);
  console.log(`cut: the banner after ${Date.now() - t0} ms: ${text0}`);
  assert.match(text0, /^FLIGHT CONTROLLER LINK LOST: no telemetry for \d+\.\d s; the planner stops steering$/);
  assert.equal((await panel(page)).link, "LINK LOST");
  await until("the HUD's mode to say why", async () =>
    (await text(page, "#mode")) === "hover (LINK LOST: no telemetry from the flight controller)", 5000);
  await shot(page, "fc06-link-lost");
  const p = await confirmed(page, "hold", /^Hold\?/);
  assert.equal(p.resultClass, "bad", `hold over a cut link: ${p.result}`);
  console.log(`hold over the cut link: ${p.result}`);
  assert.match(p.result, /^hold: no COMMAND_ACK in \d+ attempts$/, "the server's reason, naming the command once");
  await shot(page, "fc07-command-failed");
  autopilot.command("restore");
  await until("the link back", async () => (await panel(page)).link === "LINK OK", 5000);
  // The banner follows the panel by up to a status message: waited for, as the cut's was.
  await until("the left-OFFBOARD banner again (still armed in POSCTL)", async () =>
    (await banner(page)).startsWith("FLIGHT CONTROLLER LEFT OFFBOARD"), BANNER_MS);
});

test("an ArduPilot: Guided in place of Offboard, and GUIDED is the mode the planner steers in", async () => {
  const ardupilot = await startAutopilot({ extra: ["--autopilot", "ardupilot"], logName: "gpa-autopilot-ardupilot.log" });
  let second = null, page = null;
  try {
    second = await startServer({ token: "ap-token", logName: "gpa-server-ardupilot.log",
                                 extra: ["--vehicle", `mavlink:udpout://127.0.0.1:${ardupilot.port}`] });
    const opened = await openPage(browser, `${second.url}/?token=ap-token`);
    page = opened.page;
    await until("the pilot role", async () => (await text(page, "#role")) === "pilot", 15000);
    const p = await until("the panel with ArduPilot's telemetry", async () => {
      const q = await panel(page);
      return q.shown && q.autopilot.startsWith("ArduPilot") && q.link === "LINK OK" && q.mode !== "no mode yet" ? q : null;
    }, 20000);
    assert.equal(p.armed, "DISARMED");
    const offered = await page.$$eval("[data-fc-command]", (bs) => bs.filter((b) => b.checkVisibility()).map((b) => b.textContent));
    assert.deepEqual(offered, ["Arm", "Disarm", "Guided", "Hold", "Land"]);
    assert.equal((await confirmed(page, "arm", /^Arm the drone\?/)).result, "arm: accepted");
    const g = await confirmed(page, "guided", /^Switch to GUIDED\? The planner steers the drone\.$/);
    assert.equal(g.result, "guided: accepted");
    const q = await until("GUIDED and the planner steering", async () => {
      const r = await panel(page);
      return r.mode === "GUIDED" && r.steer === "planner steers" ? r : null;
    }, 5000);
    assert.ok(q.modeClass.includes("ours"), "GUIDED is highlighted as our mode");
    assert.equal((await ardupilot.status()).mode, "GUIDED", "the autopilot is in GUIDED");
    await shot(page, "fc08-ardupilot-guided");
    noErrors(opened.watch, "the ArduPilot pilot's page");
  } finally {
    if (page) await page.close();
    if (second) assert.equal(await second.stop(), 0, "the second gpa-server exits cleanly");
    assert.equal(await ardupilot.stop(), 0, "the ArduPilot-like gpa-autopilot quits cleanly");
  }
});

test("the pages stayed free of errors and off-machine requests", () => {
  noErrors(pilot.watch, "the pilot's page");
  noErrors(observer.watch, "the observer's page");
});
