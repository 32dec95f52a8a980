"""Training from Python: the CLI's runs, deterministic, from arrays or Trajectory-like
objects, refusing bad input, and stopped cleanly (then resumed) by Ctrl-C."""

import os
import signal

import numpy as np
import pytest

import gairl

SMALL = {"iterations": 3, "batch_steps": 400, "eval_episodes": 2}


@pytest.fixture(scope="module")
def expert(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "expert"
    return gairl.train.expert("CartPole-v0", out, seed=1, config=SMALL)


def rollouts(model, n):
    """n episodes of the model's sampled actions in the trainer's (libm) CartPole-v0."""
    env = gairl.GairlEnv("CartPole-v0", trig="libm")
    episodes = []
    for s in range(n):
        o, _ = env.reset(seed=s)
        obs, acts, done, rng = [o], [], False, np.random.default_rng(s)
        while not done:
            a = model.policy.act(o, rng=rng)
            o, _, terminated, truncated, _ = env.step(a)
            obs.append(o)
            acts.append(a)
            done = terminated or truncated
        episodes.append((np.array(obs), np.array(acts), terminated))
    return episodes


class Trajectory:
    """What imitation's Trajectory has, without importing imitation."""

    def __init__(self, obs, acts, terminal):
        self.obs, self.acts, self.terminal = obs, acts, terminal


def test_expert_returns_model_and_log_and_is_deterministic(expert, tmp_path):
    model, log = expert
    assert model.policy is not None and model.reward is None
    assert [row["iteration"] for row in log] == [0, 1, 2]
    assert all(row["steps"] >= 400 for row in log)
    again, _ = gairl.train.expert("CartPole-v0", tmp_path / "again", seed=1, config=SMALL)
    assert again.to_bytes() == model.to_bytes()
    other, _ = gairl.train.expert("CartPole-v0", tmp_path / "other", seed=2, config=SMALL)
    assert other.to_bytes() != model.to_bytes()


@pytest.mark.parametrize("algo", ["gairl", "mixgan", "optiongan"])
def test_train_from_pairs_and_trajectories_gives_the_same_model(expert, tmp_path, algo):
    episodes = rollouts(expert[0], 4)
    config = dict(SMALL, iterations=2, n_demos=3)
    m1, log = gairl.train.train(algo, "CartPole-v0", episodes, tmp_path / "pairs", config=config)
    trajectories = [Trajectory(*e) for e in episodes]
    m2, _ = gairl.train.train(algo, "CartPole-v0", trajectories, tmp_path / "traj", config=config)
    assert m1.to_bytes() == m2.to_bytes()
    assert m1.algorithm == algo and m1.reward is not None and m1.policy is not None
    assert len(log) == 2 and "disc_loss" in log[0]


def test_bad_input_is_refused(expert, tmp_path):
    episodes = rollouts(expert[0], 3)
    with pytest.raises(ValueError, match="unknown field `iteration`"):
        gairl.train.expert("CartPole-v0", tmp_path / "a", config={"iteration": 3})
    with pytest.raises(ValueError, match="unknown training environment \"Walker-v9\""):
        gairl.train.expert("Walker-v9", tmp_path / "b")
    # CartPole episodes for Pendulum-v1: without returns, then with them.
    with pytest.raises(ValueError, match="demos: episode 0 has no return"):
        gairl.train.train("gairl", "Pendulum-v1", episodes, tmp_path / "b")
    with_returns = [gairl.train.Trajectory(o, a, t, 10.0) for o, a, t in episodes]
    with pytest.raises(ValueError, match="is this a demo of another environment"):
        gairl.train.train("gairl", "Pendulum-v1", with_returns, tmp_path / "b")
    assert not (tmp_path / "b").exists()
    with pytest.raises(ValueError, match="algo: gairl, mixgan or optiongan"):
        gairl.train.train("gail", "CartPole-v0", episodes, tmp_path / "c")
    obs, acts, term = episodes[0]
    with pytest.raises(ValueError, match=r"demos\[0\]: expected obs of shape \(T \+ 1, obs_dim\)"):
        gairl.train.train("gairl", "CartPole-v0", [(obs[:-2], acts, term)], tmp_path / "d")
    bad = obs.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="demos:.*(finite|NaN)"):
        gairl.train.train("gairl", "CartPole-v0", [(bad, acts, term)], tmp_path / "e")
    with pytest.raises(ValueError, match="demos"):
        gairl.train.train("gairl", "MountainCar-v0", episodes, tmp_path / "f")
    with pytest.raises(TypeError, match=r"demos\[0\]: expected an object with .obs and .acts"):
        gairl.train.train("gairl", "CartPole-v0", [obs], tmp_path / "g")
    with pytest.raises(ValueError, match="missing.json"):
        gairl.train.train("gairl", "CartPole-v0", tmp_path / "missing.json", tmp_path / "h")
    # A folder that holds a finished run is refused, not overwritten.
    gairl.train.expert("CartPole-v0", tmp_path / "done", config=dict(SMALL, iterations=1))
    before = (tmp_path / "done" / "policy.gairl").read_bytes()
    with pytest.raises(ValueError, match="done already holds a run; pass resume=True"):
        gairl.train.expert("CartPole-v0", tmp_path / "done", seed=5, config=dict(SMALL, iterations=1))
    assert (tmp_path / "done" / "policy.gairl").read_bytes() == before
    # Resumed with other settings or fewer iterations: refused in Python's words.
    with pytest.raises(ValueError, match="change only the config's iterations"):
        gairl.train.expert("CartPole-v0", tmp_path / "done", seed=5, config=dict(SMALL, iterations=1), resume=True)
    gairl.train.expert("CartPole-v0", tmp_path / "two", config=dict(SMALL, iterations=2))
    with pytest.raises(ValueError, match="has done 2 iterations; to continue it, the config's iterations must"):
        gairl.train.expert("CartPole-v0", tmp_path / "two", config=dict(SMALL, iterations=1), resume=True)
    assert (tmp_path / "done" / "policy.gairl").read_bytes() == before
    for name in "abcdefgh":
        assert not (tmp_path / name / "model.gairl").exists()


@pytest.fixture
def python_handles_ctrl_c():
    """Python's own SIGINT handler, whatever the harness inherited: a background job of a
    non-interactive shell starts Python with SIGINT ignored, and then no Ctrl-C arrives."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_stops_cleanly_and_the_run_resumes_bit_for_bit(tmp_path, python_handles_ctrl_c):
    config = {"iterations": 100, "batch_steps": 400, "eval_episodes": 2}
    whole, _ = gairl.train.expert("CartPole-v0", tmp_path / "whole", seed=3, config=config)
    sent = []

    def ctrl_c(row):
        # A real SIGINT, sent once training has logged its first row, so that it lands
        # during the run (a timer could fire before or after it).
        if not sent:
            sent.append(row["iteration"])
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        gairl.train.expert("CartPole-v0", tmp_path / "cut", seed=3, config=config, progress=ctrl_c)
    assert sent
    assert not (tmp_path / "cut" / "policy.gairl").exists()
    resumed, log = gairl.train.expert("CartPole-v0", tmp_path / "cut", seed=3, config=config, resume=True)
    assert len(log) == 100
    assert resumed.to_bytes() == whole.to_bytes()
    # Python still handles Ctrl-C after training.
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_progress_gets_log_rows_and_can_stop_the_run(tmp_path):
    rows = []
    config = {"iterations": 6, "batch_steps": 400, "eval_episodes": 2}
    _, log = gairl.train.expert("CartPole-v0", tmp_path / "a", seed=4, config=config, progress=rows.append)
    iterations = [r["iteration"] for r in rows]
    assert iterations and iterations == sorted(set(iterations)) and iterations[-1] == 5
    # The same rows, but for the wall-time breakdown: the checkpoint a row is read from
    # cannot hold the time of its own writing, which log.jsonl then records.
    def untimed(row):
        return {k: v for k, v in row.items() if k != "time"}

    assert all(untimed(r) == untimed(log[r["iteration"]]) for r in rows)

    def stop_at_2(row):
        if row["iteration"] >= 2:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        gairl.train.expert("CartPole-v0", tmp_path / "b", seed=4, config=dict(config, iterations=200), progress=stop_at_2)
    assert not (tmp_path / "b" / "policy.gairl").exists()
    assert (tmp_path / "b" / "checkpoint.json").exists()
