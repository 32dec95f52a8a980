#!/usr/bin/env bash
# Side by side, one thread each, runs interleaved (peer, gairl, peer, ...):
# sb3-contrib TRPO (zoo hyperparameters, results/issue13/peer/peer_trpo_continuous.py) and
# `gairl expert` on MountainCarContinuous-v0 and Pendulum-v1, seeds 1-5.
#   GAIRL=path/to/gairl PY=/path/to/venv/bin/python OUT=dir bash run.sh
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
GAIRL=${GAIRL:-gairl}; PY=${PY:-python3}; OUT=${OUT:-side-by-side}
PEER=$HERE/../peer/peer_trpo_continuous.py
mkdir -p "$OUT"; cd "$OUT"
T='%U %S %e'
for s in ${SEEDS:-1 2 3 4 5}; do
  uptime > mcc-peer-s$s.uptime
  OMP_NUM_THREADS=1 NT=1 /usr/bin/time -f "$T" -o mcc-peer-s$s.time nice "$PY" "$PEER" --env MountainCarContinuous-v0 \
    --seed $s --max-steps 100000 --target 90 --every 2 --out mcc-peer-s$s > mcc-peer-s$s.log 2>&1
  uptime > mcc-gairl-s$s.uptime
  /usr/bin/time -f "$T" -o mcc-gairl-s$s.time nice "$GAIRL" --threads 1 expert --env mountaincar-continuous-v0 \
    --seed $s --eval-episodes 100 --out mcc-gairl-s$s > mcc-gairl-s$s.log 2>&1
  uptime > pend-peer-s$s.uptime
  OMP_NUM_THREADS=1 NT=1 /usr/bin/time -f "$T" -o pend-peer-s$s.time nice "$PY" "$PEER" --env Pendulum-v1 \
    --seed $s --max-steps 100000 --target -200 --out pend-peer-s$s > pend-peer-s$s.log 2>&1
  uptime > pend-gairl-s$s.uptime
  /usr/bin/time -f "$T" -o pend-gairl-s$s.time nice "$GAIRL" --threads 1 expert --env pendulum-v1 \
    --seed $s --eval-episodes 100 --out pend-gairl-s$s > pend-gairl-s$s.log 2>&1
done
