"""Tables of run / expert (mean-action returns, 100 episodes) per variant, method and seed:
    fresh seeds 6-10 for every setting, then window 2 against the default on seeds 1-5.
    python3 collect.py RUNS  (RUNS: run.sh's OUT, or runs/ here)"""
import json, sys
from pathlib import Path

runs = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).parent / "runs")
seeds = [6, 7, 8, 9, 10]
mean = lambda p: json.loads(p.read_text())["eval_mean_action"]["mean"]
expert = {s: mean(runs / f"experts/expert-s{s}/summary.json") for s in seeds}
print("| budget | method | " + " | ".join(f"seed {s}" for s in seeds) + " | within 10% | CPU s per run (mean) |")
print("|---|---|" + "---:|" * (len(seeds) + 2))
print("| expert (mean action) | TRPO | " + " | ".join(f"{expert[s]:.1f}" for s in seeds) + " | | |")
for v, label in [("v0", "100 x 2000 (default)"), ("v1", "200 x 2000"), ("v2", "100 x 5000"), ("v3", "100 x 2000, reward log D"),
                 ("v4", "default, discount 0.99"), ("v5", "default, window 2"), ("v6", "default, discriminator every 2 iterations")]:
    for a in ["gairl", "mixgan", "optiongan"]:
        ratios = [mean(runs / v / f"{a}-s{s}/summary.json") / expert[s] for s in seeds]
        cpu = [sum(map(float, (runs / v / f"{a}-s{s}.time").read_text().split()[:2])) for s in seeds]
        cells = [f"{r:.2f}" + ("" if r <= 1.1 else " **miss**") for r in ratios]
        hits = sum(r <= 1.1 for r in ratios)
        print(f"| {label} | {a} | " + " | ".join(cells) + f" | {hits} of 5 | {sum(cpu)/len(cpu):.0f} |")

# Window 2 on the reported seeds 1-5, against the committed default (window 4) runs of
# `gairl experiment continuous` (its continuous.csv: the same experts, demonstrations and
# seeds; only the window differs).
import csv
committed = Path(__file__).parent.parent / "continuous/experiment/continuous.csv"
rows = [r for r in csv.DictReader(committed.open()) if r["env"] == "pendulum-v1"]
exp15 = {int(r["seed"]): float(r["expert_mean_action_mean"]) for r in rows}
w4 = {(r["policy"], int(r["seed"])): float(r["ratio"]) for r in rows}
seeds15 = [1, 2, 3, 4, 5]
print()
print("| window | method | " + " | ".join(f"seed {s}" for s in seeds15) + " | within 10% | CPU s per run (mean) |")
print("|---|---|" + "---:|" * (len(seeds15) + 2))
print("| expert (mean action) | TRPO | " + " | ".join(f"{exp15[s]:.1f}" for s in seeds15) + " | | |")
for a in ["gairl", "mixgan", "optiongan"]:
    for label, ratios, cpu in [
        ("4 (default, committed)", [w4[(a, s)] for s in seeds15], None),
        ("2", [mean(runs / "w2-seeds1-5" / f"{a}-s{s}/summary.json") / exp15[s] for s in seeds15],
         [sum(map(float, (runs / "w2-seeds1-5" / f"{a}-s{s}.time").read_text().split()[:2])) for s in seeds15]),
    ]:
        cells = [f"{r:.2f}" + ("" if r <= 1.1 else " **miss**") for r in ratios]
        hits = sum(r <= 1.1 for r in ratios)
        c = "" if cpu is None else f"{sum(cpu)/len(cpu):.0f}"
        print(f"| {label} | {a} | " + " | ".join(cells) + f" | {hits} of 5 | {c} |")
