#!/usr/bin/env python3
"""sb3-contrib TRPO on Pendulum-v1 and MountainCarContinuous-v0 with rl-baselines3-zoo's
tuned hyperparameters (hyperparams/trpo.yml), through results/peers/train_trpo.py.

train_trpo.py holds the zoo's CartPole-v1 and MountainCar-v0 entries; this adds the two
continuous ones, as trpo.yml states them, and runs its main() unchanged (deterministic
20-episode evaluation after every update, stop at the first mean >= --target).

    python peer_trpo_continuous.py --env Pendulum-v1 \
        --seed 1 --max-steps 100000 --target -200 --out pend-s1
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.environ.get("PEERS", os.path.join(HERE, "..", "..", "peers")))
import train_trpo  # noqa: E402

train_trpo.ZOO.update(
    {
        # Pendulum-v1: n_envs 2, 1e5 steps, n_steps 1024, gamma 0.9, n_critic_updates 15, gSDE.
        "Pendulum-v1": dict(
            n_envs=2,
            normalize=False,
            kw=dict(n_steps=1024, gamma=0.9, n_critic_updates=15, use_sde=True, sde_sample_freq=4),
        ),
        # MountainCarContinuous-v0: normalize, n_envs 2, 50k steps, gSDE; the rest TRPO's defaults.
        "MountainCarContinuous-v0": dict(
            n_envs=2,
            normalize=True,
            kw=dict(use_sde=True, sde_sample_freq=4),
        ),
    }
)

if __name__ == "__main__":
    train_trpo.main()
