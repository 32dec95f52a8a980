# CartPole-v1 expert to 475: sb3-contrib TRPO (zoo) vs gairl's fast recipe with AVX2 (auto) and portable, interleaved, one thread each
# Run in an empty folder; G is the release gairl binary (first session: main at 8ca68b0), M the
# modern peer venv's python; the second session (stop 32) set both from the environment.
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 NT=1
M=${M:-/work/venvs/modern/bin/python}; G=${G:-/tmp/bits/gairl-new}; P=${P:-$(cd "$(dirname "$0")/../../peers" && pwd)}; FAST="--config $(cd "$(dirname "$0")/../../.." && pwd)/recipes/expert-cartpole-v1-fast.toml"
for i in 0 1 2 3 4; do s=$((i+1))
  /usr/bin/time -f "%U %S %e" -o trpo_s$i.time timeout 600 $M $P/train_trpo.py --env CartPole-v1 --seed $i --max-steps 200000 --target 475 --stop 1 --every 1 --rmax 500 --out trpo_s$i > trpo_s$i.log 2>&1
  /usr/bin/time -f "%U %S %e" -o fast_s$s.time $G expert --threads 1 --env cartpole-v1 --seed $s --target 475 $FAST --out fast_s$s > fast_s$s.log 2>&1
  GAIRL_CPU=portable /usr/bin/time -f "%U %S %e" -o fastp_s$s.time $G expert --threads 1 --env cartpole-v1 --seed $s --target 475 $FAST --out fastp_s$s > fastp_s$s.log 2>&1
  $G eval --threads 1 --model fast_s$s/policy.gairl --env cartpole-v1 --episodes 20 --seed 100 --greedy --json > fast_s$s.eval.json
done
echo DONE > done
