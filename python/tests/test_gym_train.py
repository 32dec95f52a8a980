"""Training on a user's gymnasium.Env (the rollouts call Python): the Python CartPole-v1
itself to a batch mean of 475, deterministic whatever the environments are, unsupported
spaces refused, and an exception inside `step` reaching the caller with the run's
checkpoint still resumable."""

import gymnasium
import numpy as np
import pytest

import gairl

SMALL = {"iterations": 2, "batch_steps": 400, "eval_episodes": 2}


def cartpole():
    return gymnasium.make("CartPole-v1")


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """A TRPO expert trained on Python's CartPole-v1 until a batch mean of 475."""
    out = tmp_path_factory.mktemp("gym") / "expert"
    config = {"iterations": 60, "batch_steps": 4000, "target": 475.0, "eval_episodes": 5}
    return gairl.train.expert(cartpole, out, seed=1, config=config)


def test_a_trpo_expert_on_the_python_cartpole_reaches_475(solved):
    model, log = solved
    assert log[-1]["return_mean"] >= 475.0, [r["return_mean"] for r in log]
    assert (model.env_id, model.obs_dim, model.n_actions) == ("gym.CartPole-v1", 4, 2)


def test_the_same_seed_gives_the_same_model_from_an_instance_or_a_callable(tmp_path):
    a, log_a = gairl.train.expert(cartpole, tmp_path / "a", seed=5, config=SMALL)
    b, log_b = gairl.train.expert(cartpole(), tmp_path / "b", seed=5, config=SMALL)
    assert a.to_bytes() == b.to_bytes()
    assert [r["return_mean"] for r in log_a] == [r["return_mean"] for r in log_b]
    c, _ = gairl.train.expert(cartpole, tmp_path / "c", seed=6, config=SMALL)
    assert c.to_bytes() != a.to_bytes()


def test_gairl_and_bc_train_from_demos_recorded_on_the_python_env(solved, tmp_path):
    expert, _ = solved
    demos = gairl.train.demos(expert, cartpole, 6, seed=0, out=tmp_path / "demos.json")
    assert all(d.ret == len(d) for d in demos) and np.mean([d.ret for d in demos]) > 400
    config = dict(SMALL, n_demos=5)
    model, log = gairl.train.train("gairl", cartpole, demos, tmp_path / "gairl", config=config)
    assert (model.env_id, model.algorithm, len(log)) == ("gym.CartPole-v1", "gairl", 2)
    again, _ = gairl.train.train("gairl", cartpole, tmp_path / "demos.json", tmp_path / "gairl2", config=config)
    assert again.to_bytes() == model.to_bytes()
    bc, _, summary = gairl.train.bc(cartpole, demos, tmp_path / "bc", config={"steps": 200}, eval_episodes=2)
    assert bc.env_id == "gym.CartPole-v1" and len(summary["eval"]["returns"]) == 2
    # Without returns, a Gymnasium environment's demonstrations are refused.
    with pytest.raises(ValueError, match="need their rewards"):
        gairl.train.train("gairl", cartpole, [(d.obs, d.acts) for d in demos], tmp_path / "norew", config=config)
    # A model of a built-in task is not one of this environment.
    with pytest.raises(ValueError, match="the model is for"):
        builtin, _ = gairl.train.expert("CartPole-v1", tmp_path / "builtin", config=dict(SMALL, iterations=1))
        gairl.train.demos(builtin, cartpole, 1)


def test_unsupported_spaces_are_a_type_error_naming_what_is_supported(tmp_path):
    with pytest.raises(TypeError, match="a Box observation space and a Discrete action space"):
        gairl.train.expert(lambda: gymnasium.make("FrozenLake-v1"), tmp_path / "x", config=SMALL)
    # A Box action space: the built-in continuous tasks are named as the way to train them.
    for train in (lambda e: gairl.train.expert(e, tmp_path / "x"), lambda e: gairl.train.bc(e, [], tmp_path / "x")):
        with pytest.raises(TypeError, match=r'continuous \(Box\) action space.*pass env="Pendulum-v1"'):
            train(lambda: gymnasium.make("Pendulum-v1"))
    with pytest.raises(TypeError, match="a gymnasium.Env or a callable"):
        gairl.train.expert(42, tmp_path / "x")
    with pytest.raises(TypeError, match="not a gymnasium.Env"):
        gairl.train.expert(lambda: 42, tmp_path / "x")
    with pytest.raises(ValueError, match="user environment name 'a b'"):
        gairl.train.expert(cartpole, tmp_path / "x", config=SMALL, name="a b")
    assert not (tmp_path / "x").exists()


class Breaks(gymnasium.Wrapper):
    """CartPole that raises inside `step` once `after` steps were taken in total."""

    steps = 0

    def __init__(self, env, after):
        super().__init__(env)
        self.after = after

    def step(self, action):
        Breaks.steps += 1
        if Breaks.steps > self.after:
            raise RuntimeError("the simulator crashed")
        return self.env.step(action)


def test_an_exception_in_step_reaches_the_caller_and_the_checkpoint_resumes(tmp_path):
    config = {"iterations": 3, "batch_steps": 400, "eval_episodes": 2}
    whole, _ = gairl.train.expert(cartpole, tmp_path / "whole", seed=2, config=config)
    Breaks.steps = 0
    # 3 probe episodes and at least 400 steps of iteration 0 pass; iteration 1 or 2 breaks.
    with pytest.raises(RuntimeError, match="the simulator crashed"):
        gairl.train.expert(lambda: Breaks(cartpole(), after=900), tmp_path / "cut", seed=2, config=config)
    assert (tmp_path / "cut" / "checkpoint.json").exists()
    assert not (tmp_path / "cut" / "policy.gairl").exists()
    resumed, log = gairl.train.expert(cartpole, tmp_path / "cut", seed=2, config=config, resume=True)
    assert len(log) == 3
    assert resumed.to_bytes() == whole.to_bytes()


def test_a_gymnasium_env_model_loads_and_rewards_its_env_through_learned_reward(solved, tmp_path):
    expert, _ = solved
    demos = gairl.train.demos(expert, cartpole, 5, seed=1)
    model, _ = gairl.train.train("gairl", cartpole, demos, tmp_path / "g", config=dict(SMALL, n_demos=5))
    again = gairl.loads(model.to_bytes())
    assert (again.env_id, again.policy.env_id, again.reward.env_id) == ("gym.CartPole-v1",) * 3
    env = gairl.wrappers.LearnedReward(cartpole(), model)
    env.reset(seed=0)
    _, r, _, _, info = env.step(0)
    assert np.isfinite(r) and info["true_reward"] == 1.0
    with pytest.raises(ValueError, match="cannot reward MountainCar-v0"):
        gairl.wrappers.LearnedReward(gymnasium.make("MountainCar-v0"), model)
