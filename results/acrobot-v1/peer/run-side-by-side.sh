#!/bin/bash
# Acrobot-v1, gairl's expert and the sb3-contrib TRPO peer side by side (issue 12), seeds 1-5.
# For each seed the peer and gairl run at the same time (one thread each), so that the
# machine's background load hits both alike; the seeds run one after another.
#   GAIRL=path/to/release/gairl PY=/work/venvs/modern/bin/python OUT=runs bash run-side-by-side.sh
# gairl: the unchanged CLI recipe (200 x 5000 steps, best batch kept), evaluated by the
# expert over 100 sampled episodes, then by `gairl eval` over 100 sampled and 100 greedy.
# SEEDS picks the seeds (default 1 2 3 4 5). For results/acrobot-v1/peer/ the seeds ran as
# separate copies (SEEDS=3, SEEDS=4, SEEDS=5 at once, after 1 and 2) to finish in time on a
# loaded machine; the peer of seed 1 started 13 minutes before its gairl run.
# Then: python3 summarize.py runs
B=${GAIRL:-gairl}; PY=${PY:-python3}; HERE=$(cd "$(dirname "$0")" && pwd)
D=${OUT:-runs}; mkdir -p $D
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
peer() {
  [ -f $D/peer-s$1.json ] || nice $PY $HERE/peer_trpo_acrobot.py --seed $1 --out $D/peer-s$1 > $D/peer-s$1.log 2>&1
}
expert() {
  local E=$D/gairl-s$1
  [ -f $E/summary.json ] || nice $B --threads 1 expert --env acrobot-v1 --seed $1 --eval-episodes 100 --out $E > $D/gairl-s$1.log 2>&1
  nice $B --threads 1 eval --model $E/policy.gairl --episodes 100 --seed $1 --json > $D/gairl-s$1-eval-sampled.json
  nice $B --threads 1 eval --model $E/policy.gairl --episodes 100 --seed $1 --greedy --json > $D/gairl-s$1-eval-greedy.json
}
for s in ${SEEDS:-1 2 3 4 5}; do
  peer $s & expert $s & wait
done
echo ALL-DONE
