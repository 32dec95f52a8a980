"""Reader of the `.golden` fixtures (fixtures/README.md, versions 1 and 2), standard library
and NumPy."""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
ENVS = {0: "CartPole-v0", 1: "CartPole-v1", 2: "MountainCar-v0"}


@dataclass
class Episode:
    init_state: np.ndarray  # float64 (obs_dim,)
    obs: np.ndarray  # float32 (T+1, obs_dim)
    u: np.ndarray  # float32 (T+1,)
    probs: np.ndarray  # float32 (T+1, n_actions)
    greedy: np.ndarray  # (T+1,)
    sampled: np.ndarray  # (T+1,)
    reward: np.ndarray = field(default=None)  # float32 (T+1,) or None
    top: np.ndarray = field(default=None)
    gate: np.ndarray = field(default=None)  # float32 (T+1, options)


@dataclass
class Golden:
    env_id: str
    obs_dim: int
    n_actions: int
    options: int
    episodes: list


def read(path: Path) -> Golden:
    b = path.read_bytes()
    assert b[:8] == b"GAIRLGLD"
    version, tag, d, a, options, n_eps = struct.unpack_from("<6I", b, 8)
    assert version == 1
    pos = 32
    episodes = []

    def take(fmt):
        nonlocal pos
        v = struct.unpack_from("<" + fmt, b, pos)
        pos += struct.calcsize("<" + fmt)
        return v

    for _ in range(n_eps):
        (t,) = take("I")
        init = np.array(take(f"{d}d"), dtype=np.float64)
        rec = {k: [] for k in ("obs", "u", "probs", "greedy", "sampled", "reward", "top", "gate")}
        for _ in range(t + 1):
            rec["obs"].append(take(f"{d}f"))
            rec["u"].append(take("f")[0])
            rec["probs"].append(take(f"{a}f"))
            g, s = take("2I")
            rec["greedy"].append(g)
            rec["sampled"].append(s)
            if options > 0:
                rec["reward"].append(take("f")[0])
                rec["top"].append(take("I")[0])
                rec["gate"].append(take(f"{options}f"))
        f32 = lambda k: np.array(rec[k], dtype=np.float32)  # noqa: E731
        ep = Episode(init, f32("obs"), f32("u"), f32("probs"), np.array(rec["greedy"]), np.array(rec["sampled"]))
        if options > 0:
            ep.reward, ep.top, ep.gate = f32("reward"), np.array(rec["top"]), f32("gate")
        episodes.append(ep)
    assert pos == len(b), "trailing bytes"
    return Golden(ENVS[tag], d, a, options, episodes)


# Version 2 (continuous actions): environment tag -> (Gymnasium id, float64 state length).
GAUSSIAN_ENVS = {4: ("Pendulum-v1", 2), 5: ("MountainCarContinuous-v0", 2)}


@dataclass
class GaussianEpisode:
    init_state: np.ndarray  # float64 (state_dim,)
    obs: np.ndarray  # float32 (T+1, obs_dim)
    z: np.ndarray  # float32 (T+1, action_dim)
    mean: np.ndarray  # float32 (T+1, action_dim), unclipped
    act: np.ndarray  # float32 (T+1, action_dim), the mean clipped
    sampled: np.ndarray  # float32 (T+1, action_dim), clipped; the action taken for t < T
    reward: np.ndarray = field(default=None)  # float32 (T+1,), with a reward model
    top: np.ndarray = field(default=None)
    gate: np.ndarray = field(default=None)  # float32 (T+1, options)


def read_gaussian(path: Path) -> tuple[str, list]:
    """A version-2 golden file: (Gymnasium id, episodes); `options > 0` adds each record's
    reward part (reward f32, top u32, gate f32 x options)."""
    b = path.read_bytes()
    assert b[:8] == b"GAIRLGLD"
    version, tag, d, k, options, n_eps = struct.unpack_from("<6I", b, 8)
    assert version == 2
    env_id, state_dim = GAUSSIAN_ENVS[tag]
    pos, episodes = 32, []
    for _ in range(n_eps):
        (t,) = struct.unpack_from("<I", b, pos)
        pos += 4
        init = np.frombuffer(b, "<f8", state_dim, pos).astype(np.float64)
        pos += 8 * state_dim
        policy = d + 4 * k
        width = policy + (2 + options if options else 0)
        raw = np.frombuffer(b, "<u4", (t + 1) * width, pos).reshape(t + 1, width)
        pos += 4 * raw.size
        records = raw.view("<f4").astype(np.float32)
        cols = [d, d + k, d + 2 * k, d + 3 * k]
        obs, z, mean, act, sampled = np.split(records[:, :policy], cols, axis=1)
        ep = GaussianEpisode(init, obs, z, mean, act, sampled)
        if options:
            ep.reward, ep.top, ep.gate = records[:, policy], raw[:, policy + 1].astype(np.int64), records[:, policy + 2 :]
        episodes.append(ep)
    assert pos == len(b), "trailing bytes"
    return env_id, episodes


def bits(a) -> np.ndarray:
    """The IEEE-754 bit patterns of a float32 array (compare these, not values)."""
    return np.asarray(a, dtype=np.float32).view(np.uint32)


def fixtures() -> list[str]:
    """The version-1 (discrete-action) golden fixtures (`gaussian_fixtures` has the others)."""
    return sorted(p.stem for p in FIXTURES.glob("*.golden") if p.read_bytes()[8:12] == struct.pack("<I", 1))


def gaussian_fixtures() -> list[str]:
    """The version-2 (continuous-action, Gaussian policy) golden fixtures."""
    return sorted(p.stem for p in FIXTURES.glob("*.golden") if p.read_bytes()[8:12] == struct.pack("<I", 2))
