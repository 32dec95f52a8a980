"""Training from Python: a TRPO expert, demonstrations, BC and GAIRL/MixGan/OptionGan, on
the built-in tasks (``"CartPole-v0"``, ``"CartPole-v1"``, ``"MountainCar-v0"``,
``"Acrobot-v1"``) or on any ``gymnasium.Env`` with a ``Box`` observation and a
``Discrete`` action space.

**Continuous actions.** On ``"Pendulum-v1"`` and ``"MountainCarContinuous-v0"``,
:func:`expert` trains a diagonal Gaussian policy (TRPO; the model's ``policy`` is a
``GaussianPolicy``), :func:`demos` records its sampled actions (``acts`` of shape
``(T, 1)`` float32) and :func:`bc` clones them (negative log-likelihood; the summary has
``train_mse`` instead of ``train_accuracy``). :func:`train` (GAIRL/MixGan/OptionGan)
refuses them for now, and so does every function for a ``gymnasium.Env`` with a ``Box``
action space: the trainer's user-environment path takes discrete actions only.

Each function runs the trainer exactly as the ``gairl`` CLI does (the same folder
``out``: ``config.toml``, checkpoint, model, ``log.csv``/``log.jsonl``, ``summary.json``;
resumable with ``resume=True``, which also trains a finished run on when only its
``iterations`` grew, to the bits of a run started with that many), with the GIL released. Ctrl-C stops the run cleanly: the
iteration in progress finishes, the checkpoint is saved, and ``KeyboardInterrupt`` reaches
the caller (``resume=True`` continues it bit for bit). ``progress``, if given, is called
with the newest log row (a dict) after each iteration (at most once per iteration; rows may
be skipped if iterations finish faster than it is polled, every 20 ms, or much faster than
a checkpoint is written); an exception it
raises stops the run the same way and reaches the caller.

``config`` is a dict of the CLI's TOML configuration keys laid over the defaults, e.g.
``{"iterations": 30, "batch_steps": 5000, "policy": {"trpo": {"max_kl": 0.01}}}``; an unknown
key is a ``ValueError``.

**Your own Gymnasium environment.** Pass ``env=`` a ``gymnasium.Env`` or a callable
returning one (``lambda: gymnasium.make("CartPole-v1")``): the rollouts call its ``reset``
and ``step``. With a callable, gairl builds as many environments as its threads run
episodes at once and reuses them; with an instance, episodes run one after another on it.
Every episode starts with ``env.reset(seed=s)``, ``s`` drawn from gairl's seeded streams
(the episode stream's first double times 2**53), so the same ``seed`` gives the same run
for an environment whose ``reset(seed=)`` reseeds all of its randomness. The model file
records the environment's name (``name=``, by default ``"gym."`` + ``env.spec.id``) and
sizes. The episode limit is ``env.spec.max_episode_steps`` (or ``max_episode_steps=``).
An exception the environment raises reaches the caller; the run's checkpoint (of the last
finished iteration) stays, so ``resume=True`` with a working environment continues it.
"""

from __future__ import annotations

import json
import tempfile
import math
import os
from pathlib import Path
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from gairl._gairl import GymSource, Model, load, record_demos, train_bc, train_expert, train_irl

__all__ = ["Trajectory", "bc", "demos", "expert", "log_array", "train"]

PathLike = Union[str, "os.PathLike[str]"]


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"config: unsupported value {v!r} ({type(v).__name__})")


def _toml(config: Optional[dict], prefix: str = "") -> str:
    """``config`` as TOML text (scalars first, then one table per nested dict)."""
    if not config:
        return ""
    if not isinstance(config, dict):
        raise TypeError(f"config: expected a dict, got {type(config).__name__}")
    lines, tables = [], []
    for k, v in config.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{json.dumps(str(k))} = {_toml_value(v)}")
    for k, v in tables:
        name = f"{prefix}{json.dumps(str(k))}"
        lines.append(f"[{name}]")
        lines.append(_toml(v, name + "."))
    return "\n".join(lines) + "\n"


Progress = Optional[Callable[[dict], Any]]
EnvLike = Union[str, Any]
"""A built-in task's id, a ``gymnasium.Env``, or a callable returning one."""


def _flat(row: Mapping, prefix: str = "") -> dict:
    out = {}
    for k, v in row.items():
        if isinstance(v, Mapping):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[prefix + k] = v
    return out


def log_array(log: Sequence[Mapping]) -> np.ndarray:
    """The log rows as a structured NumPy array, one record per row.

    Nested dicts become dotted fields (``time.rollout``); booleans are ``bool``, integers
    ``int64``, other numbers ``float64``, anything else a string. A field missing from a
    row is ``NaN`` (float fields) or ``0``/``False``/``""``.
    """
    rows = [_flat(r) for r in log]
    names: list[str] = []
    for r in rows:
        names += [k for k in r if k not in names]

    def kind(name: str) -> Any:
        values = [r[name] for r in rows if name in r]
        if all(isinstance(v, (bool, np.bool_)) for v in values):
            return np.bool_
        if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in values):
            return np.int64
        if all(isinstance(v, (int, float, np.number)) for v in values):
            return np.float64
        return f"U{max(len(str(v)) for v in values)}"

    dtype = np.dtype([(n, kind(n)) for n in names])
    out = np.zeros(len(rows), dtype=dtype)
    for n in names:
        if dtype[n].kind == "f":
            out[n] = np.nan
    for i, r in enumerate(rows):
        for n, v in r.items():
            out[i][n] = str(v) if dtype[n].kind == "U" else v
    return out


def _log(out: Path, structured: bool) -> Union[list, np.ndarray]:
    with open(out / "log.jsonl") as f:
        rows = [json.loads(line) for line in f if line.strip()]
    return log_array(rows) if structured else rows


def _gym_source(
    env: Any,
    name: Optional[str],
    max_episode_steps: Optional[int],
    step_reward_bound: Optional[float],
) -> GymSource:
    """A ``gymnasium.Env`` (or a callable returning one) with what its spaces say;
    ``TypeError`` for spaces the learners cannot use."""
    import gymnasium

    factory = None if isinstance(env, gymnasium.Env) else env
    if factory is not None and not callable(factory):
        raise TypeError(
            f"env: expected a built-in task's id (str), a gymnasium.Env or a callable returning one, got {type(env).__name__}"
        )
    first = factory() if factory is not None else env
    if not isinstance(first, gymnasium.Env):
        raise TypeError(f"env: the callable returned {type(first).__name__}, not a gymnasium.Env")
    obs_space, act_space = first.observation_space, first.action_space
    box, discrete = gymnasium.spaces.Box, gymnasium.spaces.Discrete
    if isinstance(obs_space, box) and isinstance(act_space, box):
        spec_id = getattr(getattr(first, "spec", None), "id", None)
        builtin = {"Pendulum-v1", "MountainCarContinuous-v0"}
        hint = f' (for this task pass env="{spec_id}", gairl\'s own)' if spec_id in builtin else ""
        raise TypeError(
            "env: this gymnasium.Env has a continuous (Box) action space; gairl trains Gaussian policies "
            "on its built-in continuous tasks only (env=\"Pendulum-v1\" or \"MountainCarContinuous-v0\"): "
            f"the trainer's user-environment path takes Discrete actions{hint}"
        )
    if not isinstance(obs_space, box) or not isinstance(act_space, discrete):
        raise TypeError(
            "env: gairl trains on a gymnasium.Env with a Box observation space and a Discrete "
            f"action space; this one has observation_space={obs_space} and action_space={act_space}"
        )
    spec = getattr(first, "spec", None)
    steps = max_episode_steps if max_episode_steps is not None else getattr(spec, "max_episode_steps", None)
    if steps is None:
        raise ValueError("env: it has no spec.max_episode_steps; pass max_episode_steps=")
    if name is None:
        base = spec.id if spec is not None and spec.id else type(first.unwrapped).__name__
        name = "gym." + "".join(c if c.isalnum() or c in "-_." else "_" for c in base)
    threshold = getattr(spec, "reward_threshold", None)
    return GymSource(
        first,
        factory,
        name,
        int(np.prod(obs_space.shape)),
        int(act_space.n),
        int(act_space.start),
        int(steps),
        1.0 if step_reward_bound is None else float(step_reward_bound),
        None if threshold is None else float(threshold),
    )


def _env(env: EnvLike, name=None, max_episode_steps=None, step_reward_bound=None) -> Any:
    if isinstance(env, str):
        return env
    return _gym_source(env, name, max_episode_steps, step_reward_bound)


def expert(
    env: EnvLike,
    out: PathLike,
    *,
    seed: int = 1,
    config: Optional[dict] = None,
    resume: bool = False,
    progress: Progress = None,
    structured: bool = False,
    name: Optional[str] = None,
    max_episode_steps: Optional[int] = None,
    step_reward_bound: Optional[float] = None,
) -> tuple[Model, Union[list, np.ndarray]]:
    """Trains a TRPO expert on the true reward (``gairl expert``).

    ``env`` is a built-in task's id or a ``gymnasium.Env`` (or a callable returning one;
    see the module docs, with ``name``, ``max_episode_steps`` and ``step_reward_bound``, the
    largest ``|reward|`` of one step, default 1). Returns the model (``out/policy.gairl``)
    and the per-iteration log: ``log.jsonl``'s rows as dicts, or as a structured NumPy
    array if ``structured`` (see :func:`log_array`).
    """
    out = Path(out)
    train_expert(_env(env, name, max_episode_steps, step_reward_bound), out, int(seed), _toml(config), bool(resume), progress)
    return load(out / "policy.gairl"), _log(out, structured)


@dataclass
class Trajectory:
    """One demonstration: ``obs`` ``(T + 1, obs_dim)`` float32 (the last one after the final
    step), ``acts`` ``(T,)`` int64 (``(T, action_dim)`` float32 for continuous actions), ``terminal`` (ended in a terminal state) and ``ret``
    (its true return). The attributes imitation's ``Trajectory`` has, so either kind goes
    into :func:`train` and :func:`bc`."""

    obs: np.ndarray
    acts: np.ndarray
    terminal: bool
    ret: float

    def __len__(self) -> int:
        return len(self.acts)


def _model_path(model: Union[Model, PathLike], keep: list) -> Path:
    """A path to ``model``'s file (a loaded model is written to a temporary folder that
    ``keep`` holds on to)."""
    if isinstance(model, Model):
        tmp = tempfile.TemporaryDirectory(prefix="gairl-")
        keep.append(tmp)
        path = Path(tmp.name) / "model.gairl"
        path.write_bytes(model.to_bytes())
        return path
    return Path(model)


def demos(
    model: Union[Model, PathLike],
    env: EnvLike,
    episodes: int,
    *,
    seed: int = 0,
    out: Optional[PathLike] = None,
    name: Optional[str] = None,
    max_episode_steps: Optional[int] = None,
    step_reward_bound: Optional[float] = None,
) -> list[Trajectory]:
    """Records ``episodes`` demonstrations of ``model``'s policy (a :class:`Model` or a
    model file) acting in ``env`` with sampled actions, from the evaluation streams of
    ``seed`` (``gairl demos``: the same episodes for the same seed). Writes them to
    ``out`` if given (``.json``, or ``.npz`` by extension, the CLI's formats). The model
    must be one of ``env``'s (a Gymnasium environment's: the same name and sizes; a
    Gaussian policy on a discrete task, or the other way round, is a ``ValueError``). On a
    continuous task each ``acts`` is ``(T, action_dim)`` float32: the sampled actions as
    the policy drew them (the environment clips them to its bounds inside ``step``).
    """
    keep: list = []
    rows = record_demos(
        _model_path(model, keep),
        _env(env, name, max_episode_steps, step_reward_bound),
        int(episodes),
        int(seed),
        None if out is None else Path(out),
    )
    return [Trajectory(obs, acts, terminated, ret) for obs, acts, ret, terminated in rows]


_Episode = tuple[list, list, bool, Optional[float]]


def _episode(item: Any, k: int) -> _Episode:
    """(obs, actions, terminated, return) of one demonstration: an object with ``.obs`` and
    ``.acts`` (imitation's ``Trajectory``; ``.terminal``, ``.rews`` or ``.ret`` if present)
    or a tuple ``(obs, acts)`` or ``(obs, acts, terminated)``."""
    ret = None
    if hasattr(item, "obs"):
        obs, acts = item.obs, getattr(item, "acts", None)
        terminated = bool(getattr(item, "terminal", False))
        if getattr(item, "ret", None) is not None:
            ret = float(item.ret)
        elif getattr(item, "rews", None) is not None:
            ret = float(np.sum(np.asarray(item.rews, dtype=np.float64)))
    elif isinstance(item, (tuple, list)) and len(item) in (2, 3):
        obs, acts = item[0], item[1]
        terminated = bool(item[2]) if len(item) == 3 else False
    else:
        raise TypeError(f"demos[{k}]: expected an object with .obs and .acts or a pair (obs, acts), got {type(item).__name__}")
    if acts is None:
        raise TypeError(f"demos[{k}]: has .obs but no .acts")
    obs = np.asarray(obs)
    acts = np.asarray(acts)
    if obs.ndim != 2 or acts.ndim not in (1, 2) or len(obs) != len(acts) + 1:
        raise ValueError(
            f"demos[{k}]: expected obs of shape (T + 1, obs_dim) and acts of shape (T,) "
            f"(or (T, action_dim) for continuous actions), got {obs.shape} and {acts.shape}"
        )
    flat_obs = obs.astype(np.float32).ravel().tolist()
    if acts.ndim == 2:
        # Continuous actions: float32 rows (the trainer checks their length and values).
        if not (np.issubdtype(acts.dtype, np.floating) or np.issubdtype(acts.dtype, np.integer)):
            raise ValueError(f"demos[{k}]: continuous acts must be numbers, got dtype {acts.dtype}")
        return flat_obs, acts.astype(np.float32).tolist(), terminated, ret
    if not np.issubdtype(acts.dtype, np.integer) or (acts.size and acts.min() < 0):
        raise ValueError(
            f"demos[{k}]: acts of shape (T,) must be non-negative integers, got dtype {acts.dtype} "
            "(continuous actions have shape (T, action_dim))"
        )
    return flat_obs, acts.astype(np.uint32).tolist(), terminated, ret


def _split(arrays: Mapping) -> list[_Episode]:
    """The episodes of the ``.npz`` layout held as arrays (``np.load(path)`` or a dict):
    ``obs`` ``(sum(T_k + 1), obs_dim)``, ``acts`` ``(sum(T_k),)``, ``ep_lengths`` (the
    ``T_k``), optional ``returns`` and ``terminated``."""
    for key in ("obs", "acts", "ep_lengths"):
        if key not in arrays:
            raise ValueError(f"demos: the arrays need 'obs', 'acts' and 'ep_lengths'; '{key}' is missing")
    obs, acts = np.asarray(arrays["obs"]), np.asarray(arrays["acts"])
    lengths = np.asarray(arrays["ep_lengths"])
    if lengths.ndim != 1 or not np.issubdtype(lengths.dtype, np.integer) or (lengths.size and lengths.min() < 1):
        raise ValueError("demos: ep_lengths must be a 1-D array of positive integers")
    if obs.ndim != 2 or len(obs) != int(lengths.sum()) + len(lengths) or len(acts) != int(lengths.sum()):
        raise ValueError(
            f"demos: expected obs of shape (sum(T + 1), obs_dim) = ({int(lengths.sum()) + len(lengths)}, obs_dim) "
            f"and acts of shape ({int(lengths.sum())},), got {obs.shape} and {acts.shape}"
        )
    returns = arrays["returns"] if "returns" in arrays else None
    terminated = arrays["terminated"] if "terminated" in arrays else None
    episodes, o, a = [], 0, 0
    for k, t in enumerate(lengths.tolist()):
        ep = Trajectory(
            obs[o : o + t + 1],
            acts[a : a + t],
            bool(terminated[k]) if terminated is not None else False,
            None if returns is None else float(returns[k]),
        )
        episodes.append(_episode(ep, k))
        o, a = o + t + 1, a + t
    return episodes


def _demos(demos: Any) -> tuple[Optional[Path], Optional[list]]:
    """(file, None) or (None, episodes)."""
    if isinstance(demos, (str, os.PathLike)):
        return Path(demos), None
    if isinstance(demos, Mapping) or hasattr(demos, "files"):
        return None, _split(demos)
    return None, [_episode(d, k) for k, d in enumerate(demos)]


def train(
    algo: str,
    env: EnvLike,
    demos: Union[PathLike, Iterable[Any], Mapping],
    out: PathLike,
    *,
    seed: int = 1,
    config: Optional[dict] = None,
    resume: bool = False,
    progress: Progress = None,
    structured: bool = False,
    name: Optional[str] = None,
    max_episode_steps: Optional[int] = None,
    step_reward_bound: Optional[float] = None,
) -> tuple[Model, Union[list, np.ndarray]]:
    """Trains a reward and a policy from demonstrations' states (``gairl train``).

    ``algo`` is ``"gairl"``, ``"mixgan"`` or ``"optiongan"``; ``env`` as for :func:`expert`.
    ``demos`` is a demonstrations file (``.json`` or ``.npz``, as ``gairl demos`` writes), a
    dict of NumPy arrays in the ``.npz`` layout (``obs``, ``acts``, ``ep_lengths``, optional
    ``returns`` and ``terminated``; ``np.load(path)`` works), or a sequence of episodes of
    ``env``: objects with ``.obs`` ``(T + 1, obs_dim)`` and ``.acts`` ``(T,)`` (imitation's
    ``Trajectory``, :class:`Trajectory`; ``.terminal`` if present) or tuples ``(obs, acts)``
    / ``(obs, acts, terminated)``. A Gymnasium environment's episodes need their return
    (``.ret``, ``.rews`` or ``returns``). Returns the model (``out/model.gairl``: policy
    and reward) and the per-iteration log (dicts, or a structured array if ``structured``).
    On a continuous task (``"Pendulum-v1"``, ``"MountainCarContinuous-v0"``) the policy is a
    :class:`GaussianPolicy` (format version 4) trained with the task's defaults for the
    method, those of ``gairl train --env --algo`` (on Pendulum-v1 windows of 2 states for
    ``"gairl"`` and ``"mixgan"``, 4 for ``"optiongan"``); ``config`` is laid over them.
    """
    out = Path(out)
    path, episodes = _demos(demos)
    source = _env(env, name, max_episode_steps, step_reward_bound)
    train_irl(algo, source, path, episodes, out, int(seed), _toml(config), bool(resume), progress)
    return load(out / "model.gairl"), _log(out, structured)


def bc(
    env: EnvLike,
    demos: Union[PathLike, Iterable[Any], Mapping],
    out: PathLike,
    *,
    seed: int = 1,
    config: Optional[dict] = None,
    eval_episodes: int = 20,
    structured: bool = False,
    name: Optional[str] = None,
    max_episode_steps: Optional[int] = None,
    step_reward_bound: Optional[float] = None,
) -> tuple[Model, Union[list, np.ndarray], dict]:
    """Behavioural cloning from the demonstrations' actions (``gairl bc``).

    ``demos`` as for :func:`train`; ``config`` the BC settings (``steps``, ``batch_size``,
    ``loss``, ``adam``, ``policy``). Writes ``out/policy.gairl`` and ``out/summary.json``
    (refusing a folder that holds them). Returns the model, the training curve (rows
    ``{"step", "loss"}``, the mean minibatch loss every 100 steps; a structured array if
    ``structured``) and the summary (``eval``: greedy evaluation over ``eval_episodes``
    episodes on the true reward; ``train_accuracy``). On a continuous task the policy is a
    Gaussian one trained by negative log-likelihood (the curve's ``loss``), ``eval`` uses
    its mean action and the summary has ``train_mse`` (mean action against the
    demonstrated one) instead of ``train_accuracy``; the demonstrations need their returns.
    """
    out = Path(out)
    path, episodes = _demos(demos)
    source = _env(env, name, max_episode_steps, step_reward_bound)
    summary = json.loads(train_bc(source, path, episodes, out, int(seed), _toml(config), int(eval_episodes)))
    curve = [{"step": int(s), "loss": float(l)} for s, l in summary.pop("curve")]
    return load(out / "policy.gairl"), (log_array(curve) if structured else curve), summary
