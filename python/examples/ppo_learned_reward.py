#!/usr/bin/env python3
"""Train stable-baselines3 PPO on CartPole-v1 with a gairl reward, report the true return.

The agent never sees CartPole's reward: `gairl.wrappers.LearnedReward` gives it the reward
model of a gairl model file (by default `fixtures/gairl-n4.gairl`, a GAIRL reward learned
from 10 expert demonstrations' states on CartPole-v0, whose dynamics are CartPole-v1's).
For comparison the same PPO is trained as long on the true reward (`--also-true`).
Every `--eval-every` steps the policy is evaluated greedily on Gymnasium's own
CartPole-v1 (the true reward, 20 episodes).

Needs stable-baselines3 (and torch); gairl itself does not.
Usage: python ppo_learned_reward.py [--model M.gairl] [--steps 100000] [--seed 0] [--also-true]
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np

import gairl
from gairl.wrappers import LearnedReward

FIXTURE = Path(__file__).resolve().parents[2] / "fixtures" / "gairl-n4.gairl"


def true_return(model, episodes: int = 20, seed: int = 10_000) -> tuple[float, float]:
    """Mean and std of the greedy policy's true return on Gymnasium's CartPole-v1."""
    env = gym.make("CartPole-v1")
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        done, total = False, 0.0
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, terminated, truncated, _ = env.step(int(action))
            total += r
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns)), float(np.std(returns))


def train(reward_model, steps: int, seed: int, eval_every: int) -> dict:
    """PPO (rl-baselines3-zoo's CartPole-v1 settings) on the learned or the true reward."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    def make_env():
        env = gym.make("gairl/CartPole-v1")
        return LearnedReward(env, reward_model) if reward_model is not None else env

    venv = make_vec_env(make_env, n_envs=8, seed=seed)
    agent = PPO(
        "MlpPolicy", venv, n_steps=32, batch_size=256, gae_lambda=0.8, gamma=0.98,
        n_epochs=20, ent_coef=0.0, learning_rate=1e-3, clip_range=0.2, seed=seed,
        device="cpu", verbose=0,
    )
    curve, t0, trained = [], time.perf_counter(), 0.0
    while agent.num_timesteps < steps:
        t = time.perf_counter()
        agent.learn(eval_every, reset_num_timesteps=False)
        trained += time.perf_counter() - t
        mean, std = true_return(agent)
        curve.append({"steps": agent.num_timesteps, "train_s": round(trained, 1), "true_return": mean, "std": std})
        print(json.dumps(curve[-1]), flush=True)
    return {"curve": curve, "final_true_return": curve[-1]["true_return"], "wall_s": time.perf_counter() - t0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, default=FIXTURE)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--eval-every", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--also-true", action="store_true", help="also train on the true reward")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    import torch

    torch.set_num_threads(1)
    model = gairl.load(args.model)
    print(f"reward: {model} from {args.model}")
    out = {"learned": train(model, args.steps, args.seed, args.eval_every)}
    if args.also_true:
        print("true reward:")
        out["true"] = train(None, args.steps, args.seed, args.eval_every)
    print(json.dumps({k: v["final_true_return"] for k, v in out.items()}))


if __name__ == "__main__":
    main()
