#!/usr/bin/env node
// Oracle test of our MAVLink codec (hardware/mavlink; ctest label `oracle`): node-mavlink 2.3.0, an
// independent implementation with its definitions generated from the MAVLink XML
// (mavlink-mappings), and our codec (behind mavlink_codec_peer's JSON lines) check each other, for
// every message of the link, with values in every field (negative numbers, fractions, arrays,
// extension fields, a 50-character STATUSTEXT), in MAVLink 2 and, where the id fits, MAVLink 1,
// unsigned and signed (the key: SHA-256 of a passphrase):
//   - each message's CRC_EXTRA and payload lengths: ours against node-mavlink's MAGIC_NUMBER table
//     and its field lists;
//   - our bytes through node-mavlink's parser (its checksum and signature checks): the values we
//     encoded;
//   - node-mavlink's bytes through our StreamParser, decodePayload and SignatureVerifier: the values
//     node-mavlink encoded, its signature accepted once and refused as a replay or with another key;
//   - our encodeFrame (or Signer) of the same message and header: node-mavlink's bytes exactly.
//     node-mavlink departs from the specification twice, and there the truth is its frame mended
//     with its own checksum and signing functions: it writes a v1 frame with the extension fields
//     (the specification's v1 frame has the base fields only), and it truncates an all-zero v2
//     payload to nothing (the specification keeps its first byte).
//
// Usage: node codec.mjs /path/to/mavlink_codec_peer        (exit 0 only if every check passes)

import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { createInterface } from "node:readline";

import {
  common, MavLinkPacketParser, MavLinkPacketSignature, MavLinkPacketSplitter, MavLinkProtocolV1, MavLinkProtocolV2,
  minimal, MSG_ID_MAGIC_NUMBER, x25crc,
} from "node-mavlink";

const OVERALL_TIMEOUT_MS = 60_000;
const REQUEST_TIMEOUT_MS = 10_000;
// The link's messages (hardware/mavlink/messages.hpp).
const IDS = [0, 1, 253, 76, 77, 84, 85, 32, 31, 331, 65, 245];
const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const PASSPHRASE = "gpa console oracle";
const KEY = MavLinkPacketSignature.key(PASSPHRASE);
const WRONG_PASSPHRASE = "gpa console oracle!";
const WRONG_KEY = MavLinkPacketSignature.key(WRONG_PASSPHRASE);
const SIGNING_EPOCH_MS = Date.UTC(2015, 0, 1);
const FIFTY = "Preflight Fail: Accel 0 uncalibrated, cal required";
assert.equal(FIFTY.length, 50);

const mismatches = [];
let checks = 0;

function expectEqual(actual, expected, what) {
  checks++;
  try {
    assert.deepStrictEqual(actual, expected);
  } catch (e) {
    mismatches.push(`${what}: ${e.message}`);
    console.error(`MISMATCH ${what}:\n${e.message}\n`);
  }
}

function expectTrue(condition, what) {
  checks++;
  if (!condition) {
    mismatches.push(what);
    console.error(`MISMATCH ${what}\n`);
  }
}

// ---------------------------------------------------------------------------------------------
// The peer: our codec, one JSON request and answer a line.

function startPeer(path) {
  const child = spawn(path, [], { stdio: ["pipe", "pipe", "inherit"] });
  const waiting = [];
  createInterface({ input: child.stdout }).on("line", (line) => {
    const w = waiting.shift();
    if (!w) return;
    clearTimeout(w.timer);
    w.resolve(JSON.parse(line));
  });
  const failAll = (why) => { for (const w of waiting.splice(0)) { clearTimeout(w.timer); w.reject(new Error(why)); } };
  child.on("error", (e) => failAll(`could not run the peer ${path}: ${e.message}`));
  child.on("exit", (code, signal) => failAll(`the peer exited (${signal ?? `code ${code}`})`));
  const ask = (request) => new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`the peer did not answer within ${REQUEST_TIMEOUT_MS} ms: ` +
                                                    JSON.stringify(request).slice(0, 300))), REQUEST_TIMEOUT_MS);
    waiting.push({ resolve, reject, timer });
    child.stdin.write(JSON.stringify(request) + "\n");
  });
  return { ask, child };
}

// ---------------------------------------------------------------------------------------------
// node-mavlink's side.

// Our JSON names are the XML's (node-mavlink's `source`), except RC_CHANNELS' chan1_raw ...
// chan18_raw, which our struct keeps as the array `chan`.
const chanIndex = (clazz, f) => {
  const m = clazz.MSG_NAME === "RC_CHANNELS" && /^chan(\d+)_raw$/.exec(f.source);
  return m ? Number(m[1]) - 1 : null;
};

function oursFromNode(clazz, data) {
  const out = {};
  for (const f of clazz.FIELDS) {
    let v = data[f.name];
    if (typeof v === "bigint") {
      assert(v <= BigInt(Number.MAX_SAFE_INTEGER), `${clazz.MSG_NAME}.${f.source}: ${v} is beyond JSON's exact integers`);
      v = Number(v);
    }
    const i = chanIndex(clazz, f);
    if (i === null) out[f.source] = v;
    else (out.chan ??= [])[i] = v;
  }
  return out;
}

function nodeFromOurs(clazz, fields) {
  const data = new clazz();
  for (const f of clazz.FIELDS) {
    const i = chanIndex(clazz, f);
    let v = i === null ? fields[f.source] : fields.chan[i];
    assert(v !== undefined, `${clazz.MSG_NAME}.${f.source}: no value`);
    if (f.type.includes("int64")) v = BigInt(v);
    data[f.name] = v;
  }
  return data;
}

const baseLength = (clazz) => clazz.FIELDS.filter((f) => !f.extension)
  .reduce((n, f) => n + f.size * Math.max(f.length, 1), 0);

// What a v1 frame carries of the fields: the extensions zero.
function withoutExtensions(clazz, fields) {
  const out = structuredClone(fields);
  for (const f of clazz.FIELDS.filter((x) => x.extension)) {
    out[f.source] = f.type === "char[]" ? "" : f.length ? new Array(f.length).fill(0) : 0;
  }
  return out;
}

// Values in every field, from node-mavlink's field list: each field its own value, negative ones for
// the signed types, fractions of many magnitudes for floats; `variant` moves them all.
function valuesFor(clazz, variant) {
  const one = (type, n) => {
    const sign = n % 2 ? -1 : 1;
    switch (type) {
      case "uint8_t": case "uint8_t_mavlink_version": return ((n * 37 + 5) % 255) + 1;
      case "int8_t": return sign * (((n * 13) % 127) + 1);
      case "uint16_t": return ((n * 4099 + 7) % 65535) + 1;
      case "int16_t": return sign * (((n * 1237) % 32767) + 1);
      case "uint32_t": return ((n * 2654435761) % 0xFFFFFFFF) + 1;
      case "int32_t": return sign * (((n * 40503) % 2147483647) + 1);
      case "uint64_t": return 2 ** 52 + n * 987654321;
      case "float": return Math.fround(sign * (n * 1.37 + 0.1) * 10 ** ((n % 7) - 3));
      default: throw new Error(`${clazz.MSG_NAME}: no values for the type ${type}`);
    }
  };
  const out = {};
  clazz.FIELDS.forEach((f, k) => {
    const n = k + 1 + 29 * variant;
    const type = f.type.replace("[]", "");
    let v;
    if (f.type === "char[]") v = variant ? "EKF2 IMU0 is using GPS" : FIFTY.slice(0, f.length);
    else if (f.length) v = Array.from({ length: f.length }, (_, i) => one(type, n + 3 * i));
    else v = one(type, n);
    const i = chanIndex(clazz, f);
    if (i === null) out[f.source] = v;
    else (out.chan ??= [])[i] = v;
  });
  return out;
}

function zeroed(clazz, fields, names) {
  const out = structuredClone(fields);
  for (const f of clazz.FIELDS.filter((x) => names.includes(x.source))) {
    out[f.source] = f.type === "char[]" ? "" : f.length ? new Array(f.length).fill(0) : 0;
  }
  return out;
}

// node-mavlink's parser over a buffer: the packets it hands out and its splitter's counts.
function nodeParse(bytes) {
  return new Promise((resolve, reject) => {
    const splitter = new MavLinkPacketSplitter();
    const parser = new MavLinkPacketParser();
    const packets = [];
    splitter.on("error", reject);
    parser.on("error", reject);
    parser.on("data", (p) => packets.push(p));
    parser.on("end", () => resolve({
      packets, valid: splitter.validPackages, invalid: splitter.invalidPackages, unknown: splitter.unknownPackagesCount,
    }));
    splitter.pipe(parser);
    splitter.end(bytes);
  });
}

// node-mavlink's frame of a message: its serialiser, and its signing.
function nodeFrame(clazz, fields, h) {
  const data = nodeFromOurs(clazz, fields);
  if (h.version === 1) return new MavLinkProtocolV1(h.sysid, h.compid).serialize(data, h.seq);
  const protocol = new MavLinkProtocolV2(h.sysid, h.compid, h.signed ? MavLinkProtocolV2.IFLAG_SIGNED : 0);
  const bytes = protocol.serialize(data, h.seq);
  return h.signed ? protocol.sign(bytes, h.link_id, KEY, h.unix_ms) : bytes;
}

// node-mavlink's frame as the specification has it (see the top): a v1 frame cut to the base
// fields, an empty v2 payload given back its first byte; checksummed (and signed) again with
// node-mavlink's own x25crc and sign. null when node-mavlink's frame is the specification's.
function specFrame(clazz, nodeBytes, h) {
  const headerLength = h.version === 1 ? 6 : 10;
  const len = nodeBytes[1];
  let payload = nodeBytes.subarray(headerLength, headerLength + len);
  if (h.version === 1 && len > baseLength(clazz)) payload = payload.subarray(0, baseLength(clazz));
  else if (h.version === 2 && len === 0) payload = Buffer.from([0]);
  else return null;
  const frame = Buffer.concat([nodeBytes.subarray(0, headerLength), payload, Buffer.alloc(2)]);
  frame[1] = payload.length;
  frame.writeUInt16LE(x25crc(frame, 1, 2, clazz.MAGIC_NUMBER), frame.length - 2);
  if (!h.signed) return frame;
  return new MavLinkProtocolV2(h.sysid, h.compid, MavLinkProtocolV2.IFLAG_SIGNED).sign(frame, h.link_id, KEY, h.unix_ms);
}

// ---------------------------------------------------------------------------------------------

async function checkDefinitions(peer) {
  const { messages, error } = await peer.ask({ op: "info" });
  assert(!error, `info: ${error}`);
  expectEqual(messages.map((m) => m.id).sort((a, b) => a - b), [...IDS].sort((a, b) => a - b), "our message ids");
  for (const id of IDS) {
    const clazz = REGISTRY[id];
    const ours = messages.find((m) => m.id === id);
    if (!ours) continue;
    expectEqual(ours, {
      id, name: clazz.MSG_NAME, crc_extra: MSG_ID_MAGIC_NUMBER[id], min_length: baseLength(clazz), max_length: clazz.PAYLOAD_LENGTH,
    }, `${clazz.MSG_NAME}'s CRC_EXTRA and lengths (node-mavlink's MSG_ID_MAGIC_NUMBER and field list)`);
    expectEqual(clazz.MAGIC_NUMBER, MSG_ID_MAGIC_NUMBER[id], `${clazz.MSG_NAME}: node-mavlink's two tables`);
  }
}

// Our frame of a case through node-mavlink's parser.
async function checkOursToNode(peer, c, h, what) {
  const request = { op: "encode", message: c.clazz.MSG_NAME, fields: c.fields, seq: h.seq, sysid: h.sysid, compid: h.compid,
                    version: h.version };
  if (h.signed) Object.assign(request, { passphrase: PASSPHRASE, link_id: h.link_id, unix_ms: h.unix_ms });
  const answer = await peer.ask(request);
  if (answer.error) return expectTrue(false, `${what}: our encoder refused: ${answer.error}`);
  const bytes = Buffer.from(answer.hex, "hex");
  const parsed = await nodeParse(bytes);
  const counts = { packets: parsed.packets.length, valid: parsed.valid, invalid: parsed.invalid, unknown: parsed.unknown };
  expectEqual(counts, { packets: 1, valid: 1, invalid: 0, unknown: 0 },
              `${what}: node-mavlink's parser (checksum) on our ${answer.hex}`);
  if (parsed.packets.length !== 1) return null;
  const p = parsed.packets[0];
  expectEqual({ version: p.protocol instanceof MavLinkProtocolV2 ? 2 : 1, seq: p.header.seq, sysid: p.header.sysid,
                compid: p.header.compid, msgid: p.header.msgid, signed: p.signature !== null },
              { version: h.version, seq: h.seq, sysid: h.sysid, compid: h.compid, msgid: c.clazz.MSG_ID, signed: h.signed },
              `${what}: the header node-mavlink read from our frame`);
  if (h.signed && p.signature) {
    expectTrue(p.signature.matches(KEY), `${what}: node-mavlink refuses our signature (${p.signature})`);
    expectTrue(!p.signature.matches(WRONG_KEY), `${what}: node-mavlink accepts our signature with another key`);
    expectEqual({ linkId: p.signature.linkId, timestamp: p.signature.timestamp },
                { linkId: h.link_id, timestamp: (h.unix_ms - SIGNING_EPOCH_MS) * 100 }, `${what}: our signature block`);
  }
  expectEqual(oursFromNode(c.clazz, p.protocol.data(p.payload, c.clazz)),
              h.version === 1 ? withoutExtensions(c.clazz, c.fields) : c.fields,
              `${what}: the values node-mavlink decoded from our frame`);
  return bytes;
}

// node-mavlink's frame of a case through our parser, decoder and verifier; and our bytes of it.
async function checkNodeToOurs(peer, c, h, what, oursBytes) {
  const bytes = nodeFrame(c.clazz, c.fields, h);
  const hex = bytes.toString("hex");
  const request = { op: "decode", hex };
  if (h.signed) request.passphrase = PASSPHRASE;
  const answer = await peer.ask(request);
  if (answer.error) return expectTrue(false, `${what}: our decoder refused node-mavlink's ${hex}: ${answer.error}`);
  expectEqual(answer.counters, { frames: 1, bad_checksum: 0, unknown_message: 0, bad_length: 0, bad_flags: 0, bytes_skipped: 0 },
              `${what}: our parser's counters on node-mavlink's ${hex}`);
  if (answer.frames.length === 1) {
    const f = answer.frames[0];
    const expected = { version: h.version, seq: h.seq, sysid: h.sysid, compid: h.compid, msgid: c.clazz.MSG_ID,
                       message: c.clazz.MSG_NAME, signed: h.signed, fields: c.fields };
    if (h.signed) {
      Object.assign(expected, { link_id: h.link_id, timestamp: (h.unix_ms - SIGNING_EPOCH_MS) * 100, signature: "" });
    }
    expectEqual(f, expected, `${what}: what we decoded of node-mavlink's frame`);
  }
  if (h.signed) {
    const replay = await peer.ask({ op: "decode", hex, passphrase: PASSPHRASE });
    expectTrue(/^replayed or old timestamp/.test(replay.frames?.[0]?.signature),
               `${what}: node-mavlink's frame again: ${JSON.stringify(replay.frames?.[0]?.signature ?? replay.error)}`);
    const wrong = await peer.ask({ op: "decode", hex, passphrase: WRONG_PASSPHRASE });
    expectTrue(/^bad signature/.test(wrong.frames?.[0]?.signature),
               `${what}: node-mavlink's frame with another key: ${JSON.stringify(wrong.frames?.[0]?.signature ?? wrong.error)}`);
  }
  // Byte for byte.
  const spec = specFrame(c.clazz, bytes, h);
  if (oursBytes) {
    expectEqual(oursBytes.toString("hex"), (spec ?? bytes).toString("hex"),
                `${what}: our frame against node-mavlink's${spec ? " (mended to the specification)" : ""}`);
  }
  return spec !== null;
}

function cases() {
  const list = [];
  for (const id of IDS) {
    const clazz = REGISTRY[id];
    for (const variant of [0, 1]) list.push({ clazz, what: `values ${variant}`, fields: valuesFor(clazz, variant) });
  }
  const text = REGISTRY[253], ack = REGISTRY[77], att = REGISTRY[31], hb = REGISTRY[0], ext = REGISTRY[245];
  list.push({ clazz: text, what: "50 characters, extensions zero", fields: zeroed(text, valuesFor(text, 0), ["id", "chunk_seq"]) });
  list.push({ clazz: text, what: "empty text", fields: zeroed(text, valuesFor(text, 1), ["text"]) });
  list.push({ clazz: ack, what: "extensions zero", fields: zeroed(ack, valuesFor(ack, 0), ["progress", "result_param2",
                                                                                         "target_system", "target_component"]) });
  list.push({ clazz: att, what: "trailing zeros", fields: zeroed(att, valuesFor(att, 1), ["yawspeed", "repr_offset_q"]) });
  list.push({ clazz: hb, what: "trailing zeros", fields: zeroed(hb, valuesFor(hb, 0), ["base_mode", "system_status",
                                                                                      "mavlink_version"]) });
  list.push({ clazz: ext, what: "all zero", fields: zeroed(ext, valuesFor(ext, 0), ["vtol_state", "landed_state"]) });
  return list;
}

async function main() {
  const peerPath = process.argv[2];
  if (!peerPath) {
    console.error("usage: node codec.mjs /path/to/mavlink_codec_peer");
    process.exit(2);
  }
  const peer = startPeer(peerPath);
  setTimeout(() => {
    console.error(`mavlink codec oracle: not done within ${OVERALL_TIMEOUT_MS} ms`);
    peer.child.kill();
    process.exit(1);
  }, OVERALL_TIMEOUT_MS).unref();

  await checkDefinitions(peer);
  let frames = 0, mended = 0, n = 0;
  const messages = new Set();
  for (const c of cases()) {
    messages.add(c.clazz.MSG_NAME);
    for (const version of c.clazz.MSG_ID < 256 ? [2, 1] : [2]) {
      for (const signed of version === 2 ? [false, true] : [false]) {
        n++;
        const h = { version, signed, seq: (n * 11) % 256, sysid: 1 + ((n * 7) % 254), compid: (n * 13) % 256,
                    link_id: (n * 5) % 256, unix_ms: Date.UTC(2025, 5, 1) + n * 1000 + (n % 7) };
        const what = `${c.clazz.MSG_NAME} (${c.what}), v${version}${signed ? " signed" : ""}`;
        const oursBytes = await checkOursToNode(peer, c, h, what);
        if (await checkNodeToOurs(peer, c, h, what, oursBytes)) mended++;
        frames++;
      }
    }
  }
  peer.child.stdin.end();
  console.log(`mavlink codec oracle: ${messages.size} messages, ${frames} frames checked both ways ` +
              `(${mended} against node-mavlink's frame mended to the specification), ${checks} checks, ` +
              `${mismatches.length} mismatches`);
  if (messages.size !== IDS.length) mismatches.push(`${messages.size} messages checked, expected ${IDS.length}`);
  process.exit(mismatches.length ? 1 : 0);
}

main().catch((e) => {
  console.error(`mavlink codec oracle: ${e.stack ?? e}`);
  process.exit(1);
});
