#!/usr/bin/env python3
"""The Acrobot-v1 experiment's models evaluated again with its experts' protocol: 100
episodes, sampled actions, the run's seed, so that a run and its expert start from the same
100 states. First it checks that `gairl eval` gives each expert's committed 100-episode
mean and each run's committed 20-episode mean (same seed, same streams), then writes
eval100.csv and table.md next to this file.
  python3 eval100.py GAIRL EXP      (EXP: `gairl experiment acrobot`'s --out)"""
import csv, json, os, subprocess, sys

gairl, exp = sys.argv[1:3]
here = os.path.dirname(os.path.abspath(__file__))
METHODS = [("gairl", "GAIRL"), ("mixgan", "MixGan"), ("optiongan", "OptionGan")]


def evaluate(model, episodes, seed):
    out = subprocess.run([gairl, "eval", "--model", model, "--episodes", str(episodes),
                          "--seed", str(seed), "--threads", "1", "--json"],
                         check=True, capture_output=True, text=True).stdout
    d = json.loads(out)
    return d["mean"], d["std"]


def committed(run_dir):
    return json.load(open(os.path.join(run_dir, "summary.json")))["eval"]["mean"]


rows, table = [], {}
for s in range(1, 6):
    x = f"{exp}/experts/acrobot-v1-s{s}"
    mean, std = evaluate(f"{x}/policy.gairl", 100, s)
    assert mean == committed(x), (x, mean, committed(x))
    rows.append(("expert", s, 100, mean, std))
    table[("expert", s)] = mean
    for a, _ in METHODS:
        r = f"{exp}/acrobot/{a}-s{s}"
        m20, s20 = evaluate(f"{r}/model.gairl", 20, s)
        assert m20 == committed(r), (r, m20, committed(r))
        m100, s100 = evaluate(f"{r}/model.gairl", 100, s)
        rows += [(a, s, 20, m20, s20), (a, s, 100, m100, s100)]
        table[(a, s, 20)], table[(a, s, 100)] = m20, m100

with open(f"{here}/eval100.csv", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["run", "seed", "episodes", "mean", "std"])
    w.writerows(rows)


def within(x, e):
    """The Acrobot report's rule (report/acrobot.rs): |run - expert| <= 0.1 |expert|."""
    return abs(x - e) <= 0.1 * abs(e)


lines = ["| seed | expert (100) | " + " | ".join(f"{t}: 20 / 100 episodes (/ expert)" for _, t in METHODS) + " |",
         "|---|---:|" + "---:|" * len(METHODS)]
for s in range(1, 6):
    e = table[("expert", s)]
    cells = []
    for a, _ in METHODS:
        m20, m100 = table[(a, s, 20)], table[(a, s, 100)]
        miss = lambda m: "" if within(m, e) else " **miss**"
        cells.append(f"{m20:.2f}{miss(m20)} / {m100:.2f} ({m100 / e:.3f}){miss(m100)}")
    lines.append(f"| {s} | {e:.2f} | " + " | ".join(cells) + " |")
counts = []
for a, _ in METHODS:
    n20 = sum(within(table[(a, s, 20)], table[("expert", s)]) for s in range(1, 6))
    n100 = sum(within(table[(a, s, 100)], table[("expert", s)]) for s in range(1, 6))
    counts.append(f"{n20} / {n100} of 5")
lines.append("| within 10% of the expert (20 / 100 episodes) | | " + " | ".join(counts) + " |")
open(f"{here}/table.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
