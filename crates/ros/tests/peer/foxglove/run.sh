#!/usr/bin/env bash
# The Foxglove peer against a real `ferrobot sim ros --foxglove` (CI calls this).
# Builds nothing: expects FERROBOT_BIN or target/{release,debug}/ferrobot. Needs node >= 20.
# Runs `npm ci` here if node_modules is absent; prints the client's JSON and checks the rates:
# scans at the simulator's 10 Hz and tf at its 20 Hz step rate (within 20 %).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../../../.." && pwd)"
bin="${FERROBOT_BIN:-}"
for candidate in "$root/target/release/ferrobot" "$root/target/debug/ferrobot"; do
  [[ -z "$bin" && -x "$candidate" ]] && bin="$candidate"
done
[[ -n "$bin" && -x "$bin" ]] || { echo "run.sh: no ferrobot binary (set FERROBOT_BIN)" >&2; exit 2; }
[[ -d "$here/node_modules/@foxglove/ws-protocol" ]] || (cd "$here" && npm ci --no-audit --no-fund)
free_port() { node -e 'const s=require("net").createServer();s.listen(0,"127.0.0.1",()=>{console.log(s.address().port);s.close()})'; }
zport=$(free_port); fport=$(free_port)
"$bin" sim ros --with-router --connect "tcp/127.0.0.1:$zport" --foxglove "127.0.0.1:$fport" --duration 12 >/dev/null 2>"$here/sim.err" &
sim=$!
trap 'kill $sim 2>/dev/null || true' EXIT
for _ in $(seq 100); do (exec 3<>"/dev/tcp/127.0.0.1/$fport") 2>/dev/null && break; sleep 0.1; done
# @foxglove/ws-protocol's client offers the protocol's first name, `foxglove.websocket.v1` (as
# Lichtblick does); ferrobot's front door renames it for the foxglove crate's server, which
# speaks it as `foxglove.sdk.v1` (live.sh's client offers that name).
out=$(node "$here/client.mjs" "ws://127.0.0.1:$fport" 5)
echo "$out"
python3 - "$out" <<'PY'
import json, sys
s = json.loads(sys.argv[1])
scan, tf = s["/scan"], s["/tf"]
assert scan["schema"] == "sensor_msgs/msg/LaserScan" and scan["beams"] == 360, scan
assert abs(scan["rate_hz"] - 10) <= 2, f"scans at {scan['rate_hz']:.1f} Hz, the simulator publishes 10 Hz"
assert abs(tf["rate_hz"] - 20) <= 4, f"tf at {tf['rate_hz']:.1f} Hz, the simulator steps at 20 Hz"
assert "map->odom" in tf["frames"] and "odom->base_link" in tf["frames"], tf
assert s["/odom"]["frame"] == "odom" and s["/map"]["size"][0] > 0, s
print("foxglove peer: OK")
PY
