#!/bin/bash
# Acrobot-v1's three methods on fresh seeds with two policy sides. Usage:
#   GAIRL=path/to/gairl EXPERTS=dir OUT=runs bash run.sh VARIANT 6 7 8 9 10
# VARIANT base: the first Acrobot experiment's settings (../irl-<algo>-s1-config.toml,
# the paper's linear baseline and GAE 1), or cand: the same with the expert recipe's
# policy side (MLP baseline, GAE 0.95, entropy bonus 0.01), or long: cand with 200
# iterations instead of 100 (the expert's budget; issue 12's longer-budget try). EXPERTS: the zoo-critic-ent
# folder that ../expert-critic/run.sh wrote (the critic-recipe experts, whose policy
# files are not committed). Per seed: 20 demonstrations recorded with the seed (as the
# experiment records them), then GAIRL, MixGan and OptionGan with the seed, one thread
# each, into OUT/VARIANT/<algo>-s<seed>. Then: python3 collect.py GAIRL EXPERTS OUT.
set -u
V=$1; shift
B=${GAIRL:-gairl}; OUT=${OUT:-runs}; EXPERTS=${EXPERTS:?the critic-recipe experts folder}
for s in "$@"; do
  E=$EXPERTS/s$s
  D=$OUT/demos-s$s.json
  [ -f $D ] || $B demos --model $E/policy.gairl --episodes 20 --seed $s --threads 1 --out $D > /dev/null 2>&1
  for a in gairl mixgan optiongan; do
    R=$OUT/$V/$a-s$s
    [ -f $R/summary.json ] && continue
    mkdir -p $OUT/$V
    C=$OUT/$V/$a-s$s.toml
    grep -v '^#' ../irl-$a-s1-config.toml | sed "s/^seed = 1$/seed = $s/" > $C
    if [ $V != base ]; then
      sed -i 's/^gae_lambda = 1.0$/gae_lambda = 0.95/; s/^baseline = "auto"$/baseline = "mlp"/; s/^entropy_coef = 0.0$/entropy_coef = 0.01/' $C
    fi
    [ $V = long ] && sed -i 's/^iterations = 100$/iterations = 200/' $C
    nice -n 5 $B train --config $C --demos $D --threads 1 --out $R > $R.log 2>&1
  done
done
