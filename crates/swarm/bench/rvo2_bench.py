"""Times RVO2 (the reference 2-D ORCA in C++, version 2.0.3 through the `pyrvo` wheel) on the
workloads of `ferrobot swarm bench` (circle, crowd, crowd_obstacles), so the two can be compared in the same run on one machine.

    python3 -m venv /tmp/rvo2 && /tmp/rvo2/bin/pip install pyrvo==0.4.3
    /tmp/rvo2/bin/python crates/swarm/bench/rvo2_bench.py --agents 1000,10000
    ferrobot swarm bench --baseline /tmp/rvo2/bin/python --json   # both, one JSON object

The wheel's libRVO is built without OpenMP, so `doStep` runs on one thread. Only `doStep` is
timed (setting preferred velocities from Python is not), after 10 warm-up steps, with RVO2's
Circle parameters: step 0.25 s, neighbour distance 15 m, 10 neighbours, horizons 10 s, radius
1.5 m, speed 2 m/s; preferred speed 1 m/s with RVO2's 1e-4 m/s perturbation. Prints one JSON
object. RVO2 computes in `float`; ferrobot in `f64`.
"""

import argparse
import json
import math
import random
import statistics
import time

import pyrvo


def workload(name, n, rng):
    if name == "circle":
        r = 0.8 * n
        starts = [(r * math.cos(2 * math.pi * i / n), r * math.sin(2 * math.pi * i / n)) for i in range(n)]
    else:  # crowd: a jittered 4 m lattice, each agent walking to its mirror image through the centre
        side = math.ceil(math.sqrt(n))
        half = 0.5 * 4.0 * (side - 1)
        starts = [
            ((i % side) * 4.0 - half + rng.uniform(-0.5, 0.5), (i // side) * 4.0 - half + rng.uniform(-0.5, 0.5))
            for i in range(n)
        ]
    return starts, [(-x, -y) for (x, y) in starts]


def pillars(n):
    # As in ferrobot's crowd_obstacles: a 0.6 m square every 5 lattice gaps, counter-clockwise.
    side = math.ceil(math.sqrt(n))
    half = 0.5 * 4.0 * (side - 1)
    out = []
    for cx in range(0, side - 1, 5):
        for cy in range(0, side - 1, 5):
            x, y, h = (cx + 0.5) * 4.0 - half, (cy + 0.5) * 4.0 - half, 0.3
            out.append([(x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)])
    return out


def bench(name, n, steps, seed):
    rng = random.Random(seed)
    sim = pyrvo.RVOSimulator(0.25, 15.0, 10, 10.0, 10.0, 1.5, 2.0)
    starts, goals = workload(name, n, rng)
    for x, y in starts:
        sim.add_agent((x, y))
    if name == "crowd_obstacles":
        for polygon in pillars(n):
            sim.add_obstacle(polygon)
        sim.process_obstacles()
    elapsed = 0.0
    per_step = []
    for step in range(10 + steps):
        for i, (gx, gy) in enumerate(goals):
            p = sim.get_agent_position(i)
            dx, dy = gx - p.x, gy - p.y
            d = math.hypot(dx, dy)
            if d > 1.0:
                dx, dy = dx / d, dy / d
            a = rng.uniform(0.0, 2 * math.pi)
            e = rng.uniform(0.0, 1e-4)
            sim.set_agent_pref_velocity(i, (dx + e * math.cos(a), dy + e * math.sin(a)))
        start = time.perf_counter()
        sim.do_step()
        if step >= 10:
            t = time.perf_counter() - start
            elapsed += t
            per_step.append(t)
    ms = 1e3 * elapsed / steps
    return {
        "workload": name,
        "agents": n,
        "steps": steps,
        "ms_per_step": ms,
        "median_ms_per_step": 1e3 * statistics.median(per_step),
        "steps_per_s": 1e3 / ms,
        "agent_steps_per_s": n * 1e3 / ms,
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--agents", default="1000,10000")
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workloads", default="circle,crowd,crowd_obstacles")
    args = parser.parse_args()
    results = [
        bench(w, int(n), args.steps, args.seed) for w in args.workloads.split(",") for n in args.agents.split(",")
    ]
    print(json.dumps({"library": "RVO2 2.0.3 (pyrvo 0.4.3 wheel, float, one thread)", "results": results}))


if __name__ == "__main__":
    main()
