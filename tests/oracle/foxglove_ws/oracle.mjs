#!/usr/bin/env node
// Oracle test of gpa-server's foxglove.websocket.v1 API (ctest label `oracle`).
//
// What it proves: Foxglove's own client library, @foxglove/ws-protocol (the code Foxglove's tools
// build on), over the npm `ws` WebSocket client, is an implementation of the protocol written
// independently of ours. If it can negotiate the subprotocol with a real gpa-server process,
// parse everything the server sends (its binary message-data, service-response frames and JSON
// ops) without an `error` event, see the channels and services the console relies on, stream
// the FPV camera at video rate, hear errors for bad input, and fly the drone through its
// clientPublish API, then our server speaks the protocol as Foxglove reads it, not merely as our
// own C++ tests (written by the same hands as the server) believe it does.
//
// The library does no validation of JSON ops of its own (it only JSON.parses them), so the shape
// checks below follow its TypeScript types (src/types.ts in the package) field by field.
//
// Usage: node oracle.mjs /path/to/gpa-server       (exit 0 only if every check passes)

import { rmSync } from "node:fs";

import {
  assert, assertHealthy, BinaryOpcode, CheckFailed, connect, describeExit, encode, expectStatus, json, now,
  printServerLog, ready, ServerCapability, short, sleep, startServer, StatusLevel, stopServer, subscribe, textDecoder,
  TOKEN, until, waitForListening,
} from "./harness.mjs";

const OVERALL_TIMEOUT_MS = 60_000;
// ---------------------------------------------------------------------------------------------
// Shape checks, after the library's types (Channel, Service, ServerInfo in src/types.ts).

const isString = (v) => typeof v === "string";
const isId = (v) => Number.isInteger(v) && v >= 0 && v <= 0xffffffff;

function checkChannelShape(c) {
  const where = `advertised channel ${json(c.topic ?? c)}`;
  assert(isId(c.id), `${where}: id must be a uint32, got ${json(c.id)}`);
  for (const key of ["topic", "encoding", "schemaName", "schema"]) {
    assert(isString(c[key]), `${where}: ${key} must be a string, got ${json(c[key])}`);
  }
  assert(c.schemaEncoding === undefined || isString(c.schemaEncoding),
         `${where}: schemaEncoding must be a string when present, got ${json(c.schemaEncoding)}`);
}

function checkServiceShape(s) {
  const where = `advertised service ${json(s.name ?? s)}`;
  assert(isId(s.id), `${where}: id must be a uint32, got ${json(s.id)}`);
  assert(isString(s.name) && s.name.length > 0, `${where}: name must be a non-empty string`);
  assert(isString(s.type), `${where}: type must be a string, got ${json(s.type)}`);
  // The library's Service: `request` must be given if the deprecated `requestSchema` is not.
  for (const side of ["request", "response"]) {
    const full = s[side];
    const legacy = s[`${side}Schema`];
    assert(full !== undefined || isString(legacy),
           `${where}: needs ${side} {encoding, schemaName, schemaEncoding, schema} or ${side}Schema (a string)`);
    if (full !== undefined) {
      for (const key of ["encoding", "schemaName", "schemaEncoding", "schema"]) {
        assert(isString(full[key]), `${where}: ${side}.${key} must be a string, got ${json(full[key])}`);
      }
    }
  }
}

// The width and height in a JPEG's start-of-frame segment (any SOFn but DHT/JPG/DAC).
function jpegSize(bytes) {
  let i = 2;
  while (i + 9 < bytes.length) {
    if (bytes[i] !== 0xff) return null;
    const marker = bytes[i + 1];
    const length = (bytes[i + 2] << 8) | bytes[i + 3];
    if (marker >= 0xc0 && marker <= 0xcf && ![0xc4, 0xc8, 0xcc].includes(marker)) {
      return { height: (bytes[i + 5] << 8) | bytes[i + 6], width: (bytes[i + 7] << 8) | bytes[i + 8] };
    }
    i += 2 + length;
  }
  return null;
}

// ---------------------------------------------------------------------------------------------
// The checks. Each returns its summary line; they run in order and share `ctx`.

const SERVER_TOPICS = {
  "/fpv/image": "foxglove.CompressedImage",
  "/fpv/annotations": "foxglove.ImageAnnotations",
  "/tf": "foxglove.FrameTransform",
  "/scene": "foxglove.SceneUpdate",
  "/vehicle/state": "gpa.VehicleState",
  "/plan/stats": null,         // our own schemas: any non-empty name
  "/session/metrics": null,
  "/session/events": null,
};
const SERVICES = ["start", "stop", "reset", "select_scenario", "take_pilot", "release_pilot", "status"];

async function checkGreeting(ctx) {
  const viewer = connect(ctx.port);
  ctx.viewer = viewer;
  await ready(viewer, Object.keys(SERVER_TOPICS));
  const info = viewer.serverInfo;
  assert(info.op === "serverInfo", `serverInfo.op is ${json(info.op)}`);
  assert(isString(info.name) && info.name.length > 0, `serverInfo.name must be a non-empty string, got ${json(info.name)}`);
  assert(isString(info.sessionId) && info.sessionId.length > 0, `serverInfo.sessionId must be a non-empty string, got ${json(info.sessionId)}`);
  assert(Array.isArray(info.capabilities) && info.capabilities.every(isString),
         `serverInfo.capabilities must be an array of strings, got ${json(info.capabilities)}`);
  for (const cap of [ServerCapability.clientPublish, ServerCapability.services, ServerCapability.parameters]) {
    assert(info.capabilities.includes(cap), `serverInfo.capabilities ${json(info.capabilities)} lacks ${cap}`);
  }
  // The spec: supportedEncodings is to be set when clientPublish or services are offered.
  assert(Array.isArray(info.supportedEncodings) && info.supportedEncodings.includes("json"),
         `serverInfo.supportedEncodings must include "json", got ${json(info.supportedEncodings)}`);
  assert(info.metadata === undefined || (typeof info.metadata === "object" && !Array.isArray(info.metadata) &&
         Object.values(info.metadata).every(isString)), `serverInfo.metadata must be a string map, got ${json(info.metadata)}`);

  const channels = [...viewer.channels.values()];
  channels.forEach(checkChannelShape);
  assert(new Set(channels.map((c) => c.id)).size === channels.length,
         `channel ids are not unique: ${json(channels.map((c) => [c.id, c.topic]))}`);
  for (const [topic, schemaName] of Object.entries(SERVER_TOPICS)) {
    const c = viewer.channels.get(topic);
    assert(c.encoding === "json", `${topic}: encoding ${json(c.encoding)}, expected "json"`);
    if (schemaName) assert(c.schemaName === schemaName, `${topic}: schemaName ${json(c.schemaName)}, expected ${json(schemaName)}`);
    else assert(c.schemaName.length > 0, `${topic}: empty schemaName`);
    // A json channel's schema is a JSON Schema: it must itself parse as a JSON object.
    let schema;
    try { schema = JSON.parse(c.schema); } catch (e) { throw new CheckFailed(`${topic}: schema is not JSON (${e.message})`); }
    assert(schema && typeof schema === "object", `${topic}: schema is not a JSON object`);
    if (topic === "/fpv/image") {
      for (const field of ["timestamp", "frame_id", "format", "data"]) {
        assert(schema.properties?.[field], `/fpv/image: schema lacks foxglove.CompressedImage's field ${field}`);
      }
    }
  }

  [...viewer.services.values()].forEach(checkServiceShape);
  for (const name of SERVICES) assert(viewer.services.has(name), `service ${name} not advertised (got ${[...viewer.services.keys()]})`);
  assertHealthy(viewer);
  return `serverInfo: ${json(info.name)} session ${info.sessionId}, capabilities ${info.capabilities.join(",")}, ` +
         `encodings ${info.supportedEncodings.join(",")}; ${channels.length} channels, ${viewer.services.size} services`;
}

async function checkFpvStream(ctx) {
  const viewer = ctx.viewer;
  const frames = [];
  ctx.frames = frames;  // keeps growing through the next checks: the stream must go on
  ctx.fpvSubscription = subscribe(viewer, "/fpv/image", (m) => {
    frames.push({ at: m.at, timestamp: m.timestamp });
    if (!ctx.sample) ctx.sample = m;
  });
  await until(() => frames.length >= 40 && frames.at(-1).at - frames[0].at >= 2000, 10_000,
              () => `40 /fpv/image frames over at least 2 s (got ${frames.length})`);
  const n = frames.length;
  const seconds = (frames[n - 1].at - frames[0].at) / 1000;
  const fps = (n - 1) / seconds;
  assert(fps >= 20, `fpv: ${n} frames in ${seconds.toFixed(2)} s = ${fps.toFixed(1)} fps, below 20 fps`);
  for (let i = 1; i < n; ++i) {
    assert(frames[i].timestamp >= frames[i - 1].timestamp,
           `fpv: message timestamps go backwards: ${frames[i - 1].timestamp} then ${frames[i].timestamp}`);
  }

  const image = ctx.sample.payload;
  assert(image.format === "jpeg", `fpv: format ${json(image.format)}, expected "jpeg"`);
  assert(isString(image.frame_id), `fpv: frame_id must be a string, got ${json(image.frame_id)}`);
  assert(Number.isInteger(image.timestamp?.sec) && Number.isInteger(image.timestamp?.nsec) &&
         image.timestamp.nsec >= 0 && image.timestamp.nsec < 1e9,
         `fpv: timestamp must be {sec, nsec} integers with 0 <= nsec < 1e9, got ${json(image.timestamp)}`);
  assert(isString(image.data) && /^[A-Za-z0-9+/]*={0,2}$/.test(image.data) && image.data.length % 4 === 0,
         `fpv: data must be standard base64 (foxglove's JSON encoding of bytes), got ${json(String(image.data).slice(0, 40))}...`);
  // The frame's log time (message data header) and the image's own stamp are on one clock.
  const stampNs = BigInt(image.timestamp.sec) * 1_000_000_000n + BigInt(image.timestamp.nsec);
  const skew = Number(ctx.sample.timestamp - stampNs) / 1e9;
  assert(Math.abs(skew) < 1, `fpv: message data timestamp ${ctx.sample.timestamp} ns and the image's ` +
                             `timestamp ${json(image.timestamp)} are ${skew.toFixed(3)} s apart`);
  const jpeg = Buffer.from(image.data, "base64");
  assert(jpeg.length > 5000, `fpv: the JPEG is only ${jpeg.length} bytes (expected > 5000 for a 640x480 view)`);
  assert(jpeg[0] === 0xff && jpeg[1] === 0xd8, `fpv: the JPEG starts ${jpeg.subarray(0, 2).toString("hex")}, not ffd8 (SOI)`);
  assert(jpeg.at(-2) === 0xff && jpeg.at(-1) === 0xd9, `fpv: the JPEG ends ${jpeg.subarray(-2).toString("hex")}, not ffd9 (EOI)`);
  const size = jpegSize(jpeg);
  assert(size && size.width === 640 && size.height === 480, `fpv: the JPEG's frame header says ${json(size)}, expected 640x480`);
  assertHealthy(viewer);
  return `fpv: ${n} frames in ${seconds.toFixed(1)} s = ${fps.toFixed(1)} fps; one decoded: ${jpeg.length}-byte ` +
         `JPEG ${size.width}x${size.height}, frame_id ${json(image.frame_id)}`;
}

async function checkBadInput(ctx) {
  const observer = connect(ctx.port);
  ctx.observer = observer;
  await ready(observer, Object.keys(SERVER_TOPICS));
  const missingChannel = 987654;
  const unadvertised = 4242;
  // Through the library where its API can say something wrong, raw frames on its socket where it
  // cannot (it only sends well-formed ops); the replies come back through the library either way.
  const cases = [
    { what: `subscribe to channel ${missingChannel} (never advertised), via client.subscribe`,
      send: () => observer.client.subscribe(missingChannel), pattern: new RegExp(String(missingChannel)) },
    { what: 'the text frame {"op":"fly"}, raw',
      send: () => observer.ws.send(json({ op: "fly" })), pattern: /fly/ },
    { what: "the binary frame 7f 01 (no such opcode), raw",
      send: () => observer.ws.send(Uint8Array.of(0x7f, 0x01)), pattern: /0x7f|opcode/i },
    { what: `message data on client channel ${unadvertised} (never advertised), via client.sendMessage`,
      send: () => observer.client.sendMessage(unadvertised, encode({ value: 0.5 })), pattern: new RegExp(String(unadvertised)) },
  ];
  const heard = [];
  for (const c of cases) {
    const since = now();
    c.send();
    const status = await expectStatus(observer, { level: StatusLevel.ERROR, pattern: c.pattern, since, what: c.what });
    heard.push(status.message);
  }
  // The stream on the other connection must not have stalled or dropped: fresh frames after the
  // last bad message was answered.
  const lastAnswer = now();
  const after = () => ctx.frames.filter((f) => f.at > lastAnswer);
  await until(() => after().length >= 10, 3000,
              () => `10 /fpv/image frames on the first connection after the bad input (got ${after().length})`);
  const resumed = (after()[9].at - lastAnswer) / 1000;
  assertHealthy(observer);
  assertHealthy(ctx.viewer);
  return `bad input: ${cases.length} level-2 statuses (${heard.map((m) => short(m)).join("; ")}); ` +
         `the stream went on (10 more frames within ${resumed.toFixed(2)} s)`;
}

// Collects /vehicle/state on a connection into an array that keeps growing.
function watchVehicleState(conn) {
  const states = [];
  subscribe(conn, "/vehicle/state", (m) => states.push({ at: m.at, ...m.payload }));
  return states;
}

function checkStateShape(s) {
  for (const key of ["t", "speed", "desired_speed", "throttle"]) {
    assert(Number.isFinite(s[key]), `/vehicle/state: ${key} must be a finite number, got ${json(s[key])}`);
  }
  assert(["hover", "flying", "braking"].includes(s.mode), `/vehicle/state: mode ${json(s.mode)} is not hover, flying or braking`);
  for (const key of ["p", "v"]) {
    assert(["x", "y", "z"].every((k) => Number.isFinite(s[key]?.[k])), `/vehicle/state: ${key} must be {x,y,z}, got ${json(s[key])}`);
  }
}

async function checkObserverRefused(ctx) {
  const observer = ctx.observer;
  const states = watchVehicleState(observer);
  let since = now();
  const channel = observer.client.advertise({ topic: "/operator/throttle", encoding: "json", schemaName: "gpa.ThrottleInput" });
  const warning = await expectStatus(observer, { level: StatusLevel.WARNING, pattern: /refused/, since,
                                                 what: "an observer's advertise of /operator/throttle" });
  since = now();
  const publishStart = states.length;
  // 20 samples over ~0.6 s: more than the 300 ms staleness window, so a throttle that got through
  // would show in the state.
  const firstSend = now();
  for (let i = 0; i < 20; ++i) {
    observer.client.sendMessage(channel, encode({ value: 0.8 }));
    await sleep(30);
  }
  const publishSeconds = (now() - firstSend) / 1000;
  const refusal = await expectStatus(observer, { level: StatusLevel.ERROR, pattern: /refused/, since,
                                                 what: "an observer's publish on /operator/throttle" });
  await sleep(300);
  const during = states.slice(publishStart);
  assert(during.length >= 20, `/vehicle/state: only ${during.length} states while the observer published (expected 50 Hz)`);
  during.forEach(checkStateShape);
  const moved = during.find((s) => s.throttle !== 0);
  assert(!moved, `the observer's refused throttle reached the drone: /vehicle/state throttle ${moved?.throttle}`);
  // At most one refusal a second per channel: 20 samples in ~0.6 s give one error, not twenty.
  const errors = observer.statuses.filter((s) => s.at >= since && s.level === StatusLevel.ERROR && /refused/.test(s.message));
  const allowed = 1 + Math.floor(publishSeconds);
  assert(errors.length <= allowed, `the observer got ${errors.length} refusals for 20 samples in ` +
                                   `${publishSeconds.toFixed(2)} s (expected at most one a second: ${allowed})`);
  assertHealthy(observer);
  return `observer: advertise warned (${short(warning.message)}); publish refused (${short(refusal.message)}, ` +
         `${errors.length} for 20 samples); throttle stayed 0 over ${during.length} states`;
}

async function checkPilotFlies(ctx) {
  const pilot = connect(ctx.port, { token: TOKEN });
  ctx.pilot = pilot;
  await ready(pilot, Object.keys(SERVER_TOPICS));
  const states = watchVehicleState(pilot);
  const advertisedAt = now();
  const gaze = pilot.client.advertise({ topic: "/operator/gaze", encoding: "json", schemaName: "gpa.GazeInput" });
  const throttle = pilot.client.advertise({ topic: "/operator/throttle", encoding: "json", schemaName: "gpa.ThrottleInput" });

  // A value out of range, from the pilot (whose input is read, not refused): an error naming it.
  pilot.client.sendMessage(throttle, encode({ value: 7 }));
  const bad = await expectStatus(pilot, { level: StatusLevel.ERROR, pattern: /value/, since: advertisedAt,
                                          what: 'the pilot\'s throttle {"value": 7}' });

  const flightStart = now();
  const timer = setInterval(() => {
    pilot.client.sendMessage(gaze, encode({ u: 0.5, v: 0.5, confidence: 1, source: "foxglove-ws-oracle" }));
    pilot.client.sendMessage(throttle, encode({ value: 0.8 }));
  }, 30);
  let flying;
  try {
    flying = await until(() => states.find((s) => s.at >= flightStart && Math.abs(s.throttle - 0.8) < 0.05 &&
                                              s.desired_speed > 0 && s.speed > 0.5 && s.mode === "flying"),
                         10_000, "the drone to fly");
  } catch (e) {
    const last = states.at(-1);
    const maxSpeed = Math.max(0, ...states.map((s) => s.speed));
    throw new CheckFailed(`pilot: no /vehicle/state with throttle ~0.8, desired_speed > 0, speed > 0.5 and mode "flying" ` +
                          `within 10 s of gaze (0.5, 0.5) + throttle 0.8 every 30 ms; ${states.length} states, max speed ` +
                          `${maxSpeed.toFixed(2)}, last ${json(last && { throttle: last.throttle, desired_speed: last.desired_speed, speed: last.speed, mode: last.mode, mode_reason: last.mode_reason })}`);
  } finally {
    clearInterval(timer);
  }
  states.forEach(checkStateShape);
  // The pilot's own samples must all have been taken: no status but the deliberate one.
  const others = pilot.statuses.filter((s) => s.at >= advertisedAt && s !== bad && s.level >= StatusLevel.WARNING);
  assert(others.length === 0, `the pilot got unexpected statuses: ${json(others.map((s) => [s.level, s.message]))}`);
  assertHealthy(pilot);
  return `pilot: {"value": 7} rejected (${json(bad.message)}); then flying after ${((flying.at - flightStart) / 1000).toFixed(1)} s: ` +
         `throttle ${flying.throttle.toFixed(2)}, desired_speed ${flying.desired_speed.toFixed(2)} m/s, speed ${flying.speed.toFixed(2)} m/s`;
}

// Service calls through the library's sendServiceCallRequest: a binary response and a failure.
async function checkServices(ctx) {
  const pilot = ctx.pilot;
  const call = async (name, request, callId) => {
    const service = pilot.services.get(name);
    pilot.client.sendServiceCallRequest({ serviceId: service.id, callId, encoding: "json", data: encode(request) });
    return until(() => pilot.responses.find((r) => r.callId === callId) ?? pilot.failures.find((f) => f.callId === callId),
                 5000, `an answer to the ${name} service call ${callId}`);
  };
  const status = await call("status", {}, 101);
  assert(status.op === BinaryOpcode.SERVICE_CALL_RESPONSE,
         `status service: expected a serviceCallResponse, got ${json(status)}`);
  assert(status.serviceId === pilot.services.get("status").id, `status service: response for service ${status.serviceId}`);
  assert(status.encoding === "json", `status service: response encoding ${json(status.encoding)}, expected "json"`);
  const body = JSON.parse(textDecoder.decode(status.data));
  assert(body.ok === true, `status service: ok is ${json(body.ok)} in ${json(body)}`);
  assert(body.you === body.pilot && body.pilot !== null,
         `status service: the pilot connection should hold the pilot role, got pilot ${json(body.pilot)}, you ${json(body.you)}`);

  const failure = await call("select_scenario", { name: "no-such-scenario" }, 102);
  assert(failure.op === "serviceCallFailure", `select_scenario of an unknown name: expected serviceCallFailure, got ${json(failure)}`);
  assert(/no-such-scenario/.test(failure.message), `serviceCallFailure should name the scenario: ${json(failure.message)}`);
  assertHealthy(pilot);
  return `services: status answered (state ${json(body.message)}, this connection is the pilot); ` +
         `select_scenario "no-such-scenario" failed (${short(failure.message)})`;
}

// The `parameters` capability through getParameters: all of them, then one by name.
async function checkParameters(ctx) {
  const conn = ctx.observer;  // reading parameters needs no pilot role
  const get = (names, id) => {
    conn.client.getParameters(names, id);
    return until(() => conn.parameterValues.find((p) => p.id === id), 3000, `parameterValues with id ${json(id)}`);
  };
  const all = await get([], "oracle-all");
  assert(Array.isArray(all.parameters) && all.parameters.length > 0,
         `getParameters([]) (all) answered ${json(all.parameters)}, expected a non-empty array`);
  for (const p of all.parameters) {
    assert(isString(p.name) && p.name.length > 0, `parameter without a name: ${json(p)}`);
    assert(p.type === undefined || ["byte_array", "float64", "float64_array"].includes(p.type),
           `parameter ${p.name}: type ${json(p.type)} is not byte_array, float64 or float64_array`);
    if (p.type === "float64") assert(Number.isFinite(p.value), `parameter ${p.name}: float64 with value ${json(p.value)}`);
  }
  const names = all.parameters.map((p) => p.name);
  assert(new Set(names).size === names.length, `parameter names repeat: ${json(names)}`);
  const first = all.parameters[0];
  const one = await get([first.name], "oracle-one");
  assert(one.parameters.length === 1 && one.parameters[0].name === first.name && one.parameters[0].value === first.value,
         `getParameters([${json(first.name)}]) answered ${json(one.parameters)}, expected just ${json(first)}`);
  assertHealthy(conn);
  return `parameters: ${names.length} (e.g. ${first.name} = ${json(first.value)}), and one by name`;
}

// Unsubscribe: the server must stop sending the FPV frames to that connection.
async function checkUnsubscribe(ctx) {
  const viewer = ctx.viewer;
  viewer.client.unsubscribe(ctx.fpvSubscription);
  await sleep(300);  // frames already on the wire may still land
  const count = ctx.frames.length;
  await sleep(700);
  assert(ctx.frames.length === count,
         `/fpv/image: ${ctx.frames.length - count} frames arrived 0.3-1.0 s after unsubscribing`);
  const after = viewer.statuses.filter((s) => s.level >= StatusLevel.WARNING);
  assert(after.length === 0, `the viewer got statuses: ${json(after.map((s) => [s.level, s.message]))}`);
  assertHealthy(viewer);
  return "unsubscribe: no /fpv/image frame 0.3-1.0 s after it";
}

const CHECKS = [
  ["greeting", checkGreeting],
  ["fpv stream", checkFpvStream],
  ["bad input", checkBadInput],
  ["observer refused", checkObserverRefused],
  ["pilot flies", checkPilotFlies],
  ["services", checkServices],
  ["parameters", checkParameters],
  ["unsubscribe", checkUnsubscribe],
];

// ---------------------------------------------------------------------------------------------

async function runChecks(server, results) {
  results.current = "startup";
  const ctx = { port: await waitForListening(server) };
  console.log(`server: listening on 127.0.0.1:${ctx.port}`);
  try {
    for (const [name, check] of CHECKS) {
      results.current = name;
      const summary = await Promise.race([check(ctx), server.died]);
      results.push({ name, ok: true });
      console.log(`ok   ${summary}`);
    }
  } finally {
    for (const conn of [ctx.viewer, ctx.observer, ctx.pilot]) conn?.client.close();
  }
}

async function main() {
  const binary = process.argv[2];
  if (!binary) {
    console.error("usage: node oracle.mjs /path/to/gpa-server");
    process.exit(2);
  }
  let server;
  try {
    server = startServer(binary);
  } catch (e) {
    console.error(`FAIL setup: cannot run gpa-server at ${json(binary)}: ${e.message}`);
    process.exit(1);
  }
  const results = [];
  let failure = null;
  // A hard deadline over everything: a hung server or a lost message must not hang ctest.
  const deadline = setTimeout(async () => {
    console.error(`FAIL overall timeout: the checks took more than ${OVERALL_TIMEOUT_MS / 1000} s`);
    printServerLog(server);
    await stopServer(server, 3000);
    rmSync(server.webRoot, { recursive: true, force: true });
    process.exit(1);
  }, OVERALL_TIMEOUT_MS);

  try {
    await runChecks(server, results);
  } catch (e) {
    failure = e;
    console.error(`FAIL ${results.current}: ${e instanceof CheckFailed ? e.message : e.stack}`);
  }
  clearTimeout(deadline);

  const exit = await stopServer(server);
  rmSync(server.webRoot, { recursive: true, force: true });
  const cleanStop = !failure?.message.startsWith("gpa-server exited") && exit.code === 0 && exit.signal === null;
  if (!failure) {
    if (cleanStop) console.log("ok   server: SIGTERM -> exit 0");
    else console.error(`FAIL server stop: SIGTERM -> ${describeExit(exit)}, expected exit code 0`);
  }
  if (failure || !cleanStop) printServerLog(server);
  const passed = results.length + (cleanStop && !failure ? 1 : 0);
  const failed = CHECKS.length + 1 - passed;
  console.log(`oracle: ${passed} passed, ${failed} failed`);
  process.exit(failed === 0 ? 0 : 1);
}

await main();
