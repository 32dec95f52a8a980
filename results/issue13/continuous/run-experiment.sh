#!/usr/bin/env bash
# The continuous-control grid (issue 13) as `gairl experiment continuous` lays it out, from
# the CLI runs of run.sh and side-by-side/run.sh.
#
# One command trains and reports everything (10 experts, then 40 runs):
#   nice gairl --threads 1 experiment continuous --out exp
#
# This script adopts finished CLI runs instead of training them again: the experiment's
# plan is those commands' recipe (trainer/tests/experiment_continuous.rs checks it, and
# that the runs are the CLI's to the bit), so a CLI run copied into the experiment's layout
# (config.toml equal) is found done. Each expert (side-by-side's EXPERTS/{pend,mcc}-gairl-sS,
# with policy.gairl and log.jsonl) goes to exp/experts/<env>-sS with its run.sh
# demonstrations (RUNS/{pend,mcc}-demos-sS.json) as demos.json; each adversarial run
# (RUNS/{pend,mcc}-{gairl,mixgan,optiongan}-sS, with log.jsonl) to exp/continuous/. What is
# missing is trained by the CLI command run.sh gives for it, into the layout. The BC runs
# are not adopted: `gairl bc` writes its own config.toml (the BC settings only), which the
# experiment does not take for its run's (task, demonstrations, episodes and settings); the
# experiment trains them itself (about a second each; the same policy.gairl as `gairl bc`).
#   GAIRL=path/to/gairl EXPERTS=dir RUNS=dir OUT=exp bash run-experiment.sh
set -eu
B=${GAIRL:-gairl}; D=${OUT:-exp}; EXPERTS=${EXPERTS:-none}; RUNS=${RUNS:-none}
mkdir -p "$D/experts" "$D/continuous"
printf 'env = "pendulum-v1"\neval_episodes = 100\n' > "$D/pend.toml"
printf 'env = "mountaincar-continuous-v0"\neval_episodes = 100\n' > "$D/mcc.toml"
for t in pend mcc; do
  env=pendulum-v1; [ $t = mcc ] && env=mountaincar-continuous-v0
  for s in 1 2 3 4 5; do
    E=$D/experts/$env-s$s
    if [ ! -f "$E/summary.json" ]; then
      if [ -f "$EXPERTS/$t-gairl-s$s/log.jsonl" ]; then cp -r "$EXPERTS/$t-gairl-s$s" "$E"
      else nice "$B" --threads 1 expert --env $env --seed $s --eval-episodes 100 --out "$E"; fi
    fi
    if [ ! -f "$E/demos.json" ]; then
      if [ -f "$RUNS/$t-demos-s$s.json" ]; then cp "$RUNS/$t-demos-s$s.json" "$E/demos.json"
      else nice "$B" demos --model "$E/policy.gairl" --episodes 20 --seed $s --out "$E/demos.json"; fi
    fi
    for a in gairl mixgan optiongan; do
      R=$D/continuous/$t-$a-s$s
      [ -f "$R/summary.json" ] && continue
      if [ -f "$RUNS/$t-$a-s$s/log.jsonl" ]; then cp -r "$RUNS/$t-$a-s$s" "$R"
      else nice "$B" --threads 1 train --config "$D/$t.toml" --algo $a --demos "$E/demos.json" --n-demos 20 --seed $s --out "$R"; fi
    done
  done
done
nice "$B" --threads 1 experiment continuous --out "$D"
