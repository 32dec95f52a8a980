"""gairl from Python: models, Gymnasium environments and a learned-reward wrapper.

Everything numeric runs in gairl's Rust core (``gairl._gairl``): a model evaluated here
gives the same bits as the ``no_std`` runtime on a microcontroller.

* :func:`load` / :func:`loads`: a model file (``.gairl``) with ``.policy`` (a
  :class:`Policy`, or a :class:`GaussianPolicy` for continuous actions) and ``.reward``.
* ``gymnasium.make("gairl/CartPole-v1")`` (also ``CartPole-v0``, ``MountainCar-v0``,
  ``Acrobot-v1``, and with continuous actions ``Pendulum-v1`` and
  ``MountainCarContinuous-v0``) and ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``:
  registered on import (:mod:`gairl.envs`).
* :class:`gairl.wrappers.LearnedReward`: a Gymnasium env rewarded by a gairl model.
* :mod:`gairl.train`: ``expert``, ``demos``, ``bc`` and ``train`` (GAIRL/MixGan/OptionGan)
  from Python, on the built-in tasks or any ``gymnasium.Env`` (Box observation, Discrete
  actions).
"""

from gairl._gairl import (
    ENV_IDS,
    CoreEnv,
    CoreVecEnv,
    GaussianPolicy,
    Model,
    Policy,
    Reward,
    RewardValue,
    load,
    loads,
)
from gairl import envs, train, wrappers
from gairl.envs import GairlEnv, GairlVectorEnv

__all__ = [
    "ENV_IDS",
    "CoreEnv",
    "CoreVecEnv",
    "GairlEnv",
    "GairlVectorEnv",
    "GaussianPolicy",
    "Model",
    "Policy",
    "Reward",
    "RewardValue",
    "envs",
    "load",
    "loads",
    "train",
    "wrappers",
]
__version__ = "0.1.0"

envs.register_all()
