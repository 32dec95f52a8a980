"""gairl's environments as Gymnasium environments, stepped by the Rust core.

Registered on ``import gairl`` under the ``gairl/`` namespace: ``gairl/CartPole-v0``,
``gairl/CartPole-v1``, ``gairl/MountainCar-v0``, ``gairl/Acrobot-v1`` and the two with
continuous actions, ``gairl/Pendulum-v1`` and ``gairl/MountainCarContinuous-v0`` (a
float32 ``Box`` action of shape ``(1,)``, clipped to its bounds inside ``step`` as
Gymnasium does; an action of another shape, or a NaN or infinite one, is a
``ValueError``). With the default
``trig="platform"`` (the machine's ``sin``/``cos``, which Gymnasium calls too) an episode
gives exactly the observations of ``gymnasium.make(id)`` for the same seed and actions;
``trig="libm"`` gives the trainer's and the firmware's bits on every machine instead.

``gymnasium.make_vec("gairl/CartPole-v1", num_envs=256,
vectorization_mode="vector_entry_point")`` builds a :class:`GairlVectorEnv`: all copies
stepped in one Rust call, with Gymnasium 1.x's next-step autoreset.
"""

from __future__ import annotations

import math
import secrets
from typing import Any, Optional, Sequence, Union

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from gairl._gairl import ENV_IDS, CoreEnv, CoreVecEnv

__all__ = ["GairlEnv", "GairlVectorEnv", "register_all", "spaces_of"]


def spaces_of(env_id: str) -> tuple[spaces.Box, spaces.Space]:
    """The observation and action spaces Gymnasium gives ``env_id`` (same bounds, float32):
    a ``Discrete`` action space, or a float32 ``Box`` for the continuous tasks."""
    if env_id in ("CartPole-v0", "CartPole-v1"):
        theta = 12 * 2 * math.pi / 360
        high = np.array([2.4 * 2, np.inf, theta * 2, np.inf], dtype=np.float32)
        return spaces.Box(-high, high, dtype=np.float32), spaces.Discrete(2)
    if env_id == "MountainCar-v0":
        low = np.array([-1.2, -0.07], dtype=np.float32)
        high = np.array([0.6, 0.07], dtype=np.float32)
        return spaces.Box(low, high, dtype=np.float32), spaces.Discrete(3)
    if env_id == "Acrobot-v1":
        high = np.array([1.0, 1.0, 1.0, 1.0, 4 * math.pi, 9 * math.pi], dtype=np.float32)
        return spaces.Box(-high, high, dtype=np.float32), spaces.Discrete(3)
    if env_id == "Pendulum-v1":
        high = np.array([1.0, 1.0, 8.0], dtype=np.float32)
        torque = spaces.Box(low=-2.0, high=2.0, shape=(1,), dtype=np.float32)
        return spaces.Box(-high, high, dtype=np.float32), torque
    if env_id == "MountainCarContinuous-v0":
        low = np.array([-1.2, -0.07], dtype=np.float32)
        high = np.array([0.6, 0.07], dtype=np.float32)
        force = spaces.Box(low=-1.0, high=1.0, shape=(1,), dtype=np.float32)
        return spaces.Box(low, high, dtype=np.float32), force
    raise ValueError(f"unknown environment {env_id!r}; gairl has {', '.join(ENV_IDS)}")


def _check_render_mode(render_mode: Optional[str]) -> None:
    if render_mode is not None:
        raise ValueError(f"render_mode: gairl's environments do not render (got {render_mode!r})")


class GairlEnv(gymnasium.Env):
    """One gairl environment (any of :data:`gairl.ENV_IDS`) with Gymnasium's spaces,
    seeding and ``TimeLimit``.

    ``reset(seed=s)`` seeds ``self.np_random`` exactly as Gymnasium does and draws the start
    state from it, so seeds mean the same as for ``gymnasium.make(env_id)``.
    """

    metadata = {"render_modes": [], "render_fps": 50}

    def __init__(self, env_id: str, trig: str = "platform", render_mode: Optional[str] = None):
        _check_render_mode(render_mode)
        self.env_id = env_id
        self.observation_space, self.action_space = spaces_of(env_id)
        self._core = CoreEnv(env_id, trig)
        self.render_mode = None

    @property
    def state(self) -> np.ndarray:
        """The float64 state (Gymnasium's ``env.unwrapped.state``)."""
        return self._core.state

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """Starts an episode; returns ``(obs, {})``."""
        super().reset(seed=seed)
        uniforms = self.np_random.random(self._core.reset_draws)
        return self._core.reset(uniforms.tolist()), {}

    def step(self, action):
        """One step: ``(obs, reward, terminated, truncated, {})``. The action is an integer,
        or for a ``Box`` action space an ``(action_dim,)`` array of finite numbers (taken as
        float32; clipped to the bounds inside, as Gymnasium's dynamics clip it)."""
        try:
            obs, reward, terminated, truncated = self._core.step(action)
        except RuntimeError as e:
            raise ResetNeeded(f"{self.env_id}: {e}") from None
        return obs, reward, terminated, truncated, {}


class GairlVectorEnv(VectorEnv):
    """``num_envs`` copies of one gairl environment, all stepped in one Rust call.

    Follows Gymnasium 1.x's ``VectorEnv`` API with ``AutoresetMode.NEXT_STEP``: a copy
    whose episode ends on one ``step`` returns its reset observation on the next (reward 0,
    not terminated, not truncated). ``reset(seed=s)`` seeds copy ``i`` with ``s + i``, as
    ``SyncVectorEnv`` does, so both give the same observations.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        env_id: str,
        num_envs: int = 1,
        trig: str = "platform",
        max_episode_steps: Optional[int] = None,
        render_mode: Optional[str] = None,
    ):
        _check_render_mode(render_mode)
        self.env_id = env_id
        self.single_observation_space, self.single_action_space = spaces_of(env_id)
        self._core = CoreVecEnv(env_id, num_envs, trig)
        limit = CoreEnv(env_id, trig).max_episode_steps
        if max_episode_steps is not None and max_episode_steps != limit:
            raise ValueError(
                f"max_episode_steps: {env_id} has a fixed limit of {limit}, got {max_episode_steps}"
            )
        self.num_envs = num_envs
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._seeded = False
        self.render_mode = None

    def reset(
        self,
        *,
        seed: Union[int, Sequence[Optional[int]], None] = None,
        options: Optional[dict[str, Any]] = None,
    ):
        """Resets every copy (or those in ``options["reset_mask"]``); returns ``(obs, {})``."""
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            super().reset(seed=int(seed))
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: expected {self.num_envs} seeds, got {len(seeds)}")
        if not self._seeded:
            # Unseeded copies start from fresh entropy, as Gymnasium's do.
            seeds = [secrets.randbits(63) if s is None else s for s in seeds]
        mask = None
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
                raise ValueError(f"reset_mask: expected a bool array of shape ({self.num_envs},)")
            mask = mask.tolist()
        obs = self._core.reset(seeds, mask)
        self._seeded = True
        return obs, {}

    def step(self, actions):
        """Steps every copy: ``(obs, rewards, terminations, truncations, {})``; ``actions``
        is ``(num_envs,)`` integers or, for a ``Box`` action space, ``(num_envs, action_dim)``
        finite numbers."""
        obs, rewards, terminations, truncations = self._core.step(np.asarray(actions))
        return obs, rewards, terminations, truncations, {}


def register_all() -> None:
    """Registers ``gairl/<id>`` for every environment (idempotent)."""
    limits = {
        "CartPole-v0": 200,
        "CartPole-v1": 500,
        "MountainCar-v0": 200,
        "Acrobot-v1": 500,
        "Pendulum-v1": 200,
        "MountainCarContinuous-v0": 999,
    }
    # Pendulum-v1 registers no threshold in Gymnasium.
    thresholds = {
        "CartPole-v0": 195.0,
        "CartPole-v1": 475.0,
        "MountainCar-v0": -110.0,
        "Acrobot-v1": -100.0,
        "Pendulum-v1": None,
        "MountainCarContinuous-v0": 90.0,
    }
    for env_id in ENV_IDS:
        name = f"gairl/{env_id}"
        if name in gymnasium.registry:
            continue
        gymnasium.register(
            id=name,
            entry_point="gairl.envs:GairlEnv",
            vector_entry_point="gairl.envs:GairlVectorEnv",
            max_episode_steps=limits[env_id],
            reward_threshold=thresholds[env_id],
            kwargs={"env_id": env_id},
        )
