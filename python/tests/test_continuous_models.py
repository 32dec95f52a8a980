"""Gaussian policies (format version 4) from Python: the golden fixture's means and actions
bit for bit, seeded sampling, errors; and training on the continuous tasks: an expert that
improves on Pendulum-v1, demonstrations with continuous actions, BC, the learned-reward
wrapper on a continuous env, GAIRL/MixGan/OptionGan on Pendulum-v1, and the clear refusals
(a Box Gymnasium env, a model of the other kind of actions)."""

import json
import warnings

import gymnasium as gym
import numpy as np
import pytest

import gairl
from gairl.wrappers import LearnedReward
from golden import FIXTURES, bits, gaussian_fixtures, read_gaussian

PENDULUM = FIXTURES / "pendulum-v1-expert.gairl"


def test_there_is_a_gaussian_fixture():
    assert gaussian_fixtures() == ["pendulum-v1-expert", "pendulum-v1-optiongan"]


def test_model_holds_a_gaussian_policy():
    m = gairl.load(PENDULUM)
    p = m.policy
    assert isinstance(p, gairl.GaussianPolicy)
    assert (m.env_id, m.obs_dim, m.n_actions, m.action_dim) == ("Pendulum-v1", 3, 0, 1)
    assert m.reward is None and m.algorithm == "expert-trpo"
    assert (p.obs_dim, p.action_dim, p.hidden, p.activation, p.env_id) == (3, 1, (16, 16), "tanh", "Pendulum-v1")
    low, high = p.bounds
    assert low.tolist() == [-2.0] and high.tolist() == [2.0]
    assert p.log_std.dtype == np.float32 and p.log_std.shape == (1,)
    # log_std is the last parameter.
    assert bits(p.weights()[-1:]) == bits(p.log_std)
    assert gairl.load(FIXTURES / "gairl-n4.gairl").action_dim is None
    assert "GaussianPolicy 3-16-16-1" in repr(p)


@pytest.mark.parametrize("name", gaussian_fixtures())
def test_golden_means_actions_and_dynamics_bit_for_bit(name):
    env_id, episodes = read_gaussian(FIXTURES / f"{name}.golden")
    p = gairl.load(FIXTURES / f"{name}.gairl").policy
    core = gairl.CoreEnv(env_id, trig="libm")
    for ep in episodes:
        obs = core.reset_to_state(ep.init_state.tolist())
        assert np.array_equal(bits(obs), bits(ep.obs[0]))
        for t in range(len(ep.obs)):
            o = ep.obs[t]
            assert np.array_equal(bits(p.mean(o)), bits(ep.mean[t])), t
            assert np.array_equal(bits(p.act(o)), bits(ep.act[t])), t
            assert np.array_equal(bits(p.act(o, z=ep.z[t])), bits(ep.sampled[t])), t
            if t + 1 < len(ep.obs):
                obs, _, terminated, truncated = core.step(ep.sampled[t])
                assert np.array_equal(bits(obs), bits(ep.obs[t + 1])), t
        assert terminated or truncated
        # A batch gives every row's values.
        assert np.array_equal(bits(p.mean(ep.obs)), bits(ep.mean))
        assert np.array_equal(bits(p.act(ep.obs, z=ep.z)), bits(ep.sampled))


def test_golden_reward_of_the_pendulum_optiongan_fixture_bit_for_bit():
    """The policy-and-reward fixture: the reward model's reward, top option and gate on
    every recorded window, scored and online."""
    name = "pendulum-v1-optiongan"
    env_id, episodes = read_gaussian(FIXTURES / f"{name}.golden")
    r = gairl.load(FIXTURES / f"{name}.gairl").reward
    assert env_id == "Pendulum-v1" and r.options == 3
    for ep in episodes:
        rewards, gates, tops = r.score(ep.obs)
        assert np.array_equal(bits(rewards), bits(ep.reward))
        assert np.array_equal(bits(gates), bits(ep.gate))
        assert np.array_equal(tops, ep.top)
        r.reset()
        for t in range(0, len(ep.obs)):
            r.observe(ep.obs[t])
            v = r.value()
            assert bits(v.reward) == bits(ep.reward[t]) and v.top_option == ep.top[t], t
            assert np.array_equal(bits(v.gate), bits(ep.gate[t])), t
    assert set(np.concatenate([ep.top for ep in episodes]).tolist()) == {0, 1, 2}


def test_sampling_is_seeded_and_clipped():
    p = gairl.load(PENDULUM).policy
    obs = np.array([[0.5, 0.8, -1.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 2.0]], np.float32)
    a = p.act(obs, rng=3)
    assert a.shape == (3, 1) and a.dtype == np.float32
    assert np.array_equal(a, p.act(obs, rng=3))
    z = np.random.default_rng(3).standard_normal((3, 1), dtype=np.float32)
    assert np.array_equal(bits(a), bits(p.act(obs, z=z)))
    gen = np.random.default_rng(9)
    assert not np.array_equal(p.act(obs, rng=gen), p.act(obs, rng=gen))
    huge = p.act(obs, z=np.full((3, 1), 1e6, np.float32))
    assert huge.tolist() == [[2.0]] * 3
    assert p.act(obs[0]).shape == (1,)


def test_bad_policy_inputs():
    p = gairl.load(PENDULUM).policy
    obs = np.zeros(3, np.float32)
    with pytest.raises(ValueError, match="act: pass rng or z, not both"):
        p.act(obs, rng=1, z=np.zeros(1, np.float32))
    with pytest.raises(ValueError, match=r"act: z: value NaN at row 0, column 0 is not finite"):
        p.act(obs, z=np.array([np.nan], np.float32))
    with pytest.raises(ValueError, match=r"act: z: expected a float32 array of shape \(1,\)"):
        p.act(obs, z=np.zeros(2, np.float32))
    with pytest.raises(ValueError, match=r"act: z has 1 rows for 2 observations"):
        p.act(np.zeros((2, 3), np.float32), z=np.zeros((1, 1), np.float32))
    with pytest.raises(ValueError, match=r"mean: obs: expected a float32 array of shape \(3,\) or \(N, 3\)"):
        p.mean(np.zeros(4, np.float32))


def test_a_model_of_the_other_kind_of_actions_is_refused(tmp_path):
    with pytest.raises(ValueError, match="pendulum-v1.*not for cartpole-v1"):
        gairl.train.demos(gairl.load(PENDULUM), "CartPole-v1", 1)
    with pytest.raises(ValueError, match=r"cartpole-v0 \(discrete actions\) cannot act in pendulum-v1 \(continuous actions\)"):
        gairl.train.demos(FIXTURES / "cartpole-v0-expert.gairl", "Pendulum-v1", 1)


def test_demos_with_continuous_actions_and_bc(tmp_path):
    demos = gairl.train.demos(PENDULUM, "Pendulum-v1", 4, seed=2, out=tmp_path / "d.npz")
    assert len(demos) == 4
    for d in demos:
        assert d.obs.shape == (201, 3) and d.acts.shape == (200, 1) and d.acts.dtype == np.float32
        # As the policy drew them (the environment clips them inside step).
        assert np.all(np.isfinite(d.acts)) and np.isfinite(d.ret) and not d.terminal
    again = gairl.train.demos(PENDULUM, "Pendulum-v1", 4, seed=2, out=tmp_path / "d.json")
    assert all(np.array_equal(a.acts, b.acts) and a.ret == b.ret for a, b in zip(demos, again))
    stored = json.loads((tmp_path / "d.json").read_text())["episodes"][0]
    assert np.array_equal(np.array(stored["continuous_actions"], np.float32), demos[0].acts)
    config = {"steps": 300, "batch_size": 64}
    m1, curve, summary = gairl.train.bc("Pendulum-v1", demos, tmp_path / "bc1", config=config, eval_episodes=2)
    m2, _, _ = gairl.train.bc("Pendulum-v1", tmp_path / "d.npz", tmp_path / "bc2", config=config, eval_episodes=2)
    m3, _, _ = gairl.train.bc("Pendulum-v1", tmp_path / "d.json", tmp_path / "bc3", config=config, eval_episodes=2)
    m4, _, _ = gairl.train.bc("Pendulum-v1", np.load(tmp_path / "d.npz"), tmp_path / "bc4", config=config, eval_episodes=2)
    assert m1.to_bytes() == m2.to_bytes() == m3.to_bytes() == m4.to_bytes()
    assert isinstance(m1.policy, gairl.GaussianPolicy) and m1.algorithm == "bc"
    assert set(summary) >= {"eval", "train_mse"} and np.isfinite(summary["train_mse"])
    assert len(summary["eval"]["returns"]) == 2
    assert [r["step"] for r in curve] == [100, 200, 300]
    # The NLL goes down as it clones.
    assert curve[-1]["loss"] < curve[0]["loss"]
    with pytest.raises(ValueError, match="episode 0 has no return"):
        gairl.train.bc("Pendulum-v1", [(d.obs, d.acts) for d in demos], tmp_path / "bc5")
    with pytest.raises(ValueError, match="episode 0: discrete actions, but pendulum-v1 has continuous"):
        ints = [gairl.train.Trajectory(d.obs, np.zeros(200, np.int64), False, d.ret) for d in demos]
        gairl.train.bc("Pendulum-v1", ints, tmp_path / "bc6")
    wide = [gairl.train.Trajectory(d.obs, np.zeros((200, 2), np.float32), False, d.ret) for d in demos]
    with pytest.raises(ValueError, match="action has 2 values, pendulum-v1 takes 1"):
        gairl.train.bc("Pendulum-v1", wide, tmp_path / "bc7")
    nan = demos[0].acts.copy()
    nan[5, 0] = np.nan
    with pytest.raises(ValueError, match="demos:.*(finite|NaN)"):
        gairl.train.bc("Pendulum-v1", [gairl.train.Trajectory(demos[0].obs, nan, False, -1.0)], tmp_path / "bc8")
    assert not any((tmp_path / f"bc{k}").exists() for k in (5, 6, 7, 8))


def test_expert_improves_on_pendulum(tmp_path):
    """A short run of the trainer's Pendulum-v1 recipe (the 100x100 Gaussian head): the
    batch return of the last iterations beats the first's."""
    config = {"iterations": 15, "batch_steps": 1000, "eval_episodes": 5}
    model, log = gairl.train.expert("Pendulum-v1", tmp_path / "e", seed=1, config=config)
    assert isinstance(model.policy, gairl.GaussianPolicy) and model.algorithm == "expert-trpo"
    returns = [row["return_mean"] for row in log]
    assert len(returns) == 15
    # Seed 1: about -1094 over the first three batches, -739 over the last three.
    assert np.mean(returns[-3:]) > np.mean(returns[:3]) + 200, returns
    summary = json.loads((tmp_path / "e" / "summary.json").read_text())
    assert "eval_mean_action" in summary


def test_adversarial_methods_train_gaussian_policies(tmp_path):
    """GAIRL, MixGan and OptionGan on Pendulum-v1 from Python: the task's defaults for the
    method (its expert recipe's policy side, the method's window), a version-4 model with the Gaussian policy and the
    reward, both evaluations in the summary, and the same bytes when run again."""
    demos = gairl.train.demos(PENDULUM, "Pendulum-v1", 2, seed=0)
    config = {"iterations": 2, "batch_steps": 400, "n_demos": 2, "eval_episodes": 2}
    for algo in ("gairl", "mixgan", "optiongan"):
        model, log = gairl.train.train(algo, "Pendulum-v1", demos, tmp_path / algo, seed=1, config=config)
        assert isinstance(model.policy, gairl.GaussianPolicy), algo
        assert model.reward is not None and model.action_dim == 1, algo
        assert len(log) == 2, algo
        summary = json.loads((tmp_path / algo / "summary.json").read_text())
        assert "eval_mean_action" in summary, algo
        # The task's defaults: the expert recipe's discount, not the discrete tasks' 0.99.
        assert "gamma = 0.9\n" in (tmp_path / algo / "config.toml").read_text(), algo
        # And the method's own window, as `gairl train --env pendulum-v1 --algo A` has it.
        assert model.reward.window == {"gairl": 2, "mixgan": 2, "optiongan": 4}[algo], algo
    gairl.train.train("gairl", "Pendulum-v1", demos, tmp_path / "again", seed=1, config=config)
    assert (tmp_path / "again" / "model.gairl").read_bytes() == (tmp_path / "gairl" / "model.gairl").read_bytes()


def test_box_gym_envs_are_refused(tmp_path):
    with pytest.raises(TypeError, match='continuous \\(Box\\) action space.*pass env="MountainCarContinuous-v0"'):
        gairl.train.expert(gym.make("MountainCarContinuous-v0"), tmp_path / "x")
    assert not any(tmp_path.iterdir())


def test_learned_reward_on_a_continuous_env():
    """The state-only reward of MountainCar-v0's GAIRL fixture on MountainCarContinuous-v0:
    continuous actions pass through, the reward is the model's score of the states."""
    model = gairl.load(FIXTURES / "mountaincar-gairl.gairl")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = LearnedReward(gym.make("gairl/MountainCarContinuous-v0"), model)
        plain = gym.make("MountainCarContinuous-v0")
    obs, _ = env.reset(seed=4)
    plain.reset(seed=4)
    path, rewards = [obs], []
    rng = np.random.default_rng(0)
    for _ in range(120):
        a = rng.uniform(-1, 1, size=1).astype(np.float32)
        obs, r, _, _, info = env.step(a)
        assert info["true_reward"] == plain.step(a)[1]
        path.append(obs)
        rewards.append(r)
    scored, _, _ = model.reward.score(np.stack(path))
    assert np.array_equal(bits(np.array(rewards, np.float32)), bits(scored[1:]))
    with pytest.raises(ValueError, match="cannot reward Pendulum-v1"):
        LearnedReward(gym.make("gairl/Pendulum-v1"), model)
