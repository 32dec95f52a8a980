#!/usr/bin/env python3
"""sb3-contrib TRPO on Acrobot-v1 with rl-baselines3-zoo's hyperparameters, the peer of
gairl's Acrobot expert (issue 12).

Zoo (hyperparams/trpo.yml, Acrobot-v1): normalize: true, n_envs: 2, n_timesteps: 1e5,
policy: MlpPolicy, n_steps: 1024; everything else sb3-contrib's defaults. "normalize: true"
is VecNormalize(gamma=0.99) on the training envs (observations and rewards); the
evaluation env shares the observation statistics (training=False, norm_reward=False).

What it records, one thread (torch.set_num_threads(1), OMP_NUM_THREADS=1 from the caller):
- after every policy update: the mean true return of the episodes that ended in that
  rollout (the training batch mean, gairl's time-to criterion) and a deterministic
  20-episode evaluation (SB3's criterion); env steps and training wall seconds
  (evaluation time excluded) at each;
- at the end: 100 episodes deterministic and 100 episodes stochastic (sampled actions),
  each on fresh seeded episodes;
- the first update whose batch mean / deterministic evaluation reaches -100 and -85.

Usage: peer_trpo_acrobot.py --seed S --out DIR/peer-sS  (writes .json and .updates.csv)
"""
import argparse
import csv
import json
import os
import sys
import time

import numpy as np
import torch

torch.set_num_threads(1)

import gymnasium as gym
import sb3_contrib
import stable_baselines3
from sb3_contrib import TRPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecNormalize, sync_envs_normalization

ENV = "Acrobot-v1"
ZOO = dict(n_envs=2, normalize=True, n_timesteps=100_000, kw=dict(n_steps=1024))
LEVELS = (-100.0, -85.0)


class Progress(BaseCallback):
    """Per update: training batch mean, deterministic evaluation, steps, training wall time."""

    def __init__(self, eval_env, n_eval, eval_seed, t0):
        super().__init__()
        self.eval_env, self.n_eval, self.eval_seed, self.t0 = eval_env, n_eval, eval_seed, t0
        self.eval_time, self.updates, self.rows, self.batch = 0.0, 0, [], []

    def _on_step(self):
        for info in self.locals["infos"]:
            if "episode" in info:
                self.batch.append(float(info["episode"]["r"]))
        return True

    def _on_rollout_end(self):
        # the rollout is complete; the policy update follows. Record the batch now.
        self.batch_of_rollout = self.batch
        self.batch = []

    def _on_rollout_start(self):
        # from the 2nd rollout on, this is right after a policy update
        if self.num_timesteps == 0:
            return
        self.record()

    def record(self):
        self.updates += 1
        te = time.perf_counter()
        sync_envs_normalization(self.training_env, self.eval_env)
        self.eval_env.seed(self.eval_seed + self.updates)
        rews, _ = evaluate_policy(self.model, self.eval_env, n_eval_episodes=self.n_eval,
                                  deterministic=True, return_episode_rewards=True)
        self.eval_time += time.perf_counter() - te
        batch = self.batch_of_rollout
        self.rows.append(dict(update=self.updates, steps=int(self.num_timesteps),
                              train_wall_s=time.perf_counter() - self.t0 - self.eval_time,
                              batch_episodes=len(batch),
                              batch_mean=float(np.mean(batch)) if batch else float("nan"),
                              det20_mean=float(np.mean(rews)), loadavg1=os.getloadavg()[0]))


def first_reach(rows, key, level):
    for r in rows:
        if r[key] >= level:
            return dict(update=r["update"], steps=r["steps"], train_wall_s=r["train_wall_s"])
    return None


def final_eval(model, eval_env, seed, deterministic, n):
    eval_env.seed(seed)
    rews, lens = evaluate_policy(model, eval_env, n_eval_episodes=n, deterministic=deterministic,
                                 return_episode_rewards=True)
    return dict(mean=float(np.mean(rews)), std=float(np.std(rews)), n=len(rews),
                min=float(np.min(rews)), max=float(np.max(rews)), mean_length=float(np.mean(lens)))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--episodes", type=int, default=100, help="final evaluation episodes per protocol")
    p.add_argument("--out", required=True, help="output prefix")
    a = p.parse_args()
    t0 = time.perf_counter()
    venv = VecNormalize(make_vec_env(ENV, n_envs=ZOO["n_envs"], seed=a.seed), gamma=0.99)
    eval_env = VecNormalize(make_vec_env(ENV, n_envs=1, seed=10_000 + a.seed), training=False,
                            norm_reward=False, gamma=0.99)
    model = TRPO("MlpPolicy", venv, seed=a.seed, verbose=0, device="cpu", **ZOO["kw"])
    cb = Progress(eval_env, 20, 20_000 + 1000 * a.seed, t0)
    model.learn(total_timesteps=ZOO["n_timesteps"], callback=cb)
    cb.record()  # the last update has no following rollout start
    train_wall = time.perf_counter() - t0 - cb.eval_time
    sync_envs_normalization(venv, eval_env)
    res = dict(env=ENV, seed=a.seed, zoo=ZOO, total_steps=int(model.num_timesteps),
               updates=cb.updates, train_wall_s=train_wall,
               deterministic=final_eval(model, eval_env, 99_999, True, a.episodes),
               stochastic=final_eval(model, eval_env, 199_999, False, a.episodes),
               reach={f"batch_mean_{int(-l)}": first_reach(cb.rows, "batch_mean", l) for l in LEVELS}
               | {f"det20_{int(-l)}": first_reach(cb.rows, "det20_mean", l) for l in LEVELS},
               total_wall_s=time.perf_counter() - t0, loadavg=os.getloadavg(),
               torch_threads=torch.get_num_threads(),
               versions=dict(torch=torch.__version__, gymnasium=gym.__version__,
                             sb3=stable_baselines3.__version__, sb3_contrib=sb3_contrib.__version__,
                             numpy=np.__version__, python=sys.version.split()[0]))
    with open(a.out + ".updates.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(cb.rows[0]))
        w.writeheader()
        w.writerows(cb.rows)
    with open(a.out + ".json", "w") as f:
        json.dump(res, f, indent=1)
    print(json.dumps(dict(seed=a.seed, det=res["deterministic"], sto=res["stochastic"],
                          train_wall_s=train_wall, steps=res["total_steps"])))


if __name__ == "__main__":
    main()
