// The tests' independent client of narrate's Foxglove WebSocket server (components/viz), built on
// the official @foxglove/ws-protocol client and the ROS 2 message libraries. It prints one JSON
// document on stdout and exits.
//
//   node viz_client.mjs --url ws://127.0.0.1:PORT --subscribe /a,/b --count N [--digest]
//       [--timeout-ms T]
//     Receives serverInfo and the advertised channels, subscribes to the named topics, decodes
//     each message with the channel's ros2msg schema (@foxglove/rosmsg parse + rosmsg2
//     MessageReader) and prints {serverInfo, channels, messages: {topic: [{timestamp, message}]},
//     statuses, errors, close, result} once N messages of every topic arrived (exit 0), or the
//     server closed the connection first (exit 2), or T ms passed (exit 3). BigInts are printed as
//     strings, typed arrays as arrays; with --digest, strings longer than 64 characters and arrays
//     longer than 16 items are printed as {length, head}.
//
//   node viz_client.mjs --url ws://127.0.0.1:PORT --subscribe all --count-only [--timeout-ms T]
//     Subscribes to every channel advertised, counts what arrives per topic without decoding
//     (a viewer's load stays off the measured machine), says "subscribed N" on stderr after
//     each advertise, and prints {channels, counts, bytes, result} on SIGINT/SIGTERM or at T ms.
//
//   node viz_client.mjs --url ws://127.0.0.1:PORT --garbage [--timeout-ms T]
//     Opens one raw `ws` connection per kind of bad input, sends it, and prints a JSON array of
//     {case, statuses: [{level, message}], close: {code, reason} | null}. The case "unknown
//     channel" sends a subscribe to a channel that does not exist, waits for its status, then
//     sends a JSON array (no op) on the same connection. Exit 0 when every connection was closed.
import wsProtocol from "@foxglove/ws-protocol";
import rosmsg from "@foxglove/rosmsg";
import serialization from "@foxglove/rosmsg2-serialization";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
const { parse } = rosmsg;
const { MessageReader } = serialization;

function parseArgs(argv) {
  const args = { url: null, subscribe: [], count: 1, digest: false, garbage: false, timeoutMs: 20000 };
  for (let i = 0; i < argv.length; ++i) {
    const flag = argv[i];
    const value = () => {
      if (i + 1 >= argv.length) throw new Error(`${flag} needs a value`);
      return argv[++i];
    };
    if (flag === "--url") args.url = value();
    else if (flag === "--subscribe") args.subscribe = value().split(",").filter((t) => t.length > 0);
    else if (flag === "--count") args.count = Number.parseInt(value(), 10);
    else if (flag === "--timeout-ms") args.timeoutMs = Number.parseInt(value(), 10);
    else if (flag === "--digest") args.digest = true;
    else if (flag === "--count-only") args.countOnly = true;
    else if (flag === "--garbage") args.garbage = true;
    else throw new Error(`unknown argument ${flag}`);
  }
  if (!args.url) throw new Error("--url is required");
  args.all = args.subscribe.length === 1 && args.subscribe[0] === "all";
  if (!args.garbage && (args.subscribe.length === 0 || !(args.count > 0)))
    throw new Error("--subscribe and a positive --count are required");
  return args;
}

// Decoded ROS 2 values as JSON: bigint -> string, typed arrays -> arrays.
function toPlain(value, digest) {
  if (typeof value === "bigint") return value.toString();
  if (ArrayBuffer.isView(value)) return toPlain(Array.from(value), digest);
  if (Array.isArray(value)) {
    const items = value.map((v) => toPlain(v, digest));
    return digest && items.length > 16 ? { length: items.length, head: items.slice(0, 16) } : items;
  }
  if (typeof value === "string")
    return digest && value.length > 64 ? { length: value.length, head: value.slice(0, 64) } : value;
  if (value !== null && typeof value === "object") {
    const out = {};
    for (const [k, v] of Object.entries(value)) out[k] = toPlain(v, digest);
    return out;
  }
  return value;
}

function finish(output, code) {
  process.stdout.write(JSON.stringify(output) + "\n", () => process.exit(code));
}

function runClient(args) {
  const output = {
    serverInfo: null,
    channels: [],
    messages: Object.fromEntries(args.subscribe.map((t) => [t, []])),
    statuses: [],
    errors: [],
    close: null,
    result: null,
  };
  let done = false;
  const end = (result, code) => {
    if (done) return;
    done = true;
    output.result = result;
    clearTimeout(timer);
    finish(output, code);
  };
  const timer = setTimeout(() => end("timeout", args.countOnly ? 0 : 3), args.timeoutMs);
  if (args.countOnly) {
    output.counts = {};
    output.bytes = 0;
    for (const signal of ["SIGINT", "SIGTERM"]) process.on(signal, () => end("stopped", 0));
  }

  const client = new FoxgloveClient({
    ws: new WebSocket(args.url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
  });
  const bySubscription = new Map(); // subscription id -> {topic, reader}
  const subscribedTopics = new Set();

  client.on("serverInfo", (info) => {
    output.serverInfo = info;
  });
  client.on("status", (status) => output.statuses.push({ level: status.level, message: status.message }));
  client.on("error", (error) => output.errors.push(String(error?.message ?? error)));
  client.on("advertise", (channels) => {
    for (const channel of channels) {
      output.channels.push(channel);
      if (!(args.all || args.subscribe.includes(channel.topic)) || subscribedTopics.has(channel.topic))
        continue;
      let reader;
      try {
        reader = new MessageReader(parse(channel.schema, { ros2: true }));
      } catch (error) {
        output.errors.push(`schema of ${channel.topic}: ${error.message}`);
        continue;
      }
      subscribedTopics.add(channel.topic);
      bySubscription.set(client.subscribe(channel.id), { topic: channel.topic, reader });
    }
    process.stderr.write(`subscribed ${subscribedTopics.size}\n`);
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const subscription = bySubscription.get(subscriptionId);
    if (!subscription) {
      output.errors.push(`message for unknown subscription ${subscriptionId}`);
      return;
    }
    if (args.countOnly) {
      output.counts[subscription.topic] = (output.counts[subscription.topic] ?? 0) + 1;
      output.bytes += data.byteLength;
      return;
    }
    const list = output.messages[subscription.topic];
    if (list.length >= args.count) return;
    try {
      const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
      const message = subscription.reader.readMessage(bytes);
      list.push({ timestamp: timestamp.toString(), message: toPlain(message, args.digest) });
    } catch (error) {
      output.errors.push(`decoding ${subscription.topic}: ${error.message}`);
    }
    if (args.subscribe.every((t) => output.messages[t].length >= args.count)) {
      end("ok", 0);
      client.close();
    }
  });
  client.on("close", (event) => {
    output.close = { code: event.code, reason: String(event.reason ?? "") };
    end("closed", 2);
  });
}

// One raw connection per case: what it sends, and whether it waits for a warning first.
const GARBAGE_CASES = [
  { name: "not json", send: ["this is not json {"] },
  { name: "unknown op", send: ['{"op":"frobnicate"}'] },
  { name: "binary opcode", send: [Uint8Array.from([0x7f, 1, 2, 3])] },
  { name: "malformed subscribe", send: ['{"op":"subscribe","subscriptions":"all of them"}'] },
  {
    name: "unknown channel",
    send: ['{"op":"subscribe","subscriptions":[{"id":5,"channelId":4000000000}]}', "[1,2,3]"],
  },
];

function runGarbageCase(url, testCase, timeoutMs) {
  return new Promise((resolve) => {
    const result = { case: testCase.name, statuses: [], close: null, errors: [] };
    const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
    const pending = [...testCase.send];
    const timer = setTimeout(() => {
      result.errors.push("timeout");
      ws.terminate();
    }, timeoutMs);
    const sendNext = () => {
      if (pending.length > 0) ws.send(pending.shift());
    };
    ws.on("open", sendNext);
    ws.on("message", (data, isBinary) => {
      if (isBinary) return;
      const message = JSON.parse(data.toString());
      if (message.op !== "status") return;
      result.statuses.push({ level: message.level, message: message.message });
      sendNext(); // the next input only once the previous one was answered
    });
    ws.on("error", (error) => result.errors.push(String(error.message)));
    ws.on("close", (code, reason) => {
      clearTimeout(timer);
      result.close = { code, reason: reason.toString() };
      resolve(result);
    });
  });
}

async function runGarbage(args) {
  const results = [];
  for (const testCase of GARBAGE_CASES) results.push(await runGarbageCase(args.url, testCase, args.timeoutMs));
  finish(results, results.every((r) => r.errors.length === 0 && r.close !== null) ? 0 : 1);
}

let args;
try {
  args = parseArgs(process.argv.slice(2));
} catch (error) {
  process.stderr.write(`viz_client.mjs: ${error.message}\n`);
  process.exit(64);
}
if (args.garbage) runGarbage(args);
else runClient(args);
