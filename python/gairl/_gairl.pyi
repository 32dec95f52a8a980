"""Type stubs of gairl's Rust extension module (python/src/)."""

from os import PathLike
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

ENV_IDS: list[str]

Obs = npt.NDArray[np.float32]
RngLike = Union[int, np.random.Generator]

def load(path: Union[str, PathLike[str]]) -> Model:
    """Loads and checks a model file; ValueError naming the file if it is invalid, OSError if unreadable."""

def loads(data: bytes) -> Model:
    """Loads and checks a model from the bytes of a model file."""

class Model:
    """A gairl model file: a policy, a reward model, or both, for one environment."""

    @property
    def env_id(self) -> str: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def action_dim(self) -> Optional[int]:
        """A Gaussian policy's action length; None for discrete actions."""
    @property
    def algorithm(self) -> str: ...
    @property
    def trainer_version(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def iterations(self) -> int: ...
    @property
    def policy(self) -> Union[Policy, GaussianPolicy, None]:
        """A Policy (discrete actions), a GaussianPolicy (continuous), or None."""
    @property
    def reward(self) -> Optional[Reward]: ...
    def to_bytes(self) -> bytes:
        """The file's bytes exactly as loaded."""

class Policy:
    """The categorical MLP policy (stateless)."""

    @property
    def obs_dim(self) -> int: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def hidden(self) -> tuple[int, int]: ...
    @property
    def env_id(self) -> str: ...
    @property
    def activation(self) -> str: ...
    def weights(self) -> npt.NDArray[np.float32]:
        """A copy of the weights in file order (per layer the (in, out) matrix row-major, then biases)."""
    def probs(self, obs: Obs) -> npt.NDArray[np.float32]:
        """(n_actions,) for an (obs_dim,) observation, (N, n_actions) for an (N, obs_dim) batch."""
    def act(
        self,
        obs: Obs,
        *,
        rng: Optional[RngLike] = None,
        u: Union[float, npt.NDArray[np.float32], None] = None,
    ) -> Union[int, npt.NDArray[np.int64]]:
        """Greedy actions, or sampled with rng (seed or Generator) or u (uniforms in [0, 1))."""

class GaussianPolicy:
    """The diagonal Gaussian MLP policy of a version-4 model (stateless)."""

    @property
    def obs_dim(self) -> int: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def hidden(self) -> tuple[int, int]: ...
    @property
    def env_id(self) -> str: ...
    @property
    def activation(self) -> str: ...
    @property
    def log_std(self) -> npt.NDArray[np.float32]:
        """(action_dim,) state-independent log standard deviations."""
    @property
    def bounds(self) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """(low, high) action bounds, each (action_dim,)."""
    def weights(self) -> npt.NDArray[np.float32]:
        """A copy of the parameters in file order (the mean network's layers, then log_std)."""
    def mean(self, obs: Obs) -> npt.NDArray[np.float32]:
        """The unclipped mean: (action_dim,) for an (obs_dim,) observation, (N, action_dim) for a batch."""
    def act(
        self,
        obs: Obs,
        *,
        rng: Optional[RngLike] = None,
        z: Optional[npt.NDArray[np.float32]] = None,
    ) -> npt.NDArray[np.float32]:
        """The mean, or mean + exp(log_std) * z with rng (seed or Generator) or z (standard normals), clipped to the bounds."""

class RewardValue:
    """The reward model's output for one window."""

    reward: float
    top_option: int
    gate: npt.NDArray[np.float32]
    logits: npt.NDArray[np.float32]

class Reward:
    """The learned reward model with its own window of the last `window` states."""

    @property
    def obs_dim(self) -> int: ...
    @property
    def window(self) -> int: ...
    @property
    def options(self) -> int: ...
    @property
    def env_id(self) -> str: ...
    @property
    def is_empty(self) -> bool: ...
    def copy(self) -> Reward:
        """An independent reward model with the same weights and an empty window."""
    def reset(self) -> None:
        """Empties the window (call at every episode start)."""
    def observe(self, obs: Obs) -> None:
        """Appends an (obs_dim,) float32 observation to the window."""
    def value(self) -> RewardValue:
        """The reward of the window ending at the latest observation."""
    def score(
        self, states: Obs
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.int64]]:
        """(rewards (T,), gates (T, options), top options (T,)) of a path of (T, obs_dim) states."""

class CoreEnv:
    """One environment stepped by the core (gairl.envs.GairlEnv wraps it)."""

    def __init__(self, env_id: str, trig: str = "platform") -> None: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def action_dim(self) -> int:
        """Length of a continuous action (0 for discrete actions)."""
    @property
    def max_episode_steps(self) -> int: ...
    @property
    def reset_draws(self) -> int: ...
    @property
    def elapsed_steps(self) -> int: ...
    @property
    def state(self) -> npt.NDArray[np.float64]: ...
    def reset(self, uniforms: Sequence[float]) -> Obs:
        """Starts an episode from `reset_draws` uniform numbers in [0, 1)."""
    def reset_to_state(self, state: Sequence[float]) -> Obs:
        """Starts an episode at an exact float64 state."""
    def step(self, action: Union[int, npt.ArrayLike]) -> tuple[Obs, float, bool, bool]:
        """(obs, reward, terminated, truncated); a continuous action is an (action_dim,) array of finite numbers."""

class CoreVecEnv:
    """num_envs copies stepped in one call, next-step autoreset (gairl.envs.GairlVectorEnv wraps it)."""

    def __init__(self, env_id: str, num_envs: int, trig: str = "platform") -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def action_dim(self) -> int:
        """Length of one copy's continuous action (0 for discrete actions)."""
    def reset(self, seeds: Sequence[Optional[int]], mask: Optional[Sequence[bool]] = None) -> Obs:
        """Resets the copies (all, or where mask is true); None continues a copy's generator."""
    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[Obs, npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
        """(obs, rewards, terminations, truncations); actions (num_envs,) ints or (num_envs, action_dim) floats."""

class GymSource:
    """A user's gymnasium.Env (or a callable building them) with its sizes, as gairl.train reads them. Use gairl.train's env= instead."""

    def __init__(
        self,
        first: Any,
        factory: Optional[Callable[[], Any]],
        name: str,
        obs_dim: int,
        n_actions: int,
        action_start: int,
        max_episode_steps: int,
        step_reward_bound: float,
        reward_threshold: Optional[float] = None,
    ) -> None: ...
    @property
    def name(self) -> str:
        """The name the model file records."""

_Env = Union[str, GymSource]
_DemoIn = tuple[Sequence[float], Union[Sequence[int], Sequence[Sequence[float]]], bool, Optional[float]]

def train_expert(
    env: _Env,
    out: PathLike[str],
    seed: int,
    config: str = "",
    resume: bool = False,
    progress: Optional[Callable[[dict], Any]] = None,
) -> str:
    """Trains a TRPO expert into `out` (config: TOML text); returns summary.json's text. Use gairl.train.expert."""

def train_irl(
    algo: str,
    env: _Env,
    demos_path: Optional[PathLike[str]],
    demos: Optional[Sequence[_DemoIn]],
    out: PathLike[str],
    seed: int,
    config: str = "",
    resume: bool = False,
    progress: Optional[Callable[[dict], Any]] = None,
) -> str:
    """Trains GAIRL/MixGan/OptionGan into `out`; returns summary.json's text. Use gairl.train.train."""

def train_bc(
    env: _Env,
    demos_path: Optional[PathLike[str]],
    demos: Optional[Sequence[_DemoIn]],
    out: PathLike[str],
    seed: int,
    config: str = "",
    eval_episodes: int = 20,
) -> str:
    """Behavioural cloning into `out`; returns summary.json's text. Use gairl.train.bc."""

def record_demos(
    model: PathLike[str],
    env: _Env,
    episodes: int,
    seed: int,
    save: Optional[PathLike[str]] = None,
) -> list[tuple[npt.NDArray[np.float32], Union[npt.NDArray[np.int64], npt.NDArray[np.float32]], float, bool]]:
    """Records demonstrations of a model file's policy: (obs, acts, return, terminated) per episode. Use gairl.train.demos."""
