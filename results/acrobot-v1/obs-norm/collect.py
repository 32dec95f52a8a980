#!/usr/bin/env python3
"""Per-seed table of the obs-norm Acrobot-v1 runs: collect.py NAME [NAME ...]

For each recipe folder NAME/ (written by run.sh): per seed the 100-episode sampled and
greedy means (`gairl eval`), the first training batch with a mean >= -100 and >= -85
(steps and iteration), total steps and iterations, and the expert's user+sys CPU seconds.
Writes NAME/table.md and NAME/table.json and prints the table.
"""
import csv
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
LEVELS = (-100.0, -85.0)


def first_reach(rows, level):
    steps = 0
    for r in rows:
        steps += int(r["steps"])
        if float(r["return_mean"]) >= level:
            return steps, int(r["iteration"])
    return None


def seed_row(d, s):
    p = lambda f: os.path.join(d, f"s{s}-{f}")
    if not os.path.exists(p("summary.json")):
        return None
    summary = json.load(open(p("summary.json")))
    sampled = json.load(open(p("eval-sampled.json")))
    greedy = json.load(open(p("eval-greedy.json")))
    rows = list(csv.DictReader(open(p("log.csv"))))
    user, sys_, wall = (float(x) for x in open(p("time.txt")).read().split()[-3:])
    assert sampled["returns"] == summary["eval"]["returns"], "eval differs from the expert's own"
    return {
        "seed": s,
        "sampled": sampled["mean"],
        "greedy": greedy["mean"],
        "reach": {str(l): first_reach(rows, l) for l in LEVELS},
        "steps": sum(int(r["steps"]) for r in rows),
        "iterations": len(rows),
        "kept_iteration": summary["kept_iteration"],
        "cpu_s": round(user + sys_, 1),
        "wall_s": wall,
    }


def fmt_reach(r):
    return "never" if r is None else f"{r[0]:,} ({r[1]})"


def table(name):
    d = os.path.join(HERE, name)
    rows = [r for s in range(1, 6) if (r := seed_row(d, s))]
    head = ("| seed | sampled (100) | greedy (100) | first batch >= -100: steps (it) "
            "| first batch >= -85 | total steps (its) | kept it | CPU s |")
    out = [head, "|" + "---|" * 8]
    for r in rows:
        out.append(
            f"| {r['seed']} | {r['sampled']:.2f} | {r['greedy']:.2f} | {fmt_reach(r['reach']['-100.0'])} "
            f"| {fmt_reach(r['reach']['-85.0'])} | {r['steps']:,} ({r['iterations']}) "
            f"| {r['kept_iteration']} | {r['cpu_s']} |")
    n = len(rows)
    ok_s = sum(r["sampled"] >= -85 for r in rows)
    ok_g = sum(r["greedy"] >= -85 for r in rows)
    out.append(f"| >= -85 | {ok_s} of {n} | {ok_g} of {n} | | | | | |")
    text = "\n".join(out) + "\n"
    open(os.path.join(d, "table.md"), "w").write(text)
    json.dump(rows, open(os.path.join(d, "table.json"), "w"), indent=1)
    print(f"## {name}\n{text}")


for name in sys.argv[1:]:
    table(name)
