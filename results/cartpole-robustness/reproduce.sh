#!/usr/bin/env bash
# How often do CartPole-v0 policies trained for Table 1's 30 iterations fail under
# sampled actions? Trains GAIRL, MixGan and OptionGan on seeds 1-10 with the defaults,
# with the MLP baseline and with an entropy bonus, plus TRPO experts on the true reward
# after 30 and 60 iterations, and evaluates every final policy on 200 sampled episodes.
#
#   results/cartpole-robustness/reproduce.sh DEMOS OUT
#
# DEMOS: CartPole-v0 expert demonstrations, e.g. `runs/experts/cartpole-v0-s1/demos.json`
# from `gairl experiment table1 --out runs`. Writes OUT/robustness.csv; finished runs in
# OUT are kept, so an interrupted call can simply be repeated. About 15 minutes on 2 cores.
set -euo pipefail
demos=${1:?usage: reproduce.sh DEMOS OUT}
out=${2:?usage: reproduce.sh DEMOS OUT}
gairl=${GAIRL:-target/release/gairl}
[ -x "$gairl" ] || cargo build --release -q -p gairl-trainer
mkdir -p "$out"

jobs=()
for variant in default mlp entropy; do
    for algo in gairl mixgan optiongan; do
        for seed in $(seq 1 10); do jobs+=("train $variant $algo $seed"); done
    done
done
for iters in 30 60; do
    for seed in 1 2 3 4 5; do jobs+=("expert it$iters expert $seed"); done
done

run_one() {
    local kind=$1 variant=$2 algo=$3 seed=$4 dir="$out/$2-$3-s$4"
    [ -f "$dir/summary.json" ] && return 0
    local flags=()
    case $variant in
        mlp) flags=(--baseline mlp) ;;
        entropy) flags=(--entropy-coef 0.01) ;;
        it*) flags=(--iterations "${variant#it}") ;;
    esac
    if [ "$kind" = train ]; then
        "$gairl" --threads 1 train --algo "$algo" --env cartpole-v0 --demos "$demos" \
            --seed "$seed" "${flags[@]}" --out "$dir" > "$dir.log" 2>&1
    else
        "$gairl" --threads 1 expert --env cartpole-v0 --seed "$seed" "${flags[@]}" \
            --out "$dir" > "$dir.log" 2>&1
    fi
}
export -f run_one
export out demos gairl
printf '%s\n' "${jobs[@]}" | xargs -P 2 -L 1 bash -c 'run_one "$@"' _

csv="$out/robustness.csv"
echo "variant,method,seed,eval20_mean,failed_of_200,eval200_mean" > "$csv.tmp"
for job in "${jobs[@]}"; do
    read -r kind variant algo seed <<< "$job"
    dir="$out/$variant-$algo-s$seed"
    model=$dir/model.gairl
    [ "$kind" = expert ] && model=$dir/policy.gairl
    "$gairl" --threads 1 eval --model "$model" --episodes 200 --seed 99 --json > "$dir.eval.json"
    python3 - "$dir/summary.json" "$dir.eval.json" "$variant,$algo,$seed" >> "$csv.tmp" <<'PY'
import json, sys
e20 = json.load(open(sys.argv[1]))["eval"]["mean"]
e200 = json.load(open(sys.argv[2]))
failed = sum(1 for r in e200["returns"] if r < 200)
print(f"{sys.argv[3]},{e20},{failed},{e200['mean']}")
PY
done
mv "$csv.tmp" "$csv"
echo "wrote $csv"
