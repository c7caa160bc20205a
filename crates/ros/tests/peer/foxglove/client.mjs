// A Foxglove WebSocket client ferrobot did not write: @foxglove/ws-protocol for the protocol,
// @foxglove/rosmsg + rosmsg2-serialization to parse each channel's ros2msg schema and decode its
// CDR. Connects to URL, subscribes to /scan, /tf, /odom and /map for SECONDS, decodes every
// message and prints one JSON line: counts, rates, the last scan's beam count. Exits 1 with the
// reason when something is off.
import wsProtocol from "@foxglove/ws-protocol";
import rosmsg from "@foxglove/rosmsg";
import serialization from "@foxglove/rosmsg2-serialization";
import WebSocket from "ws";

// The packages are CommonJS: take their exports from the default import.
const { FoxgloveClient } = wsProtocol;
const { parse } = rosmsg;
const { MessageReader } = serialization;

const [url, seconds = "4"] = process.argv.slice(2);
if (!url) {
  console.error("usage: client.mjs ws://HOST:PORT [SECONDS]");
  process.exit(2);
}
const wanted = new Set(["/scan", "/tf", "/odom", "/map"]);
const readers = new Map(); // subscription id -> { topic, reader }
const stats = {};
let fail = null;

const client = new FoxgloveClient({
  ws: new WebSocket(url, [process.env.FOXGLOVE_SUBPROTOCOL ?? FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
});
client.on("error", (e) => { fail ??= `websocket: ${e.message ?? e}`; });
client.on("advertise", (channels) => {
  for (const ch of channels) {
    if (!wanted.has(ch.topic)) continue;
    if (ch.encoding !== "cdr" || ch.schemaEncoding !== "ros2msg") {
      fail ??= `${ch.topic}: encoding ${ch.encoding}/${ch.schemaEncoding}, expected cdr/ros2msg`;
      continue;
    }
    const reader = new MessageReader(parse(ch.schema, { ros2: true }));
    const id = client.subscribe(ch.id);
    readers.set(id, { topic: ch.topic, schemaName: ch.schemaName, reader });
    stats[ch.topic] = { schema: ch.schemaName, count: 0, first: null, last: null };
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const sub = readers.get(subscriptionId);
  if (!sub) return;
  let msg;
  try {
    msg = sub.reader.readMessage(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
  } catch (e) {
    fail ??= `${sub.topic}: cannot decode: ${e.message}`;
    return;
  }
  const s = stats[sub.topic];
  const now = Number(process.hrtime.bigint()) / 1e9;
  s.count += 1;
  s.first ??= now;
  s.last = now;
  if (sub.topic === "/scan") s.beams = msg.ranges.length;
  if (sub.topic === "/tf") s.frames = msg.transforms.map((t) => `${t.header.frame_id}->${t.child_frame_id}`);
  if (sub.topic === "/odom") s.frame = msg.header.frame_id;
  if (sub.topic === "/map") s.size = [msg.info.width, msg.info.height];
});

setTimeout(() => {
  client.close();
  for (const [topic, s] of Object.entries(stats)) {
    s.rate_hz = s.count > 1 ? (s.count - 1) / (s.last - s.first) : 0;
    delete s.first;
    delete s.last;
  }
  for (const topic of wanted) {
    if (!stats[topic] || stats[topic].count === 0) fail ??= `no message on ${topic}`;
  }
  console.log(JSON.stringify(stats));
  if (fail) {
    console.error(`foxglove client: FAIL: ${fail}`);
    process.exit(1);
  }
  process.exit(0);
}, Number(seconds) * 1000);
