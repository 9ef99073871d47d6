// The oracle's side of the MCAP tests: Foxglove's own reader (@mcap/core 2.2.2, with @mcap/support's
// zstd, lz4 and bz2 decompressors) over a file, through both of its readers, and Ajv over the JSON
// messages. A module without side effects; files.mjs drives it.
//   - readIndexed(path): McapIndexedReader, the summary's way in: header, footer, schemas, channels,
//     statistics, chunk, attachment and metadata indexes, summary offsets; every message through the
//     chunk and message indexes (log-time order, ties in file order: its chunk cursors break them by
//     chunk and message offset; so none of an unchunked file's, which has no chunk indexes to go
//     by), every attachment and metadata record through its index; and the
//     data section's CRC, which the reader does not check, recomputed (node:zlib's crc32).
//   - readStreamed(path, { allowTruncated }): McapStreamReader, the data's way in, fed 64 KiB at a
//     time, CRCs checked: every record in file order, each chunk with the file offset it ends at
//     and the messages and message indexes that belong to it. A file that stops short is an error,
//     or with allowTruncated everything up to its last complete record and complete: false.
//   - countsByTopic(result), validateJsonMessages(result): messages per topic; every message of a
//     json channel with a jsonschema schema against its schema (Ajv, its draft by the "$schema").
//
// In what both readers return, times, sizes and offsets are bigints, as @mcap/core has them; the
// byte fields (data) are Uint8Arrays of their own (copies, not views of a reader's buffers).

import { open } from "node:fs/promises";
import { crc32 } from "node:zlib";

import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import Ajv from "ajv";
import Ajv2019 from "ajv/dist/2019.js";
import Ajv2020 from "ajv/dist/2020.js";
import addFormats from "ajv-formats";

export const STREAM_PIECE_BYTES = 64 * 1024;
const CRC_PIECE_BYTES = 1n << 20n;
const MAX_LISTED_FAILURES = 20;

const copy = (bytes) => new Uint8Array(bytes);

const schemaOf = (r) => ({ id: r.id, name: r.name, encoding: r.encoding, data: copy(r.data) });
const channelOf = (r) => ({ id: r.id, topic: r.topic, schemaId: r.schemaId, messageEncoding: r.messageEncoding,
                            metadata: new Map(r.metadata) });
const messageOf = (r) => ({ channelId: r.channelId, sequence: r.sequence, logTime: r.logTime, publishTime: r.publishTime,
                            data: copy(r.data) });
const attachmentOf = (r) => ({ name: r.name, mediaType: r.mediaType, logTime: r.logTime, createTime: r.createTime,
                               data: copy(r.data) });
const metadataOf = (r) => ({ name: r.name, metadata: new Map(r.metadata) });

// An IReadable (@mcap/core's types.ts: size() and read(offset, length), bigints, both async) over
// a file. Each read gets a buffer of its own: the reader keeps views into what it was handed.
async function openReadable(path) {
  const handle = await open(path, "r");
  const size = BigInt((await handle.stat()).size);
  const readable = {
    size: async () => size,
    read: async (offset, length) => {
      if (offset < 0n || length < 0n || offset + length > size) {
        throw new Error(`read of ${length} bytes at ${offset} is beyond the file's ${size} bytes`);
      }
      const buffer = new Uint8Array(Number(length));
      for (let done = 0; done < buffer.length;) {
        const { bytesRead } = await handle.read(buffer, done, buffer.length - done, Number(offset) + done);
        if (bytesRead === 0) throw new Error(`the file ended at ${Number(offset) + done} (it had ${size} bytes)`);
        done += bytesRead;
      }
      return buffer;
    },
  };
  return { handle, readable, size };
}

// McapIndexedReader over the file: see the top.
export async function readIndexed(path) {
  const decompressHandlers = await loadDecompressHandlers();
  const { handle, readable, size } = await openReadable(path);
  try {
    const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    const messages = [];
    for await (const m of reader.readMessages({ validateCrcs: true })) messages.push(messageOf(m));
    const attachments = [];
    for await (const a of reader.readAttachments({ validateCrcs: true })) attachments.push(attachmentOf(a));
    const metadata = [];
    for await (const m of reader.readMetadata()) metadata.push(metadataOf(m));

    // DataEnd's CRC covers every byte before the DataEnd record (0 in it: not computed).
    const dataEndStart = reader.dataEndOffset;
    let computedDataCrc = 0;
    for (let at = 0n; at < dataEndStart;) {
      const n = dataEndStart - at < CRC_PIECE_BYTES ? dataEndStart - at : CRC_PIECE_BYTES;
      computedDataCrc = crc32(await readable.read(at, n), computedDataCrc);
      at += n;
    }
    const dataEnd = await readable.read(dataEndStart, 13n);
    const storedDataCrc = new DataView(dataEnd.buffer).getUint32(9, true);

    return {
      header: { profile: reader.header.profile, library: reader.header.library },
      footer: { ...reader.footer },
      schemas: new Map([...reader.schemasById].map(([id, s]) => [id, schemaOf(s)])),
      channels: new Map([...reader.channelsById].map(([id, c]) => [id, channelOf(c)])),
      messages,
      attachments,
      metadata,
      statistics: reader.statistics,
      chunkIndexes: [...reader.chunkIndexes],
      attachmentIndexes: [...reader.attachmentIndexes],
      metadataIndexes: [...reader.metadataIndexes],
      summaryOffsetsByOpcode: new Map(reader.summaryOffsetsByOpcode),
      dataEndOffset: dataEndStart,
      dataSectionCrc: { stored: storedDataCrc, computed: computedDataCrc >>> 0 },
      size,
    };
  } finally {
    await handle.close();
  }
}

function emptyResult() {
  return {
    header: undefined, footer: undefined, schemas: new Map(), channels: new Map(), messages: [], attachments: [],
    metadata: [], statistics: undefined, chunkIndexes: [], attachmentIndexes: [], metadataIndexes: [],
    summaryOffsets: [], dataEnd: undefined, chunks: [], unchunkedMessages: 0, recordCounts: {}, complete: false,
    bytesRead: 0, bytesUnparsed: 0,
  };
}

const sameBytes = (a, b) => a.length === b.length && a.every((x, i) => x === b[i]);

// One record of McapStreamReader into the result. `endOffset`: where in the file the reader stood
// when it handed the record out (for a chunk's own records: the end of the chunk).
function collect(result, record, endOffset) {
  result.recordCounts[record.type] = (result.recordCounts[record.type] ?? 0) + 1;
  const chunk = result.chunks.at(-1);
  const inChunk = chunk !== undefined && chunk.endOffset === endOffset;
  switch (record.type) {
    case "Header":
      result.header = { profile: record.profile, library: record.library };
      break;
    case "Footer":
      result.footer = { summaryStart: record.summaryStart, summaryOffsetStart: record.summaryOffsetStart,
                        summaryCrc: record.summaryCrc };
      break;
    case "Schema": {
      // The reader checks that a channel id means one channel throughout; the same for schemas here.
      const s = schemaOf(record), seen = result.schemas.get(s.id);
      if (seen && (seen.name !== s.name || seen.encoding !== s.encoding || !sameBytes(seen.data, s.data))) {
        throw new Error(`schema ${s.id} (${s.name}) ending at ${endOffset} differs from the earlier schema ${s.id} (${seen.name})`);
      }
      result.schemas.set(s.id, s);
      break;
    }
    case "Channel":
      result.channels.set(record.id, channelOf(record));
      break;
    case "Message":
      result.messages.push(messageOf(record));
      if (inChunk) chunk.messages++;
      else result.unchunkedMessages++;
      break;
    case "Chunk":
      result.chunks.push({
        endOffset, compression: record.compression, messageStartTime: record.messageStartTime,
        messageEndTime: record.messageEndTime, uncompressedSize: record.uncompressedSize,
        uncompressedCrc: record.uncompressedCrc, compressedSize: BigInt(record.records.byteLength),
        firstMessage: result.messages.length, messages: 0, messageIndexes: [],
      });
      break;
    case "MessageIndex":
      // Message indexes follow their chunk.
      if (!chunk) throw new Error(`a message index (channel ${record.channelId}) ending at ${endOffset} before any chunk`);
      chunk.messageIndexes.push({ channelId: record.channelId, records: record.records.map(([t, o]) => [t, o]) });
      break;
    case "Attachment":
      result.attachments.push(attachmentOf(record));
      break;
    case "Metadata":
      result.metadata.push(metadataOf(record));
      break;
    case "Statistics":
      result.statistics = record;
      break;
    case "ChunkIndex":
      result.chunkIndexes.push(record);
      break;
    case "AttachmentIndex":
      result.attachmentIndexes.push(record);
      break;
    case "MetadataIndex":
      result.metadataIndexes.push(record);
      break;
    case "SummaryOffset":
      result.summaryOffsets.push({ groupOpcode: record.groupOpcode, groupStart: record.groupStart, groupLength: record.groupLength });
      break;
    case "DataEnd":
      result.dataEnd = { dataSectionCrc: record.dataSectionCrc, endOffset };
      break;
    default:
      break;
  }
}

// McapStreamReader over the file: see the top.
export async function readStreamed(path, { allowTruncated = false } = {}) {
  const decompressHandlers = await loadDecompressHandlers();
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true, includeChunks: true });
  const result = emptyResult();
  const handle = await open(path, "r");
  try {
    const piece = new Uint8Array(STREAM_PIECE_BYTES);
    let fed = 0;
    for (;;) {
      const { bytesRead } = await handle.read(piece, 0, piece.length, fed);
      if (bytesRead === 0) break;
      if (reader.done()) throw new Error(`${bytesRead} or more bytes after the footer's magic, at ${fed}`);
      reader.append(piece.subarray(0, bytesRead));
      fed += bytesRead;
      try {
        for (let record; (record = reader.nextRecord());) collect(result, record, BigInt(fed - reader.bytesRemaining()));
      } catch (e) {
        throw new Error(`McapStreamReader, in the record from ${fed - reader.bytesRemaining()} ` +
                        `(${fed} bytes fed): ${e.message}`, { cause: e });
      }
    }
    result.bytesRead = fed;
    result.bytesUnparsed = reader.bytesRemaining();
  } finally {
    await handle.close();
  }
  result.complete = reader.done();
  if (!result.complete && !allowTruncated) {
    throw new Error(`the file stops short: ${result.bytesUnparsed} of its ${result.bytesRead} bytes are not a complete ` +
                    `record (at ${result.bytesRead - result.bytesUnparsed}), and no footer and magic came`);
  }
  return result;
}

export function countsByTopic(result) {
  const counts = {};
  for (const m of result.messages) {
    const topic = result.channels.get(m.channelId)?.topic ?? `(channel ${m.channelId})`;
    counts[topic] = (counts[topic] ?? 0) + 1;
  }
  return counts;
}

// The Ajv class for a schema's "$schema" (none: draft-07, Ajv's own).
function ajvFor(schema) {
  const uri = typeof schema.$schema === "string" ? schema.$schema : "";
  const options = { strict: false, allErrors: true };
  let ajv;
  if (/json-schema\.org\/draft\/2020-12\//.test(uri)) ajv = new Ajv2020(options);
  else if (/json-schema\.org\/draft\/2019-09\//.test(uri)) ajv = new Ajv2019(options);
  else if (uri === "" || /json-schema\.org\/draft-07\/schema/.test(uri)) ajv = new Ajv(options);
  else throw new Error(`no validator here for "$schema": ${JSON.stringify(uri)}`);
  addFormats(ajv);
  return ajv;
}

// Every message of a json channel with a jsonschema schema against the schema. Returns
// { failures: the first 20 {topic, sequence, logTime, errors}, total: how many failed, checked:
// how many messages were validated }. A message that is not UTF-8 JSON fails; so does every
// message of a channel whose schema is not JSON or does not compile (listed once, sequence null).
export function validateJsonMessages(result) {
  const failures = [];
  let total = 0, checked = 0;
  const fail = (f, count = 1) => {
    total += count;
    if (failures.length < MAX_LISTED_FAILURES) failures.push(f);
  };
  const text = new TextDecoder("utf-8", { fatal: true });
  const validators = new Map();
  const validatorOf = (channel) => {
    if (!validators.has(channel.schemaId)) {
      const schema = result.schemas.get(channel.schemaId);
      try {
        const json = JSON.parse(text.decode(schema.data));
        validators.set(channel.schemaId, { validate: ajvFor(json).compile(json) });
      } catch (e) {
        validators.set(channel.schemaId, { error: `schema ${schema.id} (${schema.name}): ${e.message}` });
      }
    }
    return validators.get(channel.schemaId);
  };
  const channels = new Map([...result.channels].filter(([, c]) => c.messageEncoding === "json" &&
    result.schemas.get(c.schemaId)?.encoding === "jsonschema"));
  const broken = new Set();
  for (const m of result.messages) {
    const channel = channels.get(m.channelId);
    if (!channel) continue;
    checked++;
    const v = validatorOf(channel);
    const where = { topic: channel.topic, sequence: m.sequence, logTime: m.logTime };
    if (v.error) {
      if (broken.has(channel.id)) total++;
      else fail({ ...where, sequence: null, logTime: null, errors: [v.error] });
      broken.add(channel.id);
      continue;
    }
    let value;
    try {
      value = JSON.parse(text.decode(m.data));
    } catch (e) {
      fail({ ...where, errors: [`not JSON (${m.data.length} bytes): ${e.message}`] });
      continue;
    }
    if (!v.validate(value)) {
      fail({ ...where, errors: v.validate.errors.map((e) => `${e.instancePath || "/"} ${e.message}` +
                                                         (e.params && Object.keys(e.params).length ? ` ${JSON.stringify(e.params)}` : "")) });
    }
  }
  return { failures, total, checked };
}
