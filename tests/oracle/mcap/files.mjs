#!/usr/bin/env node
// Oracle test of our MCAP writer and reader (ctest label `oracle`): Foxglove's @mcap/core 2.2.2 (its
// McapIndexedReader, McapStreamReader and McapWriter; zstd through @foxglove/wasm-zstd, lz4 frames
// through lz4js and @foxglove/wasm-lz4) and ours (behind mcap_peer's `write` and `read`, each of
// which prints a JSON manifest of what it wrote or read) check each other:
//   a. our writer, zstd, lz4 and uncompressed, chunks of 4 KiB and 1 MiB (two seeds each): both of
//      @mcap/core's readers give back the manifest exactly (header, schemas, channels with their
//      metadata, every message's fields and bytes: indexed in log-time order with ties in file
//      order, streamed in file order; attachments; metadata), and the file's indexes hold up: the
//      statistics (counts, per-channel counts, first and last log time), one chunk index per chunk
//      agreeing with the chunk (offsets, sizes, compression: the one asked for, times), message
//      indexes that cover each chunk's messages, where its chunk index says, summary offsets for
//      every group of the summary (these two through our own walk over the records), and the data
//      section's CRC where written (the readers check the summary's and the chunks');
//   b. @mcap/core's McapWriter, chunked with zstd, lz4 and none, unchunked, and a file of edge
//      cases (u64 times past 2^53 and 2^63, a sequence of 2^32-1, empty messages and attachments,
//      a schema and a channel that only the summary has, channel id 0, a channel without a schema):
//      our reader gives back what was written (first checked against @mcap/core's own readers);
//   c. a zstd file of ours cut short (in the magic, the header, a chunk, after a chunk, after its
//      message indexes, at DataEnd, in the summary, the footer and the closing magic): the stream
//      reader gives back the complete chunks' messages, a prefix of the manifest's, and so does our
//      reader, which refuses the file naming the byte offset where its good bytes end.
// The JSON messages of our files are also checked against their JSON schemas (Ajv), for the record.
//
// Usage: node files.mjs /path/to/mcap_peer        (exit 0 only if every check passes)
//   MCAP_ORACLE_KEEP=1 keeps the files in the temporary folder (kept anyway when a check fails).

import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { mkdtemp, open, readFile, rm, writeFile } from "node:fs/promises";
import { tmpdir } from "node:os";
import { join } from "node:path";

import { McapWriter, Opcode, TempBuffer } from "@mcap/core";
import zstd from "@foxglove/wasm-zstd";
import lz4 from "lz4js";

import { countsByTopic, readIndexed, readStreamed, validateJsonMessages } from "./mcap_oracle.mjs";

const OVERALL_TIMEOUT_MS = 60_000;
const PEER_TIMEOUT_MS = 20_000;
const COMPRESSIONS = ["zstd", "lz4", "none"];
// Chunk sizes and the seeds for each.
const CHUNK_SIZES = [4096, 1048576];
const SEEDS = { 4096: [1, 2], 1048576: [3, 4] };
const MAX_LISTED = 5;
const U64_MAX = (1n << 64n) - 1n;

const mismatches = [];
let checks = 0;
const children = new Set();

function fail(what, detail) {
  mismatches.push(what);
  console.error(`MISMATCH ${what}${detail ? `:\n${detail}` : ""}\n`);
}

function expectEqual(actual, expected, what) {
  checks++;
  try {
    assert.deepStrictEqual(actual, expected);
  } catch (e) {
    fail(what, e.message);
  }
}

function expectTrue(condition, what) {
  checks++;
  if (!condition) fail(what);
}

// ---------------------------------------------------------------------------------------------
// The peer.

function runPeer(peer, args) {
  return new Promise((resolve) => {
    const child = spawn(peer, args, { stdio: ["ignore", "pipe", "pipe"] });
    children.add(child);
    const out = [], err = [];
    child.stdout.on("data", (b) => out.push(b));
    child.stderr.on("data", (b) => err.push(b));
    const timer = setTimeout(() => child.kill("SIGKILL"), PEER_TIMEOUT_MS);
    const done = (code, signal, error) => {
      clearTimeout(timer);
      children.delete(child);
      resolve({ code, signal, error, stdout: Buffer.concat(out).toString("utf8"), stderr: Buffer.concat(err).toString("utf8") });
    };
    child.on("error", (e) => done(null, null, e.message));
    child.on("close", (code, signal) => done(code, signal, null));
  });
}

const exitOf = (r) => r.error ? `could not run: ${r.error}` : r.signal ? `killed by ${r.signal}` : `exit ${r.code}`;
const firstLines = (s, n = 3) => s.trim().split("\n").slice(0, n).join(" | ").slice(0, 400);

// `mcap_peer ARGS`, which must succeed and print one JSON document; null (and a mismatch) if not.
async function peerManifest(peer, args, what) {
  const r = await runPeer(peer, args);
  checks++;
  if (r.code !== 0) {
    fail(`${what}: mcap_peer ${args.join(" ")}: ${exitOf(r)}`, firstLines(r.stderr, 10));
    return null;
  }
  try {
    return JSON.parse(r.stdout);
  } catch (e) {
    fail(`${what}: mcap_peer ${args.join(" ")} printed no JSON (${e.message})`, r.stdout.slice(0, 300));
    return null;
  }
}

// ---------------------------------------------------------------------------------------------
// What a file holds, in one comparable form: times as decimal strings, bytes as base64, maps as
// sorted [key, value] pairs.

const b64 = (u8) => (typeof u8 === "string" ? u8 : Buffer.from(u8.buffer, u8.byteOffset, u8.byteLength).toString("base64"));
const base64Length = (s) => (s.length / 4) * 3 - (s.endsWith("==") ? 2 : s.endsWith("=") ? 1 : 0);
const entries = (map) => [...map].sort(([a], [b]) => (a < b ? -1 : a > b ? 1 : 0));

function canonical({ header, schemas, channels, messages, attachments, metadata }) {
  return {
    header: header && { profile: header.profile, library: header.library },
    schemas: [...schemas].map((s) => ({ id: s.id, name: s.name, encoding: s.encoding, data: b64(s.data) }))
      .sort((a, b) => a.id - b.id),
    channels: [...channels].map((c) => ({ id: c.id, topic: c.topic, schemaId: c.schemaId, messageEncoding: c.messageEncoding,
                                          metadata: entries(c.metadata) })).sort((a, b) => a.id - b.id),
    messages: messages.map((m) => ({ channelId: m.channelId, sequence: m.sequence, logTime: String(m.logTime),
                                     publishTime: String(m.publishTime), data: b64(m.data) })),
    attachments: attachments.map((a) => ({ name: a.name, mediaType: a.mediaType, logTime: String(a.logTime),
                                           createTime: String(a.createTime), data: b64(a.data) })),
    metadata: metadata.map((m) => ({ name: m.name, metadata: entries(m.metadata) })),
  };
}

const ofResult = (r) => canonical({ ...r, schemas: r.schemas.values(), channels: r.channels.values() });

// A manifest's time: a u64 in a decimal string; anything else is kept as a description, to differ.
const timeOf = (v) => (typeof v === "string" && /^\d+$/.test(v) && BigInt(v) <= U64_MAX ? BigInt(v)
  : `not a u64 decimal string: ${JSON.stringify(v)}`);
// A manifest's bytes stay in their base64, as the canonical form has them (Buffer's: standard, padded);
// spelt another way, they differ, and the difference says so.
const base64Of = (v) => (typeof v === "string" ? v : `not a base64 string: ${JSON.stringify(v)}`);
const mapOf = (v) => new Map(Object.entries(v ?? {}));

function ofManifest(m) {
  return canonical({
    header: { profile: m.profile, library: m.library },
    schemas: (m.schemas ?? []).map((s) => ({ id: s.id, name: s.name, encoding: s.encoding, data: base64Of(s.data_base64) })),
    channels: (m.channels ?? []).map((c) => ({ id: c.id, topic: c.topic, schemaId: c.schema_id,
                                               messageEncoding: c.message_encoding, metadata: mapOf(c.metadata) })),
    messages: (m.messages ?? []).map((x) => ({ channelId: x.channel_id, sequence: x.sequence, logTime: timeOf(x.log_time),
                                               publishTime: timeOf(x.publish_time), data: base64Of(x.data_base64) })),
    attachments: (m.attachments ?? []).map((a) => ({ name: a.name, mediaType: a.media_type, logTime: timeOf(a.log_time),
                                                     createTime: timeOf(a.create_time), data: base64Of(a.data_base64) })),
    metadata: (m.metadata ?? []).map((x) => ({ name: x.name, metadata: mapOf(x.metadata) })),
  });
}

// Stable: equal log times keep their order.
const byLogTime = (messages) => [...messages].sort((a, b) => {
  const d = BigInt(a.logTime) - BigInt(b.logTime);
  return d < 0n ? -1 : d > 0n ? 1 : 0;
});

function describe(key, v) {
  if (key === "data" && typeof v === "string") return `${Buffer.from(v, "base64").length} bytes`;
  const s = JSON.stringify(v);
  return s === undefined ? "undefined" : s.length > 120 ? `${s.slice(0, 100)}... (${s.length} characters)` : s;
}

// Equal canonical values: strings (the long base64 ones among them) compared as they are, the rest
// (numbers, [key, value] pairs) through JSON.
const sameValue = (a, b) => (typeof a === "string" || typeof b === "string" ? a === b : JSON.stringify(a) === JSON.stringify(b));

function sameItem(a, b) {
  if (a === undefined || b === undefined || a === null || b === null || typeof a !== "object") return sameValue(a, b);
  const keys = Object.keys(a);
  return keys.length === Object.keys(b).length && keys.every((k) => Object.hasOwn(b, k) && sameValue(a[k], b[k]));
}

function fieldDiffs(actual, expected) {
  const keys = new Set([...Object.keys(actual ?? {}), ...Object.keys(expected ?? {})]);
  const out = [];
  for (const k of keys) {
    const a = actual?.[k], e = expected?.[k];
    if (sameValue(a, e)) continue;
    let d = `${k}: ${describe(k, a)}, expected ${describe(k, e)}`;
    if (k === "data" && typeof a === "string" && typeof e === "string") {
      const x = Buffer.from(a, "base64"), y = Buffer.from(e, "base64");
      let i = 0;
      while (i < x.length && i < y.length && x[i] === y[i]) i++;
      d += x.equals(y) ? " (the same bytes, spelt in other base64)" : ` (first difference at byte ${i})`;
    }
    out.push(d);
  }
  return out.join("; ");
}

// Two lists, item by item: one check; the first few differing items, by field, and how many differ.
function expectList(actual, expected, what, label = (i) => `#${i}`) {
  checks++;
  const lines = [];
  let differing = 0;
  if (actual.length !== expected.length) lines.push(`${actual.length} items, expected ${expected.length}`);
  for (let i = 0; i < Math.max(actual.length, expected.length); i++) {
    if (sameItem(actual[i], expected[i])) continue;
    differing++;
    if (differing <= MAX_LISTED) {
      lines.push(i >= actual.length ? `${label(i, expected[i])}: missing (expected ${describe("", expected[i])})`
        : i >= expected.length ? `${label(i, actual[i])}: extra (${describe("", actual[i])})`
          : `${label(i, expected[i])}: ${fieldDiffs(actual[i], expected[i])}`);
    }
  }
  if (differing > MAX_LISTED) lines.push(`... ${differing} items differ in all`);
  if (lines.length) fail(what, lines.join("\n"));
}

const messageLabel = (i, m) => `message #${i} (channel ${m?.channelId}, sequence ${m?.sequence}, log time ${m?.logTime})`;

// Everything of `actual` against `expected` (both canonical). messages: "same" or "byLogTime"
// (expected's in log-time order) or "skip".
function expectSameFile(actual, expected, what, { messages = "same" } = {}) {
  expectEqual(actual.header, expected.header, `${what}: header`);
  expectList(actual.schemas, expected.schemas, `${what}: schemas`, (i, s) => `schema ${s?.id}`);
  expectList(actual.channels, expected.channels, `${what}: channels`, (i, c) => `channel ${c?.id} (${c?.topic})`);
  if (messages !== "skip") {
    expectList(actual.messages, messages === "byLogTime" ? byLogTime(expected.messages) : expected.messages,
               `${what}: messages${messages === "byLogTime" ? " (in log-time order)" : ""}`, messageLabel);
  }
  expectList(actual.attachments, expected.attachments, `${what}: attachments`, (i, a) => `attachment #${i} (${a?.name})`);
  expectList(actual.metadata, expected.metadata, `${what}: metadata`, (i, m) => `metadata #${i} (${m?.name})`);
}

// ---------------------------------------------------------------------------------------------
// The file's own structure, against the manifest and through our walk over its records.

// Top-level records between two file offsets, in `bytes`, which hold the file from offset `base`:
// [{opcode, start, length}] (start: the file offset; length: the whole record's).
function walkRecords(bytes, from, to, base = 0n) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const out = [];
  let at = from;
  while (at < to) {
    if (at + 9n > to) throw new Error(`a record's opcode and length at ${at} run past ${to}`);
    const i = Number(at - base);
    const length = 9n + view.getBigUint64(i + 1, true);
    out.push({ opcode: bytes[i], start: at, length });
    at += length;
  }
  if (at !== to) throw new Error(`the records from ${from} run to ${at}, past ${to}`);
  return out;
}

// Consecutive records of one opcode, as a SummaryOffset would have them.
function groupsOf(records) {
  const groups = [];
  for (const r of records) {
    const last = groups.at(-1);
    if (last && last.groupOpcode === r.opcode) last.groupLength += r.length;
    else groups.push({ groupOpcode: r.opcode, groupStart: r.start, groupLength: r.length });
  }
  return groups;
}

const opcodeName = (op) => Object.keys(Opcode).find((k) => Opcode[k] === op && k !== "MIN" && k !== "MAX") ?? `0x${op.toString(16)}`;
const plain = (o) => JSON.parse(JSON.stringify(o, (k, v) => (typeof v === "bigint" ? String(v) : v instanceof Map ? entries(v) : v)));

async function expectStructure(path, indexed, streamed, expected, compression, what) {
  const messages = expected.messages;
  const times = messages.map((m) => BigInt(m.logTime));
  const perChannel = new Map();
  for (const m of messages) perChannel.set(m.channelId, (perChannel.get(m.channelId) ?? 0n) + 1n);

  // Statistics.
  const s = indexed.statistics;
  expectTrue(s !== undefined, `${what}: a Statistics record`);
  if (s) {
    expectEqual(plain({ messageCount: s.messageCount, schemaCount: s.schemaCount, channelCount: s.channelCount,
                        attachmentCount: s.attachmentCount, metadataCount: s.metadataCount, chunkCount: s.chunkCount }),
                plain({ messageCount: BigInt(messages.length), schemaCount: expected.schemas.length,
                        channelCount: expected.channels.length, attachmentCount: expected.attachments.length,
                        metadataCount: expected.metadata.length, chunkCount: indexed.chunkIndexes.length }),
                `${what}: statistics' counts (chunkCount: the chunk indexes')`);
    expectEqual(plain(entries(new Map([...s.channelMessageCounts].filter(([, n]) => n !== 0n)))), plain(entries(perChannel)),
                `${what}: statistics' channel message counts`);
    if (times.length) {
      expectEqual(plain({ messageStartTime: s.messageStartTime, messageEndTime: s.messageEndTime }),
                  plain({ messageStartTime: times.reduce((a, b) => (b < a ? b : a)), messageEndTime: times.reduce((a, b) => (b > a ? b : a)) }),
                  `${what}: statistics' first and last log time`);
    }
  }

  // Chunks: each chunk index against its chunk, as the stream reader found it.
  expectEqual(streamed.chunks.length, indexed.chunkIndexes.length, `${what}: chunks in the data, chunk indexes in the summary`);
  expectEqual(streamed.unchunkedMessages, 0, `${what}: messages outside chunks`);
  const want = compression === "none" ? "" : compression;
  expectEqual([...new Set(indexed.chunkIndexes.map((c) => c.compression))], indexed.chunkIndexes.length ? [want] : [],
              `${what}: the chunk indexes' compression`);
  expectEqual([...new Set(streamed.chunks.map((c) => c.compression))], streamed.chunks.length ? [want] : [],
              `${what}: the chunks' compression`);
  const fromIndexes = [], fromChunks = [], messageTimes = [], chunkTimes = [];
  streamed.chunks.forEach((c, k) => {
    const ci = indexed.chunkIndexes[k];
    const own = streamed.messages.slice(c.firstMessage, c.firstMessage + c.messages);
    const ts = own.map((m) => m.logTime);
    const channels = [...new Set(own.map((m) => m.channelId))].sort((a, b) => a - b);
    fromChunks.push(plain({ end: c.endOffset, compression: c.compression, compressedSize: c.compressedSize,
                            uncompressedSize: c.uncompressedSize, messageStartTime: c.messageStartTime, messageEndTime: c.messageEndTime,
                            channels }));
    fromIndexes.push(ci && plain({ end: ci.chunkStartOffset + ci.chunkLength, compression: ci.compression,
                                   compressedSize: ci.compressedSize, uncompressedSize: ci.uncompressedSize,
                                   messageStartTime: ci.messageStartTime, messageEndTime: ci.messageEndTime,
                                   channels: [...ci.messageIndexOffsets.keys()].sort((a, b) => a - b) }));
    // The chunk's own times, from its messages.
    if (ts.length) {
      chunkTimes.push(plain({ chunk: k, messageStartTime: c.messageStartTime, messageEndTime: c.messageEndTime }));
      messageTimes.push(plain({ chunk: k, messageStartTime: ts.reduce((a, b) => (b < a ? b : a)), messageEndTime: ts.reduce((a, b) => (b > a ? b : a)) }));
    }
  });
  expectList(fromIndexes, fromChunks, `${what}: chunk indexes against their chunks (end offset, sizes, times, channels)`,
             (k) => `chunk ${k}`);
  expectList(chunkTimes, messageTimes, `${what}: each chunk's first and last log time against its messages'`, (k) => `chunk ${k}`);

  // Message indexes: per chunk and channel, the log times of the chunk's messages (as multisets).
  const idx = [], own = [];
  streamed.chunks.forEach((c, k) => {
    const msgs = streamed.messages.slice(c.firstMessage, c.firstMessage + c.messages);
    const ids = [...new Set([...msgs.map((m) => m.channelId), ...c.messageIndexes.map((m) => m.channelId)])].sort((a, b) => a - b);
    for (const id of ids) {
      const sorted = (list) => list.sort((a, b) => (a < b ? -1 : a > b ? 1 : 0)).map(String);
      const entriesOf = c.messageIndexes.filter((m) => m.channelId === id).flatMap((m) => m.records);
      idx.push({ chunk: k, channel: id, logTimes: sorted(entriesOf.map(([t]) => t)),
                 distinctOffsets: new Set(entriesOf.map(([, o]) => o)).size === entriesOf.length });
      const logTimes = sorted(msgs.filter((m) => m.channelId === id).map((m) => m.logTime));
      own.push({ chunk: k, channel: id, logTimes, distinctOffsets: true });
    }
  });
  expectList(idx, own, `${what}: message indexes against their chunks' messages`, (i, x) => `chunk ${x?.chunk} channel ${x?.channel}`);

  // The chunk indexes' message index offsets and lengths, through our walk: each offset at the
  // channel's MessageIndex record, the length exactly that of the MessageIndex records after the chunk.
  const handle = await open(path, "r");
  const range = async (from, to) => {
    const b = Buffer.alloc(Number(to - from));
    await handle.read(b, 0, b.length, Number(from));
    return b;
  };
  const pointed = [], found = [];
  for (const [k, ci] of indexed.chunkIndexes.entries()) {
    const end = ci.chunkStartOffset + ci.chunkLength;
    const at = await range(end, end + ci.messageIndexLength);
    let records;
    try {
      records = walkRecords(at, end, end + ci.messageIndexLength, end);
    } catch (e) {
      records = [{ opcode: -1, start: end, length: 0n, error: e.message }];
    }
    pointed.push(plain({ chunk: k, records: [...new Set(records.map((r) => r.error ?? opcodeName(r.opcode)))],
                         offsets: [...ci.messageIndexOffsets].sort(([a], [b]) => a - b) }));
    const ours = records.filter((r) => r.opcode === Opcode.MESSAGE_INDEX)
      .map((r) => [at.readUInt16LE(Number(r.start - end) + 9), r.start]);
    found.push(plain({ chunk: k, records: ci.messageIndexLength ? ["MESSAGE_INDEX"] : [], offsets: ours.sort(([a], [b]) => a - b) }));
  }
  expectList(pointed, found, `${what}: chunk indexes' message index offsets and length against the records after each chunk`,
             (k) => `chunk ${k}`);

  // The summary: DataEnd just before it; summary offsets for each group of records in it.
  const footer = indexed.footer;
  const size = indexed.size;
  const tail = await range(indexed.dataEndOffset, size);  // DataEnd, the summary and its offsets, the footer, the magic
  await handle.close();
  expectEqual(plain({ dataEndOpcode: opcodeName(tail[0]), dataEndEnd: streamed.dataEnd?.endOffset }),
              plain({ dataEndOpcode: "DATA_END", dataEndEnd: footer.summaryStart }),
              `${what}: DataEnd, and the summary (the footer's summary_start) right after it`);
  expectTrue(footer.summaryOffsetStart !== 0n, `${what}: a summary offset section (the footer's summary_offset_start)`);
  if (footer.summaryOffsetStart !== 0n) {
    try {
      const footerStart = size - 8n - 29n;
      const groups = groupsOf(walkRecords(tail, footer.summaryStart, footer.summaryOffsetStart, indexed.dataEndOffset));
      const offsets = walkRecords(tail, footer.summaryOffsetStart, footerStart, indexed.dataEndOffset);
      expectEqual([...new Set(offsets.map((r) => opcodeName(r.opcode)))], ["SUMMARY_OFFSET"],
                  `${what}: the summary offset section holds summary offsets only`);
      const name = (g) => ({ ...plain(g), groupOpcode: opcodeName(g.groupOpcode) });
      expectList(streamed.summaryOffsets.map(name), groups.map(name), `${what}: summary offsets against the summary's groups`,
                 (i, g) => `group ${g?.groupOpcode}`);
      const present = groups.map((g) => opcodeName(g.groupOpcode));
      for (const op of ["SCHEMA", "CHANNEL", "STATISTICS", "CHUNK_INDEX", "ATTACHMENT_INDEX", "METADATA_INDEX"]) {
        const has = op === "ATTACHMENT_INDEX" ? expected.attachments.length : op === "METADATA_INDEX" ? expected.metadata.length : 1;
        if (has) expectTrue(present.includes(op) && indexed.summaryOffsetsByOpcode.has(Opcode[op]), `${what}: the summary has ${op} records, with a summary offset`);
      }
    } catch (e) {
      fail(`${what}: our walk over the summary`, e.message);
    }
  }

  // CRCs: the readers check the summary's and the chunks'; the data section's here.
  const crcs = indexed.dataSectionCrc;
  const hex = (n) => `0x${n.toString(16).padStart(8, "0")}`;
  if (crcs.stored !== 0) {
    expectEqual(hex(crcs.stored), hex(crcs.computed), `${what}: the data section CRC (DataEnd's, expected: the bytes' before it)`);
  }
  return {
    dataCrc: crcs.stored !== 0, summaryCrc: footer.summaryCrc !== 0,
    chunkCrcs: streamed.chunks.filter((c) => c.uncompressedCrc !== 0).length, chunks: streamed.chunks.length,
  };
}

// ---------------------------------------------------------------------------------------------
// a. Our writer, read by @mcap/core.

// One file of ours against its manifest.
async function checkOurFile({ path, what, compression, chunkSize }, manifest) {
  if (!manifest) return null;
  const expected = ofManifest(manifest);
  let indexed, streamed;
  try {
    indexed = await readIndexed(path);
  } catch (e) {
    fail(`${what}: McapIndexedReader refuses the file`, e.message);
  }
  try {
    streamed = await readStreamed(path);
  } catch (e) {
    fail(`${what}: McapStreamReader refuses the file`, e.message);
  }
  if (indexed) expectSameFile(ofResult(indexed), expected, `${what}, McapIndexedReader`, { messages: "byLogTime" });
  if (streamed) {
    expectSameFile(ofResult(streamed), expected, `${what}, McapStreamReader`);
    expectTrue(streamed.complete, `${what}: McapStreamReader reached the footer and the closing magic`);
  }
  if (!indexed || !streamed) return null;
  const topics = countsByTopic({ messages: expected.messages, channels: new Map(expected.channels.map((c) => [c.id, c])) });
  expectEqual({ indexed: countsByTopic(indexed), streamed: countsByTopic(streamed) }, { indexed: topics, streamed: topics },
              `${what}: messages per topic`);
  const crcs = await expectStructure(path, indexed, streamed, expected, compression, what);
  const schemaCheck = validateJsonMessages(streamed);
  const big = expected.messages.filter((m) => base64Length(m.data) > chunkSize).length;
  const empty = expected.messages.filter((m) => m.data === "").length;
  console.log(`${what}: ${expected.messages.length} messages (${empty} empty, ${big} larger than a chunk) on ` +
              `${expected.channels.length} channels, ${crcs.chunks} chunks, ${expected.attachments.length} attachments, ` +
              `${expected.metadata.length} metadata; CRCs: data section ${crcs.dataCrc ? "yes" : "no"}, summary ` +
              `${crcs.summaryCrc ? "yes" : "no"}, chunks ${crcs.chunkCrcs}/${crcs.chunks}; JSON messages against their ` +
              `schemas: ${schemaCheck.checked - schemaCheck.total}/${schemaCheck.checked} valid`);
  for (const f of schemaCheck.failures.slice(0, 3)) {
    console.log(`  (for the record) ${f.topic} sequence ${f.sequence}, log time ${f.logTime}: ${f.errors.slice(0, 3).join("; ")}`);
  }
  return { path, manifest: expected, indexed, streamed };
}

// Every compression, chunk size and seed; the next file written while this one is read. Returns
// the first zstd file with small chunks, for part c.
async function checkOurWriter(peer, dir) {
  const jobs = [];
  for (const compression of COMPRESSIONS) {
    for (const chunkSize of CHUNK_SIZES) {
      for (const seed of SEEDS[chunkSize]) {
        jobs.push({ compression, chunkSize, seed, path: join(dir, `ours-${compression}-${chunkSize}-${seed}.mcap`),
                    what: `our writer (${compression}, chunks of ${chunkSize}, seed ${seed})` });
      }
    }
  }
  const write = (j) => peerManifest(peer, ["write", j.path, "--compression", j.compression, "--chunk-size", String(j.chunkSize),
                                           "--seed", String(j.seed)], j.what);
  let truncation = null;
  let next = write(jobs[0]);
  for (let i = 0; i < jobs.length; i++) {
    const manifest = await next;
    if (i + 1 < jobs.length) next = write(jobs[i + 1]);
    const file = await checkOurFile(jobs[i], manifest);
    if (file && !truncation && jobs[i].compression === "zstd" && jobs[i].chunkSize === CHUNK_SIZES[0]) truncation = file;
  }
  return truncation;
}

// ---------------------------------------------------------------------------------------------
// b. @mcap/core's writer, read by ours.

// xorshift32: the same content from the same seed.
function random(seed) {
  let x = (seed * 2654435761) >>> 0 || 1;
  const next = () => {
    x ^= x << 13; x >>>= 0;
    x ^= x >>> 17;
    x ^= x << 5; x >>>= 0;
    return x / 4294967296;
  };
  const int = (lo, hi) => lo + Math.floor(next() * (hi - lo + 1));
  const bytes = (n) => Uint8Array.from({ length: n }, () => int(0, 255));
  return { next, int, bytes };
}

const text = (s) => new TextEncoder().encode(s);
const json = (v) => text(JSON.stringify(v));

const POSE_SCHEMA = {
  $schema: "http://json-schema.org/draft-07/schema#", title: "gpa.Pose", type: "object",
  properties: { timestamp: { type: "object", properties: { sec: { type: "integer" }, nsec: { type: "integer" } },
                             required: ["sec", "nsec"] },
                frame_id: { type: "string" },
                position: { type: "object", properties: { x: { type: "number" }, y: { type: "number" }, z: { type: "number" } } } },
  required: ["timestamp", "frame_id", "position"],
};
const TELEMETRY_SCHEMA = {
  $schema: "https://json-schema.org/draft/2020-12/schema", title: "gpa.Telemetry", type: "object",
  properties: { battery: { type: "number", minimum: 0, maximum: 1 }, mode: { enum: ["hover", "cruise", "land"] },
                note: { type: "string" }, cells: { type: "array", prefixItems: [{ type: "number" }] } },
  required: ["battery", "mode"],
};

// A file's worth of content for McapWriter, and the order to add it in: schema ids 1.. and channel
// ids 0.. in the order McapWriter hands them out.
function dataset(seed, { chunkSize, edge = false, attachmentsFirst = false }) {
  const r = random(seed);
  const schemas = [
    { id: 1, name: "gpa.Pose", encoding: "jsonschema", data: json(POSE_SCHEMA) },
    { id: 2, name: "gpa.Telemetry", encoding: "jsonschema", data: json(TELEMETRY_SCHEMA) },
    { id: 3, name: "std_msgs/msg/String", encoding: "ros2msg", data: text("string data\n") },
    { id: 4, name: "foxglove.CompressedImage", encoding: "protobuf", data: r.bytes(300) },
  ];
  const channels = [
    { id: 0, topic: "/pose", schemaId: 1, messageEncoding: "json", metadata: new Map([["frame_id", "map"], ["unit", "m"]]) },
    { id: 1, topic: "/telemetry", schemaId: 2, messageEncoding: "json", metadata: new Map() },
    { id: 2, topic: "/telemetry/backup", schemaId: 2, messageEncoding: "json", metadata: new Map([["名前", "ドローン 🚁"]]) },
    { id: 3, topic: "/chatter", schemaId: 3, messageEncoding: "cdr", metadata: new Map([["", "empty key"], ["k", ""]]) },
    { id: 4, topic: "/camera", schemaId: 4, messageEncoding: "protobuf", metadata: new Map([["fps", "30"]]) },
    { id: 5, topic: "/raw", schemaId: 0, messageEncoding: "x-gpa-raw", metadata: new Map() },
  ];
  if (edge) {
    schemas.push({ id: 5, name: "unused", encoding: "jsonschema", data: json({ type: "null" }) });
    channels.push({ id: 6, topic: "/silent", schemaId: 1, messageEncoding: "json", metadata: new Map([["why", "no messages"]]) });
  }
  const seq = new Map(channels.map((c) => [c.id, c.id === 3 ? 0xFFFFFFF0 : 0]));
  const base = 1_750_000_000_000_000_000n + BigInt(seed) * 1_000_000_000n;
  const lag = [0n, 3_000_000n, 7_500_000n, 0n, 40_000_000n, 1n];  // ns behind the clock, per channel: out of order across channels
  const messages = [];
  const count = edge ? 400 : 2000;
  for (let i = 0; i < count; i++) {
    const channelId = r.int(0, 5);
    const clock = base + BigInt(i) * 1_000_000n;
    let logTime = clock - lag[channelId];
    if (i % 97 === 0 && messages.length) logTime = messages.at(-1).logTime;  // equal log times
    const sec = Number(logTime / 1_000_000_000n), nsec = Number(logTime % 1_000_000_000n);
    let data;
    switch (channelId) {
      case 0: data = json({ timestamp: { sec, nsec }, frame_id: "map", position: { x: r.next() * 100, y: -r.next(), z: r.int(0, 120) } }); break;
      case 1: case 2: data = json({ battery: r.next(), mode: ["hover", "cruise", "land"][r.int(0, 2)], note: "é".repeat(r.int(0, 40)),
                                    cells: [3.7 + r.next() / 2] }); break;
      case 3: data = r.int(0, 9) === 0 ? new Uint8Array(0) : r.bytes(r.int(1, 64)); break;
      case 4: data = r.int(0, 7) === 0 ? new Uint8Array(0) : r.bytes(i % 400 === 123 ? chunkSize + r.int(1, 5000) : r.int(100, 3000)); break;
      default: data = r.bytes(r.int(0, 16)); break;
    }
    const sequence = seq.get(channelId);
    seq.set(channelId, (sequence + 1) >>> 0);
    messages.push({ channelId, sequence, logTime, publishTime: logTime - BigInt(r.int(0, 2_000_000)), data });
  }
  if (edge) {
    const t = [0n, (1n << 53n) + 1n, (1n << 63n) - 1n, 1n << 63n, U64_MAX - 1n, U64_MAX];
    t.forEach((logTime, k) => messages.push({ channelId: k % 6, sequence: 0xFFFFFFFF, logTime, publishTime: t[t.length - 1 - k],
                                               data: new Uint8Array(0) }));
  }
  const attachments = [
    { name: "scenario.json", mediaType: "application/json", logTime: base, createTime: base - 5n, data: json({ scenario: "orchard", seed }) },
    { name: "map.bin", mediaType: "application/octet-stream", logTime: base + 500_000_000n, createTime: 0n, data: r.bytes(edge ? 70_000 : 9000) },
    { name: "empty ∅", mediaType: "", logTime: edge ? U64_MAX : base + 1n, createTime: edge ? (1n << 63n) : base, data: new Uint8Array(0) },
  ];
  const metadata = [
    { name: "session", metadata: new Map([["pilot", "oracle"], ["vehicle", "x500"], ["ключ", "значение"]]) },
    { name: "empty", metadata: new Map() },
    { name: "session", metadata: new Map([["again", "the same name"]]) },
  ];
  // Where the attachments and metadata go among the messages (their index: added before it).
  const at = attachmentsFirst ? [0, 0, 0, 0, 0, 0] : [0, Math.floor(count / 3), count, 1, Math.floor(count / 2), count];
  const header = { profile: edge ? "" : "gpa", library: `mcap-typescript/2.2.2 oracle seed ${seed}` };
  return { header, schemas, channels, messages, attachments, metadata, at };
}

function compressorOf(compression) {
  if (compression === "zstd") return (data) => ({ compression, compressedData: zstd.compress(data, 3) });
  if (compression === "lz4") return (data) => ({ compression, compressedData: lz4.compress(data) });
  return undefined;
}

async function writeWithMcapWriter(path, d, { compression, chunkSize, useChunks }) {
  const buffer = new TempBuffer();
  const writer = new McapWriter({ writable: buffer, useChunks, chunkSize, compressChunk: compressorOf(compression) });
  await writer.start(d.header);
  for (const s of d.schemas) assert.equal(await writer.registerSchema({ name: s.name, encoding: s.encoding, data: s.data }), s.id);
  for (const c of d.channels) {
    assert.equal(await writer.registerChannel({ topic: c.topic, schemaId: c.schemaId, messageEncoding: c.messageEncoding,
                                                metadata: c.metadata }), c.id);
  }
  const extras = [...d.attachments.map((a, k) => ({ before: d.at[k], add: () => writer.addAttachment(a) })),
                  ...d.metadata.map((m, k) => ({ before: d.at[3 + k], add: () => writer.addMetadata(m) }))]
    .sort((a, b) => a.before - b.before);
  const order = { attachments: [], metadata: [] };
  for (let i = 0; i <= d.messages.length; i++) {
    while (extras.length && extras[0].before === i) await extras.shift().add();
    if (i < d.messages.length) await writer.addMessage(d.messages[i]);
  }
  for (const e of extras) await e.add();
  await writer.end();
  await writeFile(path, buffer.get());
  // File order of the attachments and metadata: the order they were added in (sorted by position).
  const byPosition = (list, offset) => list.map((x, k) => ({ x, before: d.at[offset + k], k }))
    .sort((a, b) => a.before - b.before || a.k - b.k).map((e) => e.x);
  order.attachments = byPosition(d.attachments, 0);
  order.metadata = byPosition(d.metadata, 3);
  return canonical({ ...d, attachments: order.attachments, metadata: order.metadata });
}

async function checkOurReader(peer, dir) {
  const files = [
    { name: "zstd", compression: "zstd", chunkSize: 4096, useChunks: true, seed: 11 },
    { name: "lz4", compression: "lz4", chunkSize: 16384, useChunks: true, seed: 12 },
    { name: "none", compression: "none", chunkSize: 1048576, useChunks: true, seed: 13 },
    // McapWriter without chunks holds the messages back until the next attachment or metadata
    // record and then indexes that record at the messages' offset: the attachments and metadata go first.
    { name: "unchunked", compression: "none", chunkSize: 4096, useChunks: false, seed: 14, attachmentsFirst: true },
    { name: "edge cases (lz4)", compression: "lz4", chunkSize: 65536, useChunks: true, seed: 15, edge: true },
  ];
  for (const f of files) {
    const path = join(dir, `mcap-core-${f.name.split(" ")[0]}.mcap`);
    const what = `@mcap/core's writer (${f.name}${f.useChunks ? `, chunks of ${f.chunkSize}` : ""})`;
    const d = dataset(f.seed, f);
    const expected = await writeWithMcapWriter(path, d, f);
    // First @mcap/core's readers: what the file holds is what was added.
    const streamed = await readStreamed(path);
    expectSameFile(ofResult(streamed), expected, `${what}, McapStreamReader (self-check)`);
    if (f.useChunks) {
      const indexed = await readIndexed(path);
      expectSameFile(ofResult(indexed), expected, `${what}, McapIndexedReader (self-check)`, { messages: "byLogTime" });
      expectEqual([...new Set(indexed.chunkIndexes.map((c) => c.compression))], [f.compression === "none" ? "" : f.compression],
                  `${what}: its chunks' compression (self-check)`);
    }
    const manifest = await peerManifest(peer, ["read", path], `${what}, our reader`);
    if (manifest) expectSameFile(ofManifest(manifest), expected, `${what}, our reader`);
    console.log(`${what}: ${expected.messages.length} messages, ${streamed.chunks.length} chunks, ` +
                `${expected.attachments.length} attachments, ${expected.metadata.length} metadata: our reader ` +
                `${manifest ? "read it" : "failed"}`);
  }
}

// ---------------------------------------------------------------------------------------------
// c. Our file cut short.

function cutsOf(indexed) {
  const chunks = indexed.chunkIndexes;
  const cuts = [
    { at: 4n, where: "in the magic" },
    { at: 8n + 5n, where: "in the header" },
  ];
  const picks = [...new Set([0, Math.floor(chunks.length / 2), chunks.length - 1])].filter((k) => k >= 0);
  for (const k of picks) {
    const c = chunks[k];
    const end = c.chunkStartOffset + c.chunkLength;
    cuts.push({ at: c.chunkStartOffset + c.chunkLength / 2n, where: `in chunk ${k}` });
    cuts.push({ at: end, where: `right after chunk ${k}, before its message indexes` });
    cuts.push({ at: end + c.messageIndexLength, where: `right after chunk ${k}'s message indexes` });
  }
  const size = indexed.size;
  const summaryStart = indexed.footer.summaryStart;
  cuts.push({ at: indexed.dataEndOffset + 5n, where: "in DataEnd" });
  cuts.push({ at: summaryStart, where: "right after DataEnd, before the summary" });
  cuts.push({ at: summaryStart + (size - 37n - summaryStart) / 2n, where: "in the summary" });
  cuts.push({ at: size - 8n - 10n, where: "in the footer" });
  cuts.push({ at: size - 3n, where: "in the closing magic" });
  return cuts;
}

async function checkTruncation(peer, dir, file) {
  const { path, manifest, indexed, streamed } = file;
  const bytes = await readFile(path);
  const attachmentEnds = indexed.attachmentIndexes.map((a) => a.offset + a.length).sort((a, b) => (a < b ? -1 : 1));
  const metadataEnds = indexed.metadataIndexes.map((m) => m.offset + m.length).sort((a, b) => (a < b ? -1 : 1));
  const full = ofResult(streamed);
  const headerEnd = 8n + 9n + bytes.readBigUInt64LE(9);
  for (const { at, where } of cutsOf(indexed)) {
    const cutPath = join(dir, `cut-${at}.mcap`);
    await writeFile(cutPath, bytes.subarray(0, Number(at)));
    const what = `our zstd file cut at ${at} of ${bytes.length} (${where})`;
    // The complete chunks: their messages, a prefix of the manifest's.
    const complete = streamed.chunks.filter((c) => c.endOffset <= at);
    const n = complete.reduce((sum, c) => sum + c.messages, 0);
    let cut;
    try {
      cut = await readStreamed(cutPath, { allowTruncated: true });
    } catch (e) {
      fail(`${what}: McapStreamReader with allowTruncated refuses it`, e.message);
    }
    if (cut) {
      const got = ofResult(cut);
      expectTrue(!cut.complete, `${what}: McapStreamReader says complete: false`);
      expectEqual(got.header, at >= headerEnd ? full.header : undefined,
                  `${what}: the header`);
      expectList(got.messages, manifest.messages.slice(0, n),
                 `${what}: McapStreamReader's messages: the ${complete.length} complete chunks' ${n}, a prefix of the manifest's`, messageLabel);
      expectList(got.attachments, full.attachments.slice(0, attachmentEnds.filter((e) => e <= at).length),
                 `${what}: the complete attachments`, (i, a) => `attachment #${i} (${a?.name})`);
      expectList(got.metadata, full.metadata.slice(0, metadataEnds.filter((e) => e <= at).length),
                 `${what}: the complete metadata`, (i, m) => `metadata #${i} (${m?.name})`);
    }
    // Our reader: it refuses the cut file naming the byte where it ends (its good_bytes, at most
    // the cut) and gives back the complete chunks' messages, as McapStreamReader does.
    const r = await runPeer(peer, ["read", cutPath]);
    expectTrue(r.code === 1, `${what}: our reader exits 1 (${exitOf(r)})`);
    let printedJson;
    try {
      printedJson = JSON.parse(r.stdout);
    } catch (e) {
      fail(`${what}: our reader printed no manifest`, e.message);
    }
    if (printedJson) {
      const m = ofManifest(printedJson);
      expectList(m.messages, manifest.messages.slice(0, n),
                 `${what}: our reader's messages: the ${complete.length} complete chunks' ${n}`, messageLabel);
      expectTrue(!printedJson.complete, `${what}: our reader says complete: false`);
      const error = r.stderr.replaceAll(cutPath, "FILE");
      const offset = /^FILE: byte (\d+): /.exec(error);
      expectTrue(offset !== null, `${what}: our reader's error begins "FILE: byte N: ": ${JSON.stringify(firstLines(error))}`);
      if (offset) {
        expectTrue(BigInt(offset[1]) <= at, `${what}: the fault's offset ${offset[1]} lies within the cut file`);
        expectEqual(BigInt(offset[1]), BigInt(printedJson.good_bytes), `${what}: the fault's offset is where the good bytes end`);
      }
      console.log(`${what}: our reader: ${m.messages.length} messages; ${firstLines(r.stderr.replaceAll(cutPath, "FILE"))}`);
    }
  }
}

// ---------------------------------------------------------------------------------------------

async function main() {
  const peer = process.argv[2];
  if (!peer) {
    console.error("usage: node files.mjs /path/to/mcap_peer");
    process.exit(2);
  }
  setTimeout(() => {
    console.error(`mcap oracle: not done within ${OVERALL_TIMEOUT_MS} ms`);
    for (const child of children) child.kill("SIGKILL");
    process.exit(1);
  }, OVERALL_TIMEOUT_MS).unref();
  await zstd.isLoaded;

  const dir = await mkdtemp(join(tmpdir(), "mcap-oracle-"));
  const started = Date.now(), seconds = [];
  const lap = () => seconds.push((Date.now() - started) / 1000 - seconds.reduce((a, b) => a + b, 0));
  const truncation = await checkOurWriter(peer, dir);
  lap();
  await checkOurReader(peer, dir);
  lap();
  if (truncation) await checkTruncation(peer, dir, truncation);
  else fail("no zstd file of ours to cut short");
  lap();

  console.log(`mcap oracle: ${checks} checks, ${mismatches.length} mismatches (a, b, c: ${seconds.map((t) => t.toFixed(1)).join(" s, ")} s)`);
  if (mismatches.length || process.env.MCAP_ORACLE_KEEP) console.log(`mcap oracle: the files are in ${dir}`);
  else await rm(dir, { recursive: true, force: true });
  process.exit(mismatches.length ? 1 : 0);
}

main().catch((e) => {
  console.error(`mcap oracle: ${e.stack ?? e}`);
  process.exit(1);
});
