#!/usr/bin/env python3
"""Table of run.sh's finished runs: GAIRL's training seconds to its first batch mean >= 475
and imitation GAIL's training seconds to its first 20-episode evaluation >= 475."""
import json, os, statistics as st
rows = []
for s in range(1, 6):
    r = {"seed": s}
    g = f"gt_s{s}/summary.json"
    if os.path.exists(g):
        d = json.load(open(g))
        r["gairl_train_s"] = d["train_time_s"]
        r["gairl_reached_it"] = d["target"]["reached_at"]
        u, sy, w = map(float, open(f"gt_s{s}.time").read().split())
        r["gairl_process_wall_s"], r["gairl_cpu_s"] = w, u + sy
    p = f"gail_s{s-1}.json"
    if os.path.exists(p):
        d = json.load(open(p))["gail"]
        hit = d.get("hit")
        r["gail_train_s_to_475"] = hit["train_wall"] if hit else None
        r["gail_gen_steps_to_475"] = hit["gen_steps"] if hit else None
    rows.append(r)
json.dump(rows, open("table.json", "w"), indent=1)
for r in rows:
    print(r)
a = [r["gairl_train_s"] for r in rows if "gairl_train_s" in r]
b = [r["gail_train_s_to_475"] for r in rows if r.get("gail_train_s_to_475")]
if a and b:
    print(f"median GAIRL {st.median(a):.2f} s ({len(a)} seeds), GAIL {st.median(b):.1f} s ({len(b)} seeds), ratio {st.median(b)/st.median(a):.1f}x")
