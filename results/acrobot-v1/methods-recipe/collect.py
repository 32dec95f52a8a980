#!/usr/bin/env python3
"""The fresh-seed runs of run.sh evaluated as the Acrobot experiment's 100-episode check
does (sampled actions, the run's seed, 100 episodes; the expert's committed 100-episode
mean): per variant, method and seed the 20- and 100-episode means and their ratio to the
expert, and the within-10% counts. Writes table.md and eval100.csv next to this file.
  python3 collect.py GAIRL EXPERTS OUT"""
import csv, json, os, subprocess, sys

gairl, experts, out = sys.argv[1:4]
here = os.path.dirname(os.path.abspath(__file__))
SEEDS = range(6, 11)
METHODS = [("gairl", "GAIRL"), ("mixgan", "MixGan"), ("optiongan", "OptionGan")]
VARIANTS = [("base", "paper's policy side: linear baseline, GAE 1.0"),
            ("cand", "expert recipe's policy side: MLP baseline, GAE 0.95, entropy 0.01"),
            ("long", "cand with 200 iterations (the expert's budget) instead of 100")]


def evaluate(model, episodes, seed):
    res = subprocess.run([gairl, "eval", "--model", model, "--episodes", str(episodes),
                          "--seed", str(seed), "--threads", "1", "--json"],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(res)["mean"]


def summary_mean(d):
    return json.load(open(os.path.join(d, "summary.json")))["eval"]["mean"]


expert = {s: summary_mean(f"{experts}/s{s}") for s in SEEDS}
rows, lines = [], []
for v, what in VARIANTS:
    lines += [f"## {v}: {what}", "",
              "| seed | expert (100) | " + " | ".join(f"{n}: 20 / 100 episodes (/ expert)" for _, n in METHODS) + " |",
              "|---|---:|" + "---:|" * len(METHODS)]
    within = {a: [0, 0] for a, _ in METHODS}
    for s in SEEDS:
        cells = []
        for a, _ in METHODS:
            r = f"{out}/{v}/{a}-s{s}"
            m20 = evaluate(f"{r}/model.gairl", 20, s)
            assert m20 == summary_mean(r), (r, m20, summary_mean(r))
            m100 = evaluate(f"{r}/model.gairl", 100, s)
            ok = [abs(m - expert[s]) <= 0.1 * abs(expert[s]) for m in (m20, m100)]
            within[a][0] += ok[0]
            within[a][1] += ok[1]
            miss = lambda k: "" if ok[k] else " **miss**"
            cells.append(f"{m20:.2f}{miss(0)} / {m100:.2f} ({m100 / expert[s]:.3f}){miss(1)}")
            rows.append((v, a, s, expert[s], m20, m100))
        lines.append(f"| {s} | {expert[s]:.2f} | " + " | ".join(cells) + " |")
    lines.append("| within 10% of the expert (20 / 100 episodes) | | " +
                 " | ".join(f"{within[a][0]} / {within[a][1]} of 5" for a, _ in METHODS) + " |")
    lines.append("")
with open(os.path.join(here, "table.md"), "w") as f:
    f.write("\n".join(lines))
with open(os.path.join(here, "eval100.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["variant", "method", "seed", "expert_mean_100", "mean_20", "mean_100"])
    w.writerows(rows)
print("\n".join(lines))
