#!/bin/bash
# MountainCar-v0 expert against sb3-contrib TRPO, side by side (issue 20): per seed, the
# peer's zoo run (100k steps, one deterministic 100-episode evaluation at the end) and then
# `gairl expert --config recipes/expert-mountaincar-v0-fast.toml`, one thread each, one
# run at a time, followed by gairl's greedy and sampled 100-episode evaluations.
#   GAIRL=target/release/gairl PY=venv-modern/bin/python PEERS=../shared/peers \
#     bash results/issue20/mc-side-by-side.sh OUT 1 2 3 4 5
set -u
OUT=$1; shift
RECIPE=$(cd "$(dirname "$0")/../.." && pwd)/recipes/expert-mountaincar-v0-fast.toml
mkdir -p $OUT
for s in "$@"; do
  echo "peer s$s start $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg)" >> $OUT/log.txt
  NT=1 /usr/bin/time -f "%e wall %U user %S sys" -o $OUT/peer-s$s.time $PY $PEERS/train_trpo.py --env MountainCar-v0 \
    --seed $s --max-steps 100000 --target -110 --stop 0 --every 1000 --n-eval 100 --out $OUT/peer-s$s > /dev/null 2> $OUT/peer-s$s.err
  echo "gairl s$s start $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg)" >> $OUT/log.txt
  d=$OUT/gairl-s$s; rm -rf $d
  /usr/bin/time -f "%e wall %U user %S sys" -o $d.time $GAIRL expert --config $RECIPE --seed $s --threads 1 --out $d > $d.stdout 2>&1
  $GAIRL eval --model $d/policy.gairl --episodes 100 --greedy --json --threads 1 > $d.greedy.json
  $GAIRL eval --model $d/policy.gairl --episodes 100 --json --threads 1 > $d.sampled.json
  echo "done s$s $(date -u +%T)" >> $OUT/log.txt
done
