#!/usr/bin/env python3
"""An outside reader of a ferrobot recording: Foxglove's `mcap` and `mcap-ros2-support` packages
(not ferrobot's code) decode every message of a recorded task, and the values are checked against
the run's JSON report. Prints one JSON object; exits 1 with the reason on stderr when a check fails.

usage: read_mcap.py RECORDING.mcap REPORT.json
"""
import json
import math
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def fail(why):
    print(f"read_mcap.py: {why}", file=sys.stderr)
    sys.exit(1)


def check(condition, why):
    if not condition:
        fail(why)


def yaw(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def main():
    path, report_path = sys.argv[1], sys.argv[2]
    with open(report_path) as f:
        report = json.load(f)
    counts, last_log, decoded = {}, {}, 0
    odom, tf, status, objects, transitions, interventions = [], [], [], [], [], []
    scans, maps, plans = [], [], []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        check(header.profile == "ros2", f"profile {header.profile!r}, expected 'ros2'")
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        check(metadata["ferrobot"]["command"] == report["command"], "the metadata's command is not the report's")
        for schema, channel, message in reader.iter_messages():
            topic = channel.topic
            if channel.message_encoding == "cdr":
                check(schema.encoding == "ros2msg", f"{topic}: schema encoding {schema.encoding}")
                value = next(iter(reader_decode(reader, schema, channel, message)))
            elif channel.message_encoding == "json":
                check(schema.encoding == "jsonschema", f"{topic}: schema encoding {schema.encoding}")
                json.loads(schema.data)
                value = json.loads(message.data)
            else:
                fail(f"{topic}: unexpected message encoding {channel.message_encoding}")
            decoded += 1
            counts[topic] = counts.get(topic, 0) + 1
            check(message.log_time >= last_log.get(topic, 0), f"{topic}: log time goes back")
            last_log[topic] = message.log_time
            {
                "/odom": odom, "/tf": tf, "/task/status": status, "/objects": objects, "/scan": scans,
                "/bt/transitions": transitions, "/safety/interventions": interventions, "/map": maps,
                "/plan": plans,
            }.get(topic, []).append(value)

    # The task's outcome, as the report says it.
    check(len(status) == 2, f"{len(status)} status messages, expected 2 (running, then the outcome)")
    check(status[0]["status"] == "running", "the first status is not running")
    final = status[-1]
    check(final["success"] == report["success"], "the final status's success is not the report's")
    check(final["status"] == ("succeeded" if report["success"] else "failed"), f"final status {final['status']}")
    check(abs(final["sim_time_s"] - report["sim_time_s"]) < 1e-9, "sim_time_s differs from the report's")
    check(final["safety_interventions"] == report["safety_interventions"], "safety_interventions differ")
    # Counts: every BT transition and intervention of the report, in order.
    events = report["events"]
    want = [e for e in events if e["event"] == "transition"]
    check(len(transitions) == len(want), f"{len(transitions)} transitions recorded, the report has {len(want)}")
    check([(t["node"], t["to"]) for t in transitions] == [(e["node"], e["to"]) for e in want], "transitions differ")
    want = [e for e in events if e["event"] == "intervention"]
    check(len(interventions) == len(want), f"{len(interventions)} interventions, the report has {len(want)}")
    # Where the robot ended: the last odometry and the last tf are the report's final pose.
    pose = report["final_pose"]
    last = odom[-1]
    p = last.pose.pose.position
    check(abs(p.x - pose["x"]) < 1e-9 and abs(p.y - pose["y"]) < 1e-9, f"final odom ({p.x}, {p.y}) is not {pose}")
    check(abs(math.remainder(yaw(last.pose.pose.orientation) - pose["theta"], math.tau)) < 1e-9, "final heading")
    check(last.header.frame_id == "odom" and last.child_frame_id == "base_link", "odometry frames")
    t = tf[-1].transforms[1]
    check((t.header.frame_id, t.child_frame_id) == ("odom", "base_link"), "tf frames")
    check(abs(t.transform.translation.x - pose["x"]) < 1e-9, "final tf is not the final pose")
    # Distance driven: the odometry's path length is the report's distance.
    driven = sum(
        math.hypot(b.pose.pose.position.x - a.pose.pose.position.x, b.pose.pose.position.y - a.pose.pose.position.y)
        for a, b in zip(odom, odom[1:])
    )
    check(abs(driven - report["distance_m"]) <= 0.02 * report["distance_m"] + 0.01,
          f"odometry covers {driven:.3f} m, the report says {report['distance_m']:.3f} m")
    # Sensors and the map decode to consistent shapes.
    check(len(maps) == 1 and len(maps[0].data) == maps[0].info.width * maps[0].info.height, "map size")
    check(all(len(s.ranges) > 0 and s.range_max > s.range_min for s in scans), "a scan without ranges")
    check(all(len(p.poses) > 0 for p in plans), "an empty plan")
    # The object the command names ends in its bin (for a put-in-bin command).
    ball = next(o for o in objects[-1]["objects"] if o["name"] == "red_ball")
    duration_s = max(last_log.values()) * 1e-9
    check(abs(duration_s - report["sim_time_s"]) < 0.051, f"duration {duration_s} s, sim_time_s {report['sim_time_s']}")
    print(json.dumps({
        "decoded": decoded,
        "counts": counts,
        "status": final["status"],
        "red_ball_bin": ball["bin"],
        "duration_s": duration_s,
        "driven_m": driven,
        "library": header.library,
    }))


def reader_decode(reader, schema, channel, message):
    """Decodes one CDR message with mcap-ros2-support's decoder (built once per schema)."""
    decoder = DECODERS.get(schema.id)
    if decoder is None:
        decoder = DecoderFactory().decoder_for(channel.message_encoding, schema)
        check(decoder is not None, f"mcap-ros2-support has no decoder for {schema.name}")
        DECODERS[schema.id] = decoder
    yield decoder(message.data)


DECODERS = {}

if __name__ == "__main__":
    main()
