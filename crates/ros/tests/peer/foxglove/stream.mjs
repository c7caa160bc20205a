// A Foxglove WebSocket client ferrobot did not write, for any ferrobot stream (`serve
// --foxglove`, `replay --foxglove`, `sim ros --foxglove`): @foxglove/ws-protocol for the
// protocol, @foxglove/rosmsg + rosmsg2-serialization to decode each cdr/ros2msg channel, JSON.parse
// for json channels. Subscribes to every advertised channel whose topic matches PATTERN (a
// regular expression; default all) for SECONDS (or until a /task/status message says a task
// ended, with --until-done), decodes every message and prints one JSON object:
//   topics: per topic { schema, encoding, count, first/last decoded fields of interest },
//   latency_ms: { p50, p99, max, samples } — receive time minus the message's log time (the
//     server stamps live messages with its wall clock; same machine, same clock),
//   scans: { received, dropped } — a LaserScan whose header stamp is more than 1.5 periods after
//     the previous one on its topic counts the scans missing in between as dropped.
// Exits 1 with the reason when a message cannot be decoded.
import wsProtocol from "@foxglove/ws-protocol";
import rosmsg from "@foxglove/rosmsg";
import serialization from "@foxglove/rosmsg2-serialization";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
const { parse } = rosmsg;
const { MessageReader } = serialization;

const args = process.argv.slice(2);
const untilDone = args.includes("--until-done");
const [url, seconds = "5", pattern = "."] = args.filter((a) => !a.startsWith("--"));
if (!url) {
  console.error("usage: stream.mjs ws://HOST:PORT [SECONDS] [TOPIC_REGEX] [--until-done]");
  process.exit(2);
}
const wanted = new RegExp(pattern);
const subs = new Map(); // subscription id -> { topic, decode }
const topics = {};
const latencies = [];
const lastStamp = new Map(); // scan topic -> seconds
const scans = { received: 0, dropped: 0 };
let fail = null;

const stampOf = (h) => h.stamp.sec + h.stamp.nanosec * 1e-9;

const client = new FoxgloveClient({
  ws: new WebSocket(url, [process.env.FOXGLOVE_SUBPROTOCOL ?? "foxglove.sdk.v1"]),
});
client.on("error", (e) => { fail ??= `websocket: ${e.message ?? e}`; });
client.on("advertise", (channels) => {
  for (const ch of channels) {
    if (!wanted.test(ch.topic)) continue;
    let decode;
    if (ch.encoding === "cdr" && ch.schemaEncoding === "ros2msg") {
      const reader = new MessageReader(parse(ch.schema, { ros2: true }));
      decode = (bytes) => reader.readMessage(bytes);
    } else if (ch.encoding === "json") {
      const text = new TextDecoder();
      decode = (bytes) => JSON.parse(text.decode(bytes));
    } else {
      fail ??= `${ch.topic}: encoding ${ch.encoding}/${ch.schemaEncoding} is neither cdr/ros2msg nor json`;
      continue;
    }
    const id = client.subscribe(ch.id);
    subs.set(id, { topic: ch.topic, decode });
    topics[ch.topic] = { schema: ch.schemaName, encoding: ch.encoding, count: 0 };
  }
});

let finish;
client.on("message", ({ subscriptionId, timestamp, data }) => {
  // The wall clock with sub-millisecond precision (Date.now() has whole milliseconds).
  const nowNs = BigInt(Math.round((performance.timeOrigin + performance.now()) * 1e6));
  const sub = subs.get(subscriptionId);
  if (!sub) return;
  let msg;
  try {
    msg = sub.decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
  } catch (e) {
    fail ??= `${sub.topic}: cannot decode: ${e.message}`;
    return;
  }
  latencies.push(Number(nowNs - timestamp) / 1e6);
  const t = topics[sub.topic];
  t.count += 1;
  const name = sub.topic.split("/").pop();
  if (t.schema === "sensor_msgs/msg/LaserScan") {
    t.beams = msg.ranges.length;
    const stamp = stampOf(msg.header);
    const period = msg.scan_time > 0 ? msg.scan_time : 0.1;
    const last = lastStamp.get(sub.topic);
    if (last !== undefined && stamp - last > 1.5 * period) {
      scans.dropped += Math.round((stamp - last) / period) - 1;
    }
    lastStamp.set(sub.topic, stamp);
    scans.received += 1;
  } else if (t.schema === "tf2_msgs/msg/TFMessage") {
    t.frames = msg.transforms.map((x) => `${x.header.frame_id}->${x.child_frame_id}`);
  } else if (t.schema === "nav_msgs/msg/Path") {
    t.poses = msg.poses.length;
  } else if (t.schema === "nav_msgs/msg/OccupancyGrid") {
    t.size = [msg.info.width, msg.info.height];
  } else if (t.schema === "nav_msgs/msg/Odometry") {
    t.frame = msg.header.frame_id;
    t.position = [msg.pose.pose.position.x, msg.pose.pose.position.y];
  } else if (t.schema === "sensor_msgs/msg/JointState") {
    t.names = msg.name;
  } else if (t.schema === "geometry_msgs/msg/WrenchStamped") {
    t.force = [msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z];
  } else if (name === "status") {
    (t.statuses ??= []).push(msg.status);
    if (untilDone && msg.status !== "running") setTimeout(() => finish(), 300);
  } else if (name === "objects") {
    t.objects = msg.objects.length;
  } else if (name === "transitions") {
    t.last = `${msg.node}: ${msg.from} -> ${msg.to}`;
  }
});

const percentile = (xs, p) => {
  if (xs.length === 0) return null;
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.floor((p / 100) * s.length))];
};

let done = false;
finish = () => {
  if (done) return;
  done = true;
  client.close();
  const out = {
    topics,
    latency_ms: {
      p50: percentile(latencies, 50),
      p99: percentile(latencies, 99),
      max: latencies.length ? Math.max(...latencies) : null,
      samples: latencies.length,
    },
    scans,
  };
  console.log(JSON.stringify(out));
  if (fail) {
    console.error(`foxglove stream client: FAIL: ${fail}`);
    process.exit(1);
  }
  process.exit(0);
};
setTimeout(finish, Number(seconds) * 1000);
