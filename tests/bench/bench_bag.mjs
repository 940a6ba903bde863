// Recording and live-view figures (README "Measured figures"): whole runs of a launch file with and
// without `narrate bag record` (every run topic), with and without `narrate viz` and one client
// subscribed to everything, and with a stalled client. Prints medians over the runs, measured in
// one go, baseline and variant alternating.
//
//   node tests/bench/bench_bag.mjs --narrate build/components/narrate [--runs 3]
//       [--launch components/launch/stack.yaml] [--old OLD_NARRATE] [--tasks stack,pyramid,...]
//
// --old: a narrate built before MCAP (f32193c), whose recorder writes the first SQLite bags: the
// same run (same seed, lockstep: the same samples) recorded by it gives the size to compare.
// --tasks: record one run of each task (a launch of the four participants) and have the
// official readers (tests/npm/read_mcap.mjs) read and decode every sample of each bag.
import { spawn, spawnSync } from "node:child_process";
import fs from "node:fs";
import net from "node:net";
import os from "node:os";
import path from "node:path";

const here = path.dirname(new URL(import.meta.url).pathname);
const root = path.resolve(here, "../..");
const args = { narrate: "build/components/narrate", runs: 3, launch: "components/launch/stack.yaml",
               old: null, tasks: [] };
for (let i = 2; i < process.argv.length; ++i) {
  const flag = process.argv[i], value = process.argv[++i];
  if (flag === "--narrate") args.narrate = value;
  else if (flag === "--runs") args.runs = Number(value);
  else if (flag === "--launch") args.launch = value;
  else if (flag === "--old") args.old = value;
  else if (flag === "--tasks") args.tasks = value.split(",");
  else throw new Error(`unknown flag ${flag}`);
}
const narrate = path.resolve(args.narrate);
const work = fs.mkdtempSync(path.join(os.tmpdir(), "bench-bag-"));
let serial = 0;
const partition = () => `bench-bag-${process.pid}-${++serial}`;
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; };

function launch(file, p, bin = narrate) {
  const t0 = process.hrtime.bigint();
  const r = spawnSync(bin, ["launch", file, "--partition", p, "--json"], { encoding: "utf8",
                                                                          maxBuffer: 1 << 28 });
  const wall = Number(process.hrtime.bigint() - t0) / 1e9;
  const lines = r.stdout.trim().split("\n");
  const verdict = JSON.parse(lines[lines.length - 1]);
  if (!verdict.success) throw new Error(`${file} failed: ${r.stderr.slice(-2000)}`);
  return { wall, verdict };
}

// Starts a long-running narrate command; resolves once `ready(line)` accepts a line of output.
function start(cmd, argv, ready) {
  const child = spawn(cmd, argv, { stdio: ["ignore", "pipe", "pipe"] });
  let out = "";
  const up = new Promise((resolve, reject) => {
    const look = (chunk) => {
      out += chunk;
      if (out.split("\n").some(ready)) resolve();
    };
    child.stdout.on("data", look);
    child.stderr.on("data", look);
    child.on("exit", (code) => reject(new Error(`${cmd} ${argv.join(" ")} exited ${code}: ${out}`)));
  });
  const done = new Promise((resolve) => child.on("exit", () => resolve(out)));
  return { child, up, done, output: () => out };
}

// Waits until the recorder's readers are matched: `narrate topic list` sees it read /robot/state.
function waitForReader(p, name, bin = narrate) {
  for (let i = 0; i < 60; ++i) {
    const r = spawnSync(bin, ["topic", "list", "--partition", p, "--wait", "0.5", "--json"],
                        { encoding: "utf8" });
    try {
      const t = JSON.parse(r.stdout).find((x) => x.name === "/robot/state" ||
                                                 x.name === "rt/robot/state");
      if (t && t.readers.includes(name)) return;
    } catch { /* not yet */ }
  }
  throw new Error(`${name} never joined partition ${p}`);
}

async function recorded(file, p, bag, extra = [], bin = narrate) {
  const rec = start(bin, ["bag", "record", bag, "--partition", p, ...extra], (l) => l.startsWith("bag:"));
  await rec.up;
  waitForReader(p, "narrate_bag_record", bin);
  const run = launch(file, p, bin);
  rec.child.kill("SIGINT");
  await rec.done;
  return run;
}

function sizeOf(p) {
  const st = fs.statSync(p);
  if (!st.isDirectory()) return st.size;
  return fs.readdirSync(p).reduce((n, f) => n + sizeOf(path.join(p, f)), 0);
}

function readOfficially(bag) {
  const r = spawnSync(process.execPath, [path.join(root, "tests/npm/read_mcap.mjs"), bag, "--all"],
                      { encoding: "utf8", maxBuffer: 1 << 30 });
  if (r.status !== 0) throw new Error(`read_mcap.mjs ${bag}: ${r.stderr}`);
  return JSON.parse(r.stdout);
}

// Every tick on the 1 kHz topics, every MPC tick on the lockstep ones: what was lost, as ticks
// before the first one recorded (written before the recorder's reader matched the writer) and
// gaps after it.
function losses(reading, verdict) {
  const ticks = Math.round(verdict.time_s / 0.001);
  const missing = {};
  const count = (topic, every) => {
    const s = new Set((reading.decoded[topic] ?? []).map((m) => Number(m.tick)));
    let before = 0, after = 0, seenOne = false;
    for (let k = 0; k < ticks; k += every) {
      if (s.has(k)) seenOne = true;
      else if (seenOne) ++after;
      else ++before;
    }
    missing[topic] = { before_first: before, gaps: after };
  };
  count("/robot/state", 1);
  count("/tracker/command", 1);
  count("/robot/state/mpc_tick", 50);
  missing["/mpc/trajectory"] = verdict.mpc.solves - (reading.decoded["/mpc/trajectory"] ?? []).length;
  return missing;
}

// One masked client text frame (RFC 6455: a client masks what it sends).
function textFrame(text) {
  const payload = Buffer.from(text);
  const mask = Buffer.from([1, 2, 3, 4]);
  const head = payload.length < 126 ? Buffer.from([0x81, 0x80 | payload.length])
                                    : Buffer.from([0x81, 0x80 | 126, payload.length >> 8, payload.length & 255]);
  return Buffer.concat([head, mask, Buffer.from(payload.map((b, i) => b ^ mask[i % 4]))]);
}

// A client that upgrades, subscribes to channels 1..n (every run topic) and then never reads.
function stalledClient(port, n) {
  return new Promise((resolve, reject) => {
    const s = net.connect(port, "127.0.0.1", () => {
      s.write("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n" +
              "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n" +
              "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n");
    });
    s.once("data", () => {
      const subscriptions = Array.from({ length: n }, (_, i) => ({ id: i + 1, channelId: i + 1 }));
      s.write(textFrame(JSON.stringify({ op: "subscribe", subscriptions })));
      s.pause();  // and never reads again
      resolve(s);
    });
    s.on("error", reject);
  });
}

// A run with `narrate viz` joined and either a client counting everything or a stalled one.
async function viewed(file, p, mode, topics) {
  const viz = start(narrate, ["viz", "--port", "0", "--partition", p], (l) => l.startsWith("viz: ws://"));
  await viz.up;
  const port = Number(/ws:\/\/[^:]+:(\d+)/.exec(viz.output())[1]);
  let client = null, stalled = null;
  if (mode === "client") {
    client = start(process.execPath, [path.join(root, "tests/npm/viz_client.mjs"), "--url",
                                      `ws://127.0.0.1:${port}`, "--subscribe", "all", "--count-only",
                                      "--timeout-ms", "900000"], (l) => /^subscribed [1-9]/.test(l));
    await client.up;
  } else {
    stalled = await stalledClient(port, topics);
  }
  waitForReader(p, "narrate_viz");  // it reads a topic once a client subscribed to it
  const run = launch(file, p);
  let received = null;
  if (client) {
    client.child.kill("SIGINT");
    const out = await client.done;
    received = JSON.parse(out.split("\n").find((l) => l.startsWith("{")));
  }
  if (stalled) stalled.destroy();
  viz.child.kill("SIGINT");
  const stats = /sent (\d+) samples, dropped (\d+)/.exec(await viz.done);
  return { run, received, sent: Number(stats?.[1]), dropped: Number(stats?.[2]) };
}

async function main() {
  const figures = { base: [], rec: [], base_rtf: [], viz_rtf: [], stalled_rtf: [] };
  let bagSize = 0, sqliteSize = 0, oldSize = null, lost = null, samples = 0;
  for (let i = 0; i < args.runs; ++i) {
    figures.base.push(launch(args.launch, partition()).wall);
    const bag = path.join(work, `run${i}.mcap`);
    const r = await recorded(args.launch, partition(), bag);
    figures.rec.push(r.wall);
    if (i === 0) {
      bagSize = sizeOf(bag);
      const reading = readOfficially(bag);
      if (reading.decodeErrorCount !== 0) throw new Error(`${bag}: ${reading.decodeErrorCount} decode errors`);
      samples = reading.streamedMessages;
      lost = losses(reading, r.verdict);
    }
  }
  const topics = JSON.parse(spawnSync(narrate, ["bag", "info", path.join(work, "run0.mcap"), "--json"],
                                     { encoding: "utf8" }).stdout).topics.length;
  let client = null, stalled = null;
  for (let i = 0; i < args.runs; ++i) {
    figures.base_rtf.push(launch(args.launch, partition()).verdict.real_time_factor);
    client = await viewed(args.launch, partition(), "client", topics);
    figures.viz_rtf.push(client.run.verdict.real_time_factor);
    stalled = await viewed(args.launch, partition(), "stalled", topics);
    figures.stalled_rtf.push(stalled.run.verdict.real_time_factor);
  }
  const sqlite = path.join(work, "run.sqlite3");
  await recorded(args.launch, partition(), sqlite, ["--storage", "sqlite3"]);
  sqliteSize = sizeOf(sqlite);
  if (args.old) {
    const old = path.join(work, "old.bag");
    await recorded(args.launch, partition(), old, [], path.resolve(args.old));
    oldSize = sizeOf(old);
  }
  console.log(`recording ${args.launch}, ${args.runs} runs alternating (wall s, median):`);
  console.log(`  without the recorder ${median(figures.base).toFixed(2)}, with it ${median(figures.rec).toFixed(2)}` +
              ` (+${(100 * (median(figures.rec) / median(figures.base) - 1)).toFixed(1)} %)`);
  console.log(`  one bag: ${samples} samples, ${(bagSize / 1e6).toFixed(2)} MB MCAP (zstd); rosbag2 sqlite3 ` +
              `${(sqliteSize / 1e6).toFixed(2)} MB (MCAP = ${(100 * bagSize / sqliteSize).toFixed(0)} %)` +
              (oldSize ? `; first narrate bag ${(oldSize / 1e6).toFixed(2)} MB (MCAP = ${(100 * bagSize / oldSize).toFixed(0)} %)` : ""));
  console.log(`  samples lost (by topic): ${JSON.stringify(lost)}`);
  const rtf = (k) => median(figures[k]);
  console.log(`live view (narrate viz), ${args.runs} runs alternating, real-time factor (median):`);
  console.log(`  without it ${rtf("base_rtf").toFixed(2)}; one client subscribed to everything ` +
              `${rtf("viz_rtf").toFixed(2)} (${(100 * (rtf("viz_rtf") / rtf("base_rtf") - 1)).toFixed(1)} %; ` +
              `last run: ${client.sent} sent, ${client.dropped} dropped, ` +
              `${Object.values(client.received.counts).reduce((a, b) => a + b, 0)} received); ` +
              `a stalled client ${rtf("stalled_rtf").toFixed(2)} ` +
              `(${(100 * (rtf("stalled_rtf") / rtf("base_rtf") - 1)).toFixed(1)} %; ${stalled.dropped} dropped)`);
  for (const task of args.tasks) {
    const file = path.join(work, `${task}.yaml`);
    fs.writeFileSync(file, fs.readFileSync(path.join(root, "components/launch/stack.yaml"), "utf8")
      .replaceAll('"--task", "stack"', `"--task", "${task}"`)
      .replace(/, "--query", "[^"]*"/, ""));
    const bag = path.join(work, `${task}.mcap`);
    const r = await recorded(file, partition(), bag);
    const reading = readOfficially(bag);
    const topics = Object.keys(reading.decoded).length;
    console.log(`  ${task}: success ${r.verdict.success}, ${reading.streamedMessages} samples of ${topics} topics ` +
                `read by @mcap/core (stream = indexed: ${reading.streamedMessages === reading.indexedMessages}), ` +
                `${reading.decodeErrorCount} decode errors, lost ${JSON.stringify(losses(reading, r.verdict))}`);
  }
  fs.rmSync(work, { recursive: true, force: true });
}

main().catch((e) => { console.error(e); process.exit(1); });
