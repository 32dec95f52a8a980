"""Tables of the expert probe: python3 collect.py runs > table.md (OUT of run.sh).

Per recipe and seed: 100 sampled and 100 greedy episodes of `gairl eval` (the sampled one is
checked against the expert's own evaluation in summary.json), the first training batch with
a mean of -100 and of -85, and the expert process's CPU seconds (user + sys)."""
import csv, json, os, sys

out = sys.argv[1]
RECIPES = [("base", "CLI recipe (linear baseline, GAE lambda 1.0)"),
           ("zoo-critic", "MLP baseline, GAE lambda 0.95"),
           ("zoo-critic-ent", "MLP baseline, GAE lambda 0.95, entropy bonus 0.01")]

def first(log, level):
    """The first batch whose mean true return reaches `level`: steps sampled until then."""
    total = 0
    for r in log:
        total += int(r["steps"])
        if float(r["return_mean"]) >= level:
            return f'{total:,} ({r["iteration"]})'
    return "never"

for name, label in RECIPES:
    rows = []
    for seed in range(1, 11):
        d = os.path.join(out, name, f"s{seed}")
        if not os.path.exists(os.path.join(d, "done")):
            continue
        ev = {m: json.load(open(os.path.join(d, f"eval-{m}.json")))
              for m in ("sampled", "greedy")}
        summary = json.load(open(os.path.join(d, "summary.json")))
        own = summary["eval"]["mean"]
        assert abs(own - ev["sampled"]["mean"]) < 1e-9, (d, own)
        log = list(csv.DictReader(open(os.path.join(d, "log.csv"))))
        steps = sum(int(r["steps"]) for r in log)
        u, s, _ = open(os.path.join(d, "time.txt")).read().split()
        rows.append((seed, ev["sampled"]["mean"], ev["greedy"]["mean"], first(log, -100),
                     first(log, -85), steps, summary["kept_iteration"], float(u) + float(s)))
    if not rows:
        continue
    print(f"## {name}: {label}\n")
    print("| seed | sampled (100) | greedy (100) | to -100: steps (it) | to -85 | total steps | kept it | CPU s |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for seed, sm, gm, r100, r85, steps, kept, cpu in rows:
        b = lambda x: f"**{x:.2f}**" if x >= -85 else f"{x:.2f}"
        print(f"| {seed} | {b(sm)} | {b(gm)} | {r100} | {r85} | {steps:,} | {kept} | {cpu:.0f} |")
    for group, seeds in (("fresh seeds 6-10", range(6, 11)), ("reported seeds 1-5", range(1, 6))):
        g = [r for r in rows if r[0] in seeds]
        if g:
            ns = sum(r[1] >= -85 for r in g); ng = sum(r[2] >= -85 for r in g)
            ms = sum(r[1] for r in g) / len(g); mg = sum(r[2] for r in g) / len(g)
            print(f"\n{group}: >= -85 sampled {ns} of {len(g)} (mean {ms:.2f}), "
                  f"greedy {ng} of {len(g)} (mean {mg:.2f}).")
    print()
