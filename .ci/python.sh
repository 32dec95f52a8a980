#!/usr/bin/env bash
# The Python package (python/): a fresh virtual environment, `pip install ./python` (builds
# the Rust extension), then its pytest suite. Run by .ci/run; about 2-3 minutes from scratch.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD

py=${PYTHON:-python3}
if ! "$py" -c 'import venv, ensurepip' 2>/dev/null; then
  apt-get update -qq && apt-get install -y -qq python3-venv python3-pip >/dev/null
  py=python3
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$py" -m venv "$tmp/venv"
pip="$tmp/venv/bin/pip"
"$pip" install -q --upgrade pip
start=$(date +%s)
"$pip" install -q ./python gymnasium numpy pytest
echo "pip install ./python: $(( $(date +%s) - start )) s"
# From outside python/, so `import gairl` is the installed package, not the source folder.
cd "$tmp" && "$tmp/venv/bin/pytest" -q -p no:cacheprovider "$root/python/tests"
