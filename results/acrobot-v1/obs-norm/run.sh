#!/bin/bash
# Acrobot-v1 TRPO expert with observation normalisation (--obs-norm), seeds 1-5, one run at
# a time, one thread, nice. Each expert evaluates itself over 100 sampled episodes; then
# `gairl eval` evaluates its policy.gairl over 100 sampled and 100 greedy episodes.
#   GAIRL=path/to/release/gairl RUNS=/tmp/runs bash run.sh NAME [expert flags...]
# e.g. `bash run.sh paper-obsnorm` (the CLI recipe, 200 x 5000 steps, plus --obs-norm).
# Writes RUNS/NAME-sS/ (the run) and, next to this script, NAME/sS-{summary.json,
# config.toml,log.csv,eval-sampled.json,eval-greedy.json,time.txt}; then collect.py.
set -e
B=${GAIRL:-gairl}; HERE=$(cd "$(dirname "$0")" && pwd)
NAME=$1; shift
R=${RUNS:-/tmp/obsnorm-runs}; K=$HERE/$NAME; mkdir -p $R $K
for s in ${SEEDS:-1 2 3 4 5}; do
  E=$R/$NAME-s$s
  if [ ! -f $E/summary.json ]; then
    /usr/bin/time -f '%U %S %e' -o $K/s$s-time.txt \
      nice $B --threads 1 expert --env acrobot-v1 --seed $s --eval-episodes 100 --obs-norm "$@" --out $E > $R/$NAME-s$s.log 2>&1
  fi
  nice $B --threads 1 eval --model $E/policy.gairl --episodes 100 --seed $s --json > $K/s$s-eval-sampled.json
  nice $B --threads 1 eval --model $E/policy.gairl --episodes 100 --seed $s --greedy --json > $K/s$s-eval-greedy.json
  cp $E/summary.json $K/s$s-summary.json; cp $E/config.toml $K/s$s-config.toml; cp $E/log.csv $K/s$s-log.csv
done
echo ALL-DONE
