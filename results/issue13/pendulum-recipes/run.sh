#!/usr/bin/env bash
# Three adversarial budgets on Pendulum-v1 for GAIRL, MixGan and OptionGan, on fresh seeds
# 6-10 (not the reported seeds 1-5): v0 is TrainConfig::for_env's (100 iterations of 2000
# steps), v1 twice the iterations, v2 batches of 5000 steps, v3 the default budget with
# GAIL's cost form log D instead of the default reward form D; then one change each to the
# default: v4 discount 0.99, v5 windows of 2 states, v6 a discriminator update every 2
# iterations instead of 6. v5 is then checked on the reported seeds 1-5 (w2-seeds1-5/,
# with the demonstrations of the experiment's experts: DEMOS15=dir of demos-s1..5.json). Experts and their 20
# demonstrations as results/issue13/side-by-side and continuous/run.sh make them.
#   GAIRL=path/to/gairl OUT=dir JOBS=2 bash run.sh
set -u
GAIRL=${GAIRL:-gairl}; OUT=${OUT:-pendulum-recipes}; JOBS=${JOBS:-2}
mkdir -p "$OUT"; cd "$OUT"
for s in 6 7 8 9 10; do
  nice "$GAIRL" --threads 1 expert --env pendulum-v1 --seed $s --eval-episodes 100 \
    --out experts/expert-s$s > expert-s$s.log 2>&1
  "$GAIRL" demos --model experts/expert-s$s/policy.gairl --episodes 20 --seed $s \
    --out demos-s$s.json > demos-s$s.log 2>&1
done
variant() { # name, extra TOML lines
  mkdir -p "$1"; printf 'env = "pendulum-v1"\neval_episodes = 100\n%b' "$2" > "$1/cfg.toml"
  for s in 6 7 8 9 10; do for a in gairl mixgan optiongan; do
    echo "/usr/bin/time -f '%U %S %e' -o $1/$a-s$s.time nice $GAIRL --threads 1 train --config $1/cfg.toml --algo $a --demos demos-s$s.json --n-demos 20 --seed $s --out $1/$a-s$s > $1/$a-s$s.log 2>&1"
  done; done | xargs -d "\n" -P "$JOBS" -n 1 bash -c
}
variant v0 ""
variant v1 "iterations = 200\n"
variant v2 "batch_steps = 5000\n"
variant v3 'reward_form = "log-d"\n'
variant v4 "[policy]\ngamma = 0.99\n"
variant v5 "window = 2\n"
variant v6 "[schedule]\nkind = \"fixed\"\nepochs = 3\nevery = 2\n"
if [ -n "${DEMOS15:-}" ]; then
  d=w2-seeds1-5; mkdir -p $d; printf 'env = "pendulum-v1"\neval_episodes = 100\nwindow = 2\n' > $d/cfg.toml
  for s in 1 2 3 4 5; do for a in gairl mixgan optiongan; do
    echo "/usr/bin/time -f '%U %S %e' -o $d/$a-s$s.time nice $GAIRL --threads 1 train --config $d/cfg.toml --algo $a --demos $DEMOS15/demos-s$s.json --n-demos 20 --seed $s --out $d/$a-s$s > $d/$a-s$s.log 2>&1"
  done; done | xargs -d "\n" -P "$JOBS" -n 1 bash -c
fi
