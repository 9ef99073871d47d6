// The console's foxglove.websocket.v1 client (web/js/protocol.js) against a fake WebSocket. The
// binary layouts are written out byte by byte from the spec (github.com/foxglove/ws-protocol,
// docs/spec.md, "Binary messages"; every integer little-endian):
//   server message data   0x01 | u32 subscription id | u64 timestamp (ns) | payload
//   server time           0x02 | u64 timestamp (ns)
//   service call response 0x03 | u32 service id | u32 call id | u32 encoding length | encoding | payload
//   client message data   0x01 | u32 channel id | payload
//   service call request  0x02 | u32 service id | u32 call id | u32 encoding length | encoding | payload

import { test, beforeEach, afterEach, mock } from "node:test";
import assert from "node:assert/strict";
import { FoxgloveClient, SUBPROTOCOL, BACKOFF_FIRST_MS, BACKOFF_MAX_MS } from "../../web/js/protocol.js";
import { FakeWebSocket, u32le, u64le, utf8 } from "./fake_websocket.mjs";

const TOPICS = ["/vehicle/state", "/scene"];
const CLIENT_CHANNELS = [
  { topic: "/operator/gaze", schemaName: "gpa.GazeInput" },
  { topic: "/operator/throttle", schemaName: "gpa.ThrottleInput" },
];

function events(client, type) {
  const seen = [];
  client.addEventListener(type, (e) => seen.push(e.detail));
  return seen;
}

// A client connected to a fake server that said hello, advertised three channels (two of them
// wanted) and two services.
function connected(options = {}) {
  const client = new FoxgloveClient("ws://127.0.0.1:1/", { topics: TOPICS, clientChannels: CLIENT_CHANNELS, WebSocket: FakeWebSocket, ...options });
  client.connect();
  const ws = FakeWebSocket.last();
  ws.open();
  ws.text({ op: "serverInfo", name: "gpa-server", capabilities: ["clientPublish", "services"], sessionId: "session-a" });
  ws.text({ op: "advertise", channels: [
    { id: 0x0102, topic: "/vehicle/state", encoding: "json", schemaName: "gpa.VehicleState" },
    { id: 7, topic: "/not/wanted", encoding: "json", schemaName: "x" },
    { id: 0x0a0b0c0d, topic: "/scene", encoding: "json", schemaName: "foxglove.SceneUpdate" },
  ] });
  ws.text({ op: "advertiseServices", services: [
    { id: 0x11223344, name: "status", type: "gpa.Status" },
    { id: 5, name: "ping", type: "gpa.Ping" },
  ] });
  return { client, ws };
}

beforeEach(() => FakeWebSocket.reset());
afterEach(() => mock.timers.reset());

test("connects with the foxglove.websocket.v1 subprotocol and binary frames as ArrayBuffers", () => {
  const { client, ws } = connected();
  assert.equal(SUBPROTOCOL, "foxglove.websocket.v1");
  assert.deepEqual(ws.protocols, ["foxglove.websocket.v1"]);
  assert.equal(ws.binaryType, "arraybuffer");
  assert.equal(ws.url, "ws://127.0.0.1:1/");
  assert.equal(client.open, true);
  assert.equal(client.serverName, "gpa-server");
});

test("advertises its client channels after serverInfo and subscribes to the wanted topics only", () => {
  const { client, ws } = connected();
  const sent = ws.sentJson();
  assert.deepEqual(sent[0], { op: "advertise", channels: [
    { id: 1, topic: "/operator/gaze", encoding: "json", schemaName: "gpa.GazeInput" },
    { id: 2, topic: "/operator/throttle", encoding: "json", schemaName: "gpa.ThrottleInput" },
  ] });
  assert.deepEqual(sent[1], { op: "subscribe", subscriptions: [{ id: 1, channelId: 0x0102 }, { id: 2, channelId: 0x0a0b0c0d }] });
  assert.equal(sent.length, 2);
  assert.deepEqual([...client.services.keys()], ["status", "ping"]);
  assert.deepEqual([...client.channels.keys()], ["/vehicle/state", "/not/wanted", "/scene"]);
});

test("an observer (no client channels) advertises nothing", () => {
  const client = new FoxgloveClient("ws://h/", { topics: TOPICS, WebSocket: FakeWebSocket });
  client.connect();
  const ws = FakeWebSocket.last();
  ws.open();
  ws.text({ op: "serverInfo", name: "s", capabilities: [], sessionId: "x" });
  assert.deepEqual(ws.sentJson(), []);
  assert.equal(client.publish("/operator/gaze", {}), false);
});

test("message data (0x01): subscription id and timestamp little-endian, then the JSON payload", () => {
  const { client, ws } = connected();
  const messages = events(client, "message");
  const body = utf8(JSON.stringify({ speed: 1.25, mode: "flying" }));
  ws.binary([0x01, ...u32le(2), ...u64le(0x0102030405060708n), ...body]);
  assert.equal(messages.length, 1);
  assert.equal(messages[0].topic, "/scene");
  assert.equal(messages[0].stampNs, 0x0102030405060708n);
  assert.deepEqual(messages[0].payload, { speed: 1.25, mode: "flying" });
  assert.equal(messages[0].bytes, 13 + body.length);
  // A large timestamp: every one of its eight bytes counts (1.7e18 ns, a 2023 wall clock).
  ws.binary([0x01, ...u32le(1), ...u64le(1700000000123456789n), ...utf8("{}")]);
  assert.equal(messages[1].topic, "/vehicle/state");
  assert.equal(messages[1].stampNs, 1700000000123456789n);
});

test("message data on an unknown subscription is dropped; a payload that is not JSON is an error", () => {
  const { client, ws } = connected();
  const messages = events(client, "message");
  const errors = events(client, "error");
  ws.binary([0x01, ...u32le(0x0100), ...u64le(1n), ...utf8("{}")]);  // 256: no such subscription
  ws.binary([0x01, ...u32le(3), ...u64le(1n), ...utf8("{}")]);
  assert.equal(messages.length, 0);
  assert.equal(errors.length, 0);
  ws.binary([0x01, ...u32le(1), ...u64le(1n), ...utf8("{not json")]);
  assert.equal(messages.length, 0);
  assert.equal(errors.length, 1);
  assert.match(errors[0].message, /\/vehicle\/state is not JSON/);
});

test("a time message (0x02) is not read as message data", () => {
  const { client, ws } = connected();
  const messages = events(client, "message");
  const errors = events(client, "error");
  ws.binary([0x02, ...u64le(0x0000000100000001n)]);  // its bytes 1..4 would read as subscription 1
  assert.equal(messages.length, 0);
  assert.equal(errors.length, 0);
});

test("client message data (0x01): channel id little-endian, then the JSON payload", () => {
  const { client, ws } = connected();
  assert.equal(client.publish("/operator/throttle", { value: 0.5, t: 2 }), true);
  assert.equal(client.publish("/operator/gaze", { u: 0.25, v: 0.75 }), true);
  assert.equal(client.publish("/operator/unknown", {}), false);
  const frames = ws.sentBinary();
  assert.deepEqual(frames[0], [0x01, ...u32le(2), ...utf8('{"value":0.5,"t":2}')]);
  assert.deepEqual(frames[1], [0x01, ...u32le(1), ...utf8('{"u":0.25,"v":0.75}')]);
  assert.equal(frames.length, 2);
});

test("service call request (0x02) and its response (0x03)", async () => {
  const { client, ws } = connected();
  const reply = client.call("status", { verbose: true });
  const [frame] = ws.sentBinary();
  assert.deepEqual(frame, [0x02, 0x44, 0x33, 0x22, 0x11, ...u32le(1), ...u32le(4), ...utf8("json"), ...utf8('{"verbose":true}')]);
  ws.binary([0x03, ...u32le(0x11223344), ...u32le(1), ...u32le(4), ...utf8("json"), ...utf8('{"scenario":"racing"}')]);
  assert.deepEqual(await reply, { scenario: "racing" });
  // The next call has the next id; a response is found by its call id and skips the encoding by
  // its length (here longer than "json").
  const second = client.call("ping");
  assert.deepEqual(ws.sentBinary()[1].slice(0, 13), [0x02, ...u32le(5), ...u32le(2), ...u32le(4)]);
  ws.binary([0x03, ...u32le(5), ...u32le(2), ...u32le(10), ...utf8("json;v=1.0"), ...utf8('{"server_time_ns":"5"}')]);
  assert.deepEqual(await second, { server_time_ns: "5" });
});

test("a service call fails with the server's serviceCallFailure message, or at once without a link or a service", async () => {
  const { client, ws } = connected();
  const reply = client.call("status");
  ws.text({ op: "serviceCallFailure", serviceId: 0x11223344, callId: 1, message: "no flight yet" });
  await assert.rejects(reply, { message: "no flight yet" });
  await assert.rejects(client.call("warp"), /warp: the server offers no such service/);
  ws.lose();
  await assert.rejects(client.call("status"), /status: not connected/);
});

test("a service call times out; its late answer is ignored", async () => {
  mock.timers.enable({ apis: ["setTimeout"] });
  const { client, ws } = connected();
  let settled = null;
  const reply = client.call("ping", {}, 3000).then((r) => (settled = { r }), (e) => (settled = { e }));
  mock.timers.tick(2999);
  await Promise.resolve();
  assert.equal(settled, null, "pending before its timeout");
  mock.timers.tick(1);
  await reply;
  assert.ok(settled.e, "rejected at its timeout");
  assert.match(settled.e.message, /ping: no answer within 3 s/);
  assert.equal(client.calls.size, 0);
  const errors = events(client, "error");
  ws.binary([0x03, ...u32le(5), ...u32le(1), ...u32le(4), ...utf8("json"), ...utf8("{}")]);
  assert.equal(errors.length, 0);
});

test("a lost link fails the pending calls and forgets the channels, services and subscriptions", async () => {
  mock.timers.enable({ apis: ["setTimeout"] });
  const { client, ws } = connected({ random: () => 0 });
  const reply = client.call("status");
  ws.lose();
  await assert.rejects(reply, /the link was lost/);
  assert.equal(client.open, false);
  assert.equal(client.channels.size, 0);
  assert.equal(client.services.size, 0);
  assert.equal(client.subscriptions.size, 0);
  assert.equal(client.publish("/operator/gaze", {}), false);
});

test("unadvertise forgets the channel", () => {
  const { client, ws } = connected();
  ws.text({ op: "unadvertise", channelIds: [0x0a0b0c0d] });
  assert.deepEqual([...client.channels.keys()], ["/vehicle/state", "/not/wanted"]);
});

test("reconnects with exponential backoff: each wait within [0.5, 1) of a doubling step, at most 8 s", () => {
  mock.timers.enable({ apis: ["setTimeout"] });
  const draws = [0, 0.999999, 0.5, 0, 0.999999, 0, 0.25];
  let i = 0;
  const client = new FoxgloveClient("ws://h/", { topics: TOPICS, WebSocket: FakeWebSocket, random: () => draws[i++] });
  const closes = events(client, "close");
  client.connect();
  const steps = [500, 1000, 2000, 4000, 8000, 8000, 8000];  // the first step, doubled, capped
  assert.equal(BACKOFF_FIRST_MS, 500);
  assert.equal(BACKOFF_MAX_MS, 8000);
  for (let k = 0; k < steps.length; ++k) {
    FakeWebSocket.last().lose();
    const wait = closes[k].retryInMs;
    assert.equal(wait, steps[k] * (0.5 + 0.5 * draws[k]), `wait ${k}`);
    assert.ok(wait >= steps[k] / 2 && wait < steps[k], `wait ${k} (${wait} ms) within [${steps[k] / 2}, ${steps[k]})`);
    const sockets = FakeWebSocket.instances.length;
    mock.timers.tick(Math.ceil(wait) - 1);
    assert.equal(FakeWebSocket.instances.length, sockets, `no reconnect before the wait ${k}`);
    mock.timers.tick(1);
    assert.equal(FakeWebSocket.instances.length, sockets + 1, `a reconnect after the wait ${k}`);
  }
});

test("an open link starts the backoff again; close() cancels a pending reconnect", () => {
  mock.timers.enable({ apis: ["setTimeout"] });
  const client = new FoxgloveClient("ws://h/", { WebSocket: FakeWebSocket, random: () => 0 });
  const closes = events(client, "close");
  client.connect();
  FakeWebSocket.last().lose();
  mock.timers.tick(250);
  FakeWebSocket.last().lose();
  mock.timers.tick(500);
  assert.deepEqual(closes.map((c) => c.retryInMs), [250, 500]);
  FakeWebSocket.last().open();
  FakeWebSocket.last().lose();
  assert.equal(closes[2].retryInMs, 250, "back to the first step after an open link");
  client.close();
  const sockets = FakeWebSocket.instances.length;
  mock.timers.tick(60000);
  assert.equal(FakeWebSocket.instances.length, sockets, "no reconnect after close()");
});

test("close() by the console does not reconnect", async () => {
  mock.timers.enable({ apis: ["setTimeout"] });
  const { client } = connected();
  const closes = events(client, "close");
  client.close();
  await Promise.resolve();
  mock.timers.tick(60000);
  assert.equal(FakeWebSocket.instances.length, 1);
  assert.equal(closes.length, 0, "no retry announced");
});

test("tells a changed sessionId (a restarted server) after a reconnect", () => {
  mock.timers.enable({ apis: ["setTimeout"] });
  const { client, ws } = connected({ random: () => 0 });
  const infos = events(client, "serverInfo");
  ws.lose();
  mock.timers.tick(250);
  const again = FakeWebSocket.last();
  assert.notEqual(again, ws);
  again.open();
  again.text({ op: "serverInfo", name: "gpa-server", capabilities: [], sessionId: "session-a" });
  again.text({ op: "serverInfo", name: "gpa-server", capabilities: [], sessionId: "session-b" });
  assert.deepEqual(infos.map((i) => i.sessionChanged), [false, true]);
  assert.equal(client.sessionId, "session-b");
  // The client channels are advertised again on the new link.
  assert.deepEqual(again.sentJson()[0].channels.map((c) => c.id), [1, 2]);
});

test("text that is not JSON is an error, not a crash", () => {
  const { client, ws } = connected();
  const errors = events(client, "error");
  ws.onmessage({ data: "{oops" });
  assert.equal(errors.length, 1);
  assert.match(errors[0].message, /not JSON/);
});

test("parameters: getParameters and setParameters as JSON, parameterValues told", () => {
  const { client, ws } = connected();
  const values = events(client, "parameters");
  client.getParameters(["/planner/w_vis"], "q1");
  client.setParameters([{ name: "/planner/w_vis", value: 2 }], "q2");
  const sent = ws.sentJson().slice(2);
  assert.deepEqual(sent, [
    { op: "getParameters", parameterNames: ["/planner/w_vis"], id: "q1" },
    { op: "setParameters", parameters: [{ name: "/planner/w_vis", value: 2 }], id: "q2" },
  ]);
  ws.text({ op: "parameterValues", parameters: [{ name: "/planner/w_vis", value: 2 }], id: "q2" });
  assert.equal(values.length, 1);
  assert.equal(values[0].id, "q2");
});
