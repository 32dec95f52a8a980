#!/bin/bash
# Recipes over 10 seeds: today's CartPole-v1 expert recipe (60 x 4000 steps, best batch kept)
# against the short-batch recipe with --target 475 (1000-step batches), each seed's kept
# policy then sampled for 200 episodes (robustness: episodes below 475).
set -u
cd "${PEERS:?}"; : "${GAIRL:?}"
mkdir -p runs/recipes logs
for s in 1 2 3 4 5 6 7 8 9 10; do
  for r in paper fast; do
    case $r in
      paper) flags="" ;;
      fast) flags="--config /work/wt/h20/recipes/expert-cartpole-v1-fast.toml" ;;
    esac
    d=runs/recipes/${r}_s$s
    [ -e $d/summary.json ] || "$GAIRL" expert --threads 1 --env cartpole-v1 --seed $s $flags --eval-episodes 1 --out $d > logs/recipe_${r}_s$s.out 2>&1
    "$GAIRL" eval --threads 1 --model $d/policy.gairl --env cartpole-v1 --episodes 200 --seed 1000 --json > $d/eval200.json
  done
done
python3 - <<'PY'
import json,statistics as st
for r in ["paper","fast"]:
    rows=[]
    for s in range(1,11):
        d=f"runs/recipes/{r}_s{s}"
        summ=json.load(open(f"{d}/summary.json")); ev=json.load(open(f"{d}/eval200.json"))
        log=[json.loads(l) for l in open(f"{d}/log.jsonl")]
        hit=next((x for x in log if x["return_mean"]>=475),None)
        rows.append(dict(seed=s,train_s=summ["train_time_s"],iters=summ["iterations"],
            steps=sum(x["steps"] for x in log),
            first475_s=hit["wall_time_s"] if hit else None,
            first475_steps=sum(x["steps"] for x in log if x["iteration"]<=hit["iteration"]) if hit else None,
            failed=sum(1 for v in ev["returns"] if v<475),mean200=ev["mean"]))
    json.dump(rows,open(f"runs/recipes/{r}.json","w"),indent=1)
    f=[x["first475_s"] for x in rows if x["first475_s"] is not None]
    print(r, "reached", len(f), "/10; median first-475", st.median(f) if f else None,
          "median steps", st.median([x["first475_steps"] for x in rows if x["first475_steps"]]) if f else None,
          "median run", st.median(x["train_s"] for x in rows),
          "failed episodes (of 2000)", sum(x["failed"] for x in rows),
          "per seed", [x["failed"] for x in rows])
PY
