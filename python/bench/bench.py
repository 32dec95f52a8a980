#!/usr/bin/env python3
"""gairl from Python against its peers, measured in one run on one machine.

1. Vectorised CartPole-v1, 256 copies, random actions: gairl's GairlVectorEnv (all copies
   stepped in one Rust call) against Gymnasium's SyncVectorEnv of gymnasium.make copies.
2. One action for one observation from the paper's 4-100-100-2 tanh policy: gairl's
   policy.act against a torch forward of the same network (same weights) and SB3's
   model.predict on a PPO policy of that shape (with the same weights in its actor); and
   gairl's act over a 10,000-row batch per row (the Rust forward pass without the call).

Runs alternate (gairl, peer, gairl, peer, ...) so background load hits both; each figure is
the best of --reps repetitions. Needs torch and stable-baselines3 (the package does not).
Usage: python bench.py [--reps 5] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np

import gairl

MODEL = Path(__file__).resolve().parents[2] / "fixtures" / "gairl-n4.gairl"


def per_call(fn, n: int) -> float:
    """Seconds per call of fn over n calls."""
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n


def vector_rate(env, actions) -> float:
    """Steps per second (copies x steps) of env over the precomputed actions."""
    env.reset(seed=0)
    t = time.perf_counter()
    for a in actions:
        env.step(a)
    return actions.size / (time.perf_counter() - t)


def bench_vector(reps: int, steps: int, n: int = 256) -> dict:
    actions = np.random.default_rng(0).integers(2, size=(steps, n))
    ours = gym.make_vec("gairl/CartPole-v1", num_envs=n, vectorization_mode="vector_entry_point")
    theirs = gym.vector.SyncVectorEnv([lambda: gym.make("CartPole-v1") for _ in range(n)])
    # The peer is ~100x slower: give it fewer steps so both runs last similar times.
    peer_steps = max(steps // 50, 20)
    best = {"gairl": 0.0, "gymnasium_sync": 0.0}
    for _ in range(reps):
        best["gairl"] = max(best["gairl"], vector_rate(ours, actions))
        best["gymnasium_sync"] = max(best["gymnasium_sync"], vector_rate(theirs, actions[:peer_steps]))
    best["speedup"] = best["gairl"] / best["gymnasium_sync"]
    best["num_envs"] = n
    return best


def torch_net(policy):
    """A torch 4-100-100-2 tanh MLP + softmax holding the gairl policy's weights."""
    import torch

    w = policy.weights()
    sizes = [policy.obs_dim, *policy.hidden, policy.n_actions]
    layers, off = [], 0
    for i, (a, b) in enumerate(zip(sizes, sizes[1:])):
        lin = torch.nn.Linear(a, b)
        with torch.no_grad():
            lin.weight.copy_(torch.from_numpy(w[off : off + a * b].reshape(a, b).T.copy()))
            lin.bias.copy_(torch.from_numpy(w[off + a * b : off + a * b + b].copy()))
        off += a * b + b
        layers += [lin] + ([torch.nn.Tanh()] if i < 2 else [torch.nn.Softmax(-1)])
    assert off == w.size
    return torch.nn.Sequential(*layers)


def sb3_model(policy, net):
    """SB3 PPO with a 100-100 tanh actor whose weights are the gairl policy's."""
    import torch
    from stable_baselines3 import PPO

    m = PPO(
        "MlpPolicy",
        gym.make("CartPole-v1"),
        device="cpu",
        policy_kwargs=dict(net_arch=dict(pi=[100, 100], vf=[100, 100]), activation_fn=torch.nn.Tanh),
    )
    lins = [l for l in net if isinstance(l, torch.nn.Linear)]
    pi = [l for l in m.policy.mlp_extractor.policy_net if isinstance(l, torch.nn.Linear)]
    with torch.no_grad():
        for dst, src in zip(pi + [m.policy.action_net], lins):
            dst.weight.copy_(src.weight)
            dst.bias.copy_(src.bias)
    return m


def bench_act(reps: int, n: int) -> dict:
    import torch

    torch.set_num_threads(1)
    policy = gairl.load(MODEL).policy
    net = torch_net(policy)
    model = sb3_model(policy, net)
    obs = np.array([0.01, -0.02, 0.03, -0.04], dtype=np.float32)
    x = torch.from_numpy(obs).unsqueeze(0)
    with torch.no_grad():
        # Same network: the probabilities agree to float32 rounding, the actions exactly.
        p_torch = net(x).numpy()[0]
    assert np.allclose(p_torch, policy.probs(obs), atol=1e-5), (p_torch, policy.probs(obs))
    assert model.predict(obs, deterministic=True)[0] == policy.act(obs)

    def torch_forward():
        with torch.no_grad():
            return net(x)

    calls = {
        "gairl_act": lambda: policy.act(obs),
        "gairl_probs": lambda: policy.probs(obs),
        "torch_forward": torch_forward,
        "sb3_predict": lambda: model.predict(obs, deterministic=True),
    }
    counts = {"gairl_act": n, "gairl_probs": n, "torch_forward": n // 4, "sb3_predict": n // 40}
    best = {k: float("inf") for k in calls}
    for k, f in calls.items():  # warm up
        per_call(f, 200)
    for _ in range(reps):
        for k, f in calls.items():
            best[k] = min(best[k], per_call(f, counts[k]))
    out = {f"{k}_us": v * 1e6 for k, v in best.items()}
    # The Rust forward pass alone: a 10,000-row batch per call, per row.
    batch = np.random.default_rng(0).normal(0, 0.1, (10_000, 4)).astype(np.float32)
    per_row = min(per_call(lambda: policy.act(batch), 10) for _ in range(reps)) / len(batch)
    out["gairl_act_batched_per_row_us"] = per_row * 1e6
    out["torch_threads"] = 1
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--steps", type=int, default=2000, help="vector steps per gairl run")
    ap.add_argument("--calls", type=int, default=100_000, help="gairl act calls per run")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    import stable_baselines3
    import torch

    res = {
        "machine": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "python": sys.version.split()[0],
        "versions": {
            "gairl": gairl.__version__,
            "gymnasium": gym.__version__,
            "numpy": np.__version__,
            "torch": torch.__version__,
            "stable_baselines3": stable_baselines3.__version__,
        },
        "loadavg_start": os.getloadavg(),
    }
    res["vector_cartpole_v1_steps_per_s"] = bench_vector(args.reps, args.steps)
    res["act_single_obs"] = bench_act(args.reps, args.calls)
    res["loadavg_end"] = os.getloadavg()
    text = json.dumps(res, indent=1)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")


if __name__ == "__main__":
    main()
