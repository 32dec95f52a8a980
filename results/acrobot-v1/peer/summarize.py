#!/usr/bin/env python3
"""Side-by-side table of gairl's Acrobot-v1 experts and the sb3-contrib TRPO peer.

Reads the folder run-side-by-side.sh wrote (default: runs) and the committed expert
evaluations (../experiment/runs.json), writes side-by-side.csv and side-by-side.json next
to this script and prints the Markdown table.
  python3 summarize.py [RUNS]
"""
import csv
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
LEVELS = (-100, -85)


def first_reach(rows, level):
    """First iteration whose batch mean is at least `level`: (iteration, steps so far, wall s)."""
    steps = 0
    for r in rows:
        steps += int(r["steps"])  # log.csv's steps are the batch's
        if float(r["return_mean"]) >= level:
            return int(r["iteration"]), steps, float(r["wall_time_s"])
    return None


def gairl(runs, s, committed):
    d = f"{runs}/gairl-s{s}"
    summary = json.load(open(f"{d}/summary.json"))
    rows = list(csv.DictReader(open(f"{d}/log.csv")))
    sampled = json.load(open(f"{runs}/gairl-s{s}-eval-sampled.json"))
    greedy = json.load(open(f"{runs}/gairl-s{s}-eval-greedy.json"))
    c = committed[s]
    out = dict(seed=s, gairl_sampled=summary["eval"]["mean"], gairl_sampled_std=summary["eval"]["std"],
               gairl_eval_sampled=sampled["mean"], gairl_greedy=greedy["mean"], gairl_greedy_std=greedy["std"],
               committed_sampled=c["eval"]["mean"], committed_std=c["eval"]["std"],
               reproduced=summary["eval"]["mean"] == c["eval"]["mean"] and summary["eval"]["std"] == c["eval"]["std"]
               and summary["kept_iteration"] == c["kept_iteration"] and sampled["returns"] == summary["eval"]["returns"],
               gairl_kept_iteration=summary["kept_iteration"], gairl_steps=sum(int(r["steps"]) for r in rows),
               gairl_train_s=summary["train_time_s"])
    for level in LEVELS:
        hit = first_reach(rows, level)
        out[f"gairl_batch{-level}_steps"] = hit[1] if hit else None
        out[f"gairl_batch{-level}_wall_s"] = hit[2] if hit else None
    return out


def peer(runs, s):
    if not os.path.exists(f"{runs}/peer-s{s}.json"):
        return dict(peer_deterministic=None, peer_stochastic=None, peer_steps=None, peer_train_s=None,
                    peer_batch_mean100_steps=None, peer_batch_mean100_wall_s=None,
                    peer_det20100_steps=None, peer_det20100_wall_s=None)
    p = json.load(open(f"{runs}/peer-s{s}.json"))
    out = dict(peer_deterministic=p["deterministic"]["mean"], peer_deterministic_std=p["deterministic"]["std"],
               peer_stochastic=p["stochastic"]["mean"], peer_stochastic_std=p["stochastic"]["std"],
               peer_steps=p["total_steps"], peer_train_s=p["train_wall_s"])
    for level in LEVELS:
        for crit in ("batch_mean", "det20"):
            hit = p["reach"][f"{crit}_{-level}"]
            out[f"peer_{crit}{-level}_steps"] = hit["steps"] if hit else None
            out[f"peer_{crit}{-level}_wall_s"] = hit["train_wall_s"] if hit else None
    return out


def main():
    runs = sys.argv[1] if len(sys.argv) > 1 else "runs"
    committed = {e["seed"]: e for e in json.load(open(f"{HERE}/../experiment/runs.json"))["experts"]}
    table = []
    for s in range(1, 6):
        if os.path.exists(f"{runs}/gairl-s{s}-eval-greedy.json"):
            table.append(gairl(runs, s, committed) | peer(runs, s))
    with open(f"{HERE}/side-by-side.csv", "w", newline="") as f:
        # rows without a peer run lack its reach columns: the widest row names them all
        w = csv.DictWriter(f, fieldnames=list(max(table, key=len)), restval="")
        w.writeheader()
        w.writerows(table)
    json.dump(table, open(f"{HERE}/side-by-side.json", "w"), indent=1)
    fmt = lambda v: "-" if v is None else (f"{v:,}" if isinstance(v, int) else f"{v:.2f}")
    print("| seed | gairl sampled | gairl greedy | peer deterministic | peer stochastic | gairl steps, s | peer steps, s |"
          " gairl to -100 (batch) | peer to -100 (batch) | peer to -100 (det. 20) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in table:
        print(f"| {r['seed']} | {r['gairl_sampled']:.2f} | {r['gairl_greedy']:.2f} | {fmt(r['peer_deterministic'])} |"
              f" {fmt(r['peer_stochastic'])} | {r['gairl_steps']:,}, {r['gairl_train_s']:.0f} |"
              f" {fmt(r['peer_steps'])}, {fmt(r['peer_train_s'])} |"
              f" {fmt(r['gairl_batch100_steps'])}, {fmt(r['gairl_batch100_wall_s'])} s |"
              f" {fmt(r['peer_batch_mean100_steps'])}, {fmt(r['peer_batch_mean100_wall_s'])} s |"
              f" {fmt(r['peer_det20100_steps'])}, {fmt(r['peer_det20100_wall_s'])} s |")
    meets = lambda k: f"{sum(r[k] >= -85 for r in table if r[k] is not None)}/{sum(r[k] is not None for r in table)}"
    n = len(table)
    print(f"\n>= -85: gairl sampled {meets('gairl_sampled')}, gairl greedy {meets('gairl_greedy')},"
          f" peer deterministic {meets('peer_deterministic')}, peer stochastic {meets('peer_stochastic')};"
          f" reproduced {sum(r['reproduced'] for r in table)}/{n}")
    for k in ("gairl_sampled", "gairl_greedy", "peer_deterministic", "peer_stochastic"):
        v = [r[k] for r in table if r[k] is not None]
        n = len(v)
        if not n:
            continue
        m = sum(v) / n
        sd = (sum((x - m) ** 2 for x in v) / (n - 1)) ** 0.5 if n > 1 else 0.0
        print(f"{k}: mean over seeds {m:.2f} +- {sd:.2f}")
    for lv in (100, 85):
        print(f"to -{lv}: gairl batch {[r[f'gairl_batch{lv}_steps'] for r in table]},"
              f" peer batch {[r.get(f'peer_batch_mean{lv}_steps') for r in table]},"
              f" peer det20 {[r.get(f'peer_det20{lv}_steps') for r in table]}")


if __name__ == "__main__":
    main()
