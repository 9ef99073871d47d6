// The browser tests' harness: gpa-server on an ephemeral loopback port (its own results and
// snapshot folders), Debian's /usr/bin/chromium driven by playwright-core with the flags below and
// a fresh profile (never a downloaded browser), a page that records every console
// error, page error and request, and aborts (and records) any request off the machine.

import { spawn } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { chromium } from "playwright-core";

export const CHROMIUM = process.env.GPA_CHROMIUM ?? "/usr/bin/chromium";
export const CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync"];

export function required(name) {
  const v = process.env[name];
  if (!v) throw new Error(`${name} is not set (ctest sets it: see tests/browser/CMakeLists.txt)`);
  return v;
}

export const artifacts = process.env.GPA_ARTIFACTS ?? fs.mkdtempSync(path.join(os.tmpdir(), "gpa-browser-artifacts-"));
fs.mkdirSync(artifacts, { recursive: true });

// Starts gpa-server; resolves once it prints its address.
export async function startServer({ token = "browser-test-token", extra = [], logName = "gpa-server.log" } = {}) {
  const server = required("GPA_SERVER");
  const webRoot = required("GPA_WEB_ROOT");
  const data = fs.mkdtempSync(path.join(os.tmpdir(), "gpa-browser-server-"));
  const args = ["--port", "0", "--bind", "127.0.0.1", "--pilot-token", token, "--web-root", webRoot,
    "--results-dir", path.join(data, "results"), "--snapshot-dir", path.join(data, "snapshots"), ...extra];
  const proc = spawn(server, args, { stdio: ["ignore", "pipe", "pipe"] });
  const log = fs.createWriteStream(path.join(artifacts, logName));
  proc.stderr.pipe(log);
  const url = await new Promise((resolve, reject) => {
    let out = "";
    const timer = setTimeout(() => reject(new Error(`gpa-server did not print its address within 30 s: ${out}`)), 30000);
    proc.stdout.on("data", (d) => {
      out += d;
      const m = out.match(/listening on (http:\/\/127\.0\.0\.1:\d+)/);
      if (m) {
        clearTimeout(timer);
        resolve(m[1]);
      }
    });
    proc.on("exit", (code) => reject(new Error(`gpa-server exited (${code}) before listening: ${out}`)));
  });
  return {
    url,
    token,
    data,
    async stop() {
      if (proc.exitCode !== null) return proc.exitCode;
      const exited = new Promise((r) => proc.on("exit", (code) => r(code)));
      proc.kill("SIGTERM");
      const code = await exited;
      fs.rmSync(data, { recursive: true, force: true });  // results, snapshots, recordings
      return code;
    },
  };
}

// extraArgs: more Chromium flags (e.g. the fake camera's).
export async function launchBrowser({ extraArgs = [] } = {}) {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), "gpa-chromium-profile-"));
  return chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: [...CHROMIUM_FLAGS, ...extraArgs],
    viewport: { width: 1280, height: 720 },
  });
}

const local = (u) => {
  const { protocol, hostname } = new URL(u);
  return protocol === "data:" || protocol === "blob:" || hostname === "127.0.0.1" || hostname === "localhost";
};

// A page with its watchers: errors (console errors and uncaught exceptions), offMachine (URLs of
// requests that would have left the machine: aborted), requests (all of them).
export async function openPage(context, url) {
  const page = await context.newPage();
  const watch = { errors: [], offMachine: [], requests: [], sockets: [] };
  page.on("console", (m) => {
    if (m.type() === "error") watch.errors.push(`console error: ${m.text()}`);
  });
  page.on("pageerror", (e) => watch.errors.push(`page error: ${e.message}`));
  page.on("websocket", (ws) => {
    watch.sockets.push(ws.url());
    if (!local(ws.url())) watch.offMachine.push(ws.url());
  });
  await page.route("**/*", (route) => {
    const u = route.request().url();
    watch.requests.push(u);
    if (local(u)) return route.continue();
    watch.offMachine.push(u);
    return route.abort("blockedbyclient");
  });
  await page.goto(url);
  return { page, watch };
}

export async function until(what, fn, timeoutMs, intervalMs = 100) {
  const t0 = Date.now();
  let last;
  for (;;) {
    last = await fn();
    if (last) return last;
    if (Date.now() - t0 > timeoutMs) throw new Error(`timed out after ${timeoutMs / 1000} s waiting for ${what}`);
    await new Promise((r) => setTimeout(r, intervalMs));
  }
}

export async function shot(page, name, options = {}) {
  const file = path.join(artifacts, `${name}.png`);
  await page.screenshot({ path: file, ...options });
  return file;
}

// A trainee with the mouse as the eye tracker: holds the button down on the FPV and keeps the
// pointer on the console's marker of the next course element (or its arrow on the image's edge
// when it is out of view), as a person looks at the ring they mean to fly through. Ten looks a
// second. stop() releases the button.
export async function lookAtNextElement(page) {
  const canvas = await page.$("#fpv");
  const toPage = async (x, y) => {
    const box = await canvas.boundingBox();
    const size = await page.evaluate(() => ({ w: document.getElementById("fpv").width, h: document.getElementById("fpv").height }));
    return { x: box.x + (x / size.w) * box.width, y: box.y + (y / size.h) * box.height };
  };
  const centre = await toPage(320, 240);
  await page.mouse.move(centre.x, centre.y);
  await page.mouse.down();
  let running = true;
  const looks = { total: 0, inView: 0 };
  const loop = (async () => {
    while (running) {
      const m = await page.evaluate(() => window.gpaConsole.fpv.nextMarker).catch(() => null);
      if (m) {
        const p = await toPage(m.x, m.y);
        await page.mouse.move(p.x, p.y);
        looks.total += 1;
        if (m.inView) looks.inView += 1;
      }
      await new Promise((r) => setTimeout(r, 50));
    }
  })();
  return {
    looks,
    async stop() {
      running = false;
      await loop;
      await page.mouse.up();
    },
  };
}
