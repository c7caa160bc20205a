#!/usr/bin/env bash
# The fleet across a real network stack (issue 22, item 5): the router, the dispatcher and the
# world in one Linux network namespace, the robots' agents in another, joined by veth pairs and
# a bridge, with 5 % packet loss in both directions and 20 ms of delay. Needs root, iproute2 and
# nftables; prints the run's JSON report and exits non-zero unless every task was done once.
#
#   scripts/fleet-netns.sh [path/to/ferrobot] [robots] [tasks]
#
# Loss: nftables drops 5 % of the TCP packets entering each namespace (numgen random), so Zenoh's
# TCP links retransmit for real. Delay: tc netem (20 ms each way) where the kernel has it; a
# kernel without sch_netem gets the same 20 ms each way from scripts/delay_relay.py, a TCP relay
# in the world's namespace that the agents connect through.
set -euo pipefail
bin=$(realpath "${1:-target/release/ferrobot}")
robots=${2:-4}
tasks=${3:-8}
here=$(cd "$(dirname "$0")" && pwd)
W=fbnet-world R=fbnet-robots BR=fbnet-br
cleanup() {
  ip netns pids "$R" 2>/dev/null | xargs -r kill -9 2>/dev/null || true
  ip netns pids "$W" 2>/dev/null | xargs -r kill -9 2>/dev/null || true
  ip netns del "$W" 2>/dev/null || true
  ip netns del "$R" 2>/dev/null || true
  ip link del "$BR" 2>/dev/null || true
}
trap cleanup EXIT
cleanup
if ! ip netns add "$W" 2>/dev/null; then
  echo "fleet-netns: SKIPPED — this machine does not let us create network namespaces (needs root and CAP_NET_ADMIN)" >&2
  exit 0
fi
ip netns add "$R"
ip link add "$BR" type bridge
ip link set "$BR" up
for ns in "$W" "$R"; do
  side=${ns#fbnet-}
  ip link add "v-$side" type veth peer name "b-$side"
  ip link set "v-$side" netns "$ns"
  ip link set "b-$side" master "$BR"
  ip link set "b-$side" up
  ip netns exec "$ns" ip link set lo up
done
ip netns exec "$W" ip addr add 10.77.0.1/24 dev v-world
ip netns exec "$R" ip addr add 10.77.0.2/24 dev v-robots
ip netns exec "$W" ip link set v-world up
ip netns exec "$R" ip link set v-robots up
loss="5 % of TCP packets into each namespace (nftables)"
for ns in "$W" "$R"; do
  if ! { ip netns exec "$ns" nft add table inet fbloss &&
         ip netns exec "$ns" nft add chain inet fbloss input '{ type filter hook input priority 0; }' &&
         ip netns exec "$ns" nft add rule inet fbloss input iifname != lo meta l4proto tcp numgen random mod 100 '<' 5 drop; }; then
    loss="NONE — nftables could not be set up here, so the run has delay but no loss"
  fi
done
endpoint=tcp/10.77.0.1:7447
connect=$endpoint
delay="tc netem 20 ms each way"
if ! { ip netns exec "$W" tc qdisc add dev v-world root netem delay 20ms 2>/dev/null &&
       ip netns exec "$R" tc qdisc add dev v-robots root netem delay 20ms 2>/dev/null; }; then
  delay="a user-space relay, 20 ms each way (this kernel has no sch_netem)"
  ip netns exec "$W" python3 "$here/delay_relay.py" 10.77.0.1:7448 10.77.0.1:7447 20 &
  connect=tcp/10.77.0.1:7448
fi
echo "fleet-netns: $robots agents in $R, router and world in $W; loss: $loss; delay: $delay" >&2
logs=$(mktemp -d)
ip netns exec "$W" "$bin" fleet run --robots "$robots" --tasks "$tasks" --listen "$endpoint" --external-agents \
  --timeout 600 --logs "$logs" --json > "$logs/report.json" &
run=$!
sleep 2
for i in $(seq 0 $((robots - 1))); do
  ip netns exec "$R" "$bin" fleet agent --robot "robot_$i" --robots "$robots" --connect "$connect" 2> "$logs/agent_$i.log" &
done
wait "$run"
cat "$logs/report.json"
python3 - "$logs/report.json" "$tasks" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
tasks = int(sys.argv[2])
assert r["succeeded"] == tasks and r["duplicates"] == 0, {k: r[k] for k in ("succeeded", "failed", "duplicates", "aborted")}
print(f"fleet-netns: {r['succeeded']}/{tasks} tasks done once, {r['collisions']} collisions, makespan {r['makespan_s']:.1f} s", file=sys.stderr)
PY
