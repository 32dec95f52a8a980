# The second quiet session (2026-12-21): the sb3 expert and gairl's expert again (their
# files were not kept), GAIRL seeds 1-5 again, and the two GAIL seeds run.sh did not finish
# (seeds 3 and 4, i.e. gail_s3, gail_s4). One thread each, one run at a time.
#   O=venv-imitation/bin/python G=target/release/gairl P=../shared/peers bash run2.sh
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 NT=1
: "${O:?imitation venv python}" "${G:?gairl binary}" "${P:?peers scripts folder}"
t() { local n=$1; shift; /usr/bin/time -f "%U %S %e" -o $n.time "$@" > $n.log 2>&1; }
[ -e expert_trpo_cp_old_s0.zip ] || t trpo_old timeout 900 $O $P/train_trpo.py --env CartPole-v1 --seed 0 --max-steps 100000 --target 475 --stop 0 --every 5 --rmax 500 --save expert_trpo_cp_old_s0 --out trpo_old
t gx $G expert --threads 1 --env cartpole-v1 --seed 1 --target 475 --out gx
t demos $G demos --threads 1 --model gx/policy.gairl --env cartpole-v1 --episodes 20 --seed 0 --out demos.json
for s in 1 2 3 4 5; do
  t gt_s$s timeout 600 $G train --threads 1 --algo gairl --env cartpole-v1 --demos demos.json --n-demos 20 --iterations 40 --target 475 --seed $s --out gt_s$s
done
for i in 3 4; do
  t gail_s$i timeout 900 $O $P/gail_bc.py --expert expert_trpo_cp_old_s0 --seed $i --max-steps 2000000 --cap 480 --out gail_s$i
done
echo DONE > done
