#!/bin/bash
# Issue 20's side-by-side queue (after queue.sh): gairl with --target (stop at the expert
# level) and the short-batch recipe against sb3-contrib TRPO and imitation's GAIL, runs
# interleaved, one thread each (plus gairl --threads 2 runs), on a shared machine (the load
# before every run is in logs/NAME.uptime, and every 5 s in logs/loadavg.tsv).
#   PEERS  work folder (venv/, venv-modern/, scripts/); GAIRL  the gairl release binary
set -u
cd "${PEERS:?set PEERS}"
: "${GAIRL:?set GAIRL}"
M=./venv-modern/bin/python
O=./venv/bin/python
export NT=1
mkdir -p runs logs
(while :; do echo "$(date +%s) $(cat /proc/loadavg)"; sleep 5; done) >> logs/loadavg.tsv &
SAMPLER=$!
trap 'kill $SAMPLER 2>/dev/null' EXIT
run() {
  local name=$1; shift
  uptime > "logs/$name.uptime"
  echo "$(date +%T) start $name load $(cut -d' ' -f1-3 /proc/loadavg)" >> logs/queue.status
  /usr/bin/time -v -o "logs/$name.time" "$@" > "logs/$name.out" 2> "logs/$name.err"
  echo "$(date +%T) end   $name rc=$? $(grep 'Elapsed (wall' "logs/$name.time" | awk '{print $NF}')" >> logs/queue.status
}
greedy() { # NAME MODEL ENV EPISODES
  run eval_$1 "$GAIRL" eval --threads 1 --model $2 --env $3 --episodes $4 --seed 100 --greedy --json
}
# The fast CartPole-v1 expert recipe (2000-step batches, FVPs on every 5th sample, target 475).
FAST="--config /work/wt/h20/recipes/expert-cartpole-v1-fast.toml"
PHASE=${PHASE:-cp}
if [ "$PHASE" = cp ]; then
for i in 0 1 2 3 4; do
  s=$((i + 1))
  run trpo_cp_s$i timeout 600 $M scripts/train_trpo.py --env CartPole-v1 --seed $i \
    --max-steps 200000 --target 475 --stop 1 --every 1 --rmax 500 --out runs/trpo_cp_s$i
  run gx_paper_s$s timeout 600 "$GAIRL" expert --threads 1 --env cartpole-v1 --seed $s --target 475 --out runs/gx_paper_s$s
  greedy gx_paper_s$s runs/gx_paper_s$s/policy.gairl cartpole-v1 20
  run gx_fast_s$s timeout 600 "$GAIRL" expert --threads 1 --env cartpole-v1 --seed $s --target 475 $FAST --out runs/gx_fast_s$s
  greedy gx_fast_s$s runs/gx_fast_s$s/policy.gairl cartpole-v1 20
  run gx_fast_t2_s$s timeout 600 "$GAIRL" expert --threads 2 --env cartpole-v1 --seed $s --target 475 $FAST --out runs/gx_fast_t2_s$s
done
fi
if [ "$PHASE" = gail ]; then
[ -e runs/expert_trpo_cp_old_s0.zip ] || run trpo_cp_old_s0_full timeout 900 $O scripts/train_trpo.py --env CartPole-v1 --seed 0 \
  --max-steps 100000 --target 475 --stop 0 --every 5 --rmax 500 \
  --save runs/expert_trpo_cp_old_s0 --out runs/trpo_cp_old_s0_full
run gairl_demos_cp1 "$GAIRL" demos --threads 1 --model runs/gx_paper_s1/policy.gairl \
  --env cartpole-v1 --episodes 20 --seed 0 --out runs/gairl_demos_cp1.json
for i in 0 1 2; do
  s=$((i + 1))
  run gt_cp1_s$s timeout 600 "$GAIRL" train --threads 1 --algo gairl --env cartpole-v1 \
    --demos runs/gairl_demos_cp1.json --n-demos 20 --iterations 40 --target 475 --seed $s --out runs/gt_cp1_s$s
  run gt_cp1_t2_s$s timeout 600 "$GAIRL" train --threads 2 --algo gairl --env cartpole-v1 \
    --demos runs/gairl_demos_cp1.json --n-demos 20 --iterations 40 --seed $s --out runs/gt_cp1_full_t2_s$s
  run gail_bc_s$i timeout 900 $O scripts/gail_bc.py --expert runs/expert_trpo_cp_old_s0 --seed $i \
    --max-steps 2000000 --cap 480 --out runs/gail_bc_s$i
done
for s in 4 5; do
  run gt_cp1_s$s timeout 600 "$GAIRL" train --threads 1 --algo gairl --env cartpole-v1 \
    --demos runs/gairl_demos_cp1.json --n-demos 20 --iterations 40 --target 475 --seed $s --out runs/gt_cp1_s$s
done
fi
if [ "$PHASE" = mc ]; then
run trpo_mc_s0 timeout 900 $M scripts/train_trpo.py --env MountainCar-v0 --seed 0 \
  --max-steps 100000 --target -110 --stop 0 --every 1000 --n-eval 100 --out runs/trpo_mc_s0
run gx_mc_s1 timeout 900 "$GAIRL" expert --threads 1 --env mountaincar-v0 --seed 1 --target -110 --out runs/gx_mc_s1
greedy gx_mc_s1 runs/gx_mc_s1/policy.gairl mountaincar-v0 100
run gairl_demos_mc "$GAIRL" demos --threads 1 --model runs/gx_mc_s1/policy.gairl \
  --env mountaincar-v0 --episodes 50 --seed 0 --out runs/gairl_demos_mc.json
# Table 1's GAIRL run on MountainCar (the experiment's settings: 100 x 10000 steps, 50 demos)
for t in 1 2; do
  run gt_mc_table1_t$t timeout 900 "$GAIRL" train --threads $t --algo gairl --env mountaincar-v0 \
    --demos runs/gairl_demos_mc.json --n-demos 50 --iterations 100 --batch-steps 10000 \
    --seed 1 --out runs/gt_mc_table1_t$t
done
fi
echo done > logs/queue-$PHASE.done
if [ "$PHASE" = gail1 ]; then # the short version run here (one GAIL seed: ~4 min each under load 10)
run gairl_demos_cp1 "$GAIRL" demos --threads 1 --model runs/gx_paper_s1/policy.gairl \
  --env cartpole-v1 --episodes 20 --seed 0 --out runs/gairl_demos_cp1.json
gt() { run gt_cp1_s$1 timeout 600 "$GAIRL" train --threads 1 --algo gairl --env cartpole-v1 \
    --demos runs/gairl_demos_cp1.json --n-demos 20 --iterations 40 --target 475 --seed $1 --out runs/gt_cp1_s$1; }
gt 1
run gail_bc_s0 timeout 900 $O scripts/gail_bc.py --expert runs/expert_trpo_cp_old_s0 --seed 0 \
    --max-steps 2000000 --cap 480 --out runs/gail_bc_s0
gt 2
run gt_cp1_t2_s1 timeout 600 "$GAIRL" train --threads 2 --algo gairl --env cartpole-v1 \
    --demos runs/gairl_demos_cp1.json --n-demos 20 --iterations 40 --seed 1 --out runs/gt_cp1_t2_s1
gt 3
gt 4
gt 5
echo done > logs/queue-gail1.done
fi
