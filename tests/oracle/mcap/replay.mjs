#!/usr/bin/env node
// Oracle check of gpa-server --replay (run by tests/oracle/recording_oracle.cpp): Foxglove's own
// client (@foxglove/ws-protocol, through tests/oracle/foxglove_ws/harness.mjs) watches a recording
// played back, and Foxglove's own MCAP reader (@mcap/core) says what the file holds.
//
//   node replay.mjs PORT FILE
//     PORT: a gpa-server --replay FILE --replay-paused listening on 127.0.0.1. Checks: every
//     topic of the file is advertised with its schema name and encoding, and /replay/status; the
//     client subscribes to all of them and plays the recording at 4x (replay_speed, replay_play)
//     until /replay/status says it ended; every message received is the file's message of that
//     topic and time, byte for byte; the channels whose messages are each one of a kind (events,
//     replan statistics) arrive whole, and the rest, which a slow client may lose to newer ones
//     (the server's newest-wins queues), arrive at 90 % or more; and a client channel is refused.
//
// Exit 0 only if every check passes.

import { countsByTopic, readIndexed } from "./mcap_oracle.mjs";
import {
  assertHealthy, connect, encode, ready, sleep, subscribe, textDecoder, until,
} from "../foxglove_ws/harness.mjs";

const failures = [];
let checks = 0;
function check(condition, what) {
  checks++;
  if (!condition) {
    failures.push(what);
    console.error(`FAIL ${what}`);
  }
}

async function main() {
  const [portText, file] = process.argv.slice(2);
  if (!portText || !file) throw new Error("usage: replay.mjs PORT FILE");
  const recorded = await readIndexed(file);
  const topicOf = new Map([...recorded.channels.values()].map((c) => [c.id, c]));
  const schemaOf = (c) => recorded.schemas.get(c.schemaId);
  // The file's messages by topic and log time (several may share a time: a list each).
  const inFile = new Map();
  for (const m of recorded.messages) {
    const topic = topicOf.get(m.channelId).topic;
    const key = `${topic} ${m.logTime}`;
    if (!inFile.has(key)) inFile.set(key, []);
    inFile.get(key).push(Buffer.from(m.data));
  }
  const counts = countsByTopic(recorded);
  const topics = Object.keys(counts);

  const conn = connect(Number(portText));
  await ready(conn, [...topics, "/replay/status"]);
  for (const c of recorded.channels.values()) {
    const advertised = conn.channels.get(c.topic);
    check(advertised?.encoding === c.messageEncoding, `${c.topic} is advertised as ${c.messageEncoding}`);
    check(advertised?.schemaName === (schemaOf(c)?.name ?? ""), `${c.topic}'s schema name is the file's`);
  }
  const received = new Map(topics.map((t) => [t, 0]));
  let mismatched = 0;
  for (const t of topics) {
    subscribe(conn, t, (m) => {
      received.set(t, received.get(t) + 1);
      const candidates = inFile.get(`${t} ${m.timestamp}`) ?? [];
      if (!candidates.some((b) => b.equals(Buffer.from(m.bytes)))) {
        if (mismatched++ < 5) console.error(`FAIL ${t} at ${m.timestamp}: not the file's message`);
      }
    });
  }
  let status = null;
  subscribe(conn, "/replay/status", (m) => { status = m.payload; });
  await until(() => status, 5000, "the latched /replay/status");
  check(status.playing === false, "paused at the start (--replay-paused)");
  const call = async (name, request, callId) => {
    conn.client.sendServiceCallRequest({ serviceId: conn.services.get(name).id, callId, encoding: "json",
                                         data: encode(request) });
    return until(() => conn.responses.find((r) => r.callId === callId) ?? conn.failures.find((f) => f.callId === callId),
                 5000, `an answer to ${name}`);
  };
  await sleep(300);  // the subscriptions are in place before the playback begins
  for (const t of topics) received.set(t, 0);  // (the state at the start, handed over at once)
  const speed = await call("replay_speed", { speed: 4 }, 1);
  check(speed.op !== undefined && JSON.parse(textDecoder.decode(speed.data)).speed === 4, "replay_speed 4 answered");
  await call("replay_play", {}, 2);
  const duration = status.duration_s;
  await until(() => status?.ended, (duration / 4) * 1000 + 30000, "the playback to end");
  await sleep(500);  // the last messages in flight
  assertHealthy(conn);
  check(mismatched === 0, `every message received is the file's, byte for byte (${mismatched} are not)`);
  for (const t of topics) {
    const channel = [...recorded.channels.values()].find((c) => c.topic === t);
    const whole = channel.metadata.get("every_message") === "true";
    const got = received.get(t), want = counts[t];
    if (whole) {
      check(got === want, `${t}: all ${want} messages arrive (${got})`);
    } else {
      check(got >= 0.9 * want, `${t}: ${got} of ${want} messages arrive (90 % or more)`);
    }
  }
  console.log(`received at 4x: ${JSON.stringify(Object.fromEntries(received))} of ${JSON.stringify(counts)}`);
  // A replay never flies: a client channel is refused.
  const before = conn.statuses.length;
  conn.client.advertise({ topic: "/operator/gaze", encoding: "json", schemaName: "gpa.GazeInput" });
  await until(() => conn.statuses.slice(before).some((s) => /nobody flies/.test(s.message)), 3000,
              "the gaze channel refused");
  conn.ws.close();
  console.log(`replay oracle: ${checks} checks, ${failures.length} failed`);
  process.exit(failures.length === 0 ? 0 : 1);
}

const timer = setTimeout(() => {
  console.error("FAIL: replay.mjs did not finish within 150 s");
  process.exit(1);
}, 150_000);
timer.unref();
main().catch((e) => {
  console.error(`FAIL: ${e.stack ?? e}`);
  process.exit(1);
});
