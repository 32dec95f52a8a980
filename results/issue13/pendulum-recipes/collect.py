"""Table of run / expert (mean-action returns, 100 episodes) per variant, method and seed.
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
for v, label in [("v0", "100 x 2000 (default)"), ("v1", "200 x 2000"), ("v2", "100 x 5000"), ("v3", "100 x 2000, reward log D")]:
    for a in ["gairl", "mixgan", "optiongan"]:
        ratios = [mean(runs / v / f"{a}-s{s}/summary.json") / expert[s] for s in seeds]
        cpu = [sum(map(float, (runs / v / f"{a}-s{s}.time").read_text().split()[:2])) for s in seeds]
        cells = [f"{r:.2f}" + ("" if r <= 1.1 else " **miss**") for r in ratios]
        hits = sum(r <= 1.1 for r in ratios)
        print(f"| {label} | {a} | " + " | ".join(cells) + f" | {hits} of 5 | {sum(cpu)/len(cpu):.0f} |")
