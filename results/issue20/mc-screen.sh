#!/bin/bash
# MountainCar-v0 expert candidates on screening seeds: TAG SEEDS... -- FLAGS...
set -u
G=${GAIRL:-gairl}
TAG=$1; shift; SEEDS=(); while [ "$1" != "--" ]; do SEEDS+=($1); shift; done; shift
mkdir -p ${OUT:-.} && cd ${OUT:-.}
for s in "${SEEDS[@]}"; do
  d=runs/$TAG-s$s; rm -rf $d; mkdir -p runs
  /usr/bin/time -f "%e wall %U user %S sys" -o $d.time $G expert --env mountaincar-v0 --seed $s --target -110 --threads 1 "$@" --out $d > $d.stdout 2>&1
  $G eval --model $d/policy.gairl --episodes 100 --greedy --json --threads 1 > $d.greedy.json
  $G eval --model $d/policy.gairl --episodes 100 --json --threads 1 > $d.sampled.json
  echo "$TAG s$s $(cat $d.time) $(python3 -c "import json;print(json.load(open('$d/summary.json'))['iterations'], json.load(open('$d.greedy.json'))['mean'], json.load(open('$d.sampled.json'))['mean'])")" >> log.txt
done
