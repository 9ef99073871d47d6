// The harness of the oracle tests that drive a real gpa-server through Foxglove's own client
// library (@foxglove/ws-protocol over the npm `ws` client): the server process, connections that
// record what they hear, subscriptions, waiting with a deadline and a message that says what had
// arrived. Imported by oracle.mjs here and by ../pupil_capture/flight.mjs; its packages resolve
// from this folder's node_modules (npm ci --prefix tests/oracle/foxglove_ws).

import { spawn } from "node:child_process";
import { accessSync, constants, mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const HERE = dirname(fileURLToPath(import.meta.url));
export const TOKEN = "oracle-pilot-token";
export const SUBPROTOCOL = "foxglove.websocket.v1";

// ---------------------------------------------------------------------------------------------
// Dependencies: loaded dynamically so that a missing node_modules gives a message saying what to
// run, not a bare ERR_MODULE_NOT_FOUND stack.

export async function loadDependencies() {
  try {
    const protocol = await import("@foxglove/ws-protocol");
    const ws = await import("ws");
    // The package is CommonJS: its named exports live on the default export.
    const lib = protocol.default ?? protocol;
    return { FoxgloveClient: lib.FoxgloveClient, StatusLevel: lib.StatusLevel, BinaryOpcode: lib.BinaryOpcode,
             ServerCapability: lib.ServerCapability, WebSocket: ws.default ?? ws.WebSocket };
  } catch (e) {
    if (e?.code === "ERR_MODULE_NOT_FOUND") {
      console.error(`FAIL setup: the oracle's npm packages are not installed in ${HERE}/node_modules ` +
                    `(${e.message.split("\n")[0]}).\n` +
                    "Run: npm ci --prefix tests/oracle/foxglove_ws   (from the repository root)");
      process.exit(1);
    }
    throw e;
  }
}

export const { FoxgloveClient, StatusLevel, BinaryOpcode, ServerCapability, WebSocket } = await loadDependencies();

// ---------------------------------------------------------------------------------------------
// Small helpers.

export class CheckFailed extends Error {}

export function assert(condition, message) {
  if (!condition) throw new CheckFailed(message);
}

export const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));
export const now = () => performance.now();
export const json = (value) => JSON.stringify(value);
export const short = (text, n = 60) => json(text.length > n ? text.slice(0, n - 3) + "..." : text);
export const textDecoder = new TextDecoder("utf-8", { fatal: true });
export const encode = (value) => new TextEncoder().encode(JSON.stringify(value));

// Polls cond() every 10 ms until it returns a truthy value (which is returned) or timeoutMs
// passes; polling keeps each check's waiting in one readable place, whatever the event source.
// `what` may be a function, so that the message tells what had arrived by the timeout.
export async function until(cond, timeoutMs, what) {
  const end = now() + timeoutMs;
  for (;;) {
    const value = cond();
    if (value) return value;
    if (now() > end) throw new CheckFailed(`timed out after ${(timeoutMs / 1000).toFixed(1)} s waiting for ${typeof what === "function" ? what() : what}`);
    await sleep(10);
  }
}

// ---------------------------------------------------------------------------------------------
// The server process.

const LOG_TAIL_LINES = 40;
const STDOUT_HEAD_BYTES = 64 * 1024;  // enough for the "listening on" and "pilot token" lines

export function startServer(binary, extraArgs = []) {
  accessSync(binary, constants.X_OK);  // throws ENOENT / EACCES naming the path
  const webRoot = mkdtempSync(join(tmpdir(), "gpa-oracle-web-"));
  // Results and flight recordings in a folder of their own, removed by stopServer.
  const dataDir = mkdtempSync(join(tmpdir(), "gpa-oracle-data-"));
  const proc = spawn(binary, ["--port", "0", "--pilot-token", TOKEN, "--web-root", webRoot,
    "--results-dir", dataDir, ...extraArgs], { stdio: ["ignore", "pipe", "pipe"] });
  const server = { proc, webRoot, dataDir, log: [], stdout: "", stopping: false, exit: null };
  // The log's tail from both streams (gpa-server's spdlog lines go to stdout), for a failure.
  const keep = (chunk) => {
    server.log.push(...chunk.split("\n").filter(Boolean));
    server.log.splice(0, Math.max(0, server.log.length - LOG_TAIL_LINES));
  };
  proc.stderr.setEncoding("utf8");
  proc.stderr.on("data", keep);
  proc.stdout.setEncoding("utf8");
  proc.stdout.on("data", (chunk) => {
    keep(chunk);
    if (server.stdout.length < STDOUT_HEAD_BYTES) server.stdout += chunk;
  });
  server.exited = new Promise((resolve) => {
    proc.on("exit", (code, signal) => { server.exit = { code, signal }; resolve(server.exit); });
    proc.on("error", (error) => { server.exit = { code: null, signal: null, error }; resolve(server.exit); });
  });
  // Rejects if the server dies while the checks run (not once we asked it to stop).
  server.died = server.exited.then((e) => {
    if (!server.stopping) {
      throw new CheckFailed(`gpa-server exited unexpectedly (${describeExit(e)})`);
    }
    return new Promise(() => {});
  });
  return server;
}

export function describeExit(e) {
  if (e.error) return `could not run it: ${e.error.message}`;
  return e.signal ? `killed by ${e.signal}` : `exit code ${e.code}`;
}

// The server prints "listening on http://127.0.0.1:PORT" then "pilot token: T" on stdout.
export async function waitForListening(server) {
  const found = await Promise.race([
    until(() => {
      const port = server.stdout.match(/listening on http:\/\/127\.0\.0\.1:(\d+)/);
      const token = server.stdout.match(/pilot token: (\S+)/);
      return port && token ? { port: Number(port[1]), token: token[1] } : null;
    }, 15_000, 'gpa-server to print "listening on http://127.0.0.1:PORT" and "pilot token: ..."'),
    server.died,
  ]);
  assert(found.port > 0 && found.port < 65536, `port out of range: ${found.port}`);
  assert(found.token === TOKEN, `the server printed pilot token ${json(found.token)}, but was given ${json(TOKEN)}`);
  return found.port;
}

export async function stopServer(server, graceMs = 10_000) {
  server.stopping = true;
  const removeData = () => {
    rmSync(server.dataDir, { recursive: true, force: true });
    rmSync(server.webRoot, { recursive: true, force: true });
  };
  if (server.exit) {
    removeData();
    return server.exit;
  }
  server.proc.kill("SIGTERM");
  const timer = setTimeout(() => server.proc.kill("SIGKILL"), graceMs);
  const exit = await server.exited;
  clearTimeout(timer);
  removeData();
  return exit;
}

// ---------------------------------------------------------------------------------------------
// A connection: FoxgloveClient over a `ws` WebSocket, with what it heard recorded.

export function connect(port, { token } = {}) {
  const url = `ws://127.0.0.1:${port}/` + (token ? `?token=${encodeURIComponent(token)}` : "");
  const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  const conn = {
    name: token ? "pilot" : "observer", url, ws, client,
    open: false, closed: null, serverInfo: null, channels: new Map(), services: new Map(),
    statuses: [], errors: [], responses: [], failures: [], parameterValues: [], handlers: new Map(),
  };
  client.on("open", () => { conn.open = true; });
  client.on("close", (event) => { conn.closed = { code: event.code, reason: String(event.reason ?? "") }; });
  // The library emits `error` when it cannot parse a server frame (or the socket fails): each
  // one is a protocol deviation, so every check below asserts there were none.
  client.on("error", (error) => { conn.errors.push(error); });
  client.on("serverInfo", (info) => { conn.serverInfo = info; });
  client.on("advertise", (channels) => { for (const c of channels) conn.channels.set(c.topic, c); });
  client.on("advertiseServices", (services) => { for (const s of services) conn.services.set(s.name, s); });
  client.on("status", (status) => { conn.statuses.push({ ...status, at: now() }); });
  client.on("serviceCallResponse", (r) => { conn.responses.push(r); });
  client.on("serviceCallFailure", (f) => { conn.failures.push(f); });
  client.on("parameterValues", (p) => { conn.parameterValues.push(p); });
  client.on("message", (m) => { conn.handlers.get(m.subscriptionId)?.(m); });
  return conn;
}

export function assertHealthy(conn) {
  assert(conn.errors.length === 0,
         `the library reported ${conn.errors.length} error(s) on the ${conn.name} connection; ` +
         `first: ${conn.errors[0]?.message ?? conn.errors[0]}`);
  assert(!conn.closed, `the ${conn.name} connection closed (code ${conn.closed?.code} ${conn.closed?.reason})`);
}

// Waits for the handshake and the server's greeting (serverInfo, advertise, advertiseServices).
export async function ready(conn, expectedTopics) {
  await until(() => conn.open || conn.closed || conn.errors.length, 5000, `the ${conn.name} WebSocket to open`);
  assertHealthy(conn);
  assert(conn.ws.protocol === SUBPROTOCOL,
         `the server selected subprotocol ${json(conn.ws.protocol)}, expected ${json(SUBPROTOCOL)}`);
  await until(() => conn.serverInfo && expectedTopics.every((t) => conn.channels.has(t)) && conn.services.size > 0,
              5000, () => `serverInfo, the advertise of ${expectedTopics.join(" ")} and advertiseServices on the ` +
                    `${conn.name} connection (got serverInfo: ${!!conn.serverInfo}, channels: ` +
                    `[${[...conn.channels.keys()].join(" ")}], services: ${conn.services.size})`);
  assertHealthy(conn);
}

// Subscribes to a topic through the library; onMessage gets { at, timestamp, payload, bytes }.
export function subscribe(conn, topic, onMessage) {
  const channel = conn.channels.get(topic);
  assert(channel, `no channel ${topic} advertised to the ${conn.name}`);
  const id = conn.client.subscribe(channel.id);
  conn.handlers.set(id, (m) => {
    const bytes = new Uint8Array(m.data.buffer, m.data.byteOffset, m.data.byteLength);
    let payload;
    try {
      payload = JSON.parse(textDecoder.decode(bytes));
    } catch (e) {
      conn.errors.push(new Error(`${topic}: a message that is not UTF-8 JSON although the channel's encoding is json (${e.message})`));
      return;
    }
    onMessage({ at: now(), timestamp: m.timestamp, payload, bytes });
  });
  return id;
}

// Waits for a status on conn, after `since`, matching level and pattern; returns it.
export async function expectStatus(conn, { level, pattern, since, what, timeoutMs = 3000 }) {
  const match = (s) => s.at >= since && s.level === level && pattern.test(s.message);
  return until(() => conn.statuses.find(match), timeoutMs,
               () => `a level-${level} status matching ${pattern} after ${what} (statuses since: ` +
               `${json(conn.statuses.filter((s) => s.at >= since).map((s) => [s.level, s.message]))})`);
}


export function printServerLog(server) {
  console.error(`--- the last ${server.log.length} lines gpa-server printed:`);
  for (const line of server.log) console.error(`    ${line}`);
}
