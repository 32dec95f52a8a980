#!/usr/bin/env python3
"""Tables from queue-h20.sh's runs (PEERS=work folder): medians, per-seed values, loads."""
import glob, json, os, re, statistics as st
P = os.environ.get("PEERS", "."); R, L = f"{P}/runs", f"{P}/logs"

def load1(name):
    try: return float(open(f"{L}/{name}.uptime").read().split("load average:")[1].split(",")[0])
    except Exception: return None

def wall(name):
    t = open(f"{L}/{name}.time").read()
    w = re.search(r"Elapsed \(wall clock\).*\):\s*(\S+)", t).group(1).split(":")
    return sum(float(x) * 60 ** i for i, x in enumerate(reversed(w)))

def greedy(name):
    try: return json.loads(open(f"{L}/eval_{name}.out").read())
    except Exception: return None

def gx(name):
    d = f"{R}/{name}"
    if not os.path.exists(f"{d}/summary.json"): return None
    s = json.load(open(f"{d}/summary.json"))
    log = [json.loads(l) for l in open(f"{d}/log.jsonl")]
    g = greedy(name)
    return dict(train_s=s["train_time_s"], iters=s["iterations"], steps=sum(r["steps"] for r in log),
                reached=(s.get("target") or {}).get("reached_at"), greedy=g["mean"] if g else None,
                load=load1(name), time=s.get("time"))

def med(xs):
    xs = [x for x in xs if x is not None]
    return st.median(xs) if xs else None

out = {}
trpo = {}
for f in sorted(glob.glob(f"{R}/trpo_cp_s*.json")):
    j = json.load(open(f)); n = os.path.basename(f)[:-5]
    h = j.get("hit")
    trpo[n] = dict(train_s=h["train_wall"] if h else None, steps=h["steps"] if h else None, load=load1(n))
out["trpo_cp"] = trpo
for kind in ["gx_paper", "gx_fast", "gx_fast_t2", "gt_cp1", "gt_cp1_t2"]:
    out[kind] = {os.path.basename(d): gx(os.path.basename(d)) for d in sorted(glob.glob(f"{R}/{kind}_s*"))}
gail = {}
for f in sorted(glob.glob(f"{R}/gail_bc_s*.json")):
    j = json.load(open(f)).get("gail", {}); n = os.path.basename(f)[:-5]
    h = j.get("hit")
    gail[n] = dict(train_s=h["train_wall"] if h else None, gen_steps=h["gen_steps"] if h else None, load=load1(n))
out["gail"] = gail
for n in ["gx_mc_s1", "gt_mc_table1_t1", "gt_mc_table1_t2"]:
    out[n] = gx(n)
f = f"{R}/trpo_mc_s0.json"
if os.path.exists(f):
    j = json.load(open(f)); out["trpo_mc"] = dict(train_s=j["train_wall_total"], steps=j["total_steps"],
                                                   last_eval=j["last_eval"], final_eval=j["final_eval"], load=load1("trpo_mc_s0"))
json.dump(out, open(f"{L}/summary-h20.json", "w"), indent=1)
def row(name, d, key="train_s"):
    v = [x[key] if x else None for x in d.values()]
    print(f"{name}: median {med(v)}; per seed {[round(x,2) if x else x for x in v]}")
row("sb3-contrib TRPO cp1 train s to det. 475", trpo)
row("sb3-contrib TRPO steps", trpo, "steps")
for k in ["gx_paper", "gx_fast", "gx_fast_t2", "gt_cp1", "gt_cp1_t2"]:
    row(k + " train s", out[k]); row(k + " steps", out[k], "steps"); row(k + " greedy20", out[k], "greedy")
row("imitation GAIL train s", gail); row("GAIL gen steps", gail, "gen_steps")
for n in ["gx_mc_s1", "gt_mc_table1_t1", "gt_mc_table1_t2", "trpo_mc"]:
    print(n, json.dumps(out.get(n))[:600])
