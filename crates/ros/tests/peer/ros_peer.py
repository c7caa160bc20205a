#!/usr/bin/env python3
"""A ROS 2 peer ferrobot did not write: checks `ferrobot sim ros` from the outside.

Built only from independent packages: `eclipse-zenoh` (the Zenoh project's Python API) for the
wire and `rosbags` (its own ROS 2 Jazzy typestore) for CDR and REP 2011 type hashes. It follows
rmw_zenoh's conventions (liveliness tokens under `@ros2_lv`, data keys
`<domain>/<topic>/<type>/<hash>`, the 33-byte attachment), not ferrobot's code.

    ros_peer.py FERROBOT_BINARY

1. starts `ferrobot ros router` and `ferrobot sim ros --duration D --json` (separate processes);
2. lists nodes and topics from the liveliness tokens, as `ros2 node list` / `ros2 topic list -t`
   do, and checks every topic's type hash against rosbags' own;
3. decodes `scan` and `odom` with rosbags and checks them against the simulator's JSON output;
4. publishes `geometry_msgs/Twist` on `cmd_vel` (serialized by rosbags) and checks the robot moved.

Prints one JSON line with what it saw; exits non-zero with the reason on any mismatch.
"""

import json
import math
import os
import socket
import struct
import subprocess
import sys
import threading
import time

import zenoh
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
DOMAIN = 0
DURATION_S = 8.0


def fail(message):
    print(f"ros_peer: FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ros_type(dds_name):
    """sensor_msgs::msg::dds_::LaserScan_ -> sensor_msgs/msg/LaserScan"""
    return dds_name.replace("::dds_::", "::").rstrip("_").replace("::", "/")


def parse_token(key):
    parts = key.split("/")
    if len(parts) < 9 or parts[0] != "@ros2_lv" or any(p == "" for p in parts):
        return None
    entity = {
        "kind": parts[5],
        "namespace": parts[7].replace("%", "/"),
        "node": parts[8].replace("%", "/"),
    }
    if parts[5] != "NN":
        if len(parts) < 13:
            return None
        entity.update(topic=parts[9].replace("%", "/"), dds=parts[10], hash=parts[11], qos=parts[12])
    return entity


def node_name(e):
    return ("/" + e["node"]) if e["namespace"] == "/" else (e["namespace"] + "/" + e["node"])


def attachment(sequence, gid):
    # rmw_zenoh: int64 sequence, int64 source timestamp (ns), LEB128 length 16, 16-byte GID.
    return struct.pack("<qqB", sequence, time.time_ns(), 16) + gid


def main():
    if len(sys.argv) != 2:
        fail("usage: ros_peer.py FERROBOT_BINARY")
    binary = sys.argv[1]
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = subprocess.Popen(
        [binary, "ros", "router", "--listen", endpoint], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    sim = None
    try:
        time.sleep(0.5)
        if router.poll() is not None:
            fail(f"the router exited: {router.stderr.read().decode()}")
        conf = zenoh.Config()
        conf.insert_json5("mode", '"client"')
        conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
        conf.insert_json5("scouting/multicast/enabled", "false")
        session = zenoh.open(conf)

        received = {"scan": [], "odom": []}
        attachments_ok = {"scan": 0, "odom": 0}
        lock = threading.Lock()

        def on_sample(kind, typename):
            def handle(sample):
                att = sample.attachment
                raw = bytes(sample.payload)
                msg = TYPESTORE.deserialize_cdr(raw, typename)
                with lock:
                    received[kind].append(msg)
                    if att is not None and len(bytes(att)) == 33 and bytes(att)[16] == 16:
                        attachments_ok[kind] += 1
            return handle

        # Subscribe before the robot exists, with rosbags' own type hashes in the keys.
        scan_key = f"{DOMAIN}/scan/sensor_msgs::msg::dds_::LaserScan_/{TYPESTORE.hash_rihs01('sensor_msgs/msg/LaserScan')}"
        odom_key = f"{DOMAIN}/odom/nav_msgs::msg::dds_::Odometry_/{TYPESTORE.hash_rihs01('nav_msgs/msg/Odometry')}"
        subs = [
            session.declare_subscriber(scan_key, on_sample("scan", "sensor_msgs/msg/LaserScan")),
            session.declare_subscriber(odom_key, on_sample("odom", "nav_msgs/msg/Odometry")),
        ]

        sim = subprocess.Popen(
            [binary, "sim", "ros", "--connect", endpoint, "--duration", str(DURATION_S), "--json"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        # The graph, from liveliness tokens.
        deadline = time.time() + 10
        entities = []
        while time.time() < deadline:
            entities = [e for e in (parse_token(str(r.ok.key_expr)) for r in session.liveliness().get(f"@ros2_lv/{DOMAIN}/**") if r.ok) if e]
            if any(e["kind"] == "NN" and node_name(e) == "/burger" for e in entities):
                break
            time.sleep(0.1)
        nodes = sorted({node_name(e) for e in entities if e["kind"] == "NN"})
        if "/burger" not in nodes:
            fail(f"`ros2 node list` would not show /burger: {nodes}")
        topics = {}
        for e in entities:
            if e["kind"] in ("MP", "MS"):
                topics.setdefault(e["topic"], set()).add((ros_type(e["dds"]), e["hash"]))
        expected = {
            "/scan": "sensor_msgs/msg/LaserScan",
            "/odom": "nav_msgs/msg/Odometry",
            "/tf": "tf2_msgs/msg/TFMessage",
            "/tf_static": "tf2_msgs/msg/TFMessage",
            "/map": "nav_msgs/msg/OccupancyGrid",
            "/cmd_vel": "geometry_msgs/msg/Twist",
            "/camera/image_raw": "sensor_msgs/msg/Image",
            "/joint_states": "sensor_msgs/msg/JointState",
        }
        for topic, typename in expected.items():
            seen = topics.get(topic)
            if not seen:
                fail(f"`ros2 topic list` would not show {topic}: {sorted(topics)}")
            for t, h in seen:
                if t != typename:
                    fail(f"{topic} has type {t}, expected {typename}")
                if h != TYPESTORE.hash_rihs01(typename):
                    fail(f"{topic}: type hash {h} but rosbags computes {TYPESTORE.hash_rihs01(typename)}")

        # Drive: Twist serialized by rosbags, on the hash rosbags computes.
        Twist = TYPESTORE.types["geometry_msgs/msg/Twist"]
        Vector3 = TYPESTORE.types["geometry_msgs/msg/Vector3"]
        twist = Twist(linear=Vector3(x=0.15, y=0.0, z=0.0), angular=Vector3(x=0.0, y=0.0, z=0.0))
        payload = bytes(TYPESTORE.serialize_cdr(twist, "geometry_msgs/msg/Twist"))
        cmd_key = f"{DOMAIN}/cmd_vel/geometry_msgs::msg::dds_::Twist_/{TYPESTORE.hash_rihs01('geometry_msgs/msg/Twist')}"
        publisher = session.declare_publisher(cmd_key)
        gid = os.urandom(16)
        drive_s = 3.0
        start = time.time()
        seq = 0
        while time.time() - start < drive_s:
            seq += 1
            publisher.put(payload, attachment=attachment(seq, gid))
            time.sleep(0.05)

        out, err = sim.communicate(timeout=60)
        if sim.returncode != 0:
            fail(f"sim ros exited with {sim.returncode}: {err.decode()[-2000:]}")
        report = json.loads(out.decode().strip().splitlines()[-1])
        robot = report["robots"][0]
        time.sleep(0.3)
        with lock:
            scans = list(received["scan"])
            odoms = list(received["odom"])
        if not scans or not odoms:
            fail(f"decoded {len(scans)} scans and {len(odoms)} odometry messages")
        if attachments_ok["scan"] != len(scans) or attachments_ok["odom"] != len(odoms):
            fail("a sample came without rmw_zenoh's 33-byte attachment")

        def stamp(m):
            return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9

        # The last scan the simulator published, decoded by rosbags, equals its JSON.
        last_scan = [m for m in scans if abs(stamp(m) - robot["scan_stamp_s"]) < 1e-6]
        if not last_scan:
            fail(f"no decoded scan has the simulator's last stamp {robot['scan_stamp_s']}")
        ranges = list(last_scan[-1].ranges)
        want = robot["scan_ranges_m"]
        if len(ranges) != len(want):
            fail(f"scan has {len(ranges)} beams, simulator says {len(want)}")
        for k, (got, exp) in enumerate(zip(ranges, want)):
            if exp is None:
                if not math.isinf(got):
                    fail(f"beam {k}: {got}, simulator says no return")
            elif abs(got - exp) > 1e-6:
                fail(f"beam {k}: {got} m, simulator says {exp} m")
        last_odom = [m for m in odoms if abs(stamp(m) - robot["odometry_stamp_s"]) < 1e-6]
        if not last_odom:
            fail(f"no decoded odometry has the simulator's last stamp {robot['odometry_stamp_s']}")
        p = last_odom[-1].pose.pose
        yaw = math.atan2(2 * (p.orientation.w * p.orientation.z + p.orientation.x * p.orientation.y),
                         1 - 2 * (p.orientation.y ** 2 + p.orientation.z ** 2))
        for got, exp, what in [(p.position.x, robot["odometry"][0], "x"), (p.position.y, robot["odometry"][1], "y"), (yaw, robot["odometry"][2], "yaw")]:
            if abs(got - exp) > 1e-9:
                fail(f"odometry {what} {got}, simulator says {exp}")
        # The Twist moved the robot: about 0.15 m/s for up to 3 s, capped by the safety monitor.
        first = odoms[0].pose.pose.position
        moved = math.hypot(p.position.x - first.x, p.position.y - first.y)
        if robot["cmd_vel_received"] == 0 or moved < 0.1:
            fail(f"cmd_vel did not move the robot: {robot['cmd_vel_received']} received, moved {moved:.3f} m")
        print(json.dumps({
            "nodes": nodes,
            "topics": {t: sorted(x[0] for x in v) for t, v in sorted(topics.items())},
            "scans_decoded": len(scans),
            "odometry_decoded": len(odoms),
            "cmd_vel_sent": seq,
            "cmd_vel_received": robot["cmd_vel_received"],
            "moved_m": round(moved, 4),
        }))
        for s in subs:
            s.undeclare()
        session.close()
    finally:
        for proc in (sim, router):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait()


if __name__ == "__main__":
    main()
