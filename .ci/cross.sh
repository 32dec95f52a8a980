#!/usr/bin/env bash
# Cross-target bit-exactness: installs what a fresh machine lacks, then
#   * Linux targets under user-mode QEMU (i686 natively): the core's and the runtime's tests,
#     among them the Gymnasium replay and the golden fixtures (runtime/tests/golden.rs);
#   * bare-metal firmware under qemu-system with semihosting (firmware/): every golden
#     fixture replayed on the target by gairl_runtime::golden::verify;
#   * the training check: `gairl expert` and `gairl train` under aarch64 emulation must
#     write the same model bytes as on this x86_64 host;
#   * the footprint probe (firmware/src/bin/step.rs): code size, RAM, instructions per step.
# Every value is compared bit for bit on the target (NaN as "is NaN"); this script counts
# one check per target and kind, prints a table and ends with `N passed, M failed`.
# Exit status: non-zero if any check failed. docs/embedded.md explains every step.
#
# Environment: CARGO_TARGET_DIR (default <repo>/target), GAIRL_CROSS_CACHE (default
# ~/.cache/gairl-cross: QEMU 10 user-mode binaries), GAIRL_CROSS_SKIP_INSTALL=1 (use what
# is installed), GAIRL_CROSS_ONLY=firmware,footprint (a developer's switch, never set by CI:
# run only the named parts: linux, firmware, footprint, training) and GAIRL_CROSS_BARE="t1 t2"
# (the bare-metal targets to build; default all four).
set -uo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}
TD=$CARGO_TARGET_DIR
LOGS=$TD/cross
CACHE=${GAIRL_CROSS_CACHE:-${HOME:-/root}/.cache/gairl-cross}
mkdir -p "$LOGS" "$CACHE"
T0=$(date +%s)
HOST=$(rustc -vV | sed -n 's/^host: //p')

LINUX64=(aarch64-unknown-linux-gnu s390x-unknown-linux-gnu)
LINUX32=(i686-unknown-linux-gnu armv7-unknown-linux-gnueabihf powerpc-unknown-linux-gnu)
BARE=(thumbv7em-none-eabihf thumbv7m-none-eabi thumbv6m-none-eabi riscv32imac-unknown-none-elf)
[ -n "${GAIRL_CROSS_BARE:-}" ] && read -r -a BARE <<<"$GAIRL_CROSS_BARE"
part() { [ -z "${GAIRL_CROSS_ONLY:-}" ] || [[ ",$GAIRL_CROSS_ONLY," == *",$1,"* ]]; }
APT_PACKAGES=(qemu-system-arm qemu-system-misc binutils-arm-none-eabi
  gcc-aarch64-linux-gnu libc6-dev-arm64-cross gcc-arm-linux-gnueabihf libc6-dev-armhf-cross
  gcc-powerpc-linux-gnu libc6-dev-powerpc-cross gcc-s390x-linux-gnu libc6-dev-s390x-cross
  gcc-i686-linux-gnu libc6-dev-i386-cross)
# User-mode emulators taken from QEMU 10 (bookworm-backports): 7.2 mis-emulates s390x's
# MDEB/MDEBR and rejects the POWER9 `mffscrni` that glibc's powerpc cos() executes.
QEMU_USER=(qemu-aarch64 qemu-arm qemu-ppc qemu-s390x)

# ---------------------------------------------------------------- bookkeeping
NAMES=() STATUS=() DETAIL=()
record() { # name pass|fail|ok detail ("ok": a step that is not a check, e.g. an install)
  NAMES+=("$1") STATUS+=("$2") DETAIL+=("$3")
  printf '   %-4s %-44s %s\n' "$2" "$1" "$3"
}
phase() { printf '\n== %s (%ds)\n' "$1" $(($(date +%s) - T0)); }
elapsed() { echo "$(($(date +%s) - $1))s"; }

# ---------------------------------------------------------------- install
install_apt() {
  local missing=() p
  for p in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && { echo "apt: everything installed"; return 0; }
  local had_utils=0
  dpkg-query -W -f='${Status}' qemu-utils 2>/dev/null | grep -q "ok installed" && had_utils=1
  echo "apt: installing ${missing[*]}"
  apt-get update -qq || return 1
  # Never gcc-multilib: it removes the cross compilers.
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" \
    >"$LOGS/apt.log" 2>&1 || { tail -20 "$LOGS/apt.log"; return 1; }
  # Debian 12's qemu-system-arm replaces a newer qemu-utils of the image: put it back.
  if [ $had_utils = 1 ] && ! dpkg-query -W -f='${Status}' qemu-utils 2>/dev/null | grep -q "ok installed"; then
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends qemu-utils >>"$LOGS/apt.log" 2>&1
  fi
}

qemu_version_ok() { # binary: QEMU >= 8.1
  local v
  v=$("$1" --version 2>/dev/null | sed -n 's/.*version \([0-9]*\)\.\([0-9]*\).*/\1 \2/p' | head -1)
  [ -n "$v" ] || return 1
  set -- $v
  [ "$1" -gt 8 ] || { [ "$1" -eq 8 ] && [ "$2" -ge 1 ]; }
}

# QEMU 10 user-mode binaries (static) from the backports suite of the machine's own Debian
# mirror, through a private sources list and lists folder: the system's apt configuration
# is not touched and nothing is installed system-wide.
install_qemu10() {
  local dir=$CACHE/qemu10 b ok=1
  for b in "${QEMU_USER[@]}"; do qemu_version_ok "$dir/usr/bin/$b" || ok=0; done
  [ $ok = 1 ] && { echo "qemu 10: cached in $dir"; return 0; }
  local codename mirror apt
  codename=$(. /etc/os-release && echo "${VERSION_CODENAME:-bookworm}")
  mirror=$(grep -hsE '^(URIs:|deb )' /etc/apt/sources.list.d/*.sources /etc/apt/sources.list.d/*.list /etc/apt/sources.list 2>/dev/null |
    grep -v security | sed -E 's/^URIs: *//; s/^deb (\[[^]]*\] )?//' | awk '{print $1}' | head -1)
  mirror=${mirror:-http://deb.debian.org/debian}
  apt=$CACHE/apt
  mkdir -p "$apt/lists/partial" "$apt/cache/archives/partial" "$dir"
  echo "deb [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] $mirror $codename-backports main" >"$apt/sources.list"
  local opts=(-o "Dir::Etc::sourcelist=$apt/sources.list" -o "Dir::Etc::sourceparts=-"
    -o "Dir::State::lists=$apt/lists" -o "Dir::Cache=$apt/cache" -o "APT::Sandbox::User=root")
  apt-get "${opts[@]}" update -qq >"$LOGS/qemu10.log" 2>&1 || { cat "$LOGS/qemu10.log"; return 1; }
  (cd "$apt" && rm -f qemu-user_*.deb && apt-get "${opts[@]}" download -qq "qemu-user/$codename-backports") \
    >>"$LOGS/qemu10.log" 2>&1 || { cat "$LOGS/qemu10.log"; return 1; }
  local members=()
  for b in "${QEMU_USER[@]}"; do members+=("./usr/bin/$b"); done
  dpkg-deb --fsys-tarfile "$apt"/qemu-user_*.deb | tar -x -C "$dir" "${members[@]}" || return 1
  rm -f "$apt"/qemu-user_*.deb
  qemu_version_ok "$dir/usr/bin/qemu-s390x" && echo "qemu 10: $("$dir/usr/bin/qemu-s390x" --version | head -1)"
}

install_rust() {
  local want=("${LINUX64[@]}" "${LINUX32[@]}" "${BARE[@]}") have missing=() t
  have=$(rustup target list --installed)
  for t in "${want[@]}"; do grep -qx "$t" <<<"$have" || missing+=("$t"); done
  [ ${#missing[@]} -gt 0 ] && { rustup target add "${missing[@]}" || return 1; }
  local bin
  bin=$(rustc --print sysroot)/lib/rustlib/$HOST/bin
  [ -x "$bin/llvm-size" ] || rustup component add llvm-tools >/dev/null 2>&1 || true
  return 0
}

phase "install"
if [ "${GAIRL_CROSS_SKIP_INSTALL:-0}" != 1 ]; then
  t=$(date +%s)
  install_apt && record "install: apt packages" ok "$(elapsed $t)" || record "install: apt packages" fail "see $LOGS/apt.log"
  t=$(date +%s)
  install_qemu10 && record "install: QEMU 10 user-mode" ok "$(elapsed $t)" || record "install: QEMU 10 user-mode" fail "see $LOGS/qemu10.log"
  t=$(date +%s)
  install_rust && record "install: rust targets" ok "$(elapsed $t)" || record "install: rust targets" fail "rustup failed"
fi
QBIN=$CACHE/qemu10/usr/bin
for b in "${QEMU_USER[@]}"; do
  [ -x "$QBIN/$b" ] || { QBIN=""; break; }
done
user_runner() { # qemu binary name, sysroot
  if [ -n "$QBIN" ]; then echo "$QBIN/$1 -L $2"; else echo "$1 -L $2"; fi
}
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER="$(user_runner qemu-aarch64 /usr/aarch64-linux-gnu)"
export CARGO_TARGET_ARMV7_UNKNOWN_LINUX_GNUEABIHF_RUNNER="$(user_runner qemu-arm /usr/arm-linux-gnueabihf)"
export CARGO_TARGET_POWERPC_UNKNOWN_LINUX_GNU_RUNNER="$(user_runner qemu-ppc /usr/powerpc-linux-gnu)"
export CARGO_TARGET_S390X_UNKNOWN_LINUX_GNU_RUNNER="$(user_runner qemu-s390x /usr/s390x-linux-gnu)"
SYSROOT_BIN=$(rustc --print sysroot)/lib/rustlib/$HOST/bin
tool() { # llvm tool name, binutils fallback
  if [ -x "$SYSROOT_BIN/$1" ]; then echo "$SYSROOT_BIN/$1"
  elif command -v "$1" >/dev/null; then command -v "$1"
  else echo "$2"; fi
}
LLVM_SIZE=$(tool llvm-size arm-none-eabi-size)
LLVM_NM=$(tool llvm-nm arm-none-eabi-nm)
LLVM_OBJDUMP=$(tool llvm-objdump arm-none-eabi-objdump)

# ---------------------------------------------------------------- Linux targets
# The code under test (gairl-core, gairl-runtime, libm, postcard) keeps the test profile's
# opt-level 3; the test-only dependencies (proptest, criterion, serde_json) are built at
# opt-level 0 without debug info, which halves the build on each target.
TEST_CFG=(--config 'profile.test.package."*".opt-level=0'
  --config 'profile.test.package.libm.opt-level=3'
  --config 'profile.test.package.postcard.opt-level=3'
  --config 'profile.test.debug=0')
TESTS=()
for f in core/tests/*.rs runtime/tests/*.rs; do
  n=$(basename "$f" .rs)
  # runtime/tests/roundtrip.rs has `hidden[0] = 1 << 33` (a usize): no 32-bit build.
  [ "$n" = roundtrip ] && continue
  TESTS+=(--test "$n")
done
target_args() { for t in "$@"; do printf -- '--target\n%s\n' "$t"; done; }

if part linux; then
phase "build: Linux cross tests"
t=$(date +%s)
mapfile -t A64 < <(target_args "${LINUX64[@]}")
mapfile -t A32 < <(target_args "${LINUX32[@]}")
# 64-bit: every test of both crates. 32-bit: the core's unit tests (`n_actions = 1 << 40`)
# and runtime/tests/roundtrip.rs do not compile where usize has 32 bits; the rest runs.
build64=ok build32=ok
cargo test -p gairl-core -p gairl-runtime "${A64[@]}" "${TEST_CFG[@]}" --lib --tests --no-run \
  >"$LOGS/build-linux64.log" 2>&1 || build64=fail
cargo test -p gairl-core -p gairl-runtime "${A32[@]}" "${TEST_CFG[@]}" "${TESTS[@]}" --no-run \
  >"$LOGS/build-linux32.log" 2>&1 || build32=fail
cargo test -p gairl-runtime "${A32[@]}" "${TEST_CFG[@]}" --lib --no-run \
  >>"$LOGS/build-linux32.log" 2>&1 || build32=fail
echo "   built in $(elapsed $t)"

phase "run: Linux cross tests"
run_linux() { # target, kind(64|32)
  local t=$1 log=$LOGS/test-$1.log s status=pass
  s=$(date +%s)
  if [ "$2" = 64 ]; then
    cargo test -p gairl-core -p gairl-runtime --target "$t" "${TEST_CFG[@]}" --lib --tests -- --nocapture >"$log" 2>&1 || status=fail
  else
    { cargo test -p gairl-core -p gairl-runtime --target "$t" "${TEST_CFG[@]}" "${TESTS[@]}" -- --nocapture &&
      cargo test -p gairl-runtime --target "$t" "${TEST_CFG[@]}" --lib; } >"$log" 2>&1 || status=fail
  fi
  local values tests failed
  values=$(sed -n 's/^all fixtures: \([0-9]*\) values compared, 0 mismatches$/\1/p' "$log" | head -1)
  tests=$(awk '/^test result: /{n += $4} END {print n + 0}' "$log")
  failed=$(awk '/^test result: /{n += $6} END {print n + 0}' "$log")
  [ -n "$values" ] || status=fail
  local note=""
  [ "$2" = 32 ] && note=" (core unit tests, roundtrip.rs: no 32-bit build)"
  record "$t: core + runtime tests" $status "${values:-0} golden values, $tests tests passed, $failed failed, $(elapsed $s)$note"
  [ $status = pass ] || tail -30 "$log"
}
[ $build64 = ok ] || tail -30 "$LOGS/build-linux64.log"
[ $build32 = ok ] || tail -30 "$LOGS/build-linux32.log"
for t in "${LINUX64[@]}"; do run_linux "$t" 64; done
for t in "${LINUX32[@]}"; do run_linux "$t" 32; done
fi

# ---------------------------------------------------------------- bare metal
machine() {
  case $1 in
    thumbv7em-none-eabihf) echo "qemu-system-arm -machine mps2-an386 -cpu cortex-m4" ;;
    thumbv7m-none-eabi) echo "qemu-system-arm -machine lm3s6965evb -cpu cortex-m3" ;;
    thumbv6m-none-eabi) echo "qemu-system-arm -machine microbit -cpu cortex-m0" ;;
    riscv32imac-unknown-none-elf) echo "qemu-system-riscv32 -machine virt -bios none" ;;
  esac
}
# Fixture sets per firmware build: all twelve fit the 4 MiB / 16 MiB machines; the 256 KiB
# flash parts take three builds: two of about 140 KB of models and golden files each (plus
# about 60 KB of code) and one of the four small coverage fixtures, the two Gaussian ones
# and the two policy-options ones (about 140 KB).
fixture_sets() {
  case $1 in
    thumbv7m-none-eabi | thumbv6m-none-eabi)
      echo "fx-expert,fx-optiongan fx-gairl-n4,fx-mixgan fx-mixed-logit,fx-sigmoid,fx-cartpole-v1,fx-mountaincar,fx-pendulum,fx-pendulum-optiongan,fx-options-separate,fx-options-shared" ;;
    *) echo "fx-expert,fx-gairl-n4,fx-mixgan,fx-optiongan,fx-mixed-logit,fx-sigmoid,fx-cartpole-v1,fx-mountaincar,fx-pendulum,fx-pendulum-optiongan,fx-options-separate,fx-options-shared" ;;
  esac
}
qemu_run() { # elf, output file, machine args...: semihosting, stdin closed, never piped
  local elf=$1 out=$2
  shift 2
  timeout 300 $* -nographic -monitor none -semihosting-config enable=on,target=native \
    -kernel "$elf" </dev/null >"$out" 2>&1
}

FW=$ROOT/firmware
if part firmware; then
phase "build + run: firmware"
for t in "${BARE[@]}"; do
  s=$(date +%s)
  status=pass passed=0 failed=0 n=0
  for fx in $(fixture_sets "$t"); do
    n=$((n + 1))
    elf=$LOGS/fw-$t-$n.elf out=$LOGS/fw-$t-$n.txt
    if ! (cd "$FW" && cargo build --release --target "$t" --bin gairl-firmware \
      --no-default-features --features "$fx") >"$LOGS/build-fw-$t-$n.log" 2>&1; then
      tail -20 "$LOGS/build-fw-$t-$n.log"
      status=fail
      continue
    fi
    cp "$TD/$t/release/gairl-firmware" "$elf"
    qemu_run "$elf" "$out" $(machine "$t") || status=fail
    line=$(grep -E "^firmware $t: [0-9]+ passed, [0-9]+ failed$" "$out")
    [ -n "$line" ] || status=fail
    p=$(sed -n 's/.*: \([0-9]*\) passed, \([0-9]*\) failed$/\1/p' <<<"$line")
    f=$(sed -n 's/.*: \([0-9]*\) passed, \([0-9]*\) failed$/\2/p' <<<"$line")
    passed=$((passed + ${p:-0})) failed=$((failed + ${f:-0}))
    [ "${f:-1}" = 0 ] || status=fail
    [ $status = pass ] || cat "$out"
  done
  fpu=$(grep -h "^fpu:" "$LOGS"/fw-"$t"-*.txt 2>/dev/null | head -1)
  record "$t: firmware golden replay" $status "$passed values passed, $failed failed in $n build(s), $(elapsed $s); ${fpu:-no fpu line}"
done
# The size profile (opt-level "z") takes the kernel's other loop form (core/build.rs): replay
# every fixture with it too, on the Cortex-M4F.
t=thumbv7em-none-eabihf
if [[ " ${BARE[*]} " == *" $t "* ]]; then
  s=$(date +%s) status=pass
  elf=$LOGS/fw-$t-size.elf out=$LOGS/fw-$t-size.txt
  if (cd "$FW" && cargo build --profile size --target "$t" --bin gairl-firmware) >"$LOGS/build-fw-$t-size.log" 2>&1; then
    cp "$TD/$t/size/gairl-firmware" "$elf"
    qemu_run "$elf" "$out" $(machine "$t") || status=fail
  else
    tail -20 "$LOGS/build-fw-$t-size.log"
    status=fail
  fi
  line=$(grep -E "^firmware $t: [0-9]+ passed, 0 failed$" "$out" 2>/dev/null)
  [ -n "$line" ] || { status=fail; cat "$out" 2>/dev/null; }
  record "$t: firmware golden replay (opt z)" $status "${line#firmware $t: }, $(elapsed $s)"
fi
fi

# ---------------------------------------------------------------- footprint probe
# Instructions between the probe's markers: QEMU translates one instruction per block
# (-singlestep, or one-insn-per-tb from QEMU 8.1) and logs every block it executes
# (-d exec,nochain); awk counts the log lines between the first entries of the markers.
count_insns() { # elf, machine args...
  local elf=$1 fifo apid one
  shift
  one=-singlestep
  qemu_version_ok "$1" && one="-accel tcg,one-insn-per-tb=on"
  fifo=$(mktemp -u "$LOGS/exec.XXXXXX")
  mkfifo "$fifo"
  awk '/marker_begin/ && !b {b = NR} /marker_policy/ && b && !p {p = NR}
       /marker_end/ && p && !e {e = NR}
       END {if (e) print p - b, e - p, e - b; else print "- - -"}' "$fifo" >"$fifo.count" &
  apid=$!
  timeout 300 "$@" -nographic -monitor none -semihosting-config enable=on,target=native \
    -kernel "$elf" $one -d exec,nochain -D "$fifo" </dev/null >"$fifo.out" 2>&1
  # If QEMU failed before opening the log, awk still waits for a writer: open the FIFO
  # read-write (never blocks on Linux) and close it, which gives awk its end of file.
  local fd
  exec {fd}<>"$fifo"
  exec {fd}>&-
  wait $apid
  cat "$fifo.count"
  rm -f "$fifo" "$fifo.count" "$fifo.out"
}
FOOT=$LOGS/footprint.md
if part footprint; then
phase "footprint probe"
{
  echo "| target | profile | .text | model | other .rodata | .data + .bss | peak stack: load | peak stack: steps | runners | step RAM | instructions: policy / reward / step |"
  echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
} >"$FOOT"
# One probe's row: target, profile, binary, its label in the table and the checks, the
# embedded model file, then cargo's feature arguments.
rm -f "$LOGS"/code-split-*.txt
probe_row() {
  local t=$1 prof=$2 bin=$3 label=$4 model=$5 s log elf out status text rodata data bss
  shift 5
  local model_bytes
  model_bytes=$(stat -c %s "$model")
  s=$(date +%s)
  log=$LOGS/build-$bin-$t-$prof.log
  if ! (cd "$FW" && cargo build --profile "$prof" --target "$t" --bin "$bin" "$@") >"$log" 2>&1; then
    tail -20 "$log"
    record "$t: $label ($prof)" fail "build failed"
    return
  fi
  elf=$TD/$t/$prof/$bin
  out=$LOGS/$bin-$t-$prof.txt
  status=pass
  qemu_run "$elf" "$out" $(machine "$t") || status=fail
  grep -q "^action " "$out" || status=fail
  read -r ip ir is <<<"$(count_insns "$elf" $(machine "$t"))"
  sec() { "$LLVM_SIZE" -A "$elf" | awk -v s="$1" '$1 == s {print $2}'; }
  text=$(sec .text) rodata=$(sec .rodata) data=$(sec .data) bss=$(sec .bss)
  local st_load st_step runners depth step_ram=-
  st_load=$(sed -n 's/^stack load + runners: peak \([0-9]*\) bytes.*/\1/p' "$out")
  st_step=$(sed -n 's/^stack 2 control steps: peak \([0-9]*\) bytes.*/\1/p' "$out")
  runners=$(sed -n 's/^runners: \([0-9]*\) bytes/\1/p' "$out")
  depth=$(sed -n 's/^stack 2 control steps: .*, \([0-9]*\) below main.s frame/\1/p' "$out")
  [ -n "$runners" ] && [ -n "$depth" ] && step_ram=$((runners + depth))
  local name=$prof
  [ "$bin" = step ] || name="$bin $prof"
  echo "| $t | $name | $text | $model_bytes | $((${rodata:-0} - model_bytes)) | $((${data:-0} + ${bss:-0})) | ${st_load:--} | ${st_step:--} | ${runners:--} | $step_ram | $ip / $ir / $is |" >>"$FOOT"
  if [ "$prof" = size ] && command -v python3 >/dev/null; then
    python3 "$FW/tools/code_split.py" "$elf" "$LLVM_NM" "$LLVM_OBJDUMP" >"$LOGS/code-split-$bin-$t.txt" 2>&1 || true
  fi
  record "$t: $label ($prof)" $status "text $text B, step $is instructions, $(elapsed $s)"
  [ $status = pass ] || cat "$out"
}
for t in "${BARE[@]}"; do
  for prof in release size; do
    case "$t/$prof" in thumbv7m*/size | riscv*/size) continue ;; esac
    # No default features: no fixture and no Gaussian policy, as a discrete firmware is.
    probe_row "$t" "$prof" step "footprint probe" fixtures/gairl-n4.gairl --no-default-features
  done
done
# The Gaussian head's probe (firmware/src/bin/step_gaussian.rs: the Pendulum-v1 fixture's
# policy, no reward; its "reward" count is the two markers' calls): M4F at opt 3 and "z",
# M0 at "z". GAIRL_CROSS_GAUSSIAN_MODEL=FILE (a developer's switch, never set by CI)
# measures another version-4 model instead, with its reward step if it has a reward model
# (the paper-size rows of docs/embedded.md).
export GAIRL_PROBE_GAUSSIAN_MODEL
GAIRL_PROBE_GAUSSIAN_MODEL=$(realpath "${GAIRL_CROSS_GAUSSIAN_MODEL:-fixtures/pendulum-v1-expert.gairl}")
for tp in thumbv7em-none-eabihf/release thumbv7em-none-eabihf/size thumbv6m-none-eabi/size; do
  [[ " ${BARE[*]} " == *" ${tp%/*} "* ]] || continue
  probe_row "${tp%/*}" "${tp#*/}" step_gaussian "Gaussian probe" "$GAIRL_PROBE_GAUSSIAN_MODEL" \
    --no-default-features --features gaussian
done
fi

# ---------------------------------------------------------------- int8 path
phase "int8: golden replay + footprint probe"
# Every int8 fixture replayed on each bare-metal target (fixtures/int8/, all four fit
# the 256 KiB parts), and the int8 probe's instructions per step (firmware/src/bin/step_int8.rs).
for t in "${BARE[@]}"; do
  s=$(date +%s)
  status=pass
  log=$LOGS/build-int8-$t.log
  if ! (cd "$FW" && cargo build --release --target "$t" --bin golden_int8 --bin step_int8) >"$log" 2>&1; then
    tail -20 "$log"
    record "$t: int8 golden replay + probe" fail "build failed"
    continue
  fi
  out=$LOGS/int8-golden-$t.txt
  qemu_run "$TD/$t/release/golden_int8" "$out" $(machine "$t") || status=fail
  line=$(grep -E "^firmware-int8 $t: [0-9]+ passed, 0 failed$" "$out") || status=fail
  [ $status = pass ] || cat "$out"
  qemu_run "$TD/$t/release/step_int8" "$LOGS/int8-step-$t.txt" $(machine "$t") || status=fail
  read -r ip ir is <<<"$(count_insns "$TD/$t/release/step_int8" $(machine "$t"))"
  echo "| $t | int8 release | - | $(stat -c %s fixtures/int8/gairl-n4.gairl) | - | - | - | - | - | - | $ip / $ir / $is |" >>"$FOOT"
  record "$t: int8 golden replay + probe" $status "${line#firmware-int8 $t: }; step $is instructions, $(elapsed $s)"
done

# ---------------------------------------------------------------- training check
if part training; then
phase "training check: aarch64 vs $HOST"
# The trainer built for both architectures with the same settings (release without LTO and
# debug info, to keep the build short: LTO changes inlining, never the float semantics),
# in its own folder so that an LTO release build in $TD/release is left alone.
TRAIN_TD=$TD/cross-train
s=$(date +%s)
train_ok=1
CARGO_TARGET_DIR=$TRAIN_TD CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 \
  CARGO_PROFILE_RELEASE_DEBUG=0 cargo build --release -p gairl-trainer --bin gairl \
  --target aarch64-unknown-linux-gnu --target "$HOST" >"$LOGS/build-trainer.log" 2>&1 || train_ok=0
[ $train_ok = 1 ] || tail -30 "$LOGS/build-trainer.log"
echo "   built in $(elapsed $s)"
NATIVE=$TRAIN_TD/$HOST/release/gairl
EMU="$CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER $TRAIN_TD/aarch64-unknown-linux-gnu/release/gairl"
TR=$LOGS/train
rm -rf "$TR"
mkdir -p "$TR"
same_file() { # name, native file, emulated file
  if [ ! -f "$2" ] || [ ! -f "$3" ]; then
    record "$1" fail "missing output: see $TR/*.log"
    tail -5 "$TR"/*.log
  elif cmp -s "$2" "$3"; then
    record "$1" pass "$(stat -c %s "$2") bytes identical ($(sha256sum "$2" | cut -c1-16))"
  else
    record "$1" fail "$(cmp "$2" "$3" 2>&1 | head -1)"
  fi
}
if [ $train_ok = 1 ]; then
  args=(expert --iterations 3 --batch-steps 500 --eval-episodes 2 --seed 5)
  s=$(date +%s)
  "$NATIVE" "${args[@]}" --out "$TR/expert-native" >"$TR/expert-native.log" 2>&1
  $EMU "${args[@]}" --out "$TR/expert-aarch64" >"$TR/expert-aarch64.log" 2>&1
  same_file "aarch64: gairl expert policy.gairl" "$TR/expert-native/policy.gairl" "$TR/expert-aarch64/policy.gairl"
  # Demonstrations recorded from the fixture expert on both, then MixGan (2 options,
  # window 2: discriminators, gate and TRPO) trained from them.
  dargs=(demos --model fixtures/cartpole-v0-expert.gairl --episodes 5 --seed 3)
  "$NATIVE" "${dargs[@]}" --out "$TR/demos-native.json" >"$TR/demos-native.log" 2>&1
  $EMU "${dargs[@]}" --out "$TR/demos-aarch64.json" >"$TR/demos-aarch64.log" 2>&1
  same_file "aarch64: gairl demos (fixture expert)" "$TR/demos-native.json" "$TR/demos-aarch64.json"
  targs=(train --algo mixgan --options 2 --window 2 --demos "$TR/demos-native.json" --n-demos 5
    --seed 5 --iterations 2 --batch-steps 500)
  "$NATIVE" "${targs[@]}" --out "$TR/train-native" >"$TR/train-native.log" 2>&1
  $EMU "${targs[@]}" --out "$TR/train-aarch64" >"$TR/train-aarch64.log" 2>&1
  same_file "aarch64: gairl train mixgan model.gairl" "$TR/train-native/model.gairl" "$TR/train-aarch64/model.gairl"
  echo "   trained in $(elapsed $s)"
else
  record "aarch64: training check" fail "trainer build failed, see $LOGS/build-trainer.log"
fi
fi

# ---------------------------------------------------------------- summary
phase "summary"
printf '| %-44s | %-4s | %s\n' "check" "" "detail"
pass=0 fail=0
for i in "${!NAMES[@]}"; do
  printf '| %-44s | %-4s | %s\n' "${NAMES[$i]}" "${STATUS[$i]}" "${DETAIL[$i]}"
  case ${STATUS[$i]} in pass) pass=$((pass + 1)) ;; fail) fail=$((fail + 1)) ;; esac
done
echo
part footprint && { echo "footprint ($FOOT):"; cat "$FOOT"; }
for f in "$LOGS"/code-split-*.txt; do [ -f "$f" ] && { echo "$(basename "$f" .txt):"; cat "$f"; }; done
echo "cross-target checks took $(elapsed "$T0")"
echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
