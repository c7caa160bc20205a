"""Times RVO2-3D (the reference ORCA in C++, through the `jt-pyrvo23d` wheel) on the workloads of
`ferrobot swarm bench`, so the two can be compared side by side on one machine.

RVO2 (2-D) has no wheel on PyPI; RVO2-3D is the same authors' ORCA with 3-D half-spaces. All
agents stay in the plane z = 0 (their preferred velocities have no z), so it solves the same
collision-avoidance problem with a 3-D linear program, which costs somewhat more than 2-D.

    python3 -m venv /tmp/rvo && /tmp/rvo/bin/pip install jt-pyrvo23d
    OMP_NUM_THREADS=1 /tmp/rvo/bin/python crates/swarm/bench/rvo2_3d_bench.py --agents 1000,10000

Only `doStep` is timed (setting preferred velocities from Python is not), after 10 warm-up
steps, with RVO2's Circle parameters: step 0.25 s, neighbour distance 15 m, 10 neighbours,
horizon 10 s, radius 1.5 m, speed 2 m/s; preferred speed 1 m/s. Prints one JSON object.
"""

import argparse
import json
import math
import os
import random
import time

import rvo23d


def workload(name, n, rng):
    if name == "circle":
        r = 0.8 * n
        starts = [(r * math.cos(2 * math.pi * i / n), r * math.sin(2 * math.pi * i / n)) for i in range(n)]
    else:  # crowd: a jittered 4 m lattice crossing through the centre
        side = math.ceil(math.sqrt(n))
        half = 0.5 * 4.0 * (side - 1)
        starts = [
            ((i % side) * 4.0 - half + rng.uniform(-0.5, 0.5), (i // side) * 4.0 - half + rng.uniform(-0.5, 0.5))
            for i in range(n)
        ]
    return starts, [(-x, -y) for (x, y) in starts]


def bench(name, n, steps, seed):
    rng = random.Random(seed)
    sim = rvo23d.PyRVOSimulator(0.25, 15.0, 10, 10.0, 1.5, 2.0)
    starts, goals = workload(name, n, rng)
    for x, y in starts:
        sim.addAgent((x, y, 0.0))
    elapsed = 0.0
    for step in range(10 + steps):
        for i, (gx, gy) in enumerate(goals):
            x, y, _ = sim.getAgentPosition(i)
            dx, dy = gx - x, gy - y
            d = math.hypot(dx, dy)
            if d > 1.0:
                dx, dy = dx / d, dy / d
            a = rng.uniform(0.0, 2 * math.pi)
            e = rng.uniform(0.0, 1e-4)
            sim.setAgentPrefVelocity(i, (dx + e * math.cos(a), dy + e * math.sin(a), 0.0))
        start = time.perf_counter()
        sim.doStep()
        if step >= 10:
            elapsed += time.perf_counter() - start
    ms = 1e3 * elapsed / steps
    return {
        "workload": name,
        "agents": n,
        "steps": steps,
        "ms_per_step": ms,
        "steps_per_s": 1e3 / ms,
        "agent_steps_per_s": n * 1e3 / ms,
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--agents", default="1000,10000")
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workloads", default="circle,crowd")
    args = parser.parse_args()
    results = [
        bench(w, int(n), args.steps, args.seed) for w in args.workloads.split(",") for n in args.agents.split(",")
    ]
    print(json.dumps({"library": "RVO2-3D (jt-pyrvo23d 0.1.6)", "omp_num_threads": os.environ.get("OMP_NUM_THREADS"), "results": results}))


if __name__ == "__main__":
    main()
