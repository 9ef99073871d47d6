#!/usr/bin/env node
// Oracle check of one gpa-server flight recording (run by tests/oracle/recording_oracle.cpp):
// Foxglove's @mcap/core reads it, and what it finds must be what the server said it wrote.
//
//   node recording.mjs FILE --counts COUNTS.json
//     A finished recording. COUNTS.json is the server's `recordings` service entry for it
//     ({channels: {topic: {written, dropped}}, ...}). Checks: McapIndexedReader and
//     McapStreamReader both read it whole; their message counts per topic equal the server's
//     `written`; every JSON message validates against its channel's JSON Schema (Ajv); every topic
//     a gaze flight makes has messages (the published channels and what the planner consumed), at
//     their rates (the vehicle state at the 100 Hz control rate, depth frames at 10 Hz); each depth
//     frame is a 16UC1 image of width * height * 2 bytes with its pose beside it; sequence numbers
//     count up per channel without gaps where nothing was dropped; the input samples' times run
//     forward; the session and result metadata and the scenario and optimizer files are there.
//   node recording.mjs FILE --truncated --peer MCAP_PEER
//     A recording whose server was killed mid-flight. Checks: McapIndexedReader refuses it (no
//     footer); McapStreamReader reads it to its last complete chunk (complete: false) with seconds
//     of flight in it, all JSON valid; and our reader (mcap_peer read) refuses it naming the byte
//     where it ends, having read exactly the messages McapStreamReader read.
//
// Exit 0 only if every check passes.

import { spawnSync } from "node:child_process";
import { readFileSync } from "node:fs";

import { countsByTopic, readIndexed, readStreamed, validateJsonMessages } from "./mcap_oracle.mjs";

const failures = [];
let checks = 0;
function check(condition, what) {
  checks++;
  if (!condition) {
    failures.push(what);
    console.error(`FAIL ${what}`);
  }
}

const decoder = new TextDecoder("utf-8", { fatal: true });
const jsonOf = (m) => JSON.parse(decoder.decode(m.data));
const topicOf = (result) => {
  const byId = new Map([...result.channels.values()].map((c) => [c.id, c.topic]));
  return (m) => byId.get(m.channelId);
};
const messagesOn = (result, topic) => result.messages.filter((m) => topicOf(result)(m) === topic);

// Topics every recorded gaze flight has messages on.
const EXPECTED_TOPICS = [
  "/vehicle/state", "/tf", "/fpv/image", "/fpv/annotations", "/scene", "/plan/stats", "/session/metrics",
  "/session/events", "/training/status", "/fpv/calibration", "/tf_static", "/input/gaze", "/input/throttle",
  "/input/depth", "/input/depth_pose", "/input/vehicle", "/output/setpoint",
];

function seconds(ns) {
  return Number(ns) / 1e9;
}

// Messages of a topic per second of its own span.
function rateOf(result, topic) {
  const ms = messagesOn(result, topic);
  if (ms.length < 2) return 0;
  const times = ms.map((m) => m.logTime).sort((a, b) => (a < b ? -1 : a > b ? 1 : 0));
  return (ms.length - 1) / seconds(times.at(-1) - times[0]);
}

function checkJson(result, what) {
  const v = validateJsonMessages(result);
  check(v.total === 0, `${what}: every JSON message validates against its schema (${v.total} do not: ` +
        `${JSON.stringify(v.failures.slice(0, 3))})`);
  check(v.checked === result.messages.length, `${what}: all ${result.messages.length} messages are JSON checked ` +
        `(${v.checked})`);
}

function checkDepth(result) {
  const depth = messagesOn(result, "/input/depth");
  const poses = new Set(messagesOn(result, "/input/depth_pose").map((m) => m.logTime));
  let nonzero = 0;
  for (const m of depth) {
    const image = jsonOf(m);
    const bytes = Buffer.from(image.data, "base64");
    check(image.encoding === "16UC1" && image.step === 2 * image.width && bytes.length === image.width * image.height * 2,
          `a depth frame is 16UC1 of ${image.width} x ${image.height} (${bytes.length} bytes, step ${image.step})`);
    check(poses.has(m.logTime), `the depth frame at ${m.logTime} has its pose`);
    for (let i = 0; i < bytes.length; i += 2) if (bytes.readUInt16LE(i) > 0) nonzero++;
    if (failures.length > 20) break;
  }
  check(nonzero > 0, "the depth frames see something (non-zero millimetres)");
}

function checkSequences(result, counts) {
  const topic = topicOf(result);
  const byTopic = new Map();
  for (const m of [...result.messages].sort((a, b) => a.sequence - b.sequence)) {
    const t = topic(m);
    if (!byTopic.has(t)) byTopic.set(t, []);
    byTopic.get(t).push(m.sequence);
  }
  for (const [t, seqs] of byTopic) {
    const rising = seqs.every((s, i) => i === 0 || s > seqs[i - 1]);
    check(rising, `${t}: sequence numbers are distinct`);
    if (counts?.[t]?.dropped === 0) {
      check(seqs[0] === 0 && seqs.at(-1) === seqs.length - 1, `${t}: nothing dropped, so sequences 0..${seqs.length - 1} ` +
            `(${seqs[0]}..${seqs.at(-1)})`);
    }
  }
}

function checkInputTimes(result) {
  for (const t of ["/input/vehicle", "/input/gaze", "/output/setpoint"]) {
    const times = messagesOn(result, t).sort((a, b) => a.sequence - b.sequence).map((m) => jsonOf(m).t);
    const forward = times.every((x, i) => i === 0 || x >= times[i - 1]);
    check(forward, `${t}: its "t" runs forward in sequence order`);
  }
}

async function checkFinished(file, countsFile) {
  const server = JSON.parse(readFileSync(countsFile, "utf8"));
  const written = Object.fromEntries(Object.entries(server.channels).map(([t, c]) => [t, c.written]));
  const indexed = await readIndexed(file);
  const streamed = await readStreamed(file);
  check(streamed.complete, "McapStreamReader reads it to its footer");
  for (const [what, result] of [["indexed", indexed], ["streamed", streamed]]) {
    const got = countsByTopic(result);
    const topics = new Set([...Object.keys(got), ...Object.keys(written)]);
    for (const t of topics) {
      check((got[t] ?? 0) === (written[t] ?? 0), `${what}: ${t} has ${got[t] ?? 0} messages, the server wrote ${written[t] ?? 0}`);
    }
    console.log(`${what}: ${result.messages.length} messages: ${JSON.stringify(got)}`);
  }
  check(Number(indexed.statistics.messageCount) === server.messages,
        `the statistics count ${indexed.statistics.messageCount} messages, the server ${server.messages}`);
  checkJson(indexed, "indexed");
  for (const t of EXPECTED_TOPICS) check(messagesOn(indexed, t).length > 0, `${t} has messages`);
  check(messagesOn(indexed, "/input/sticks").length === 0, "a gaze flight has no stick samples");
  const vehicleHz = rateOf(indexed, "/input/vehicle"), depthHz = rateOf(indexed, "/input/depth");
  const fpvHz = rateOf(indexed, "/fpv/image"), stateHz = rateOf(indexed, "/vehicle/state");
  console.log(`rates: vehicle ${vehicleHz.toFixed(1)} Hz, depth ${depthHz.toFixed(2)} Hz, FPV ${fpvHz.toFixed(1)} Hz, ` +
              `state ${stateHz.toFixed(1)} Hz; ${(Number(indexed.size) / 1e6).toFixed(1)} MB for ` +
              `${seconds(indexed.statistics.messageEndTime - indexed.statistics.messageStartTime).toFixed(1)} s`);
  check(vehicleHz > 95 && vehicleHz < 105, `the vehicle state at the control rate (100 Hz): ${vehicleHz.toFixed(1)} Hz`);
  check(depthHz > 9 && depthHz < 11, `depth frames at the camera's 10 Hz: ${depthHz.toFixed(2)} Hz`);
  check(fpvHz > 10, `FPV frames recorded (30 Hz asked, newest wins under load): ${fpvHz.toFixed(1)} Hz`);
  checkDepth(indexed);
  checkSequences(indexed, server.channels);
  checkInputTimes(indexed);
  const meta = new Map(indexed.metadata.map((m) => [m.name, m.metadata]));
  check(meta.get("session")?.get("scenario") === "racing", "the session metadata names the scenario");
  check(meta.has("result") && meta.get("result").get("end") !== undefined, "the result metadata is there");
  const files = new Map(indexed.attachments.map((a) => [a.name, a]));
  const scenario = files.get("scenario/racing.json");
  check(scenario && JSON.parse(decoder.decode(scenario.data)).name === "racing", "the scenario file is attached");
  check(files.has("config/optimizer.json"), "the optimizer config is attached");
}

async function checkTruncated(file, peer) {
  let refused = false;
  try {
    await readIndexed(file);
  } catch {
    refused = true;
  }
  check(refused, "McapIndexedReader refuses a file without its footer");
  const streamed = await readStreamed(file, { allowTruncated: true });
  check(!streamed.complete, "McapStreamReader: complete false");
  const got = countsByTopic(streamed);
  console.log(`streamed (to the last complete chunk): ${streamed.messages.length} messages: ${JSON.stringify(got)}`);
  const vehicle = messagesOn(streamed, "/input/vehicle");
  check(vehicle.length > 300, `seconds of flight survive the kill (${vehicle.length} vehicle states)`);
  checkJson(streamed, "streamed");
  const r = spawnSync(peer, ["read", file], { encoding: "utf8", maxBuffer: 1 << 30 });
  check(r.status === 1, `our reader refuses the cut file (exit ${r.status})`);
  const fault = /byte (\d+): (.*)/.exec(r.stderr ?? "");
  check(fault !== null, `our reader names the byte where the file goes wrong: ${JSON.stringify(r.stderr?.slice(0, 300))}`);
  if (fault) console.log(`our reader: byte ${fault[1]}: ${fault[2]}`);
  let ours;
  try {
    ours = JSON.parse(r.stdout);
  } catch (e) {
    check(false, `our reader prints what it read (${e.message})`);
    return;
  }
  check(ours.messages.length === streamed.messages.length,
        `our reader read ${ours.messages.length} messages, McapStreamReader ${streamed.messages.length}`);
  const same = ours.messages.every((m, i) => m.sequence === streamed.messages[i]?.sequence &&
                                            BigInt(m.log_time) === streamed.messages[i]?.logTime);
  check(same, "our reader's messages are McapStreamReader's, in the same order");
  if (fault) check(BigInt(fault[1]) === BigInt(ours.good_bytes), "the fault lies where the good bytes end");
}

async function main() {
  const [file, ...args] = process.argv.slice(2);
  const option = (name) => {
    const i = args.indexOf(name);
    return i >= 0 ? args[i + 1] : undefined;
  };
  if (!file) throw new Error("usage: recording.mjs FILE (--counts COUNTS.json | --truncated --peer MCAP_PEER)");
  if (args.includes("--truncated")) await checkTruncated(file, option("--peer"));
  else await checkFinished(file, option("--counts"));
  console.log(`recording oracle: ${checks} checks, ${failures.length} failed`);
  process.exit(failures.length === 0 ? 0 : 1);
}

const timer = setTimeout(() => {
  console.error("FAIL: recording.mjs did not finish within 120 s");
  process.exit(1);
}, 120_000);
timer.unref();
main().catch((e) => {
  console.error(`FAIL: ${e.stack ?? e}`);
  process.exit(1);
});
