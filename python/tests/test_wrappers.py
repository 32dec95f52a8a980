"""LearnedReward: the model's reward per step, the window reset at episode start."""

import warnings

import gymnasium as gym
import numpy as np
import pytest

import gairl
from gairl.wrappers import LearnedReward
from golden import FIXTURES, bits


def make(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id)


@pytest.mark.parametrize("model_name", ["gairl-n4", "mixgan", "optiongan"])
@pytest.mark.parametrize("env_id", ["gairl/CartPole-v1", "CartPole-v1", "CartPole-v0"])
def test_rewards_are_the_models_scores_of_the_path(model_name, env_id):
    model = gairl.load(FIXTURES / f"{model_name}.gairl")
    env = LearnedReward(make(env_id), model)
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        path, rewards, options = [obs], [], []
        done = False
        while not done:
            obs, r, terminated, truncated, info = env.step(model.policy.act(obs))
            assert info["true_reward"] == 1.0
            path.append(obs)
            rewards.append(r)
            options.append(info["reward_option"])
            done = terminated or truncated
        # The reward of the step into s_t is the model's value after observing s_0 .. s_t.
        scored, _, top = model.reward.score(np.stack(path))
        assert np.array_equal(bits(np.array(rewards, np.float32)), bits(scored[1:]))
        assert options == top[1:].tolist()
        assert len(rewards) > 50


def test_wrong_models_and_envs_are_refused():
    cartpole = gairl.load(FIXTURES / "gairl-n4.gairl")
    with pytest.raises(ValueError, match="trained on CartPole-v0, cannot reward MountainCar-v0"):
        LearnedReward(make("MountainCar-v0"), cartpole)
    with pytest.raises(ValueError, match="has no reward model"):
        LearnedReward(make("CartPole-v1"), gairl.load(FIXTURES / "cartpole-v0-expert.gairl"))
    with pytest.raises(TypeError, match=r"supports a float32 Box observation space of shape \(4,\)"):
        LearnedReward(make("FrozenLake-v1"), cartpole)
    with pytest.raises(TypeError, match="expected a gairl.Model"):
        LearnedReward(make("CartPole-v1"), "gairl-n4.gairl")
