#!/usr/bin/env bash
# ferrobot's live Foxglove streams read by a client we did not write (stream.mjs on
# @foxglove/ws-protocol + rosmsg2-serialization). CI calls this after run.sh. Three checks:
#  1. `ferrobot serve --foxglove`: a task submitted over the API shows on /task/status (running,
#     then succeeded), its behavior-tree transitions, its plan, scans, tf with the LiDAR mount,
#     odometry, the map and the objects — every message decoded.
#  2. `ferrobot replay FILE --foxglove`: every message of a recording arrives, per topic the
#     count the recording holds (0 dropped).
#  3. `ferrobot sim ros --robots 10 --foxglove`: ten robots' scans (10 Hz) and tf: 0 scans
#     dropped; prints the latency (receive − log time) p50/p99.
# Builds nothing: expects FERROBOT_BIN or target/{release,debug}/ferrobot. Needs node >= 20.
# With FIGURES=1 it prints only the three clients' JSON (for the README's figures).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../../../.." && pwd)"
bin="${FERROBOT_BIN:-}"
for candidate in "$root/target/release/ferrobot" "$root/target/debug/ferrobot"; do
  [[ -z "$bin" && -x "$candidate" ]] && bin="$candidate"
done
[[ -n "$bin" && -x "$bin" ]] || { echo "live.sh: no ferrobot binary (set FERROBOT_BIN)" >&2; exit 2; }
[[ -d "$here/node_modules/@foxglove/ws-protocol" ]] || (cd "$here" && npm ci --no-audit --no-fund)
work=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
free_port() { node -e 'const s=require("net").createServer();s.listen(0,"127.0.0.1",()=>{console.log(s.address().port);s.close()})'; }
wait_port() { for _ in $(seq 300); do (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null && return 0; sleep 0.1; done; echo "port $1 never opened" >&2; return 1; }

# 1. The task server.
hport=$(free_port); fport=$(free_port)
"$bin" serve --db sqlite::memory: --addr "127.0.0.1:$hport" --foxglove "127.0.0.1:$fport" --token live \
  --speed 8 --record off 2>"$work/serve.err" &
pids+=($!)
wait_port "$hport"; wait_port "$fport"
node "$here/stream.mjs" "ws://127.0.0.1:$fport" 90 '^/' --until-done >"$work/serve.json" &
client=$!
sleep 1.5
curl -sf -X POST "http://127.0.0.1:$hport/api/v1/tasks" -H 'Authorization: Bearer live' \
  -H 'Content-Type: application/json' -d '{"command": "put the red ball in the red bin"}' >/dev/null
wait "$client" || { cat "$work/serve.json"; cat "$work/serve.err" >&2; exit 1; }
python3 - "$work/serve.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
t = s["topics"]
statuses = t["/task/status"]["statuses"]
assert statuses[0] == "running" and statuses[-1] == "succeeded", statuses
assert t["/bt/transitions"]["count"] > 0 and "->" in t["/bt/transitions"]["last"], t["/bt/transitions"]
assert t["/plan"]["count"] > 0 and t["/plan"]["poses"] > 1, t["/plan"]
assert t["/scan"]["schema"] == "sensor_msgs/msg/LaserScan" and t["/scan"]["beams"] == 360, t["/scan"]
assert "base_link->base_scan" in t["/tf"]["frames"] and "odom->base_link" in t["/tf"]["frames"], t["/tf"]
assert t["/odom"]["frame"] == "odom" and t["/map"]["size"][0] > 0, (t["/odom"], t["/map"])
assert t["/objects"]["objects"] > 0, t["/objects"]
assert s["scans"]["dropped"] == 0, s["scans"]
print(f"serve --foxglove: OK ({sum(v['count'] for v in t.values())} messages on {len(t)} topics, "
      f"latency p99 {s['latency_ms']['p99']:.2f} ms)")
PY
[[ "${FIGURES:-}" == 1 ]] && cat "$work/serve.json"
kill "${pids[-1]}" 2>/dev/null || true

# 2. A recording played back.
"$bin" task run "pick up the red ball and put it in the red bin" --record "$work/task.mcap" --json >/dev/null
"$bin" replay "$work/task.mcap" --json > "$work/summary.json"
fport=$(free_port)
"$bin" replay "$work/task.mcap" --foxglove "127.0.0.1:$fport" --speed 8 --timeout 30 --json >"$work/replay.out" 2>"$work/replay.err" &
replay=$!
wait_port "$fport"
node "$here/stream.mjs" "ws://127.0.0.1:$fport" 12 '^/' >"$work/replay.json"
wait "$replay" || { cat "$work/replay.err" >&2; exit 1; }
python3 - "$work/summary.json" "$work/replay.json" <<'PY'
import json, sys
summary = json.load(open(sys.argv[1]))
got = json.load(open(sys.argv[2]))["topics"]
for ch in summary["channels"]:
    n = got.get(ch["topic"], {}).get("count", 0)
    assert n == ch["messages"], f"{ch['topic']}: {n} of {ch['messages']} recorded messages arrived"
print(f"replay --foxglove: OK (all {summary['messages']} messages on {len(summary['channels'])} channels)")
PY

# 3. Ten robots.
zport=$(free_port); fport=$(free_port)
"$bin" sim ros --robots 10 --namespaced --with-router --connect "tcp/127.0.0.1:$zport" \
  --foxglove "127.0.0.1:$fport" --duration 20 >/dev/null 2>"$work/sim.err" &
pids+=($!)
wait_port "$fport"
node "$here/stream.mjs" "ws://127.0.0.1:$fport" 10 '/(scan|tf)$' >"$work/ten.json"
python3 - "$work/ten.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
scans = [k for k in s["topics"] if k.endswith("/scan")]
assert len(scans) == 10, sorted(s["topics"])
assert s["scans"]["dropped"] == 0, s["scans"]
rate = s["scans"]["received"] / 10 / 10
assert rate > 8, f"{rate:.1f} scans/s per robot"
lat = s["latency_ms"]
print(f"sim ros --robots 10 --foxglove: OK ({s['scans']['received']} scans, 0 dropped; "
      f"latency p50 {lat['p50']:.2f} ms, p99 {lat['p99']:.2f} ms over {lat['samples']} messages)")
PY
[[ "${FIGURES:-}" == 1 ]] && cat "$work/ten.json"
echo "foxglove live: OK"
