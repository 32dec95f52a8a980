"""Demonstrations and BC from Python: recorded as trajectories and files, accepted as NumPy
arrays or Trajectory-like objects (imitation's `obs` has one more row than `acts`), and the
log as a structured array."""

import json

import numpy as np
import pytest

import gairl

SMALL = {"iterations": 3, "batch_steps": 400, "eval_episodes": 2}


@pytest.fixture(scope="module")
def expert(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "expert"
    return gairl.train.expert("CartPole-v0", out, seed=1, config=SMALL)


class ImitationLike:
    """What imitation's Trajectory has (obs: T + 1 rows, acts: T, terminal), nothing else."""

    def __init__(self, obs, acts, terminal):
        self.obs, self.acts, self.terminal = obs, acts, terminal


def test_demos_are_trajectories_deterministic_and_written_like_the_cli(expert, tmp_path):
    model, _ = expert
    demos = gairl.train.demos(model, "CartPole-v0", 4, seed=3, out=tmp_path / "d.npz")
    assert len(demos) == 4
    for d in demos:
        assert d.obs.dtype == np.float32 and d.obs.shape == (len(d) + 1, 4)
        assert d.acts.dtype == np.int64 and d.acts.shape == (len(d),)
        # CartPole pays 1 per step.
        assert d.ret == len(d)
    (tmp_path / "m.gairl").write_bytes(model.to_bytes())
    again = gairl.train.demos(tmp_path / "m.gairl", "CartPole-v0", 4, seed=3, out=tmp_path / "d.json")
    assert all(np.array_equal(a.obs, b.obs) and np.array_equal(a.acts, b.acts) for a, b in zip(demos, again))
    other = gairl.train.demos(model, "CartPole-v0", 4, seed=4)
    assert not all(np.array_equal(a.obs, b.obs) for a, b in zip(demos, other))
    z = np.load(tmp_path / "d.npz")
    assert list(z["ep_lengths"]) == [len(d) for d in demos]
    assert np.array_equal(z["obs"], np.concatenate([d.obs for d in demos]))
    j = json.loads((tmp_path / "d.json").read_text())
    assert j["format"] == "gairl-demos" and len(j["episodes"]) == 4


def test_every_form_of_demonstrations_trains_the_same_model(expert, tmp_path):
    model, _ = expert
    demos = gairl.train.demos(model, "CartPole-v0", 4, seed=3, out=tmp_path / "d.npz")
    config = dict(SMALL, iterations=2, n_demos=3)
    forms = {
        "trajectories": demos,
        "imitation": [ImitationLike(d.obs, d.acts, d.terminal) for d in demos],
        "tuples": [(d.obs, d.acts, d.terminal) for d in demos],
        "npz_file": tmp_path / "d.npz",
        "npz_arrays": np.load(tmp_path / "d.npz"),
        "dict": {
            "obs": np.concatenate([d.obs for d in demos]),
            "acts": np.concatenate([d.acts for d in demos]),
            "ep_lengths": np.array([len(d) for d in demos]),
            "terminated": np.array([d.terminal for d in demos]),
        },
    }
    models = {k: gairl.train.train("gairl", "CartPole-v0", v, tmp_path / k, config=config)[0] for k, v in forms.items()}
    first = models["trajectories"].to_bytes()
    assert all(m.to_bytes() == first for m in models.values()), [k for k, m in models.items() if m.to_bytes() != first]


def test_imitation_like_obs_must_have_exactly_one_more_row_than_acts(expert, tmp_path):
    d = gairl.train.demos(expert[0], "CartPole-v0", 1, seed=0)[0]
    for obs in (d.obs[:-1], np.concatenate([d.obs, d.obs[-1:]])):
        with pytest.raises(ValueError, match=r"demos\[0\]: expected obs of shape \(T \+ 1, obs_dim\) and acts of shape \(T,\)"):
            gairl.train.bc("CartPole-v0", [ImitationLike(obs, d.acts, d.terminal)], tmp_path / "bad")
    with pytest.raises(ValueError, match="ep_lengths"):
        gairl.train.train("gairl", "CartPole-v0", {"obs": d.obs, "acts": d.acts}, tmp_path / "bad2")
    with pytest.raises(ValueError, match=r"expected obs of shape \(sum\(T \+ 1\), obs_dim\)"):
        arrays = {"obs": d.obs[:-1], "acts": d.acts, "ep_lengths": np.array([len(d)])}
        gairl.train.train("gairl", "CartPole-v0", arrays, tmp_path / "bad3")
    assert not (tmp_path / "bad").exists() or not (tmp_path / "bad" / "policy.gairl").exists()


def test_bc_returns_model_curve_and_summary_and_is_deterministic(expert, tmp_path):
    demos = gairl.train.demos(expert[0], "CartPole-v0", 5, seed=1)
    config = {"steps": 300}
    model, curve, summary = gairl.train.bc("CartPole-v0", demos, tmp_path / "bc", seed=2, config=config, eval_episodes=3)
    assert model.algorithm == "bc" and model.policy is not None and model.reward is None
    assert [r["step"] for r in curve] == [100, 200, 300]
    assert len(summary["eval"]["returns"]) == 3 and 0 <= summary["train_accuracy"] <= 1
    again, arr, _ = gairl.train.bc("CartPole-v0", demos, tmp_path / "bc2", seed=2, config=config, eval_episodes=3,
                                   structured=True)
    assert again.to_bytes() == model.to_bytes()
    assert arr.dtype.names == ("step", "loss") and list(arr["loss"]) == [r["loss"] for r in curve]
    with pytest.raises(ValueError, match="exists; choose another out folder"):
        gairl.train.bc("CartPole-v0", demos, tmp_path / "bc", seed=2, config=config)
    with pytest.raises(ValueError, match="unknown field `step`"):
        gairl.train.bc("CartPole-v0", demos, tmp_path / "bc3", config={"step": 3})


def test_the_log_as_a_structured_array_holds_the_rows(expert, tmp_path):
    _, log = expert
    model, arr = gairl.train.expert("CartPole-v0", tmp_path / "e", seed=1, config=SMALL, structured=True)
    assert arr.shape == (3,) and list(arr["iteration"]) == [0, 1, 2]
    assert arr["iteration"].dtype == np.int64 and arr["accepted"].dtype == np.bool_
    assert list(arr["return_mean"]) == [r["return_mean"] for r in log]
    assert any(n.startswith("time.") for n in arr.dtype.names)
    mixed = gairl.train.log_array([{"a": 1, "b": 0.5}, {"a": 2, "c": "x"}])
    assert mixed["a"].dtype == np.int64 and np.isnan(mixed["b"][1]) and list(mixed["c"]) == ["", "x"]
