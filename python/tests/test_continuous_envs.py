"""gairl's continuous-action environments (Pendulum-v1, MountainCarContinuous-v0) from
Gymnasium: the spaces Gymnasium gives them, Gymnasium 1.4's reference trajectories
(fixtures/reference/classic-control/) replayed bit for bit, identical to ``gymnasium.make``
and ``SyncVectorEnv`` live, and bad actions refused with clear errors."""

import json
import struct
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import gairl
from golden import FIXTURES, bits

CONTINUOUS = ["Pendulum-v1", "MountainCarContinuous-v0"]
REFERENCE = FIXTURES / "reference" / "classic-control"
REFERENCE_FILES = sorted(p.name for p in REFERENCE.glob("pendulum_seed*.jsonl")) + sorted(
    p.name for p in REFERENCE.glob("mountaincar_continuous*_seed*.jsonl")
)


def quiet_make(env_id, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kw)


def f32(hex_bits: str) -> np.float32:
    return np.frombuffer(bytes.fromhex(hex_bits)[::-1], np.float32)[0]


def f64_hex(value: float) -> str:
    return struct.pack(">d", float(value)).hex()


def core_pendulum_reward(state, action) -> float:
    """Gymnasium's Pendulum-v1 reward from the state before the step, with the torque's
    square correctly rounded (``u * u``, the core's) where Gymnasium's NumPy scalar
    ``u**2`` calls glibc's ``powf(u, 2)``: on about 0.1% of float32 torques the two differ
    by one float32 ulp, and so do the rewards (never the observations: the square is only
    in the cost)."""
    th, thdot = np.float64(state[0]), np.float64(state[1])
    u = np.clip(np.asarray(action, np.float32), -2.0, 2.0)[0]
    angle = ((th + np.pi) % (2 * np.pi)) - np.pi
    return float(-(angle**2 + 0.1 * thdot**2 + 0.001 * (u * u)))


def same_reward(env_id, ours, theirs, state, action) -> bool:
    """Gymnasium's reward bit for bit, or (Pendulum-v1, where ``powf(u, 2) != u * u``) the
    same formula with ``u * u``: nothing else may differ."""
    if f64_hex(ours) == f64_hex(theirs):
        return True
    u = np.clip(np.asarray(action, np.float32), -2.0, 2.0)[0]
    return env_id == "Pendulum-v1" and u**2 != u * u and f64_hex(ours) == f64_hex(core_pendulum_reward(state, action))


@pytest.mark.parametrize("env_id", CONTINUOUS)
def test_spaces_and_checker(env_id):
    env = quiet_make(f"gairl/{env_id}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
    ours, theirs = env.unwrapped, quiet_make(env_id).unwrapped
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    assert ours.action_space.dtype == np.float32 and ours.action_space.shape == (1,)
    assert env.spec.max_episode_steps == quiet_make(env_id).spec.max_episode_steps
    assert env.spec.reward_threshold == quiet_make(env_id).spec.reward_threshold
    core = gairl.CoreEnv(env_id)
    assert (core.n_actions, core.action_dim) == (0, 1)


def test_reference_files_are_all_there():
    assert len(REFERENCE_FILES) == 15, REFERENCE_FILES


@pytest.mark.parametrize("name", REFERENCE_FILES)
def test_replays_gymnasiums_reference_trajectories(name):
    """Every observation, state, reward and episode end of the file, bit for bit, through
    ``gymnasium.make("gairl/...")`` with the platform's trig (Gymnasium's on this machine)."""
    lines = [json.loads(line) for line in (REFERENCE / name).read_text().splitlines() if line.strip()]
    reset, steps = lines[0], lines[1:]
    assert reset["type"] == "reset"
    env = quiet_make(f"gairl/{reset['env_id']}")
    obs, _ = env.reset(seed=reset["seed"])
    assert [f"{b:08x}" for b in bits(obs)] == reset["obs_hex"]
    assert [f64_hex(s) for s in env.unwrapped.state] == reset["state_hex"]
    for line in steps:
        action = np.array([f32(h) for h in line["action_hex"]], dtype=np.float32)
        obs, reward, terminated, truncated, _ = env.step(action)
        where = (name, line["t"])
        assert [f"{b:08x}" for b in bits(obs)] == line["obs_hex"], where
        assert [f64_hex(s) for s in env.unwrapped.state] == line["state_hex"], where
        assert f64_hex(reward) == line["reward_hex"], where
        assert (terminated, truncated) == (line["terminated"], line["truncated"]), where
    assert terminated or truncated or len(steps) == 300


@pytest.mark.parametrize("env_id", CONTINUOUS)
def test_same_as_gymnasium_live(env_id):
    """Random actions up to 50% beyond the bounds (clipping inside step), float32 and
    float64 arrays and lists (all taken as float32), several episodes per seed."""
    ours, theirs = quiet_make(f"gairl/{env_id}"), quiet_make(env_id)
    high = float(ours.action_space.high[0])
    rng = np.random.default_rng(7)
    steps = 0
    for seed in (0, 3):
        for episode in range(2):
            s = seed if episode == 0 else None
            o1, _ = ours.reset(seed=s)
            o2, _ = theirs.reset(seed=s)
            assert np.array_equal(bits(o1), bits(o2))
            done = False
            while not done and steps < 3000:
                a = rng.uniform(-1.5 * high, 1.5 * high, size=1).astype(np.float32)
                given = [a, a.astype(np.float64), a.tolist()][steps % 3]
                state = np.array(theirs.unwrapped.state, np.float64)
                r1, r2 = ours.step(given), theirs.step(a)
                assert np.array_equal(bits(r1[0]), bits(r2[0])), (env_id, seed, steps)
                assert same_reward(env_id, r1[1], r2[1], state, a), (env_id, steps)
                assert r1[2:4] == r2[2:4], (env_id, steps)
                done = r1[2] or r1[3]
                steps += 1
    assert steps > 300


@pytest.mark.parametrize("env_id", CONTINUOUS)
def test_vector_env_matches_sync_vector_env(env_id):
    n = 4
    ours = gym.make_vec(f"gairl/{env_id}", num_envs=n, vectorization_mode="vector_entry_point")
    theirs = gym.vector.SyncVectorEnv([lambda: quiet_make(env_id) for _ in range(n)])
    assert ours.single_action_space == theirs.single_action_space
    assert ours.action_space == theirs.action_space
    assert ours.single_observation_space == theirs.single_observation_space
    o1, _ = ours.reset(seed=5)
    o2, _ = theirs.reset(seed=5)
    assert np.array_equal(bits(o1), bits(o2))
    rng = np.random.default_rng(1)
    ends = 0
    # Pendulum's episodes all end at 200 steps: 450 steps autoreset every copy twice.
    for t in range(450):
        a = rng.uniform(-2.5, 2.5, size=(n, 1)).astype(np.float32)
        states = [np.array(e.unwrapped.state, np.float64) for e in theirs.envs]
        r1, r2 = ours.step(a), theirs.step(a)
        assert np.array_equal(bits(r1[0]), bits(r2[0])), t
        for k in (1, 2, 3):
            assert r1[k].dtype == r2[k].dtype and r1[k].shape == (n,), (t, k)
        for i in range(n):
            assert same_reward(env_id, r1[1][i], r2[1][i], states[i], a[i]), (t, i)
        assert np.array_equal(r1[2], r2[2]) and np.array_equal(r1[3], r2[3]), t
        ends += int(np.sum(r1[2] | r1[3]))
    if env_id == "Pendulum-v1":
        assert ends == 2 * n


def test_bad_continuous_actions():
    env = quiet_make("gairl/Pendulum-v1")
    env.reset(seed=0)
    core = env.unwrapped
    shape = r"expected a float32 array of shape \(1,\)"
    for bad in (0.5, 1, np.zeros(2, np.float32), np.zeros((1, 1), np.float32), "1", [True], None):
        with pytest.raises(ValueError, match=shape):
            core.step(bad)
    for bad in (np.array([np.nan], np.float32), np.array([np.inf]), [float("-inf")]):
        with pytest.raises(ValueError, match=r"action: value .* is not finite"):
            core.step(bad)
    # A refused action changes nothing: the episode goes on as Gymnasium's.
    theirs = quiet_make("Pendulum-v1")
    theirs.reset(seed=0)
    a = np.array([0.25], np.float32)
    assert np.array_equal(bits(core.step(a)[0]), bits(theirs.step(a)[0]))
    v = gairl.GairlVectorEnv("MountainCarContinuous-v0", 3)
    v.reset(seed=0)
    with pytest.raises(ValueError, match=r"step: actions: expected a float32 array of shape \(3, 1\)"):
        v.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match=r"step: actions: value NaN at row 1, column 0 is not finite"):
        v.step(np.array([[0.0], [np.nan], [0.0]], np.float32))
    with pytest.raises(ValueError, match="expected an integer in 0..2"):
        quiet_make("gairl/CartPole-v1").unwrapped.step(np.array([0.5], np.float32))
