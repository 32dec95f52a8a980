#!/usr/bin/env python3
"""GAIRL through gairl's Python API on the Python CartPole-v1 against imitation's GAIL, one
machine, one run, seeds interleaved (GAIL, GAIRL, GAIL, GAIRL, ...) so background load hits
both.

Both learn from 20 demonstrations of an expert on `gymnasium.make("CartPole-v1")`:
* gairl: a TRPO expert trained with `gairl.train.expert(env=<the Python CartPole>)` until a
  batch mean of 475, its 20 sampled demonstrations (`gairl.train.demos`), then
  `gairl.train.train("gairl", env=<the Python CartPole>, ...)` (every rollout calls the
  Python environment) with `target=475`: the figure is the log's wall time of training at
  the first iteration whose batch mean true return reaches 475.
* imitation 1.0.1 GAIL: the peers' `gail_bc.py` (its docs' configuration, PPO
  generator, 8 envs) from 20 deterministic episodes of an sb3-contrib TRPO expert
  (`train_trpo.py`, 100k steps, saved); the figure is its training wall time (evaluations
  excluded) at the first round whose deterministic 20-episode evaluation reaches 475.

The two stop criteria differ as the README says (a batch mean of sampled actions against a
greedy evaluation); both are each library's own. One thread each (`NT=1`, `--threads` is
not needed: gairl's rollouts hold the GIL, and RAYON_NUM_THREADS=1 is set).

Usage: python bench_gail.py --imitation-python "$IMITATION_VENV/bin/python" \
           --peers "$PEERS" --work runs/bench_gail [--seeds 0 1] [--json out.json]
(run with a Python that imports gairl and gymnasium.)
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

GAIRL_CHILD = r"""
import json, sys, time
import gymnasium, gairl
work, seed = sys.argv[1], int(sys.argv[2])
config = {"iterations": 60, "n_demos": 20, "target": 475.0, "eval_episodes": 20}
t = time.perf_counter()
_, log = gairl.train.train("gairl", lambda: gymnasium.make("CartPole-v1"), work + "/demos.json",
                           f"{work}/gairl_s{seed}", seed=seed + 1, config=config)
total = time.perf_counter() - t
hit = next((r for r in log if r["return_mean"] >= 475.0), None)
print(json.dumps({"seed": seed, "hit_iteration": hit and hit["iteration"],
                  "train_wall_s": hit and hit["wall_time_s"], "steps": sum(r["steps"] for r in log[: (hit["iteration"] + 1) if hit else len(log)]),
                  "call_wall_s": total, "iterations_run": len(log)}))
"""

PREP_CHILD = r"""
import json, sys, time
import gymnasium, gairl
work = sys.argv[1]
make = lambda: gymnasium.make("CartPole-v1")
t = time.perf_counter()
model, log = gairl.train.expert(make, work + "/expert", seed=1,
                                config={"iterations": 60, "target": 475.0, "eval_episodes": 20})
demos = gairl.train.demos(model, make, 20, seed=0, out=work + "/demos.json")
print(json.dumps({"expert_wall_s": time.perf_counter() - t, "expert_iterations": len(log),
                  "expert_batch_mean": log[-1]["return_mean"],
                  "demo_return_mean": sum(d.ret for d in demos) / len(demos)}))
"""


def run(cmd: list[str], env: dict | None = None) -> tuple[str, float]:
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        sys.exit(f"{cmd[:3]} failed:\n{p.stderr[-3000:]}")
    return p.stdout, time.perf_counter() - t


def last_json(text: str) -> dict:
    return json.loads([line for line in text.splitlines() if line.startswith("{")][-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--imitation-python", required=True)
    ap.add_argument("--peers", type=Path, required=True)
    ap.add_argument("--work", type=Path, required=True)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    a.work.mkdir(parents=True, exist_ok=True)
    work = str(a.work.resolve())
    env = dict(os.environ, NT="1", RAYON_NUM_THREADS="1")
    res: dict = {"python": sys.version.split()[0], "cpus": os.cpu_count(), "loadavg_start": os.getloadavg()}
    out, _ = run([sys.executable, "-c", PREP_CHILD, work], env)
    res["gairl_prep"] = last_json(out)
    expert = a.work / "sb3_trpo_expert"
    out, wall = run([a.imitation_python, str(a.peers / "train_trpo.py"), "--env", "CartPole-v1", "--seed", "0",
                     "--max-steps", "100000", "--target", "475", "--stop", "0", "--every", "5", "--rmax", "500",
                     "--save", str(expert), "--out", str(a.work / "sb3_trpo")], env)
    res["sb3_expert_wall_s"] = wall
    res["runs"] = []
    for seed in a.seeds:
        load = os.getloadavg()
        out, wall = run([a.imitation_python, str(a.peers / "gail_bc.py"), "--expert", str(expert), "--seed", str(seed),
                         "--max-steps", "2000000", "--cap", "480", "--out", str(a.work / f"gail_s{seed}")], env)
        gail = json.loads((a.work / f"gail_s{seed}.json").read_text())["gail"]
        hit = gail["hit"]
        res["runs"].append({"lib": "imitation GAIL", "seed": seed, "loadavg": load, "process_wall_s": wall,
                            "train_wall_s": hit and hit["train_wall"], "gen_steps": hit and hit["gen_steps"],
                            "round": hit and hit["round"]})
        print(json.dumps(res["runs"][-1]), flush=True)
        load = os.getloadavg()
        out, wall = run([sys.executable, "-c", GAIRL_CHILD, work, str(seed)], env)
        res["runs"].append({"lib": "gairl GAIRL (Python API, Python env)", "loadavg": load, "process_wall_s": wall,
                            **last_json(out)})
        print(json.dumps(res["runs"][-1]), flush=True)
    res["loadavg_end"] = os.getloadavg()
    text = json.dumps(res, indent=1)
    print(text)
    if a.json:
        a.json.write_text(text + "\n")


if __name__ == "__main__":
    main()
