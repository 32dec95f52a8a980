#!/bin/bash
# Old (main) vs new (h20) release binaries on today's recipes, --threads 1 and 2:
# models byte-identical; logs identical once the wall-time columns are dropped.
set -u
OLD=/tmp/h20-old-gairl NEW=/tmp/h20-new2-gairl W=/tmp/h20cmp
cd $W
rm -rf runs; mkdir -p runs
$OLD demos --threads 1 --model /work/wt/h20/fixtures/cartpole-v0-expert.gairl --env cartpole-v0 --episodes 10 --seed 0 --out runs/demos-v0.json > /dev/null
strip() { # drop wall-time fields from jsonl logs and summaries
python3 - "$1" <<'PY'
import json,sys
d=sys.argv[1]
for f in ["log.jsonl"]:
    for line in open(f"{d}/{f}"):
        r=json.loads(line); r.pop("wall_time_s",None); r.pop("time",None); print(json.dumps(r,sort_keys=True))
s=json.load(open(f"{d}/summary.json"))
for k in ["train_time_s","time","iterations"]: s.pop(k,None)
print(json.dumps(s,sort_keys=True))
PY
}
check() { # NAME MODELFILE CMD...
  local name=$1 model=$2; shift 2
  for t in 1 2; do
    for b in OLD NEW; do
      bin=${!b}
      $bin "$@" --threads $t --out runs/$name-$b-t$t > runs/$name-$b-t$t.stdout 2>&1 || echo "FAIL $name $b $t"
    done
  done
  for t in 1 2; do
    for b in OLD NEW; do
      cmp runs/$name-OLD-t1/$model runs/$name-$b-t$t/$model || echo "MODEL DIFF $name $b t$t"
      cmp runs/$name-OLD-t1/config.toml runs/$name-$b-t$t/config.toml || echo "CONFIG DIFF $name $b t$t"
      diff <(strip runs/$name-OLD-t1) <(strip runs/$name-$b-t$t) > /dev/null || echo "LOG DIFF $name $b t$t"
    done
  done
  echo "checked $name: $(sha256sum runs/$name-OLD-t1/$model | cut -c1-16)"
}
check expert-cp0 policy.gairl expert --env cartpole-v0 --seed 1 --iterations 30
check expert-cp1 policy.gairl expert --env cartpole-v1 --seed 2 --iterations 20
check expert-mc policy.gairl expert --env mountaincar-v0 --seed 1 --iterations 8
$OLD demos --threads 1 --model runs/expert-mc-OLD-t1/policy.gairl --env mountaincar-v0 --episodes 10 --seed 0 --out runs/demos-mc.json > /dev/null
for a in gairl mixgan optiongan; do
  check train-$a model.gairl train --algo $a --env cartpole-v0 --demos runs/demos-v0.json --seed 1 --iterations 12
done
check train-mc model.gairl train --algo gairl --env mountaincar-v0 --demos runs/demos-mc.json --seed 1 --iterations 4 --n-demos 10
echo COMPARE DONE
