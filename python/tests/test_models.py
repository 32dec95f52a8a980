"""Models from Python give the Rust runtime's bits: every golden fixture replayed."""

import numpy as np
import pytest

import gairl
from golden import FIXTURES, bits, fixtures, read

NAMES = fixtures()


def test_every_fixture_is_found():
    assert set(NAMES) >= {"cartpole-v0-expert", "gairl-n4", "mixgan", "optiongan"}


@pytest.mark.parametrize("name", NAMES)
def test_policy_matches_golden_bit_for_bit(name):
    g = read(FIXTURES / f"{name}.golden")
    m = gairl.load(FIXTURES / f"{name}.gairl")
    assert (m.env_id, m.obs_dim, m.n_actions) == (g.env_id, g.obs_dim, g.n_actions)
    for ep in g.episodes:
        # Batched over the whole episode, and one observation at a time.
        assert np.array_equal(bits(m.policy.probs(ep.obs)), bits(ep.probs))
        assert np.array_equal(m.policy.act(ep.obs), ep.greedy)
        assert np.array_equal(m.policy.act(ep.obs, u=ep.u), ep.sampled)
        for t in range(0, len(ep.obs), 7):
            assert np.array_equal(bits(m.policy.probs(ep.obs[t])), bits(ep.probs[t]))
            assert m.policy.act(ep.obs[t]) == ep.greedy[t]
            assert m.policy.act(ep.obs[t], u=float(ep.u[t])) == ep.sampled[t]


@pytest.mark.parametrize("name", [n for n in NAMES if n != "cartpole-v0-expert"])
def test_reward_matches_golden_online_and_scored(name):
    g = read(FIXTURES / f"{name}.golden")
    m = gairl.load(FIXTURES / f"{name}.gairl")
    r = m.reward
    assert r.options == g.options
    for ep in g.episodes:
        rewards, gates, tops = r.score(ep.obs)
        assert np.array_equal(bits(rewards), bits(ep.reward))
        assert np.array_equal(bits(gates), bits(ep.gate))
        assert np.array_equal(tops, ep.top)
        r.reset()
        assert r.is_empty
        for t, obs in enumerate(ep.obs):
            r.observe(obs)
            v = r.value()
            assert bits(v.reward) == bits(ep.reward[t])
            assert v.top_option == ep.top[t]
            assert np.array_equal(bits(v.gate), bits(ep.gate[t]))


def test_policy_only_model_has_no_reward():
    m = gairl.load(FIXTURES / "cartpole-v0-expert.gairl")
    assert m.reward is None and m.policy is not None


def test_loads_round_trips_and_copies_are_independent():
    path = FIXTURES / "gairl-n4.gairl"
    m = gairl.loads(path.read_bytes())
    assert m.to_bytes() == path.read_bytes()
    obs = np.array([0.01, -0.02, 0.03, 0.1], dtype=np.float32)
    a, b = m.reward.copy(), m.reward.copy()
    a.observe(obs)
    assert b.is_empty and not a.is_empty


def test_sampling_with_a_seed_or_generator_is_reproducible():
    m = gairl.load(FIXTURES / "mixgan.gairl")
    obs = np.random.default_rng(0).normal(0, 0.1, (1000, 4)).astype(np.float32)
    a = m.policy.act(obs, rng=7)
    assert np.array_equal(a, m.policy.act(obs, rng=np.random.default_rng(7)))
    u = np.random.default_rng(7).random(1000, dtype=np.float32)
    assert np.array_equal(a, m.policy.act(obs, u=u))
    # Sampling differs from greedy somewhere, and follows the probabilities.
    p1 = m.policy.probs(obs)[:, 1]
    assert abs(a.mean() - p1.mean()) < 0.05
    assert a.dtype == np.int64 and a.shape == (1000,)


@pytest.mark.parametrize(
    "bad, match",
    [
        (np.zeros(3, np.float32), r"shape \(4,\) or \(N, 4\)"),
        (np.zeros((2, 5), np.float32), r"shape \(4,\) or \(N, 4\)"),
        (np.zeros((2, 2, 4), np.float32), r"shape \(4,\) or \(N, 4\)"),
        (np.zeros(4, np.float64), r"float32 array of shape \(4,\) or \(N, 4\), got an array of dtype float64"),
        ([0.0, 0.0, 0.0, 0.0], r"float32 array .* got a list"),
        (np.array([0, np.nan, 0, 0], np.float32), r"row 0, column 1 is not finite"),
        (np.array([[0, 0, 0, 0], [0, 0, np.inf, 0]], np.float32), r"row 1, column 2 is not finite"),
    ],
)
def test_bad_observations_are_value_errors(bad, match):
    m = gairl.load(FIXTURES / "gairl-n4.gairl")
    for call in (m.policy.probs, m.policy.act, m.reward.score):
        with pytest.raises(ValueError, match=match):
            call(bad)


def test_observe_takes_one_row_and_refusal_changes_nothing():
    m = gairl.load(FIXTURES / "gairl-n4.gairl")
    r = m.reward.copy()
    with pytest.raises(ValueError, match=r"shape \(4,\), got shape \[2, 4\]"):
        r.observe(np.zeros((2, 4), np.float32))
    with pytest.raises(ValueError, match="not finite"):
        r.observe(np.array([np.nan, 0, 0, 0], np.float32))
    assert r.is_empty
    with pytest.raises(RuntimeError, match="observe"):
        r.value()


def test_bad_u_and_rng():
    m = gairl.load(FIXTURES / "gairl-n4.gairl")
    obs = np.zeros((2, 4), np.float32)
    with pytest.raises(ValueError, match=r"not in \[0, 1\)"):
        m.policy.act(obs, u=np.array([0.5, 1.0], np.float32))
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        m.policy.act(obs, u=np.array([0.5], np.float32))
    with pytest.raises(ValueError, match="not both"):
        m.policy.act(obs, u=np.zeros(2, np.float32), rng=1)


def test_bad_files_name_the_file(tmp_path):
    good = (FIXTURES / "mixgan.gairl").read_bytes()
    flipped = bytearray(good)
    flipped[len(good) // 2] ^= 1
    (tmp_path / "flipped.gairl").write_bytes(bytes(flipped))
    (tmp_path / "short.gairl").write_bytes(good[:10])
    for name in ("flipped.gairl", "short.gairl"):
        with pytest.raises(ValueError, match=rf"{name}: not a valid gairl model"):
            gairl.load(tmp_path / name)
    with pytest.raises(OSError, match="missing.gairl"):
        gairl.load(tmp_path / "missing.gairl")
    with pytest.raises(ValueError, match="model bytes: not a valid gairl model"):
        gairl.loads(bytes(flipped))


def test_strided_and_fortran_arrays_read_in_row_order():
    m = gairl.load(FIXTURES / "optiongan.gairl")
    obs = np.random.default_rng(1).normal(0, 0.1, (50, 4)).astype(np.float32)
    want = bits(m.policy.probs(obs))
    assert np.array_equal(bits(m.policy.probs(np.asfortranarray(obs))), want)
    wide = np.zeros((50, 8), np.float32)
    wide[:, ::2] = obs
    assert np.array_equal(bits(m.policy.probs(wide[:, ::2])), want)
    assert np.array_equal(bits(m.reward.score(np.asfortranarray(obs))[0]), bits(m.reward.score(obs)[0]))
    assert m.policy.act(np.zeros((0, 4), np.float32)).shape == (0,)
