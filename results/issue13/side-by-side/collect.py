#!/usr/bin/env python3
"""Tables of run.sh's outputs: per seed, the peer's first deterministic 20-episode mean at the
target (steps, training wall and CPU s) and final evaluation, gairl's first batch mean at the
target (steps, training wall s from log.csv) and its 100-episode evaluations; process CPU
from /usr/bin/time. Usage: collect.py OUT_DIR"""
import csv
import json
import os
import statistics as st
import sys

d = sys.argv[1]
TASKS = [("mcc", "MountainCarContinuous-v0", 90.0), ("pend", "Pendulum-v1", -200.0)]


def cpu(path):
    u, s, e = open(path).read().split()[-3:]
    return float(u) + float(s), float(e)


def peer(t, s, target):
    r = json.load(open(f"{d}/{t}-peer-s{s}.json"))
    hit = r["hit"]
    c, w = cpu(f"{d}/{t}-peer-s{s}.time")
    return dict(
        hit_steps=hit["steps"] if hit else None,
        hit_wall=hit["train_wall"] if hit else None,
        hit_cpu=hit["train_cpu"] if hit else None,
        steps=r["total_steps"],
        final=r["final_eval"]["mean"],
        last=r["last_eval"]["mean"],
        proc_cpu=c,
    )


def gairl(t, s, target):
    run = f"{d}/{t}-gairl-s{s}"
    rows = list(csv.DictReader(open(f"{run}/log.csv")))
    steps, hit = 0, None
    for r in rows:
        steps += int(r["steps"])
        if hit is None and float(r["return_mean"]) >= target:
            hit = dict(it=int(r["iteration"]), steps=steps, wall=float(r["wall_time_s"]))
    sm = json.load(open(f"{run}/summary.json"))
    c, w = cpu(f"{run}.time")
    return dict(
        hit=hit,
        steps=steps,
        sampled=sm["eval"]["mean"],
        mean_action=sm["eval_mean_action"]["mean"],
        train_s=sm["train_time_s"],
        proc_cpu=c,
        kept=sm.get("kept_iteration"),
    )


def f(x, n=1):
    return "-" if x is None else f"{x:,.{n}f}"


for t, name, target in TASKS:
    seeds = [s for s in range(1, 6) if os.path.exists(f"{d}/{t}-gairl-s{s}.time") and os.path.exists(f"{d}/{t}-peer-s{s}.time")]
    if not seeds:
        continue
    print(f"\n### {name}, target {target:g} (seeds {', '.join(map(str, seeds))})\n")
    print("| seed | peer: steps to target | peer: train wall s / CPU s to target | peer: final 20-ep. (deterministic) | peer process CPU s | gairl: steps to a batch at target (iteration) | gairl: train wall s to it | gairl: 100-ep. sampled / mean action | gairl process CPU s (whole recipe + two 100-ep. evaluations) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    P, G = [], []
    for s in seeds:
        p, g = peer(t, s, target), gairl(t, s, target)
        P.append(p), G.append(g)
        gh = g["hit"]
        print(
            f"| {s} | {f(p['hit_steps'], 0) if p['hit_steps'] else 'not reached in ' + f(p['steps'], 0)} | "
            f"{f(p['hit_wall'])} / {f(p['hit_cpu'])} | {p['final']:.1f} | {p['proc_cpu']:.1f} | "
            f"{f(gh['steps'], 0) + ' (' + str(gh['it']) + ')' if gh else 'not reached'} | {f(gh['wall'] if gh else None)} | "
            f"{g['sampled']:.2f} / {g['mean_action']:.2f} | {g['proc_cpu']:.1f} |"
        )
    finals = ", ".join("%.1f" % p["final"] for p in P)
    sampled = ", ".join("%.2f" % g["sampled"] for g in G)
    means = ", ".join("%.2f" % g["mean_action"] for g in G)
    ph = [p for p in P if p["hit_steps"]]
    gh = [g for g in G if g["hit"]]
    print(
        f"\npeer reached the target on {len(ph)} of {len(P)} seeds"
        + (f" (median {st.median([p['hit_steps'] for p in ph]):,.0f} steps, {st.median([p['hit_wall'] for p in ph]):.1f} s wall, {st.median([p['hit_cpu'] for p in ph]):.1f} s CPU of training)" if ph else "")
        + f"; final deterministic means {finals}."
    )
    print(
        f"gairl reached a batch mean at the target on {len(gh)} of {len(G)} seeds"
        + (f" (median {st.median([g['hit']['steps'] for g in gh]):,.0f} steps, {st.median([g['hit']['wall'] for g in gh]):.1f} s wall)" if gh else "")
        + f"; 100-episode means, sampled {sampled}; mean action {means}."
    )
