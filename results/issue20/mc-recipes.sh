#!/bin/bash
# Recipes over 10 seeds on MountainCar-v0 (issue 20, item 4): today's expert recipe
# (`gairl expert --env mountaincar-v0`: 200 iterations of 10000 steps, every iteration run)
# against recipes/expert-mountaincar-v0-fast.toml (FVPs on every 5th sample, stop at the first
# batch mean of -110), each seed's kept policy then sampled for 200 episodes (robustness: an
# episode that ends at -200 never reached the flag). Two runs at a time, one thread each.
# Usage: mc-recipes.sh GAIRL OUT      then: python3 mc-recipes.py OUT
set -u
G=$(realpath "$1"); O=$2; R=$(cd "$(dirname "$0")/../.." && pwd)/recipes
mkdir -p "$O"; cd "$O"
one() {
  local r=$1 s=$2 flags=""; local d=${r}_s$s
  [ "$r" = fast ] && flags="--config $R/expert-mountaincar-v0-fast.toml"
  [ -e $d/summary.json ] || "$G" expert --threads 1 --env mountaincar-v0 --seed $s $flags --out $d > $d.out 2>&1
  "$G" eval --threads 1 --model $d/policy.gairl --env mountaincar-v0 --episodes 200 --seed 1000 --json > $d/eval200.json
}
export -f one; export G R
for s in 1 2 3 4 5 6 7 8 9 10; do for r in paper fast; do echo $r $s; done; done |
  xargs -P 2 -n 2 bash -c 'one "$0" "$1"'
echo "done $(date -u +%T)"
