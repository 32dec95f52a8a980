# GAIRL from 20 CartPole-v1 demonstrations to a batch mean of 475 vs imitation's GAIL, quiet machine, one thread each
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 NT=1
O=/work/venvs/imitation/bin/python; G=/tmp/bits/gairl-new; P=${P:-$(cd "$(dirname "$0")/../../peers" && pwd)}
t() { local n=$1; shift; /usr/bin/time -f "%U %S %e" -o $n.time "$@" > $n.log 2>&1; }
[ -e expert_trpo_cp_old_s0.zip ] || t trpo_old timeout 900 $O $P/train_trpo.py --env CartPole-v1 --seed 0 --max-steps 100000 --target 475 --stop 0 --every 5 --rmax 500 --save expert_trpo_cp_old_s0 --out trpo_old
t gx $G expert --threads 1 --env cartpole-v1 --seed 1 --target 475 --out gx
t demos $G demos --threads 1 --model gx/policy.gairl --env cartpole-v1 --episodes 20 --seed 0 --out demos.json
for i in 0 1 2 3 4; do s=$((i+1))
  t gt_s$s timeout 600 $G train --threads 1 --algo gairl --env cartpole-v1 --demos demos.json --n-demos 20 --iterations 40 --target 475 --seed $s --out gt_s$s
  t gail_s$i timeout 600 $O $P/gail_bc.py --expert expert_trpo_cp_old_s0 --seed $i --max-steps 2000000 --cap 480 --out gail_s$i
done
echo DONE > done
