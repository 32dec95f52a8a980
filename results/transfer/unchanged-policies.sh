#!/bin/bash
# (c) and (d): source policies run unchanged in each variant, as the experiment's report does.
B=${GAIRL:-gairl}; R=${1:?usage: unchanged-policies.sh RUNS/transfer}
for v in long-pole heavy-cart; do for m in gairl mixgan optiongan bc; do for s in 1 2 3 4 5; do
  if [ $m = bc ]; then f=$R/cartpole-bc-s$s/policy.gairl; g=--greedy; else f=$R/cartpole-$m-s$s/model.gairl; g=; fi
  r=$(nice $B eval --model $f --env cartpole-v0 --variant $v --transfer --episodes 20 --seed $s $g --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["mean"])')
  echo "$v,$m,$s,$r"
done; done; done
