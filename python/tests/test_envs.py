"""gairl's environments from Gymnasium: checked by Gymnasium's own checker, identical to
``gymnasium.make`` seed for seed, the vector env identical to ``SyncVectorEnv``, and the
trainer's (libm) dynamics identical to the golden fixtures."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import gairl
from golden import FIXTURES, bits, fixtures, read

# The discrete ones (test_continuous_envs.py has Pendulum-v1 and MountainCarContinuous-v0).
IDS = [e for e in gairl.ENV_IDS if e not in ("Pendulum-v1", "MountainCarContinuous-v0")]


def quiet_make(env_id, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # CartPole-v0 "out of date"
        return gym.make(env_id, **kw)


def test_every_env_is_registered():
    for env_id in gairl.ENV_IDS:
        assert f"gairl/{env_id}" in gym.registry
    assert set(IDS) == {"CartPole-v0", "CartPole-v1", "MountainCar-v0", "Acrobot-v1"}
    assert len(gairl.ENV_IDS) == 6


@pytest.mark.parametrize("env_id", IDS)
def test_passes_gymnasiums_env_checker(env_id):
    env = quiet_make(f"gairl/{env_id}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # CartPole's infinite Box bounds, as Gymnasium's own
        check_env(env.unwrapped, skip_render_check=True)
    ours, theirs = env.unwrapped, quiet_make(env_id).unwrapped
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    assert env.spec.max_episode_steps == quiet_make(env_id).spec.max_episode_steps


@pytest.mark.parametrize("env_id", IDS)
def test_same_observations_as_gymnasium(env_id):
    """Several episodes per seed (the later resets continue the env's generator)."""
    ours, theirs = quiet_make(f"gairl/{env_id}"), quiet_make(env_id)
    actions = np.random.default_rng(5)
    steps = 0
    for seed in (0, 1, 42):
        for episode in range(3):
            s = seed if episode == 0 else None
            o1, _ = ours.reset(seed=s)
            o2, _ = theirs.reset(seed=s)
            assert o1.dtype == np.float32 and np.array_equal(bits(o1), bits(o2))
            done = False
            while not done:
                a = int(actions.integers(ours.action_space.n))
                r1 = ours.step(a)
                r2 = theirs.step(a)
                assert np.array_equal(bits(r1[0]), bits(r2[0])), (env_id, seed, steps)
                assert r1[1:4] == r2[1:4]
                done = r1[2] or r1[3]
                steps += 1
    assert steps > 100


def test_state_is_gymnasiums_float64_state():
    ours, theirs = quiet_make("gairl/CartPole-v1"), quiet_make("CartPole-v1")
    ours.reset(seed=3)
    theirs.reset(seed=3)
    for a in (0, 1, 1, 0):
        ours.step(a)
        theirs.step(a)
    assert np.array_equal(ours.unwrapped.state, np.asarray(theirs.unwrapped.state))


@pytest.mark.parametrize("name", fixtures())
def test_libm_dynamics_replay_the_golden_episodes(name):
    """trig="libm" is the trainer's environment: the fixtures' states, bit for bit."""
    g = read(FIXTURES / f"{name}.golden")
    core = gairl.CoreEnv(g.env_id, trig="libm")
    for ep in g.episodes:
        obs = core.reset_to_state(ep.init_state.tolist())
        assert np.array_equal(bits(obs), bits(ep.obs[0]))
        for t in range(len(ep.obs) - 1):
            obs, _, terminated, truncated = core.step(int(ep.sampled[t]))
            assert np.array_equal(bits(obs), bits(ep.obs[t + 1]))
        assert terminated or truncated


def sync_vec(env_id, n):
    return gym.vector.SyncVectorEnv([lambda: quiet_make(env_id) for _ in range(n)])


@pytest.mark.parametrize("env_id", ["CartPole-v1", "MountainCar-v0", "Acrobot-v1"])
def test_vector_env_matches_sync_vector_env_with_autoreset(env_id):
    n = 8
    ours = gym.make_vec(f"gairl/{env_id}", num_envs=n, vectorization_mode="vector_entry_point")
    assert isinstance(ours, gairl.GairlVectorEnv)
    assert ours.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    theirs = sync_vec(env_id, n)
    assert ours.single_observation_space == theirs.single_observation_space
    assert ours.action_space == theirs.action_space
    o1, _ = ours.reset(seed=11)
    o2, _ = theirs.reset(seed=11)
    assert np.array_equal(bits(o1), bits(o2))
    rng = np.random.default_rng(0)
    ends = 0
    # CartPole: random episodes end after ~20 steps, so autoreset is exercised many times.
    for t in range(600 if env_id != "CartPole-v1" else 300):
        a = rng.integers(ours.single_action_space.n, size=n)
        r1, r2 = ours.step(a), theirs.step(a)
        assert np.array_equal(bits(r1[0]), bits(r2[0])), t
        for k in (1, 2, 3):
            assert np.array_equal(r1[k], r2[k]) and r1[k].dtype == r2[k].dtype, (t, k)
        ends += int(np.sum(r1[2] | r1[3]))
    assert ends >= n  # every copy autoreset at least once
    # A reset without a seed continues each copy's generator, as SyncVectorEnv's do.
    o1, _ = ours.reset()
    o2, _ = theirs.reset()
    assert np.array_equal(bits(o1), bits(o2))


def test_vector_reset_mask_and_seed_list():
    ours, theirs = gairl.GairlVectorEnv("CartPole-v1", 4), sync_vec("CartPole-v1", 4)
    seeds = [5, None, 7, 9]
    # Copy 1 is unseeded: seed it first, then compare a list with a None in it.
    ours.reset(seed=[1, 2, 3, 4])
    theirs.reset(seed=[1, 2, 3, 4])
    a = np.array([0, 1, 0, 1])
    ours.step(a)
    theirs.step(a)
    mask = np.array([True, False, True, True])
    o1, _ = ours.reset(seed=seeds, options={"reset_mask": mask})
    o2, _ = theirs.reset(seed=seeds, options={"reset_mask": mask})
    assert np.array_equal(bits(o1), bits(o2))


def test_bad_arguments():
    with pytest.raises(ValueError, match="unknown environment 'Pong-v5'; gairl has CartPole-v0"):
        gairl.GairlEnv("Pong-v5")
    env = quiet_make("gairl/CartPole-v1")
    with pytest.raises(gym.error.ResetNeeded):
        env.unwrapped.step(0)
    env.reset(seed=0)
    for bad in (2, -1, 0.5, "1", True):
        with pytest.raises(ValueError, match=r"expected an integer in 0..2"):
            env.unwrapped.step(bad)
    assert env.unwrapped.step(np.int64(1))[1] == 1.0
    v = gairl.GairlVectorEnv("CartPole-v1", 3)
    v.reset(seed=0)
    with pytest.raises(ValueError, match=r"int64 array of shape \(3,\)"):
        v.step(np.zeros(2, np.int64))
    with pytest.raises(ValueError, match=r"int64 array of shape \(3,\)"):
        v.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match=r"action 2 is not in 0..2"):
        v.step(np.array([0, 2, 0]))
    with pytest.raises(ValueError, match="trig"):
        gairl.CoreEnv("CartPole-v1", trig="fast")
    with pytest.raises(ValueError, match="num_envs"):
        gairl.GairlVectorEnv("CartPole-v1", 0)
    with pytest.raises(ValueError, match="render_mode"):
        gairl.GairlEnv("CartPole-v1", render_mode="human")


def test_make_passes_trig_through():
    g = read(FIXTURES / "gairl-n4.golden")
    env = quiet_make(f"gairl/{g.env_id}", trig="libm")
    env.reset(seed=0)
    ep = g.episodes[0]
    env.unwrapped._core.reset_to_state(ep.init_state.tolist())
    for t in range(len(ep.obs) - 1):
        obs = env.unwrapped.step(int(ep.sampled[t]))[0]
        assert np.array_equal(bits(obs), bits(ep.obs[t + 1]))
