#!/usr/bin/env node
// Oracle test of gpa-server's flight-controller link (ctest label `oracle`): a real gpa-server with
// --vehicle mavlink:udpin://127.0.0.1:0 against an independent autopilot scripted here on
// node-mavlink's own parser, serialiser and signing (nothing of ours on this side but the
// Foxglove harness that plays the pilot). The autopilot behaves as PX4 does where the link
// depends on it: HEARTBEAT at 1 Hz (POSCTL, disarmed), LOCAL_POSITION_NED and
// ATTITUDE_QUATERNION at 50 Hz, COMMAND_ACK for every COMMAND_LONG, OFFBOARD refused without a
// setpoint stream, and in OFFBOARD it tracks the setpoints perfectly (its position is the last
// setpoint's).
//
// It checks that the server heartbeats, streams valid SET_POSITION_TARGET_LOCAL_NED (frame, type
// mask, target, finite, in the local NED the autopilot reports) at 20 Hz or more from its first
// telemetry on, never sends a command before the pilot asks, arms only on the pilot's arm and asks
// for OFFBOARD only on the pilot's offboard with the stream already running; that its setpoints
// then move toward where the pilot looks at the throttle's speed; that it stops steering (a hold,
// and it says so) when the autopilot reports another mode; and, with signing, that every frame it
// sends carries a valid signature and unsigned frames are refused.
//
// Usage: node autopilot.mjs /path/to/gpa-server        (exit 0 only if every check passes)

import dgram from "node:dgram";
import { rmSync } from "node:fs";

import {
  assert, assertHealthy, CheckFailed, connect, describeExit, encode, json, now, printServerLog, ready, sleep,
  startServer, stopServer, subscribe, textDecoder, TOKEN, until, waitForListening,
} from "../foxglove_ws/harness.mjs";

let mavlink;
try {
  mavlink = await import("node-mavlink");
} catch (e) {
  console.error(`FAIL setup: node-mavlink is not installed (${e.message.split("\n")[0]}).\n` +
                "Run: npm ci --prefix tests/oracle/mavlink   (from the repository root)");
  process.exit(1);
}
const { MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, MavLinkPacketSignature, minimal, common } = mavlink;

const OVERALL_TIMEOUT_MS = 150_000;
const THROTTLE = 0.6;
const PASSPHRASE = "gpa console oracle key";
const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const PX4_POSCTL = 3 << 16, PX4_OFFBOARD = 6 << 16;
const MAV_CMD_DO_SET_MODE = 176, MAV_CMD_COMPONENT_ARM_DISARM = 400;
const MAV_RESULT_ACCEPTED = 0, MAV_RESULT_TEMPORARILY_REJECTED = 1;
const TOPICS = ["/vehicle/state", "/session/events", "/vehicle/flight_controller"];

// The racing scenario starts at (0, 0, 1) facing world +x; the server puts the NED origin on the
// floor under the start, north along world y (ENU): the start is 1 m up, heading east.
const START_NED = [0, 0, -1];
const START_HEADING = Math.PI / 2;

// ---------------------------------------------------------------------------------------------
// The scripted autopilot.

class ScriptedAutopilot {
  constructor({ key = null } = {}) {
    this.key = key;
    this.socket = dgram.createSocket("udp4");
    this.protocol = new MavLinkProtocolV2(1, 1);
    // A signed frame says so in its incompatibility flags (covered by the checksum).
    this.signedProtocol = new MavLinkProtocolV2(1, 1, MavLinkProtocolV2.IFLAG_SIGNED);
    this.seq = 0;
    this.armed = false;
    this.mode = PX4_POSCTL;
    this.position = [...START_NED];
    this.velocity = [0, 0, 0];
    this.heading = START_HEADING;
    this.heartbeats = [];
    this.setpoints = [];
    this.commands = [];
    this.packets = 0;
    this.crcErrors = 0;
    this.unsigned = 0;
    this.badSignatures = 0;
    this.decodeErrors = [];
    this.sendUnsigned = false;
    this.splitter = new MavLinkPacketSplitter({}, { onCrcError: () => { this.crcErrors += 1; } });
    this.splitter.pipe(new MavLinkPacketParser()).on("data", (packet) => this.onPacket(packet));
    this.socket.on("message", (buffer) => this.splitter.write(buffer));
  }

  async start(serverPort) {
    this.serverPort = serverPort;
    await new Promise((resolve) => this.socket.bind(0, "127.0.0.1", resolve));
    let k = 0;
    this.timer = setInterval(() => {
      if (k % 50 === 0) this.sendHeartbeat();
      this.sendTelemetry();
      k += 1;
    }, 20);
  }

  stop() {
    clearInterval(this.timer);
    this.socket.close();
  }

  send(message) {
    const signing = this.key && !this.sendUnsigned;
    const protocol = signing ? this.signedProtocol : this.protocol;
    let buffer = protocol.serialize(message, this.seq);
    this.seq = (this.seq + 1) & 0xff;
    if (signing) {
      buffer = protocol.sign(buffer, 0, this.key);
      // node-mavlink stamps Date.now(): frames of the same millisecond would share a timestamp,
      // and the signing spec wants each one newer (in 10 us units) than the last of its stream.
      const signature = new MavLinkPacketSignature(buffer);
      this.lastStamp = Math.max(signature.timestamp, (this.lastStamp ?? 0) + 1);
      signature.timestamp = this.lastStamp;
      signature.signature = signature.calculate(this.key);
    }
    this.socket.send(buffer, this.serverPort, "127.0.0.1");
  }

  sendHeartbeat() {
    const m = new minimal.Heartbeat();
    m.type = minimal.MavType.QUADROTOR;
    m.autopilot = minimal.MavAutopilot.PX4;
    m.baseMode = minimal.MavModeFlag.CUSTOM_MODE_ENABLED | (this.armed ? minimal.MavModeFlag.SAFETY_ARMED : 0);
    m.customMode = this.mode;
    m.systemStatus = this.armed ? minimal.MavState.ACTIVE : minimal.MavState.STANDBY;
    m.mavlinkVersion = 3;
    this.send(m);
  }

  sendTelemetry() {
    const p = new common.LocalPositionNed();
    p.timeBootMs = Math.round(now());
    [p.x, p.y, p.z] = this.position;
    [p.vx, p.vy, p.vz] = this.velocity;
    this.send(p);
    const a = new common.AttitudeQuaternion();
    a.timeBootMs = p.timeBootMs;
    // Level, heading h: a rotation by h about NED's down axis (FRD -> NED).
    a.q1 = Math.cos(this.heading / 2);
    a.q2 = 0;
    a.q3 = 0;
    a.q4 = Math.sin(this.heading / 2);
    a.rollspeed = a.pitchspeed = a.yawspeed = 0;
    a.reprOffsetQ = [0, 0, 0, 0];
    this.send(a);
  }

  ack(command, result) {
    const m = new common.CommandAck();
    m.command = command;
    m.result = result;
    m.progress = 0;
    m.resultParam2 = 0;
    m.targetSystem = 0;
    m.targetComponent = 0;
    this.send(m);
  }

  // Setpoints of the last `ms` milliseconds.
  recentSetpoints(ms, at = now()) {
    return this.setpoints.filter((s) => s.at > at - ms && s.at <= at);
  }

  onPacket(packet) {
    this.packets += 1;
    if (this.key) {
      if (!packet.signature) this.unsigned += 1;
      else if (!packet.signature.matches(this.key)) this.badSignatures += 1;
    }
    const clazz = REGISTRY[packet.header.msgid];
    if (!clazz) return;
    let m;
    try {
      m = packet.protocol.data(packet.payload, clazz);
    } catch (e) {
      this.decodeErrors.push(`${clazz.MSG_NAME}: ${e.message}`);
      return;
    }
    const at = now();
    const from = { sysid: packet.header.sysid, compid: packet.header.compid };
    if (clazz === minimal.Heartbeat) {
      this.heartbeats.push({ at, m, ...from });
    } else if (clazz === common.SetPositionTargetLocalNed) {
      this.setpoints.push({ at, m, ...from });
      if (this.armed && this.mode === PX4_OFFBOARD) {  // a perfect tracker
        this.position = [m.x, m.y, m.z];
        this.velocity = [m.vx, m.vy, m.vz];
        this.heading = m.yaw;
      }
    } else if (clazz === common.CommandLong) {
      this.commands.push({ at, m, ...from });
      if (m.command === MAV_CMD_COMPONENT_ARM_DISARM) {
        this.armed = m._param1 > 0.5;
        this.ack(m.command, MAV_RESULT_ACCEPTED);
      } else if (m.command === MAV_CMD_DO_SET_MODE) {
        const streaming = this.recentSetpoints(1000, at).length >= 2;  // PX4: > 2 Hz
        if (Math.round(m._param2) === 6 && !streaming) {
          this.ack(m.command, MAV_RESULT_TEMPORARILY_REJECTED);
        } else {
          this.mode = (Math.round(m._param2) << 16) | (Math.round(m._param3) << 24);
          this.ack(m.command, MAV_RESULT_ACCEPTED);
        }
      } else {
        this.ack(m.command, 3);  // UNSUPPORTED
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The pilot's side (Foxglove's client library through the harness).

async function serviceAnswer(conn, name, request = {}) {
  const service = conn.services.get(name);
  assert(service, `no service ${name} advertised`);
  const callId = (conn.nextCallId = (conn.nextCallId ?? 1000) + 1);
  conn.client.sendServiceCallRequest({ serviceId: service.id, callId, encoding: "json", data: encode(request) });
  return until(() => conn.responses.find((r) => r.callId === callId) ??
                     conn.failures.find((f) => f.callId === callId), 8000, `the ${name} service's answer`);
}

async function callService(conn, name, request = {}) {
  const answer = await serviceAnswer(conn, name, request);
  assert(answer.op !== "serviceCallFailure", `${name} service failed: ${answer.message}`);
  return JSON.parse(textDecoder.decode(answer.data));
}

async function startFlight(extraArgs, key) {
  const ctx = { server: startServer(process.argv[2], ["--vehicle", "mavlink:udpin://127.0.0.1:0", ...extraArgs]) };
  ctx.port = await waitForListening(ctx.server);
  const mavPort = await until(() => ctx.server.stdout.match(/mavlink port: (\d+)/), 5000, 'gpa-server to print "mavlink port: N"');
  ctx.mavPort = Number(mavPort[1]);
  ctx.autopilot = new ScriptedAutopilot({ key });
  await ctx.autopilot.start(ctx.mavPort);
  ctx.pilot = connect(ctx.port, { token: TOKEN });
  await ready(ctx.pilot, TOPICS);
  ctx.states = [];
  ctx.events = [];
  ctx.fc = [];
  subscribe(ctx.pilot, "/vehicle/state", (m) => ctx.states.push({ at: m.at, ...m.payload }));
  subscribe(ctx.pilot, "/session/events", (m) => ctx.events.push({ at: m.at, ...m.payload }));
  subscribe(ctx.pilot, "/vehicle/flight_controller", (m) => ctx.fc.push({ at: m.at, ...m.payload }));
  // The pilot role is taken by the token's connection at its first advertise.
  ctx.gaze = ctx.pilot.client.advertise({ topic: "/operator/gaze", encoding: "json", schemaName: "gpa.GazeInput" });
  ctx.throttle = ctx.pilot.client.advertise({ topic: "/operator/throttle", encoding: "json", schemaName: "gpa.ThrottleInput" });
  return ctx;
}

async function endFlight(ctx) {
  ctx.throttleTimer && clearInterval(ctx.throttleTimer);
  ctx.gazeTimer && clearInterval(ctx.gazeTimer);
  ctx.autopilot?.stop();
  if (ctx.pilot) ctx.pilot.ws.close();
  if (ctx.server) {
    const exit = await stopServer(ctx.server);
    rmSync(ctx.server.webRoot, { recursive: true, force: true });
    return exit;
  }
  return null;
}

const finite = (m) => ["x", "y", "z", "vx", "vy", "vz", "afx", "afy", "afz", "yaw"].every((f) => Number.isFinite(m[f]));

// ---------------------------------------------------------------------------------------------
// The checks.

async function checkHeartbeatsAndStreamWithoutArming(ctx) {
  const ap = ctx.autopilot;
  await until(() => ap.setpoints.length > 0, 5000, "the first SET_POSITION_TARGET_LOCAL_NED");
  await sleep(2500);
  const t = now();
  const beats = ap.heartbeats.filter((h) => h.at > t - 2200);
  assert(beats.length >= 2, `${beats.length} heartbeats in the last 2.2 s, expected 1 Hz`);
  const hb = beats.at(-1).m;
  assert(hb.autopilot === minimal.MavAutopilot.INVALID && hb.type === minimal.MavType.ONBOARD_CONTROLLER,
         `the server's heartbeat says autopilot ${hb.autopilot}, type ${hb.type}: a companion computer sends ` +
         "MAV_AUTOPILOT_INVALID, MAV_TYPE_ONBOARD_CONTROLLER");
  const recent = ap.recentSetpoints(2000, t);
  const rate = recent.length / 2;
  assert(rate >= 20, `setpoints at ${rate} Hz over the last 2 s, at least 20 Hz needed`);
  for (const { m } of recent) {
    assert(m.coordinateFrame === common.MavFrame.LOCAL_NED, `a setpoint in frame ${m.coordinateFrame}, expected LOCAL_NED (1)`);
    assert(m.typeMask === 2048, `type_mask ${m.typeMask}: expected 2048 (position, velocity, acceleration, yaw)`);
    assert(m.targetSystem === 1 && m.targetComponent === 1, `a setpoint for ${m.targetSystem}/${m.targetComponent}, the autopilot is 1/1`);
    assert(finite(m), `a setpoint with a non-finite field: ${json(m)}`);
  }
  // Disarmed, POSCTL: the stream holds where the autopilot is.
  const last = recent.at(-1).m;
  const off = Math.hypot(last.x - START_NED[0], last.y - START_NED[1], last.z - START_NED[2]);
  assert(off < 0.01, `the hold setpoint (${last.x}, ${last.y}, ${last.z}) is ${off.toFixed(3)} m from the vehicle`);
  assert(Math.abs(last.yaw - START_HEADING) < 0.01, `the hold's yaw ${last.yaw}, the vehicle's heading is ${START_HEADING}`);
  assert(ap.commands.length === 0, `the server sent ${ap.commands.length} command(s) nobody asked for: ${json(ap.commands.map((c) => c.m.command))}`);
  assert(!ap.armed, "the autopilot was armed without the pilot asking");
  const fc = await until(() => ctx.fc.at(-1)?.connected && ctx.fc.at(-1), 3000, "a connected /vehicle/flight_controller");
  assert(fc.autopilot === "PX4" && fc.mode === "POSCTL" && fc.armed === false && fc.steering === false,
         `/vehicle/flight_controller: ${json(fc)}`);
  const state = ctx.states.at(-1);
  assert(/disarmed: the planner does not steer/.test(state.mode_reason), `/vehicle/state mode_reason ${json(state.mode_reason)}`);
  ctx.streamRate = rate;
  return `heartbeats (companion), setpoints at ${rate} Hz (type_mask 2048, LOCAL_NED, for 1/1), holding at the ` +
         `vehicle; no command before the pilot's`;
}

async function checkArmsAndEngagesOnlyOnThePilotsCommand(ctx) {
  const ap = ctx.autopilot;
  const asked = now();
  const armed = await callService(ctx.pilot, "arm");
  assert(armed.result === 0 && armed.message === "arm: accepted", `arm: ${json(armed)}`);
  const arm = ap.commands.find((c) => c.m.command === MAV_CMD_COMPONENT_ARM_DISARM);
  assert(arm && arm.at >= asked && arm.m._param1 === 1, `the arm command: ${json(arm)}`);
  assert(ap.commands.length === 1, `commands after arm: ${json(ap.commands.map((c) => c.m.command))}`);
  const engageAsked = now();
  const engaged = await callService(ctx.pilot, "offboard");
  assert(engaged.message === "offboard: accepted", `offboard: ${json(engaged)}`);
  const mode = ap.commands.find((c) => c.m.command === MAV_CMD_DO_SET_MODE);
  assert(mode && mode.at >= engageAsked && mode.m._param1 === 1 && mode.m._param2 === 6,
         `the mode command: ${json(mode?.m)}`);
  const before = ap.recentSetpoints(1000, mode.at).length;
  assert(before >= 20, `${before} setpoints in the second before OFFBOARD was asked for: at least 20 Hz needed`);
  const guided = await serviceAnswer(ctx.pilot, "guided");
  assert(guided.op === "serviceCallFailure" && /is PX4: use offboard/.test(guided.message), `guided on PX4: ${json(guided)}`);
  await until(() => ctx.fc.at(-1)?.steering, 3000, () => `the flight controller to steer (${json(ctx.fc.at(-1))})`);
  return `arm (${arm.m._param1}) and DO_SET_MODE(1, 6) sent only when asked; ${before} setpoints in the second before OFFBOARD`;
}

async function checkFliesWhereThePilotLooks(ctx) {
  const pilot = ctx.pilot, ap = ctx.autopilot;
  const { gaze, throttle } = ctx;
  // Straight ahead: the FPV panel's centre, i.e. the heading's direction.
  ctx.gazeTimer = setInterval(() => pilot.client.sendMessage(gaze, encode({ u: 0.5, v: 0.5, confidence: 1 })), 10);
  ctx.throttleTimer = setInterval(() => pilot.client.sendMessage(throttle, encode({ value: THROTTLE })), 30);
  const start = now();
  await until(() => ctx.states.find((s) => s.at > start && s.mode === "flying"), 10_000,
              () => `the drone to fly (last state ${json(ctx.states.at(-1))})`);
  await sleep(2500);
  const t = now();
  const window = ap.recentSetpoints(1500, t);
  const a = window[0], b = window.at(-1);
  const dt = (b.at - a.at) / 1000;
  const dn = b.m.x - a.m.x, de = b.m.y - a.m.y;
  const speed = Math.hypot(dn, de) / dt;
  const direction = Math.atan2(de, dn);  // a heading: from north, towards east
  const off = Math.abs(Math.atan2(Math.sin(direction - START_HEADING), Math.cos(direction - START_HEADING)));
  const desired = ctx.states.at(-1).desired_speed;
  assert(desired > 0 && Math.abs(ctx.states.at(-1).throttle - THROTTLE) < 0.02, `throttle ${ctx.states.at(-1).throttle}, desired ${desired}`);
  assert(off < (25 * Math.PI) / 180, `the setpoints move along heading ${(direction * 180 / Math.PI).toFixed(1)} deg, the pilot looks along ` +
         `${(START_HEADING * 180 / Math.PI).toFixed(1)} deg`);
  assert(speed > 0.6 * desired && speed < 1.3 * desired,
         `the setpoints move at ${speed.toFixed(2)} m/s, the throttle's speed is ${desired.toFixed(2)} m/s`);
  return `setpoints move at ${speed.toFixed(2)} m/s (desired ${desired.toFixed(2)}) along ${(direction * 180 / Math.PI).toFixed(1)} deg ` +
         `(the look: ${(START_HEADING * 180 / Math.PI).toFixed(1)} deg)`;
}

async function checkStopsSteeringInAnotherMode(ctx) {
  const ap = ctx.autopilot;
  const since = now();
  ap.mode = PX4_POSCTL;  // the safety pilot flips the mode switch
  ap.sendHeartbeat();
  const told = await until(() => ctx.events.find((e) => e.at > since - 100 && e.kind === "vehicle" &&
                                                   /left OFFBOARD for POSCTL: the planner no longer steers/.test(e.message)),
                           3000, () => `the "left OFFBOARD" event (events: ${json(ctx.events.slice(-6))}, fc: ${json(ctx.fc.at(-1))})`);
  const delay = told.at - since;
  await until(() => /POSCTL, not OFFBOARD: the planner does not steer/.test(ctx.states.at(-1).mode_reason), 2000,
              () => `/vehicle/state to say why (${json(ctx.states.at(-1).mode_reason)})`);
  await sleep(1000);
  // The autopilot holds still in POSCTL; the stream must now hold too: no more progress.
  const window = ap.recentSetpoints(800);
  const moved = Math.hypot(window.at(-1).m.x - window[0].m.x, window.at(-1).m.y - window[0].m.y, window.at(-1).m.z - window[0].m.z);
  assert(moved < 0.02, `the setpoints moved ${moved.toFixed(3)} m over 0.8 s after the flight controller left OFFBOARD`);
  const held = window.at(-1).m;
  const off = Math.hypot(held.x - ap.position[0], held.y - ap.position[1], held.z - ap.position[2]);
  assert(off < 0.02, `the hold is ${off.toFixed(3)} m from where the vehicle is`);
  return `told in ${delay.toFixed(0)} ms ("${told.message}"); the stream holds at the vehicle (moved ${moved.toFixed(3)} m)`;
}

async function checkSignedLink() {
  const key = MavLinkPacketSignature.key(PASSPHRASE);
  const ctx = await startFlight(["--mavlink-signing-passphrase", PASSPHRASE, "--mavlink-require-signing"], key);
  try {
    const ap = ctx.autopilot;
    // Unsigned first: the server must refuse it (nothing connects, nothing streams to it).
    ap.sendUnsigned = true;
    await sleep(1500);
    let status = await callService(ctx.pilot, "status");
    assert(status.vehicle?.connected === false && status.vehicle.signature_refused > 0,
           `status.vehicle with an unsigned autopilot: ${json(status.vehicle)}`);
    ap.sendUnsigned = false;
    await until(() => ap.setpoints.length >= 20, 5000, () => `20 setpoints once the autopilot signs (events: ${json(ctx.events.slice(-5))})`);
    const end = now() + 3000;  // the next heartbeat (1 Hz)
    do {
      status = await callService(ctx.pilot, "status");
    } while (!status.vehicle.connected && now() < end && (await sleep(100), true));
    assert(status.vehicle.connected === true, `status.vehicle once signed: ${json(status.vehicle)}`);
    const armed = await callService(ctx.pilot, "arm");
    assert(armed.message === "arm: accepted", `arm over the signed link: ${json(armed)}`);
    await until(() => ap.packets > 100, 5000, "100 frames from the server");
    assert(ap.unsigned === 0 && ap.badSignatures === 0 && ap.crcErrors === 0,
           `of ${ap.packets} frames from the server, ${ap.unsigned} unsigned, ${ap.badSignatures} with a bad signature, ` +
           `${ap.crcErrors} with a bad checksum`);
    return `signed: ${ap.packets} frames, every signature valid (node-mavlink); ${status.vehicle.signature_refused} unsigned frames refused`;
  } finally {
    await endFlight(ctx);
  }
}

// ---------------------------------------------------------------------------------------------

async function main() {
  if (!process.argv[2]) {
    console.error("usage: node autopilot.mjs /path/to/gpa-server");
    process.exit(2);
  }
  const results = [];
  const run = async (name, check, ctx) => {
    const started = now();
    const detail = await check(ctx);
    results.push(name);
    console.log(`PASS ${name} (${((now() - started) / 1000).toFixed(1)} s): ${detail}`);
  };
  let ctx = {};
  try {
    ctx = await startFlight(["--scenario", "racing"], null);
    const flight = (async () => {
      await run("heartbeats and a setpoint stream, no command unasked", checkHeartbeatsAndStreamWithoutArming, ctx);
      await run("arms and engages OFFBOARD only on the pilot's command", checkArmsAndEngagesOnlyOnThePilotsCommand, ctx);
      await run("the setpoints follow the pilot's look at the throttle's speed", checkFliesWhereThePilotLooks, ctx);
      await run("stops steering when the autopilot reports another mode", checkStopsSteeringInAnotherMode, ctx);
      assertHealthy(ctx.pilot);
      const ap = ctx.autopilot;
      assert(ap.crcErrors === 0 && ap.decodeErrors.length === 0,
             `node-mavlink found ${ap.crcErrors} bad checksums and ${ap.decodeErrors.length} undecodable payloads ` +
             `(${json(ap.decodeErrors.slice(0, 3))}) in ${ap.packets} frames`);
      console.log(`     ${ap.packets} frames from the server, all with good checksums (node-mavlink)`);
    })();
    await Promise.race([flight, ctx.server.died]);
    const exit = await endFlight(ctx);
    ctx = {};
    assert(exit.signal === null && exit.code === 0, `gpa-server did not stop cleanly on SIGTERM (${describeExit(exit)})`);
    await run("a signed link: signatures valid, unsigned frames refused", checkSignedLink);
  } catch (e) {
    if (!(e instanceof CheckFailed)) throw e;
    console.error(`FAIL ${e.message}`);
    if (ctx.server) printServerLog(ctx.server);
    await endFlight(ctx);
    process.exit(1);
  }
  console.log(`mavlink autopilot oracle: ${results.length} checks passed`);
}

const watchdog = setTimeout(() => {
  console.error(`FAIL the oracle did not finish within ${OVERALL_TIMEOUT_MS / 1000} s`);
  process.exit(1);
}, OVERALL_TIMEOUT_MS);
watchdog.unref();
await main();
process.exit(0);
