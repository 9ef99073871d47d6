#!/usr/bin/env node
// Oracle test of gpa-server's Pupil Core gaze source (ctest label `oracle`): a real gpa-server
// with --gaze pupil:tcp://127.0.0.1:PORT?surface=fpv, an independent Pupil Capture stand-in
// (capture.mjs: npm zeromq + @msgpack/msgpack) as the eye, and the pilot's throttle through
// Foxglove's own client library (../foxglove_ws/harness.mjs). No mouse and no simulated operator:
// the drone's intent comes from the "device" alone.
//
// It checks that the server measures the stand-in's clock offset (known exactly: the stand-in's
// Pupil time is CLOCK_MONOTONIC plus it) within 1 ms; refuses the console's mouse gaze; validates
// the gaze against targets with a known offset (the accuracy in degrees from K alone); flies
// toward where the eye looks at the throttle's speed, turning when the look moves, with each
// replan's gaze age in /plan/stats and the stand-in's rate and confidence in /session/metrics; drops malformed messages, counts and tells them while the
// flight goes on; is hovering within 1 s of the stand-in's stop, with no contact; flies again
// once a new stand-in answers on the same port; and, with an eye that looks at the next ring,
// flies the racing course to its end with every ring passed and no contact.
//
// Usage: node flight.mjs /path/to/gpa-server        (exit 0 only if every check passes)

import { rmSync } from "node:fs";

import {
  assert, assertHealthy, CheckFailed, connect, describeExit, encode, expectStatus, json, now, printServerLog, ready,
  sleep, startServer, StatusLevel, stopServer, subscribe, textDecoder, TOKEN, until, waitForListening,
} from "../foxglove_ws/harness.mjs";
import { startCapture } from "./capture.mjs";
import { lookAtPoint, pixelOf, rayAngleDeg } from "./fpv_angles.mjs";

const OVERALL_TIMEOUT_MS = 200_000;
const THROTTLE = 0.6;
// Pupil time as a fresh Pupil Capture shows it (about 100 s since it started), far from our clock.
const CLOCK_OFFSET = 100 - Number(process.hrtime.bigint()) / 1e9;

const TOPICS = ["/vehicle/state", "/plan/stats", "/session/events", "/session/metrics", "/fpv/calibration", "/tf",
  "/tf_static", "/scene"];
const heading = (s) => Math.atan2(s.v.y, s.v.x);
const angleBetween = (a, b) => Math.atan2(Math.sin(a - b), Math.cos(a - b));
const deg = (rad) => (rad * 180) / Math.PI;

async function serviceAnswer(conn, name, request) {
  const service = conn.services.get(name);
  assert(service, `no service ${name} advertised`);
  const callId = (conn.nextCallId = (conn.nextCallId ?? 1000) + 1);
  conn.client.sendServiceCallRequest({ serviceId: service.id, callId, encoding: "json", data: encode(request) });
  return until(() => conn.responses.find((r) => r.callId === callId) ??
                     conn.failures.find((f) => f.callId === callId), 5000, `the ${name} service's answer`);
}

async function callService(conn, name, request = {}) {
  const answer = await serviceAnswer(conn, name, request);
  assert(answer.op !== "serviceCallFailure", `${name} service failed: ${answer.message}`);
  return JSON.parse(textDecoder.decode(answer.data));
}

// The message of a service call that must fail.
async function failedCall(conn, name, request = {}) {
  const answer = await serviceAnswer(conn, name, request);
  assert(answer.op === "serviceCallFailure", `${name} should have failed: ${textDecoder.decode(answer.data)}`);
  return answer.message;
}

// ---------------------------------------------------------------------------------------------

async function checkConnectedWithTheClockOffset(ctx) {
  const pilot = connect(ctx.port, { token: TOKEN });
  ctx.pilot = pilot;
  await ready(pilot, TOPICS);
  ctx.states = [];
  ctx.stats = [];
  ctx.events = [];
  subscribe(pilot, "/vehicle/state", (m) => ctx.states.push({ at: m.at, ...m.payload }));
  subscribe(pilot, "/plan/stats", (m) => ctx.stats.push({ at: m.at, ...m.payload }));
  subscribe(pilot, "/session/events", (m) => ctx.events.push({ at: m.at, ...m.payload }));
  subscribe(pilot, "/fpv/calibration", (m) => { ctx.calibration = m.payload; });
  subscribe(pilot, "/session/metrics", (m) => { ctx.metrics = m.payload; });
  subscribe(pilot, "/tf", (m) => { ctx.worldFromBody = m.payload; });
  subscribe(pilot, "/tf_static", (m) => { ctx.bodyFromCamera = m.payload; });
  subscribe(pilot, "/scene", (m) => {
    const course = m.payload.entities?.find((e) => e.id === "course");
    const meta = Object.fromEntries((course?.metadata ?? []).map((kv) => [kv.key, kv.value]));
    if (meta.next_center) ctx.next = { id: meta.next_id, center: meta.next_center.split(",").map(Number) };
  });
  // The server connects to the stand-in as it starts, before this client can hear the event: ask.
  let status = null;
  const end = now() + 10_000;
  while (!status?.gaze?.connected && now() < end) {
    status = await callService(pilot, "status");
    if (!status.gaze?.connected) await sleep(100);
  }
  assert(status.gaze_source === "pupil", `status: gaze_source ${json(status.gaze_source)}, expected "pupil"`);
  const g = status.gaze;
  assert(g && g.connected === true, `status: gaze ${json(g)}, expected connected`);
  assert(g.sub_port === ctx.capture.subPort, `status: sub_port ${g.sub_port}, the stand-in's SUB_PORT is ${ctx.capture.subPort}`);
  assert(g.version === "3.6.0", `status: version ${json(g.version)}, the stand-in answers "3.6.0"`);
  const error = Math.abs(g.clock_offset_s - CLOCK_OFFSET);
  assert(error < 1e-3, `the measured clock offset ${g.clock_offset_s} s is ${(error * 1e3).toFixed(3)} ms from the ` +
                       `stand-in's true ${CLOCK_OFFSET.toFixed(6)} s (allowed: 1 ms)`);
  assert(ctx.capture.requests.includes("SUB_PORT") && ctx.capture.requests.filter((r) => r === "t").length >= 10,
         `the stand-in heard ${json(ctx.capture.requests.slice(0, 15))}, expected SUB_PORT and at least 10 t`);
  return `connected (status: Pupil Capture ${g.version}, SUB_PORT ${g.sub_port}); offset ${g.clock_offset_s.toFixed(6)} s, ` +
         `${(error * 1e3).toFixed(3)} ms from the truth, round trip ${g.round_trip_ms.toFixed(3)} ms`;
}

async function checkMouseGazeRefused(ctx) {
  const pilot = ctx.pilot;
  const since = now();
  ctx.gazeChannel = pilot.client.advertise({ topic: "/operator/gaze", encoding: "json", schemaName: "gpa.GazeInput" });
  ctx.throttleChannel = pilot.client.advertise({ topic: "/operator/throttle", encoding: "json", schemaName: "gpa.ThrottleInput" });
  pilot.client.sendMessage(ctx.gazeChannel, encode({ u: 0.1, v: 0.1, confidence: 1, source: "mouse" }));
  const refused = await expectStatus(pilot, { level: StatusLevel.ERROR, pattern: /gaze comes from the pupil eye tracker/,
                                              since, what: "the pilot's mouse gaze with --gaze pupil" });
  return `mouse gaze refused (${json(refused.message)})`;
}

// The validation while hovering: the eye looks at each target 0.02 of the panel's width to its
// right, with a vertical jitter of +-0.004 from sample to sample. The expected accuracy is the
// mean of the offsets' angles, computed here from K; the precision is about the jitter's angle.
async function checkValidation(ctx) {
  const pilot = ctx.pilot, capture = ctx.capture, k = ctx.calibration;
  assert(k, "no /fpv/calibration");
  const begun = await callService(pilot, "gaze_validation_begin");
  assert(begun.targets?.length === 9, `gaze_validation_begin: ${json(begun)}`);
  const dx = 0.02, jitter = 0.004;
  const pixel = (u, v) => pixelOf(k, u, v);
  let expected = 0;
  capture.jitter = { x: 0, y: jitter };
  for (const [index, t] of begun.targets.entries()) {
    // The target shows, then the eye goes to it (as an eye does, a saccade after it appears).
    await callService(pilot, "gaze_validation_target", { index });
    capture.look = { x: t.u + dx, y: 1 - t.v };  // the surface's origin is at the bottom-left
    await sleep(begun.dwell_s * 1000);
    expected += rayAngleDeg(k, pixel(t.u, t.v), pixel(t.u + dx, t.v)) / begun.targets.length;
  }
  const result = await callService(pilot, "gaze_validation_end");
  capture.jitter = { x: 0, y: 0 };
  capture.look = null;
  assert(result.targets.every((t) => t.samples > 50), `samples per target: ${json(result.targets.map((t) => t.samples))}`);
  assert(Math.abs(result.accuracy_deg - expected) < 0.05,
         `accuracy ${result.accuracy_deg} deg, the offsets' mean angle is ${expected.toFixed(3)} deg`);
  const step = rayAngleDeg(k, pixel(0.5, 0.5 - jitter), pixel(0.5, 0.5 + jitter));
  assert(result.precision_deg > 0.5 * step && result.precision_deg <= step * 1.01,
         `precision ${result.precision_deg} deg, successive samples are at most ${step.toFixed(3)} deg apart`);
  const status = await callService(pilot, "status");
  assert(Math.abs(status.gaze.validation?.accuracy_deg - result.accuracy_deg) < 1e-12,
         `status: gaze.validation ${json(status.gaze.validation)}`);
  return `validation: accuracy ${result.accuracy_deg.toFixed(3)} deg (truth ${expected.toFixed(3)}), precision ` +
         `${result.precision_deg.toFixed(3)} deg (jitter step ${step.toFixed(3)}), ${result.samples} samples over 9 targets`;
}

// Pupil Capture's own calibration, started and stopped from the console through Pupil Remote:
// the stand-in is told "C" then "c" (Pupil Capture answers both "OK"), each told as a gaze event.
async function checkCalibrationThroughPupilRemote(ctx) {
  const since = now();
  const started = await callService(ctx.pilot, "gaze_calibration_start");
  assert(started.answer === "OK" && ctx.capture.calibrating && started.message === "Pupil Capture's calibration started (it answered \"OK\")",
         `gaze_calibration_start: ${json(started)}`);
  const stopped = await callService(ctx.pilot, "gaze_calibration_stop");
  assert(stopped.answer === "OK" && !ctx.capture.calibrating, `gaze_calibration_stop: ${json(stopped)}`);
  const told = ctx.capture.requests.filter((r) => r === "C" || r === "c");
  assert(json(told) === json(["C", "c"]), `Pupil Remote was told ${json(told)}`);
  await until(() => ctx.events.find((e) => e.at > since && e.kind === "gaze" && /calibration stopped/.test(e.message)), 3000,
              "the calibration's events");
  return `calibration started and stopped through Pupil Remote (${json(started.message)})`;
}

// Holds the throttle (every 30 ms) until the returned stop() is called.
function holdThrottle(ctx, value) {
  const timer = setInterval(() => ctx.pilot.client.sendMessage(ctx.throttleChannel, encode({ value })), 30);
  return () => clearInterval(timer);
}

async function checkFliesWhereTheEyeLooks(ctx) {
  const capture = ctx.capture;
  // The look: the FPV panel's centre (surface coordinates, origin bottom-left).
  capture.look = { x: 0.5, y: 0.5 };
  const start = now();
  const flying = await until(() => ctx.states.find((s) => s.at > start && s.mode === "flying" && s.speed > 0.5),
                             10_000, () => `the drone to fly (last state ${json(ctx.states.at(-1))})`);
  await sleep(1500);
  const recent = ctx.states.filter((s) => s.at > now() - 1000);
  const speed = recent.reduce((a, s) => a + s.speed, 0) / recent.length;
  const desired = recent.at(-1).desired_speed;
  assert(desired > 0 && Math.abs(recent.at(-1).throttle - THROTTLE) < 0.02,
         `throttle ${recent.at(-1).throttle}, desired speed ${desired}: the throttle did not reach the drone`);
  assert(speed > 0.6 * desired && speed < 1.3 * desired,
         `mean speed ${speed.toFixed(2)} m/s over the last second, desired ${desired.toFixed(2)} m/s`);
  // The console's gaze readings (/session/metrics): the rate the stand-in sends, its confidence.
  const metrics = await until(() => ctx.metrics?.t > 0 && ctx.metrics.gaze_state === "fixating" && ctx.metrics, 3000,
                              () => `/session/metrics with a fixating gaze (${json(ctx.metrics)})`);
  const sent = capture.rateHz();
  assert(Math.abs(metrics.gaze_rate - sent) <= 0.15 * sent,
         `/session/metrics gaze_rate ${metrics.gaze_rate} Hz, the stand-in sends ${sent} Hz`);
  assert(Math.abs(metrics.gaze_confidence - 0.95) < 1e-6, `gaze_confidence ${metrics.gaze_confidence}, the stand-in sends 0.95`);
  assert(metrics.gaze_age_ms >= 0 && metrics.gaze_age_ms < 100, `gaze_age_ms ${metrics.gaze_age_ms}`);
  const before = heading(recent.at(-1));
  // The look moves to the panel's left third: the drone turns left (counter-clockwise from above).
  capture.look = { x: 0.2, y: 0.5 };
  const turnStart = now();
  await sleep(2000);
  const after = ctx.states.filter((s) => s.at > turnStart + 1500);
  const turn = angleBetween(heading(after.at(-1)), before);
  assert(turn > (10 * Math.PI) / 180, `the look moved left but the drone's heading turned ${deg(turn).toFixed(1)} deg in 2 s ` +
                                      "(expected more than 10 deg to the left)");
  // Every replan flown by the eye tells the age of its gaze: Pupil's own capture time on our clock.
  const ages = ctx.stats.filter((s) => s.at > start && s.status === "planned").map((s) => s.gaze_age_ms);
  assert(ages.length >= 5, `only ${ages.length} planned replans while flying`);
  assert(ages.every((a) => Number.isFinite(a) && a >= 0 && a < 300), `gaze ages out of 0..300 ms: ${json(ages.slice(0, 20))}`);
  const sorted = [...ages].sort((a, b) => a - b);
  const median = sorted[Math.floor(sorted.length / 2)];
  // Gaze comes in 30 Hz batches of 120 Hz samples and a replan runs at a 10 Hz depth frame or a
  // new fixation: the newest supporting sample is at most a batch and a tick old, plus transport.
  assert(median < 100, `median gaze age ${median.toFixed(1)} ms over ${ages.length} replans (expected under 100 ms)`);
  return `flying after ${((flying.at - start) / 1000).toFixed(1)} s at ${speed.toFixed(2)} m/s (desired ` +
         `${desired.toFixed(2)}); metrics: gaze ${metrics.gaze_rate} Hz (sent ${sent}), confidence ` +
         `${metrics.gaze_confidence.toFixed(2)}; look left -> turned ${deg(turn).toFixed(0)} deg left in 2 s; gaze age median ` +
         `${median.toFixed(1)} ms, max ${sorted.at(-1).toFixed(1)} ms over ${ages.length} replans`;
}

async function checkBadMessagesAreDropped(ctx) {
  const capture = ctx.capture;
  capture.look = { x: 0.5, y: 0.5 };
  const before = (await callService(ctx.pilot, "status")).gaze.bad_messages;
  const since = now();
  const bad = [
    ["surfaces.fpv", new Uint8Array([0xc1])],                                        // not MessagePack
    ["surfaces.fpv", capture.encode({ name: "fpv", gaze_on_surfaces: [{ norm_pos: [NaN, 0.5], confidence: 1, on_surf: true, timestamp: capture.pupilTime() }] })],
    ["surfaces.fpv", capture.encode({ name: "fpv", gaze_on_surfaces: [{ norm_pos: [0.5, 0.5], confidence: 1.5, on_surf: true, timestamp: capture.pupilTime() }] })],
    ["surfaces.fpv", capture.encode({ name: "fpv", gaze_on_surfaces: [{ norm_pos: [0.5, 0.5], on_surf: true, timestamp: capture.pupilTime() }] })],
    ["surfaces.fpv", capture.encode({ name: "screen", gaze_on_surfaces: [] })],
  ];
  // Another surface whose name begins alike reaches the subscription (ZeroMQ matches prefixes):
  // it is not ours, and not bad either.
  const other = capture.encode({ name: "fpv2", gaze_on_surfaces: [{ norm_pos: [0.1, 0.1], confidence: 1, on_surf: true,
                                                                    timestamp: capture.pupilTime() }] });
  for (let round = 0; round < 4; ++round) {
    for (const [topic, payload] of bad) await capture.sendRaw(topic, payload);
    await capture.sendRaw("surfaces.fpv2", other);
    await sleep(250);
  }
  const told = await until(() => ctx.events.filter((e) => e.at > since && e.kind === "gaze" && /bad messages? dropped/.test(e.message)),
                           3000, "a \"bad messages dropped\" gaze event").then((events) => events);
  await sleep(1200);
  const events = ctx.events.filter((e) => e.at > since && e.kind === "gaze" && /bad messages? dropped/.test(e.message));
  const seconds = (now() - since) / 1000;
  assert(events.length <= Math.ceil(seconds) + 1,
         `${events.length} "dropped" events in ${seconds.toFixed(1)} s (at most one a second)`);
  const after = (await callService(ctx.pilot, "status")).gaze.bad_messages;
  assert(after - before === bad.length * 4, `bad_messages rose by ${after - before}, ${bad.length * 4} were sent`);
  const flying = ctx.states.filter((s) => s.at > since);
  assert(flying.length > 0 && flying.every((s) => s.mode === "flying"),
         `the flight did not go on through the bad messages: modes ${json([...new Set(flying.map((s) => s.mode_reason || s.mode))])}`);
  return `${after - before} bad messages dropped and counted, told ${events.length} time(s) in ${seconds.toFixed(1)} s ` +
         `(${json(told[0].message.slice(0, 90))}); the flight went on`;
}

async function checkStopBrakesIntoAHover(ctx) {
  await ctx.capture.close();
  const stopped = now();
  const hover = await until(() => ctx.states.find((s) => s.at > stopped && s.mode === "hover" && s.speed < 0.1),
                            3000, () => `a hover after the stand-in stopped (last state ${json(ctx.states.at(-1))})`);
  const seconds = (hover.at - stopped) / 1000;
  const braking = ctx.states.find((s) => s.at > stopped && s.mode === "braking");
  // The runtime's contract: at rest within stale_input_s + lost_input_stop_s (0.9 s) of the last
  // sample; the issue's bar is 1 s.
  assert(seconds <= 1.0, `hovering ${seconds.toFixed(2)} s after the stand-in stopped (allowed: 1 s)`);
  const status = await callService(ctx.pilot, "status");
  assert(status.collisions === 0, `${status.collisions} contact(s)`);
  await until(() => ctx.events.find((e) => e.at > stopped && e.kind === "gaze" && /gaze lost/.test(e.message)), 4000,
              "the \"gaze lost\" event of the pupil client");
  const refused = await failedCall(ctx.pilot, "gaze_calibration_start");
  assert(/Pupil Capture is not connected/.test(refused), `a calibration without Pupil Capture: ${json(refused)}`);
  return `stand-in stopped -> ${braking ? `braking (${json(braking.mode_reason)}), ` : ""}hovering after ` +
         `${seconds.toFixed(2)} s, no contact`;
}

async function checkRestartResumes(ctx) {
  const throttleStart = now();
  ctx.capture = await startCapture({ remotePort: ctx.remotePort, clockOffset: CLOCK_OFFSET });
  ctx.capture.look = { x: 0.5, y: 0.5 };
  await until(() => ctx.events.find((e) => e.at > throttleStart && e.kind === "gaze" && /connected to Pupil Capture/.test(e.message)),
              8000, "the client to reconnect by itself");
  const resumed = await until(() => ctx.states.find((s) => s.at > throttleStart && s.mode === "flying" && s.speed > 0.3),
                              8000, () => `the flight to resume (last state ${json(ctx.states.at(-1))})`);
  const status = await callService(ctx.pilot, "status");
  assert(status.gaze.connections === 2, `status: ${status.gaze.connections} connections, expected 2`);
  assert(status.collisions === 0, `${status.collisions} contact(s)`);
  return `a new stand-in on port ${ctx.remotePort}: reconnected and flying again after ` +
         `${((resumed.at - throttleStart) / 1000).toFixed(1)} s`;
}

// ---------------------------------------------------------------------------------------------
// The eye of the course flight: it looks at the next course element's opening, as a person
// flying it does (the console marks it; /scene names it): fpv_angles.mjs's lookAt.

const lookAt = (ctx, point) => lookAtPoint(ctx.worldFromBody, ctx.bodyFromCamera, ctx.calibration, point);

async function checkFliesTheRacingCourse(ctx) {
  const since = now();
  for (const command of ["reset", "start"]) {
    const answer = await callService(ctx.pilot, command);
    assert(answer.ok, `${command}: ${json(answer)}`);
  }
  const start = await until(() => ctx.metrics && ctx.next && ctx.states.find((s) => s.at > since && s.run_state === "running"),
                            5000, "the new flight to run");
  const eye = setInterval(() => {
    if (ctx.next && ctx.worldFromBody && ctx.bodyFromCamera && ctx.calibration) ctx.capture.look = lookAt(ctx, ctx.next.center);
  }, 1000 / 60);
  try {
    const end = await until(() => ctx.events.find((e) => e.at > since && e.kind === "flight"), 110_000,
                            () => `the flight's end (metrics ${json(ctx.metrics)}, next ${json(ctx.next)})`);
    const status = await callService(ctx.pilot, "status");
    assert(status.end === "finished", `the flight ended "${status.end}" (${json(end.message)}), not finished`);
    assert(status.passed === status.total, `${status.passed} of ${status.total} course elements passed`);
    assert(status.collisions === 0, `${status.collisions} contact(s)`);
    return `racing flown by the eye alone: ${status.passed}/${status.total} rings, finished in ` +
           `${status.t.toFixed(1)} s of flight (${((now() - start.at) / 1000).toFixed(1)} s), no contact`;
  } finally {
    clearInterval(eye);
  }
}

const CHECKS = [
  ["clock offset", checkConnectedWithTheClockOffset],
  ["mouse refused", checkMouseGazeRefused],
  ["validation", checkValidation],
  ["calibration", checkCalibrationThroughPupilRemote],
  ["flies where the eye looks", checkFliesWhereTheEyeLooks],
  ["bad messages", checkBadMessagesAreDropped],
  ["stop -> hover", checkStopBrakesIntoAHover],
  ["restart -> resume", checkRestartResumes],
  ["the racing course", checkFliesTheRacingCourse],
];

async function main() {
  const binary = process.argv[2];
  if (!binary) {
    console.error("usage: node flight.mjs /path/to/gpa-server");
    process.exit(2);
  }
  const ctx = {};
  ctx.capture = await startCapture({ clockOffset: CLOCK_OFFSET });
  ctx.remotePort = ctx.capture.remotePort;
  let server;
  try {
    server = startServer(binary, ["--gaze", `pupil:tcp://127.0.0.1:${ctx.remotePort}?surface=fpv`]);
  } catch (e) {
    console.error(`FAIL setup: cannot run gpa-server at ${json(binary)}: ${e.message}`);
    process.exit(1);
  }
  const deadline = setTimeout(async () => {
    console.error(`FAIL overall timeout: the checks took more than ${OVERALL_TIMEOUT_MS / 1000} s`);
    printServerLog(server);
    await stopServer(server, 3000);
    process.exit(1);
  }, OVERALL_TIMEOUT_MS);
  let passed = 0;
  let failure = null;
  let current = "startup";
  let releaseThrottle = () => {};
  try {
    ctx.port = await waitForListening(server);
    for (const [name, check] of CHECKS) {
      current = name;
      if (name === "flies where the eye looks") releaseThrottle = holdThrottle(ctx, THROTTLE);
      const summary = await Promise.race([check(ctx), server.died]);
      if (ctx.pilot) assertHealthy(ctx.pilot);
      ++passed;
      console.log(`ok   ${summary}`);
    }
  } catch (e) {
    failure = e;
    console.error(`FAIL ${current}: ${e instanceof CheckFailed ? e.message : e.stack}`);
  }
  releaseThrottle();
  clearTimeout(deadline);
  ctx.pilot?.client.close();
  await ctx.capture.close();
  const exit = await stopServer(server);
  rmSync(server.webRoot, { recursive: true, force: true });
  const cleanStop = exit.code === 0 && exit.signal === null;
  if (!cleanStop) console.error(`FAIL server stop: SIGTERM -> ${describeExit(exit)}, expected exit code 0`);
  if (failure || !cleanStop) printServerLog(server);
  const failed = CHECKS.length + 1 - passed - (cleanStop ? 1 : 0);
  console.log(`pupil flight: ${passed + (cleanStop ? 1 : 0)} passed, ${failed} failed`);
  process.exit(failed === 0 ? 0 : 1);
}

await main();
