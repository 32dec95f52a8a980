#!/usr/bin/env bash
# A real single-node Slurm on this machine: `gairl experiment table1 --quick --slurm --submit`
# must end with the same models and tables as the in-process `gairl experiment table1 --quick`.
#
# Needs root (installs slurm-wlm and munge, runs the daemons). Everything else lives in a temp
# folder; the daemons it starts are stopped on exit. Ends with `N passed, M failed`.
#   GAIRL_BIN=path/to/gairl bash .ci/slurm.sh   # reuse a built binary
set -uo pipefail
cd "$(dirname "$0")/.."
t_start=$(date +%s)
passed=0
failed=0
check() { # check NAME COMMAND...: one passed/failed line
  local name=$1
  shift
  if "$@"; then
    passed=$((passed + 1))
    echo "ok   $name"
  else
    failed=$((failed + 1))
    echo "FAIL $name"
  fi
}
finish() {
  echo "$passed passed, $failed failed ($(($(date +%s) - t_start)) s in all)"
  [ "$failed" = 0 ] && [ "$passed" -gt 0 ]
  exit $?
}

# ---------------------------------------------------------------- install
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends slurm-wlm munge >/dev/null
fi
installed() { command -v sbatch slurmctld slurmd munged >/dev/null; }
check "slurm-wlm and munge installed" installed
[ "$failed" = 0 ] || finish

# ---------------------------------------------------------------- the binary
# The release build .ci/cross.sh makes for its training check (no LTO): built once, reused.
if [ -z "${GAIRL_BIN:-}" ]; then
  host=$(rustc -vV | sed -n 's/^host: //p')
  td=${CARGO_TARGET_DIR:-$PWD/target}/cross-train
  CARGO_TARGET_DIR=$td CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 \
    CARGO_PROFILE_RELEASE_DEBUG=0 cargo build -q --release -p gairl-trainer --bin gairl \
    --target "$host" || exit 1
  GAIRL_BIN=$td/$host/release/gairl
fi
GAIRL_BIN=$(realpath "$GAIRL_BIN")
check "gairl binary $GAIRL_BIN" test -x "$GAIRL_BIN"

# ---------------------------------------------------------------- daemons
S=$(mktemp -d /tmp/gairl-slurm.XXXXXX)
chmod 700 "$S"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
  done
  [ -n "${KEEP:-}" ] || rm -rf "$S"
}
trap cleanup EXIT
node=$(hostname -s)
mem=$(awk '/^MemTotal:/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)
mkdir -p "$S/state" "$S/spool" "$S/munge"
chmod 700 "$S/munge"
# A munge key of our own, and a munged on its own socket.
dd if=/dev/urandom of="$S/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$S/munge/munge.key"
munged --force --key-file="$S/munge/munge.key" --socket="$S/munge/munge.sock" \
  --pid-file="$S/munge/munged.pid" --log-file="$S/munge/munged.log" \
  --seed-file="$S/munge/munged.seed"
check "munged started" test -S "$S/munge/munge.sock"
[ -f "$S/munge/munged.pid" ] && pids+=("$(cat "$S/munge/munged.pid")")
export SLURM_CONF=$S/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=gairl-ci
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$S/munge/munge.sock
SlurmUser=root
SlurmdUser=root
# No cgroups: plain process tracking, no task binding.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
# A failed dependency cancels the jobs waiting on it instead of leaving them pending.
DependencyParameters=kill_invalid_depend
# Finished jobs stay visible to scontrol for the checks below.
MinJobAge=3600
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/slurmctld.log
SlurmdLogFile=$S/slurmd.log
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=ci Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF" -i
slurmd -f "$SLURM_CONF" -N "$node"
for f in slurmctld slurmd; do
  for _ in $(seq 50); do [ -s "$S/$f.pid" ] && break; sleep 0.1; done
  [ -s "$S/$f.pid" ] && pids+=("$(cat "$S/$f.pid")")
done
idle=0
for _ in $(seq 60); do
  if sinfo -h -N -o %t 2>/dev/null | grep -qx idle; then idle=1; break; fi
  sleep 1
done
check "single-node Slurm up ($node, $(nproc) CPUs, $mem MB)" test $idle = 1
if [ $idle != 1 ]; then
  tail -5 "$S/slurmctld.log" "$S/slurmd.log"
  finish
fi

# ---------------------------------------------------------------- the sweep on Slurm
sweep=$S/sweep
t0=$(date +%s)
"$GAIRL_BIN" experiment table1 --quick --out "$sweep" --slurm --submit | tee "$S/submit.txt"
ids=$(sed -n 's/^submitted: experts \([0-9]*\), runs \([0-9]*\) .*, report \([0-9]*\)$/\1 \2 \3/p' "$S/submit.txt")
read -r j_experts j_runs j_report <<<"$ids"
check "submitted three chained jobs ($ids)" test -n "${j_report:-}"
[ -n "${j_report:-}" ] || finish
deadline=$((t0 + 600))
while squeue -h -j "$j_experts,$j_runs,$j_report" 2>/dev/null | grep -q .; do
  [ "$(date +%s)" -lt $deadline ] || break
  sleep 2
done
t_slurm=$(($(date +%s) - t0))
state() { scontrol -o show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | sort -u | tr '\n' ' '; }
echo "Slurm sweep: $t_slurm s; experts $(state "$j_experts"), runs $(state "$j_runs"), report $(state "$j_report")"
check "report job completed within 10 minutes" test "$(state "$j_report")" = "COMPLETED "
check "every array task completed" test "$(state "$j_runs")" = "COMPLETED "
if [ "$(state "$j_report")" != "COMPLETED " ]; then
  tail -3 "$sweep"/table1/slurm/logs/* 2>/dev/null
fi

# ---------------------------------------------------------------- the same sweep in process
local=$S/local
t0=$(date +%s)
"$GAIRL_BIN" experiment table1 --quick --out "$local" >"$S/local.txt" 2>&1
check "local sweep" test $? = 0
t_local=$(($(date +%s) - t0))
echo "local sweep: $t_local s"

# ---------------------------------------------------------------- same bits
models() { (cd "$1" && find . -name model.gairl -o -name policy.gairl | sort); }
check "same model files on both sides ($(models "$local" | wc -l))" \
  test "$(models "$sweep")" = "$(models "$local")" -a -n "$(models "$local")"
same_models() {
  local f
  for f in $(models "$local"); do cmp -s "$local/$f" "$sweep/$f" || { echo "   differs: $f"; return 1; }; done
}
check "every model.gairl and policy.gairl byte-identical" same_models
for f in table1.md table1.csv curves.csv table1-curves.svg; do
  check "table1/$f identical" cmp "$local/table1/$f" "$sweep/table1/$f"
done
# runs.csv: equal but for the training time of each run and the folder it is in.
strip() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "train_time_s" || $i == "dir") d[i] = 1 }
    { s = ""; for (i = 1; i <= NF; i++) if (!(i in d)) s = s $i ","; print s }' "$1"
}
check "table1/runs.csv identical but for train_time_s and dir" \
  diff <(strip "$local/table1/runs.csv") <(strip "$sweep/table1/runs.csv")

# ---------------------------------------------------------------- resubmitting does nothing
"$GAIRL_BIN" experiment table1 --quick --out "$sweep" --slurm --submit >"$S/resubmit.txt"
ids=$(sed -n 's/^submitted: experts \([0-9]*\), runs \([0-9]*\) .*, report \([0-9]*\)$/\1 \2 \3/p' "$S/resubmit.txt")
read -r r_experts r_runs r_report <<<"$ids"
t0=$(date +%s)
while squeue -h -j "$r_experts,$r_runs,$r_report" 2>/dev/null | grep -q .; do
  [ "$(date +%s)" -lt $((t0 + 300)) ] || break
  sleep 2
done
echo "resubmitted sweep: $(($(date +%s) - t0)) s"
check "resubmitted sweep completed" test "$(state "$r_report")" = "COMPLETED "
tasks=$(ls "$sweep"/table1/slurm/logs/run-"$r_runs"_*.out 2>/dev/null | wc -l)
check "resubmitted tasks ($tasks) found every run done" \
  test "$(cat "$sweep"/table1/slurm/logs/run-"$r_runs"_*.out | grep -c 'already done')" = "$tasks" -a "$tasks" -gt 0
same_models
check "models unchanged after the resubmission" test $? = 0
echo "wall time: Slurm sweep $t_slurm s, local sweep $t_local s"
finish
