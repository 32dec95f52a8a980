#!/bin/bash
# Acrobot-v1 experts: the CLI recipe against the zoo's critic side with and without an
# entropy bonus. Usage: GAIRL=path/to/gairl OUT=dir SEEDS="6 7" bash run.sh NAME [flags]:
#   bash run.sh base
#   bash run.sh zoo-critic --config zoo-critic.toml
#   bash run.sh zoo-critic-ent --config zoo-critic-ent.toml   (= the default recipe since issue 12's rerun)
# Per seed, OUT/NAME/sS/: the expert (one thread, 100 sampled evaluation episodes), then
# `gairl eval` of its policy over 100 episodes, greedy and sampled (eval-*.json), and the
# expert process's user, system and wall seconds (time.txt). Then: python3 collect.py OUT.
set -u
B=${GAIRL:-gairl}; OUT=${OUT:-.}; N=$1; shift
for s in ${SEEDS:-6 7 8 9 10}; do
  d=$OUT/$N/s$s; [ -f "$d/done" ] && continue; mkdir -p "$OUT/$N"
  /usr/bin/time -f "%U %S %e" -o "$OUT/$N/s$s.time" nice -n 19 "$B" --threads 1 expert \
    --env acrobot-v1 --seed "$s" --eval-episodes 100 "$@" --out "$d" > "$OUT/$N/s$s.log" 2>&1 \
    || { echo "failed: $d"; continue; }
  mv "$OUT/$N/s$s.time" "$d/time.txt"
  for mode in greedy sampled; do
    flag=$([ $mode = greedy ] && echo --greedy)
    nice -n 19 "$B" --threads 1 eval --model "$d/policy.gairl" --episodes 100 --seed "$s" \
      $flag --json > "$d/eval-$mode.json"
  done
  touch "$d/done"
done
