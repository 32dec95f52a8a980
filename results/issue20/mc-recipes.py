#!/usr/bin/env python3
"""Table of mc-recipes.sh's runs: per recipe the seeds that reached -110, the medians of the
time and steps to the first batch at -110 and of the whole run, and the failed episodes
(return -200: the flag never reached) of each seed's 200 sampled episodes.
  python3 mc-recipes.py OUT"""
import csv, json, statistics as st, sys

out = sys.argv[1]
print("| recipe | reached -110 | median s to first batch >= -110 | median steps to it | median run s | mean of 200 sampled episodes (median over seeds) | failed episodes of 2000 (per seed) |")
print("|---|---|---|---|---|---|---|")
for r, name in [("paper", "today's (200 x 10000, every iteration)"), ("fast", "fast (`fvp_subsample = 5`, target -110)")]:
    rows = []
    for s in range(1, 11):
        d = f"{out}/{r}_s{s}"
        summ = json.load(open(f"{d}/summary.json"))
        ev = json.load(open(f"{d}/eval200.json"))
        log = [{k: float(v) for k, v in row.items() if k in ("iteration", "steps", "return_mean", "wall_time_s")}
               for row in csv.DictReader(open(f"{d}/log.csv"))]
        hit = next((x for x in log if x["return_mean"] >= -110), None)
        rows.append(dict(
            hit_s=hit["wall_time_s"] if hit else None,
            hit_steps=sum(x["steps"] for x in log if x["iteration"] <= hit["iteration"]) if hit else None,
            run_s=summ["train_time_s"], mean=ev["mean"],
            failed=sum(1 for v in ev["returns"] if v <= -200)))
    hits = [x for x in rows if x["hit_s"] is not None]
    med = lambda k: st.median(x[k] for x in hits) if hits else float("nan")
    print(f"| {name} | {len(hits)}/10 | {med('hit_s'):.1f} | {med('hit_steps'):,.0f} | "
          f"{st.median(x['run_s'] for x in rows):.1f} | {st.median(x['mean'] for x in rows):.2f} | "
          f"{sum(x['failed'] for x in rows)} ({', '.join(str(x['failed']) for x in rows)}) |")
