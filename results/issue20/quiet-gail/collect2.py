#!/usr/bin/env python3
"""Five GAIL seeds against five GAIRL seeds, both from quiet sessions: GAIL seeds 0-2 from
run.sh (this folder), seeds 3-4 and GAIRL seeds 1-5 from run2.sh (session2/). Training
seconds to the first 20-episode evaluation >= 475 (GAIL) and to the first batch mean
>= 475 (GAIRL); medians and their ratio. Writes table2.json."""
import json, os, statistics as st
here = os.path.dirname(os.path.abspath(__file__))
s2 = os.path.join(here, "session2")
gail = []
for i, d in [(0, here), (1, here), (2, here), (3, s2), (4, s2)]:
    g = json.load(open(f"{d}/gail_s{i}.json"))
    hit = g["gail"]["hit"]
    gail.append(dict(seed=i, train_s=hit["train_wall"], gen_steps=hit["gen_steps"],
                     demos_mean=g["demos"]["return_mean"]))
gairl = []
for s in range(1, 6):
    d = json.load(open(f"{s2}/gt_s{s}-summary.json"))
    gairl.append(dict(seed=s, train_s=d["train_time_s"], reached_at=d["target"]["reached_at"]))
mg, ma = st.median(r["train_s"] for r in gail), st.median(r["train_s"] for r in gairl)
out = dict(gail=gail, gairl=gairl, median_gail_s=mg, median_gairl_s=ma, ratio=mg / ma)
json.dump(out, open(os.path.join(here, "table2.json"), "w"), indent=1)
for r in gail + gairl:
    print(r)
print(f"median GAIL {mg:.1f} s, GAIRL {ma:.2f} s: {mg / ma:.1f}x")
