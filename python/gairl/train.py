"""Training from Python on the built-in tasks (CartPole-v0, CartPole-v1, MountainCar-v0).

Each function runs the trainer exactly as the ``gairl`` CLI does (the same folder
``out``: ``config.toml``, checkpoint, model, ``log.csv``/``log.jsonl``, ``summary.json``;
resumable with ``resume=True``), with the GIL released. Ctrl-C stops the run cleanly: the
iteration in progress finishes, the checkpoint is saved, and ``KeyboardInterrupt`` reaches
the caller (``resume=True`` continues it bit for bit). ``progress``, if given, is called
with the newest log row (a dict) after each iteration (at most once per iteration; rows may
be skipped if iterations finish faster than it is polled, every 20 ms); an exception it
raises stops the run the same way and reaches the caller.

``config`` is a dict of the CLI's TOML configuration keys laid over the defaults, e.g.
``{"iterations": 30, "batch_steps": 5000, "policy": {"trpo": {"max_kl": 0.01}}}``; an unknown
key is a ``ValueError``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Callable, Iterable, Optional, Union

import numpy as np

from gairl._gairl import Model, load, train_expert, train_irl

__all__ = ["expert", "train"]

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


def _log(out: Path) -> list[dict]:
    with open(out / "log.jsonl") as f:
        return [json.loads(line) for line in f if line.strip()]


Progress = Optional[Callable[[dict], Any]]


def expert(
    env: str,
    out: PathLike,
    *,
    seed: int = 1,
    config: Optional[dict] = None,
    resume: bool = False,
    progress: Progress = None,
) -> tuple[Model, list[dict]]:
    """Trains a TRPO expert on the true reward (``gairl expert``).

    Returns the model (``out/policy.gairl``) and the per-iteration log (``log.jsonl`` rows).
    """
    out = Path(out)
    train_expert(env, out, int(seed), _toml(config), bool(resume), progress)
    return load(out / "policy.gairl"), _log(out)


def _episode(item: Any, k: int) -> tuple[list, list, bool]:
    """(obs, actions, terminated) of one demonstration: an object with ``.obs`` and
    ``.acts`` (imitation's ``Trajectory``) or a pair ``(obs, acts)``."""
    if hasattr(item, "obs"):
        obs, acts = item.obs, getattr(item, "acts", None)
        terminated = bool(getattr(item, "terminal", False))
    elif isinstance(item, (tuple, list)) and len(item) in (2, 3):
        obs, acts = item[0], item[1]
        terminated = bool(item[2]) if len(item) == 3 else False
    else:
        raise TypeError(f"demos[{k}]: expected an object with .obs and .acts or a pair (obs, acts), got {type(item).__name__}")
    if acts is None:
        raise TypeError(f"demos[{k}]: has .obs but no .acts")
    obs = np.asarray(obs)
    acts = np.asarray(acts)
    if obs.ndim != 2 or acts.ndim != 1 or len(obs) != len(acts) + 1:
        raise ValueError(
            f"demos[{k}]: expected obs of shape (T + 1, obs_dim) and acts of shape (T,), "
            f"got {obs.shape} and {acts.shape}"
        )
    if not np.issubdtype(acts.dtype, np.integer) or (acts.size and acts.min() < 0):
        raise ValueError(f"demos[{k}]: acts must be non-negative integers, got dtype {acts.dtype}")
    return obs.astype(np.float32).ravel().tolist(), acts.astype(np.uint32).tolist(), terminated


def train(
    algo: str,
    env: str,
    demos: Union[PathLike, Iterable[Any]],
    out: PathLike,
    *,
    seed: int = 1,
    config: Optional[dict] = None,
    resume: bool = False,
    progress: Progress = None,
) -> tuple[Model, list[dict]]:
    """Trains a reward and a policy from demonstrations' states (``gairl train``).

    ``algo`` is ``"gairl"``, ``"mixgan"`` or ``"optiongan"``; ``demos`` a demonstrations file
    (``.json`` or ``.npz``, as ``gairl demos`` writes) or a sequence of episodes of ``env``,
    each an object with ``.obs`` ``(T + 1, obs_dim)`` and ``.acts`` ``(T,)`` (imitation's
    ``Trajectory``; ``.terminal`` if present) or a pair ``(obs, acts)``. Returns the model
    (``out/model.gairl``: policy and reward) and the per-iteration log.
    """
    out = Path(out)
    if isinstance(demos, (str, os.PathLike)):
        path, episodes = Path(demos), None
    else:
        path, episodes = None, [_episode(d, k) for k, d in enumerate(demos)]
    train_irl(algo, env, path, episodes, out, int(seed), _toml(config), bool(resume), progress)
    return load(out / "model.gairl"), _log(out)
