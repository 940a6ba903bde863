#!/usr/bin/env node
// An independent reader of our MCAP bags: the official @mcap/core readers and the Foxglove ROS 2
// message libraries, none of our code. Usage:
//
//   node tests/npm/read_mcap.mjs FILE [--all | --first N]
//
// Reads FILE twice: every record from the start (McapStreamReader, zstd chunks through fzstd) and
// through the summary (McapIndexedReader: footer, summary CRC, chunk and message indexes); checks
// that the two agree on the messages per channel (and with the Statistics record), and that the
// data section's CRC is right; parses every ros2msg schema (@foxglove/rosmsg) and decodes every
// CDR message (@foxglove/rosmsg2-serialization). Prints one JSON object:
//
//   {profile, library, schemas: [{id, name, encoding}],
//    channels: [{id, topic, schemaName, messageEncoding, metadata, messages}],
//    statistics: {...} | null, metadata: {name: {key: value}}, dataSectionCrc: {...},
//    indexedMessages, streamedMessages, chunkCount,
//    decoded: {topic: [the first N decoded messages (3 unless --first N), or all with --all]},
//    decodeErrors: [{topic, ...}], decodeErrorCount}
//
// bigint -> string, typed arrays -> plain arrays, NaN and infinities -> strings. Exits 1 with a
// message on stderr when a reader fails or the readers disagree (decode errors are reported in
// the JSON, not as a failure), 2 on bad arguments.

import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { crc32Final, crc32Init, crc32Update } from "@foxglove/crc";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { decompress } from "fzstd";
import { open } from "node:fs/promises";

const MAX_DECODE_ERRORS = 100;
const READ_SIZE = 1 << 20;

function usage(message) {
  process.stderr.write(`read_mcap: ${message}\nusage: read_mcap.mjs FILE [--all | --first N]\n`);
  process.exit(2);
}

function parseArgs(argv) {
  let file;
  let first = 3;
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === "--all") first = Infinity;
    else if (a === "--first") {
      first = Number(argv[++i]);
      if (!Number.isInteger(first) || first < 0) usage("--first takes a count");
    } else if (a.startsWith("--")) usage(`unknown option ${a}`);
    else if (file === undefined) file = a;
    else usage(`one file only (got ${file} and ${a})`);
  }
  if (file === undefined) usage("no file");
  return { file, first };
}

const decompressHandlers = {
  zstd: (buffer, decompressedSize) => {
    const out = decompress(buffer, new Uint8Array(Number(decompressedSize)));
    if (out.byteLength !== Number(decompressedSize)) {
      throw new Error(`zstd chunk gave ${out.byteLength} bytes, expected ${decompressedSize}`);
    }
    return out;
  },
};

// JSON-safe values: bigint -> string, typed arrays -> arrays, Maps -> objects.
function plain(value) {
  if (typeof value === "bigint") return value.toString();
  if (typeof value === "number") return Number.isFinite(value) ? value : String(value);
  if (value === null || typeof value !== "object") return value;
  if (ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (Array.isArray(value)) return value.map(plain);
  if (value instanceof Map) {
    return Object.fromEntries(Array.from(value, ([k, v]) => [String(k), plain(v)]));
  }
  return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
}

function statisticsOf(s) {
  if (s === undefined) return null;
  return plain({
    messageCount: s.messageCount,
    schemaCount: s.schemaCount,
    channelCount: s.channelCount,
    attachmentCount: s.attachmentCount,
    metadataCount: s.metadataCount,
    chunkCount: s.chunkCount,
    messageStartTime: s.messageStartTime,
    messageEndTime: s.messageEndTime,
    channelMessageCounts: s.channelMessageCounts,
  });
}

async function readFully(handle, offset, length) {
  const buf = new Uint8Array(length);
  let done = 0;
  while (done < length) {
    const { bytesRead } = await handle.read(buf, done, length - done, offset + done);
    if (bytesRead === 0) throw new Error(`file ends at ${offset + done}, wanted ${length} bytes`);
    done += bytesRead;
  }
  return buf;
}

// Every record from the start; onMessage gets every message with its channel and the schemas
// so far.
async function stream(handle, size, onMessage) {
  const reader = new McapStreamReader({ includeChunks: true, decompressHandlers, validateCrcs: true });
  const out = {
    header: undefined,
    schemas: new Map(),
    channels: new Map(),
    counts: new Map(),
    messages: 0,
    chunks: 0,
    metadata: {},
    statistics: undefined,
    dataSectionCrc: undefined,
    dataEndOffset: undefined,
  };
  let offset = 0;
  const take = (record) => {
    switch (record.type) {
      case "Header":
        out.header = record;
        break;
      case "Schema":
        out.schemas.set(record.id, record);
        break;
      case "Channel":
        out.channels.set(record.id, record);
        break;
      case "Message":
        out.messages++;
        out.counts.set(record.channelId, (out.counts.get(record.channelId) ?? 0) + 1);
        onMessage(record, out.channels.get(record.channelId), out.schemas);
        break;
      case "Chunk":
        out.chunks++;
        break;
      case "Metadata":
        out.metadata[record.name] = plain(record.metadata);
        break;
      case "Statistics":
        out.statistics = record;
        break;
      case "DataEnd":
        out.dataSectionCrc = record.dataSectionCrc;
        break;
      default:
        break;
    }
  };
  while (offset < size) {
    const length = Math.min(READ_SIZE, size - offset);
    reader.append(await readFully(handle, offset, length));
    offset += length;
    for (let record; (record = reader.nextRecord()); ) take(record);
  }
  if (!reader.done()) {
    throw new Error(
      `McapStreamReader: the file ends before its footer and trailing magic ` +
        `(${reader.bytesRemaining()} bytes unparsed)`,
    );
  }
  return out;
}

async function indexed(handle, size) {
  const readable = {
    size: async () => BigInt(size),
    read: async (offset, length) => readFully(handle, Number(offset), Number(length)),
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const counts = new Map();
  let messages = 0;
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    messages++;
    counts.set(m.channelId, (counts.get(m.channelId) ?? 0) + 1);
  }
  return { reader, counts, messages };
}

// The CRC of the bytes before DataEnd (the magic included), where the indexed reader found it.
async function dataSectionCrc(handle, end) {
  let crc = crc32Init();
  for (let at = 0; at < end; at += READ_SIZE) {
    crc = crc32Update(crc, await readFully(handle, at, Math.min(READ_SIZE, end - at)));
  }
  return crc32Final(crc);
}

function fail(message) {
  process.stderr.write(`read_mcap: ${message}\n`);
  process.exit(1);
}

async function main() {
  const { file, first } = parseArgs(process.argv.slice(2));
  let handle;
  try {
    handle = await open(file, "r");
  } catch (e) {
    fail(`cannot open ${file}: ${e.message}`);
  }
  const size = (await handle.stat()).size;

  const decoders = new Map(); // schema id -> MessageReader, or an Error
  const decoded = {};
  const decodeErrors = [];
  let decodeErrorCount = 0;
  const decodeError = (entry) => {
    decodeErrorCount++;
    if (decodeErrors.length < MAX_DECODE_ERRORS) decodeErrors.push(entry);
  };
  const decoderFor = (schema) => {
    if (!decoders.has(schema.id)) {
      try {
        if (schema.encoding !== "ros2msg") {
          throw new Error(`schema encoding "${schema.encoding}" is not ros2msg`);
        }
        const text = new TextDecoder().decode(schema.data);
        decoders.set(schema.id, new MessageReader(parse(text, { ros2: true })));
      } catch (e) {
        decoders.set(schema.id, e);
      }
    }
    return decoders.get(schema.id);
  };

  let streamed;
  try {
    streamed = await stream(handle, size, (message, channel, schemas) => {
      const topic = channel?.topic ?? `channel ${message.channelId}`;
      decoded[topic] ??= [];
      try {
        if (channel === undefined) throw new Error(`unknown channel ${message.channelId}`);
        if (channel.messageEncoding !== "cdr") {
          throw new Error(`message encoding "${channel.messageEncoding}" is not cdr`);
        }
        const schema = schemas.get(channel.schemaId);
        if (schema === undefined) throw new Error(`channel names unknown schema ${channel.schemaId}`);
        const decoder = decoderFor(schema);
        if (decoder instanceof Error) throw new Error(`schema ${schema.name}: ${decoder.message}`);
        const value = decoder.readMessage(message.data);
        if (decoded[topic].length < first) decoded[topic].push(plain(value));
      } catch (e) {
        decodeError({
          topic,
          sequence: message.sequence,
          logTime: message.logTime.toString(),
          error: e.message,
        });
      }
    });
  } catch (e) {
    fail(`${file}: ${e.message}`);
  }

  let index;
  try {
    index = await indexed(handle, size);
  } catch (e) {
    fail(`${file}: McapIndexedReader: ${e.message}`);
  }

  // The two readers and the statistics agree, or the file is wrong.
  const disagreements = [];
  if (index.messages !== streamed.messages) {
    disagreements.push(`${index.messages} messages by the index, ${streamed.messages} streamed`);
  }
  for (const id of new Set([...index.counts.keys(), ...streamed.counts.keys()])) {
    const a = index.counts.get(id) ?? 0;
    const b = streamed.counts.get(id) ?? 0;
    if (a !== b) disagreements.push(`channel ${id}: ${a} messages by the index, ${b} streamed`);
  }
  const stats = index.reader.statistics;
  if (stats !== undefined) {
    if (stats.messageCount !== BigInt(streamed.messages)) {
      disagreements.push(`statistics say ${stats.messageCount} messages, ${streamed.messages} read`);
    }
    if (stats.chunkCount !== streamed.chunks) {
      disagreements.push(`statistics say ${stats.chunkCount} chunks, ${streamed.chunks} read`);
    }
    for (const [id, count] of stats.channelMessageCounts) {
      const read = streamed.counts.get(id) ?? 0;
      if (count !== BigInt(read)) {
        disagreements.push(`statistics say ${count} messages on channel ${id}, ${read} read`);
      }
    }
  }
  if (index.reader.chunkIndexes.length !== streamed.chunks) {
    disagreements.push(
      `${index.reader.chunkIndexes.length} chunk indexes, ${streamed.chunks} chunks read`,
    );
  }
  for (const [id, channel] of streamed.channels) {
    const other = index.reader.channelsById.get(id);
    if (other === undefined || other.topic !== channel.topic) {
      disagreements.push(`channel ${id} (${channel.topic}) is not in the summary as it is in the data`);
    }
  }
  const crc = {
    stored: streamed.dataSectionCrc ?? 0,
    computed: await dataSectionCrc(handle, Number(index.reader.dataEndOffset)),
  };
  crc.ok = crc.stored === 0 || crc.stored === crc.computed;
  if (!crc.ok) {
    disagreements.push(`data section CRC ${crc.computed}, DataEnd says ${crc.stored}`);
  }
  await handle.close();
  if (disagreements.length > 0) fail(`${file}: ${disagreements.join("; ")}`);

  const schemaName = (id) => streamed.schemas.get(id)?.name ?? null;
  const result = {
    profile: streamed.header.profile,
    library: streamed.header.library,
    schemas: Array.from(streamed.schemas.values(), (s) => ({
      id: s.id,
      name: s.name,
      encoding: s.encoding,
    })),
    channels: Array.from(streamed.channels.values(), (c) => ({
      id: c.id,
      topic: c.topic,
      schemaName: schemaName(c.schemaId),
      messageEncoding: c.messageEncoding,
      metadata: plain(c.metadata),
      messages: streamed.counts.get(c.id) ?? 0,
    })),
    statistics: statisticsOf(stats),
    metadata: streamed.metadata,
    dataSectionCrc: crc,
    indexedMessages: index.messages,
    streamedMessages: streamed.messages,
    chunkCount: streamed.chunks,
    decoded,
    decodeErrors,
    decodeErrorCount,
  };
  process.stdout.write(`${JSON.stringify(result, null, 1)}\n`);
}

main().catch((e) => fail(e.stack ?? String(e)));
