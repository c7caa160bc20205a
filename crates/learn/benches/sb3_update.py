"""Stable-Baselines3 / PyTorch update times, the baseline of `ferrobot rl bench`.

Usage: python sb3_update.py --mode dqn-update|td3-update|mlp-step --steps N [--threads T]
Prints one JSON object: {"torch", "sb3", "mode", "threads", "steps", "seconds_per_step"}.

dqn-update: SB3's DQN on CartPole-v1 with the zoo's network (MlpPolicy, net_arch [256, 256]) and
batch 64; the replay holds 10,000 random transitions; times DQN.train(gradient_steps=N), which
samples, computes the target network's values, the Huber loss, backpropagates, clips the
gradient norm at 10 and steps Adam (eps 1e-8).
td3-update: SB3's TD3 on Pendulum-v1 with the zoo's networks (net_arch [400, 300]) and batch 256
over 10,000 random transitions; times TD3.train(gradient_steps=N) (critics every step, actor and
Polyak targets every second step).
mlp-step: a 34-400-300-2 ReLU MLP, batch 128, one forward + MSE backward + Adam step.
"""

import argparse
import json
import time

import numpy as np
import torch


def dqn_update(steps):
    import gymnasium as gym
    import stable_baselines3
    from stable_baselines3 import DQN
    from stable_baselines3.common.logger import configure

    env = gym.make("CartPole-v1")
    model = DQN(
        "MlpPolicy", env, learning_rate=2.3e-3, batch_size=64, buffer_size=100_000,
        learning_starts=0, gamma=0.99, target_update_interval=10, train_freq=256,
        gradient_steps=128, policy_kwargs=dict(net_arch=[256, 256]), device="cpu", seed=0,
    )
    model.set_logger(configure(None, []))
    model._current_progress_remaining = 1.0
    rng = np.random.default_rng(0)
    for _ in range(10_000):
        obs = rng.uniform(-1, 1, size=(1, 4)).astype(np.float32)
        nxt = rng.uniform(-1, 1, size=(1, 4)).astype(np.float32)
        model.replay_buffer.add(obs, nxt, np.array([[rng.integers(0, 2)]]), np.array([1.0]),
                                np.array([rng.random() < 0.05]), [{}])
    model.train(gradient_steps=20, batch_size=64)  # warm-up
    start = time.perf_counter()
    model.train(gradient_steps=steps, batch_size=64)
    return (time.perf_counter() - start) / steps, stable_baselines3.__version__


def td3_update(steps):
    import gymnasium as gym
    import stable_baselines3
    from stable_baselines3 import TD3
    from stable_baselines3.common.logger import configure

    env = gym.make("Pendulum-v1")
    model = TD3("MlpPolicy", env, learning_rate=1e-3, batch_size=256, buffer_size=200_000,
                learning_starts=0, gamma=0.98, policy_kwargs=dict(net_arch=[400, 300]), device="cpu", seed=0)
    model.set_logger(configure(None, []))
    model._current_progress_remaining = 1.0
    rng = np.random.default_rng(0)
    for _ in range(10_000):
        obs = rng.uniform(-1, 1, size=(1, 3)).astype(np.float32)
        nxt = rng.uniform(-1, 1, size=(1, 3)).astype(np.float32)
        act = rng.uniform(-1, 1, size=(1, 1)).astype(np.float32)
        model.replay_buffer.add(obs, nxt, act, np.array([-1.0]), np.array([False]), [{}])
    model.train(gradient_steps=10, batch_size=256)  # warm-up
    start = time.perf_counter()
    model.train(gradient_steps=steps, batch_size=256)
    return (time.perf_counter() - start) / steps, stable_baselines3.__version__


def mlp_step(steps):
    torch.manual_seed(0)
    net = torch.nn.Sequential(
        torch.nn.Linear(34, 400), torch.nn.ReLU(), torch.nn.Linear(400, 300), torch.nn.ReLU(),
        torch.nn.Linear(300, 2),
    )
    opt = torch.optim.Adam(net.parameters(), lr=1e-3, eps=1e-8)
    x = torch.rand(128, 34) * 2 - 1
    y = torch.rand(128, 2) * 2 - 1
    for _ in range(20):  # warm-up
        opt.zero_grad()
        torch.nn.functional.mse_loss(net(x), y).backward()
        opt.step()
    start = time.perf_counter()
    for _ in range(steps):
        opt.zero_grad()
        torch.nn.functional.mse_loss(net(x), y).backward()
        opt.step()
    return (time.perf_counter() - start) / steps, None


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--mode", choices=["dqn-update", "td3-update", "mlp-step"], required=True)
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    run = {"dqn-update": dqn_update, "td3-update": td3_update, "mlp-step": mlp_step}[args.mode]
    seconds, sb3 = run(args.steps)
    print(json.dumps({"torch": torch.__version__, "sb3": sb3, "mode": args.mode, "threads": args.threads,
                      "steps": args.steps, "seconds_per_step": seconds}))


if __name__ == "__main__":
    main()
