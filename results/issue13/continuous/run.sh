#!/usr/bin/env bash
# GAIRL, MixGan, OptionGan and BC from 20 demonstrations of each seed's TRPO expert, on
# Pendulum-v1 and MountainCarContinuous-v0, seeds 1-5, one thread per run, JOBS runs at a
# time. The experts are side-by-side/run.sh's (`gairl expert --env E --seed S
# --eval-episodes 100`), found in EXPERTS/{pend,mcc}-gairl-sS/policy.gairl.
#   GAIRL=path/to/gairl EXPERTS=dir OUT=dir JOBS=2 bash run.sh
set -u
GAIRL=${GAIRL:-gairl}; OUT=${OUT:-continuous}; JOBS=${JOBS:-2}
EXPERTS=$(cd "${EXPERTS:?the side-by-side outputs}" && pwd)
mkdir -p "$OUT"; cd "$OUT"
printf 'env = "pendulum-v1"\neval_episodes = 100\n' > pend.toml
printf 'env = "mountaincar-continuous-v0"\neval_episodes = 100\n' > mcc.toml
for t in pend mcc; do
  env=pendulum-v1; [ $t = mcc ] && env=mountaincar-continuous-v0
  for s in 1 2 3 4 5; do
    "$GAIRL" demos --model "$EXPERTS/$t-gairl-s$s/policy.gairl" --episodes 20 --seed $s \
      --out $t-demos-s$s.json > $t-demos-s$s.log 2>&1
  done
done
jobs_list() {
  for t in pend mcc; do
    env=pendulum-v1; [ $t = mcc ] && env=mountaincar-continuous-v0
    for s in 1 2 3 4 5; do
      echo "$GAIRL bc --env $env --demos $t-demos-s$s.json --seed $s --eval-episodes 100 --out $t-bc-s$s"
      for a in gairl mixgan optiongan; do
        echo "$GAIRL --threads 1 train --config $t.toml --algo $a --demos $t-demos-s$s.json --n-demos 20 --seed $s --out $t-$a-s$s"
      done
    done
  done
}
jobs_list | while read -r cmd; do
  name=${cmd##* }
  echo "/usr/bin/time -f '%U %S %e' -o $name.time nice $cmd > $name.log 2>&1"
done | xargs -d "\n" -P "$JOBS" -n 1 bash -c
