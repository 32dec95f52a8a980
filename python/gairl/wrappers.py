"""Gymnasium wrappers around gairl models."""

from __future__ import annotations

from typing import Any, Optional

import gymnasium
import numpy as np
from gymnasium import spaces

from gairl._gairl import Model

__all__ = ["LearnedReward"]

# Environments whose states are the same quantities, so a (state-only) reward model of one
# rewards the other's states: CartPole's two time limits, and MountainCar's hill with
# discrete or continuous pushes (position and velocity, with the same bounds).
_SAME_DYNAMICS = {
    "CartPole-v0": "CartPole",
    "CartPole-v1": "CartPole",
    "MountainCar-v0": "MountainCar",
    "MountainCarContinuous-v0": "MountainCar",
}


def _base_id(env: gymnasium.Env) -> Optional[str]:
    """The environment's Gymnasium id without a namespace, if it has a spec."""
    spec = getattr(env, "spec", None)
    if spec is None or spec.id is None:
        return None
    return spec.id.split("/")[-1].split(":")[-1]


def _check_fits(env: gymnasium.Env, model: Model) -> None:
    """Refuses a model without a reward, or one trained on another environment."""
    if not isinstance(model, Model):
        raise TypeError(f"model: expected a gairl.Model (gairl.load(path)), got {type(model).__name__}")
    if model.reward is None:
        raise ValueError(f"model: this {model.algorithm} model has no reward model (policy only)")
    space = env.observation_space
    if not isinstance(space, spaces.Box) or space.dtype != np.float32 or len(space.shape) != 1:
        raise TypeError(
            f"env: LearnedReward supports a float32 Box observation space of shape "
            f"({model.obs_dim},) for a {model.env_id} model, got {space}"
        )
    env_id = _base_id(env)
    # A model trained through gairl.train on gymnasium.make(id) records "gym." + id.
    model_id = model.env_id[4:] if model.env_id.startswith("gym.") else model.env_id
    if env_id is not None and env_id != model_id:
        same = _SAME_DYNAMICS.get(env_id) is not None and _SAME_DYNAMICS.get(env_id) == _SAME_DYNAMICS.get(model_id)
        if not same:
            raise ValueError(f"model: trained on {model.env_id}, cannot reward {env_id}")
    if space.shape != (model.obs_dim,):
        raise ValueError(
            f"model: trained on {model.env_id} ({model.obs_dim} observations), "
            f"the env observes {space.shape[0]}"
        )


class LearnedReward(gymnasium.Wrapper):
    """Replaces ``env``'s reward by a gairl model's learned reward.

    The model's window of the last ``n`` states is emptied at every ``reset`` and filled
    with the first observation; each ``step`` observes the new state and returns the
    model's reward of the window ending at it (the reward the trainer gives that step).
    The environment's own reward goes to ``info["true_reward"]``, the gate's top option to
    ``info["reward_option"]``. The reward is of states only, so actions of any kind
    (``Discrete`` or a continuous ``Box``) pass to ``env`` unchanged; a reward learned on
    ``MountainCar-v0`` rewards ``MountainCarContinuous-v0``'s states (the same hill).
    """

    def __init__(self, env: gymnasium.Env, model: Model):
        _check_fits(env, model)
        super().__init__(env)
        self.model = model
        # Our own copy of the reward model: its window is this env's alone.
        self._reward = model.reward.copy()

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None):
        """Resets ``env`` and the window; returns ``(obs, info)``."""
        obs, info = self.env.reset(seed=seed, options=options)
        self._reward.reset()
        self._reward.observe(obs)
        return obs, info

    def step(self, action):
        """Steps ``env``; the reward is the model's. Returns Gymnasium's 5-tuple."""
        obs, true_reward, terminated, truncated, info = self.env.step(action)
        self._reward.observe(obs)
        value = self._reward.value()
        info = dict(info)
        info["true_reward"] = true_reward
        info["reward_option"] = value.top_option
        return obs, float(value.reward), terminated, truncated, info
