#!/bin/bash
# Acrobot-v1, 5 seeds (issue 12), as results/acrobot-v1/experiment-linear/ was made (the
# first experiment, with the recipes of then: recipes/expert-acrobot-v1-linear.toml for the
# experts and the paper's linear baseline for the methods; today's experiment is one command,
# see RESULTS.md).
#
# One command trains and reports everything (5 experts, then 15 runs; about 70 minutes of
# training on one thread of a shared 2-core machine):
#   nice gairl --threads 1 experiment acrobot --out exp
#
# What was run: the same runs through the CLI (binary of commit 986b9f1, before the
# experiment existed, to start early), written in the experiment's layout, so that
# `gairl experiment acrobot --out exp` (commit 61caa6d) then found all 5 experts and 15 runs
# done with its own settings (config.toml equal) and only wrote the report. The experts of
# seeds 4 and 5 ran first as s4-200, s5-200 and were moved to exp/experts/acrobot-v1-s4, -s5.
B=${GAIRL:-gairl}
D=exp; mkdir -p $D/experts $D/acrobot
for s in 4 5 1 2 3; do
  E=$D/experts/acrobot-v1-s$s
  [ -f $E/summary.json ] || nice $B expert --env acrobot-v1 --seed $s --iterations 200 --eval-episodes 100 --threads 1 --out $E > logs-expert-s$s.log 2>&1
done
for s in 1 2 3 4 5; do
  E=$D/experts/acrobot-v1-s$s
  [ -f $E/demos.json ] || nice $B demos --model $E/policy.gairl --episodes 20 --seed $s --threads 1 --out $E/demos.json > logs-demos-s$s.log 2>&1
done
for s in 1 2 3 4 5; do for a in gairl mixgan optiongan; do
  R=$D/acrobot/$a-s$s
  [ -f $R/summary.json ] || nice $B train --env acrobot-v1 --algo $a --demos $D/experts/acrobot-v1-s$s/demos.json --n-demos 20 --seed $s --iterations 100 --batch-steps 5000 --threads 1 --out $R > logs-$a-s$s.log 2>&1
done; done
nice $B --threads 1 experiment acrobot --out $D
