#!/usr/bin/env python3
"""Tables and curves of run.sh's outputs. Usage: collect.py RUNS EXPERTS OUT
RUNS: run.sh's OUT; EXPERTS: the side-by-side outputs ({pend,mcc}-gairl-sS); OUT: where
table.md and curves-{pend,mcc}.svg go. Within 10%: a return no more than 10% of the
expert's magnitude below the expert's (the mean-action evaluation, the zoo's protocol;
the sampled one beside it)."""
import csv
import json
import os
import statistics as st
import sys

runs, experts, out = sys.argv[1:4]
TASKS = [("pend", "Pendulum-v1"), ("mcc", "MountainCarContinuous-v0")]
METHODS = ["gairl", "mixgan", "optiongan"]
NAMES = {"gairl": "GAIRL", "mixgan": "MixGan", "optiongan": "OptionGan", "bc": "BC"}
COLOURS = {"gairl": "#1f77b4", "mixgan": "#d62728", "optiongan": "#2ca02c"}


def summary(path):
    return json.load(open(path)) if os.path.exists(path) else None


def within(x, e):
    return x >= e - 0.1 * abs(e)


def cpu(path):
    if not os.path.exists(path):
        return None
    u, s, _ = open(path).read().split()[-3:]
    return float(u) + float(s)


def curve(path):
    if not os.path.exists(path):
        return []
    return [float(r["return_mean"]) for r in csv.DictReader(open(path))]


def svg(task, name, curves, expert_mean):
    w, h, m = 640, 360, 50
    ys = [y for c in curves.values() for cs in c for y in cs] + [expert_mean]
    lo, hi = min(ys), max(ys)
    n = max(len(cs) for c in curves.values() for cs in c)
    X = lambda i: m + (w - 2 * m) * i / max(n - 1, 1)
    Y = lambda y: h - m - (h - 2 * m) * (y - lo) / (hi - lo or 1)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
             f'<rect width="{w}" height="{h}" fill="white"/>',
             f'<text x="{w / 2}" y="20" text-anchor="middle">{name}: batch mean true return per iteration, 5 seeds (thin) and their mean (thick)</text>',
             f'<line x1="{m}" y1="{h - m}" x2="{w - m}" y2="{h - m}" stroke="black"/>',
             f'<line x1="{m}" y1="{m}" x2="{m}" y2="{h - m}" stroke="black"/>',
             f'<text x="{w / 2}" y="{h - 15}" text-anchor="middle">iteration (0-{n - 1})</text>',
             f'<text x="{m - 5}" y="{Y(hi) + 4}" text-anchor="end">{hi:.0f}</text>',
             f'<text x="{m - 5}" y="{Y(lo) + 4}" text-anchor="end">{lo:.0f}</text>',
             f'<line x1="{m}" y1="{Y(expert_mean):.1f}" x2="{w - m}" y2="{Y(expert_mean):.1f}" stroke="gray" stroke-dasharray="4 3"/>',
             f'<text x="{w - m}" y="{Y(expert_mean) - 4:.1f}" text-anchor="end" fill="gray">experts (mean action, mean of seeds) {expert_mean:.1f}</text>']
    for k, (meth, cs) in enumerate(curves.items()):
        col = COLOURS[meth]
        for c in cs:
            pts = " ".join(f"{X(i):.1f},{Y(y):.1f}" for i, y in enumerate(c))
            parts.append(f'<polyline fill="none" stroke="{col}" stroke-opacity="0.3" points="{pts}"/>')
        L = min(len(c) for c in cs)
        mean = [st.mean(c[i] for c in cs) for i in range(L)]
        pts = " ".join(f"{X(i):.1f},{Y(y):.1f}" for i, y in enumerate(mean))
        parts.append(f'<polyline fill="none" stroke="{col}" stroke-width="2.5" points="{pts}"/>')
        parts.append(f'<text x="{m + 10}" y="{m + 15 * (k + 1)}" fill="{col}">{NAMES[meth]}</text>')
    parts.append("</svg>")
    open(f"{out}/curves-{task}.svg", "w").write("\n".join(parts) + "\n")


lines = []
for task, name in TASKS:
    rows, ok, curves, emeans = [], {m: 0 for m in METHODS + ["bc"]}, {m: [] for m in METHODS}, []
    ratios = {m: [] for m in METHODS + ["bc"]}
    for s in range(1, 6):
        e = summary(f"{experts}/{task}-gairl-s{s}/summary.json")
        if e is None:
            continue
        em, es = e["eval_mean_action"]["mean"], e["eval"]["mean"]
        emeans.append(em)
        cells = [f"{es:.1f} / {em:.1f}"]
        bc = summary(f"{runs}/{task}-bc-s{s}/summary.json")
        if bc:
            b = bc["eval"]["mean"]
            ok["bc"] += within(b, em)
            ratios["bc"].append(b / em)
            cells.append(f"{b:.1f} ({b / em:.2f})")
        else:
            cells.append("not run")
        for meth in METHODS:
            r = summary(f"{runs}/{task}-{meth}-s{s}/summary.json")
            if r is None:
                cells.append("not run")
                continue
            rm, rs = r["eval_mean_action"]["mean"], r["eval"]["mean"]
            ok[meth] += within(rm, em)
            ratios[meth].append(rm / em)
            c = cpu(f"{runs}/{task}-{meth}-s{s}.time")
            cells.append(f"{rs:.1f} / {rm:.1f} ({rm / em:.2f}){'' if within(rm, em) else ' **miss**'}, {c:.0f} CPU s")
            curves[meth].append(curve(f"{runs}/{task}-{meth}-s{s}/log.csv"))
        rows.append(f"| {s} | " + " | ".join(cells) + " |")
    if not rows:
        continue
    n = len(rows)
    lines += [f"\n#### {name}, 20 demonstrations, 100 evaluation episodes\n",
              "| seed | expert: sampled / mean action | BC (mean action; / expert) | GAIRL: sampled / mean action (/ expert) | MixGan | OptionGan |",
              "|---|---:|---:|---:|---:|---:|", *rows,
              f"| within 10% of the expert (mean action) | | {ok['bc']} of {len(ratios['bc'])} | "
              + " | ".join(f"{ok[m]} of {len(ratios[m])}" for m in METHODS) + " |",
              f"| mean of (run / expert) over seeds | | "
              + " | ".join(f"{st.mean(ratios[m]):.3f}" if ratios[m] else "-" for m in ["bc"] + METHODS) + " |"]
    if all(curves[m] for m in METHODS):
        svg(task, name, curves, st.mean(emeans))
open(f"{out}/table.md", "w").write("\n".join(lines).strip() + "\n")
print("\n".join(lines))
