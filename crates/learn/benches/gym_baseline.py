"""Gymnasium's CartPole-v1 throughput, the baseline of `ferrobot rl bench`.

Usage: python gym_baseline.py --mode single|vector --steps N [--seed S]
Prints one JSON object: {"gymnasium", "numpy", "mode", "steps", "seconds", "steps_per_s"}.

The same work as the Rust side: gym.make("CartPole-v1") (TimeLimit, order enforcing and the
passive checker, as users get it), actions from a fixed pseudo-random sequence, reset on
terminated or truncated. "vector" steps 8 copies through gymnasium.vector.SyncVectorEnv with
auto-reset and counts every sub-environment step.
"""

import argparse
import json
import time

import gymnasium as gym
import numpy as np


def actions(n, seed):
    rng = np.random.default_rng(seed)
    return rng.integers(0, 2, size=n).tolist()


def single(steps, seed):
    env = gym.make("CartPole-v1")
    env.reset(seed=seed)
    plan = actions(steps, seed)
    start = time.perf_counter()
    for a in plan:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return time.perf_counter() - start


def vector(steps, seed, n=8):
    envs = gym.vector.SyncVectorEnv([lambda: gym.make("CartPole-v1") for _ in range(n)])
    envs.reset(seed=seed)
    rounds = steps // n
    plan = np.array(actions(rounds * n, seed)).reshape(rounds, n)
    start = time.perf_counter()
    for a in plan:
        envs.step(a)
    return time.perf_counter() - start, rounds * n


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--mode", choices=["single", "vector"], default="single")
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.mode == "single":
        seconds, steps = single(args.steps, args.seed), args.steps
    else:
        seconds, steps = vector(args.steps, args.seed)
    print(json.dumps({
        "gymnasium": gym.__version__,
        "numpy": np.__version__,
        "mode": args.mode,
        "steps": steps,
        "seconds": seconds,
        "steps_per_s": steps / seconds,
    }))


if __name__ == "__main__":
    main()
