#!/usr/bin/env python3
"""Table of mc-side-by-side.sh's runs: per seed the peer's training wall and CPU seconds,
steps and deterministic 100-episode mean, and gairl's (training seconds from summary.json,
the process's wall and user seconds, steps, iterations, greedy and sampled 100-episode
means), then the medians. Writes mc-side-by-side.json next to this file.
  python3 mc-side-by-side.py OUT"""
import json, os, statistics, sys

out = sys.argv[1]
here = os.path.dirname(os.path.abspath(__file__))
seeds = sorted(int(f[6:-5]) for f in os.listdir(out) if f.startswith("peer-s") and f.endswith(".json"))


def time_file(p):
    w = open(p).read().split()
    return float(w[0]), float(w[2])  # wall, user


rows = []
for s in seeds:
    peer = json.load(open(f"{out}/peer-s{s}.json"))
    g = f"{out}/gairl-s{s}"
    summ = json.load(open(f"{g}/summary.json"))
    log = [json.loads(l) for l in open(f"{g}/log.jsonl")]
    gw, gu = time_file(f"{g}.time")
    pw, pu = time_file(f"{out}/peer-s{s}.time")
    rows.append(dict(seed=s,
                     peer_train_wall=peer["train_wall_total"], peer_train_cpu=peer["train_cpu_total"],
                     peer_process_wall=pw, peer_steps=peer["total_steps"], peer_eval=peer["final_eval"]["mean"],
                     gairl_train_wall=summ["train_time_s"], gairl_process_wall=gw, gairl_process_user=gu,
                     gairl_iterations=summ["iterations"], gairl_steps=sum(r["steps"] for r in log),
                     gairl_greedy=json.load(open(f"{g}.greedy.json"))["mean"],
                     gairl_sampled=json.load(open(f"{g}.sampled.json"))["mean"]))
med = {k: statistics.median(r[k] for r in rows) for k in rows[0] if k != "seed"}
json.dump(dict(rows=rows, median=med), open(os.path.join(here, "mc-side-by-side.json"), "w"), indent=1)
cols = list(rows[0])
print(" | ".join(cols))
for r in rows + [dict(seed="median", **med)]:
    print(" | ".join(f"{r[c]:.2f}" if isinstance(r[c], float) else str(r[c]) for c in cols))
