"""Differential check against real Gymnasium: writes fresh golden trajectories in the format of
tests/data/gym/classic_control_golden.txt (random seeds up to 2**63, random actions, continuous
actions beyond the bounds) for `ferrobot rl check-envs --golden FILE`.

Usage: python gym_differential.py  (writes /tmp/diff/extra_golden.txt; needs gymnasium)
"""
import os
import struct, numpy as np, gymnasium as gym
def h64(x): return struct.pack('>d', float(x)).hex()
def h32(x): return struct.pack('>f', np.float32(x)).hex()
rng = np.random.default_rng(12345)
out = []
envs = ["CartPole-v1", "Pendulum-v1", "MountainCarContinuous-v0", "Acrobot-v1"]
for k in range(120):
    eid = envs[k % 4]
    seed = int(rng.integers(0, 2**63)) if k % 3 == 0 else int(rng.integers(0, 2**32)) if k % 3 == 1 else int(rng.integers(0, 1000))
    env = gym.make(eid)
    env.reset(seed=seed)
    st = np.asarray(env.unwrapped.state, dtype=np.float64)
    out.append(f"T {eid} {seed} {env.spec.max_episode_steps} {len(st)} " + " ".join(h64(v) for v in st))
    n = int(rng.integers(50, 1200))
    for _ in range(n):
        if eid in ("CartPole-v1", "Acrobot-v1"):
            a = int(rng.integers(0, env.action_space.n)); tok = str(a)
        else:
            a = np.array([rng.normal(0, 1.5 if eid == "Pendulum-v1" else 0.8)], dtype=np.float32)
            if rng.random() < 0.3 and eid.startswith("Mountain"): a = np.array([rng.choice([-1.0, 1.0])*rng.uniform(0.9, 1.5)], dtype=np.float32)
            tok = h32(a[0])
        obs, r, term, trunc, _ = env.step(a)
        st = np.asarray(env.unwrapped.state, dtype=np.float64)
        out.append(f"S {tok} {h64(r)} {int(term)} {int(trunc)} " + " ".join(h64(v) for v in st) + " | " + " ".join(h32(v) for v in np.asarray(obs)))
        if term or trunc: break
os.makedirs('/tmp/diff', exist_ok=True)
open('/tmp/diff/extra_golden.txt', 'w').write("\n".join(out) + "\n")
print(len([l for l in out if l[0]=='T']), len([l for l in out if l[0]=='S']))
