#!/bin/bash
# Copies what is committed from a run-side-by-side.sh folder (default runs) into runs/ here:
# the peer's JSON and per-update CSV, gairl's summary.json, log.csv and its two evaluations
# (not the models or checkpoints), then writes the table.
SRC=${1:-runs}; HERE=$(cd "$(dirname "$0")" && pwd); mkdir -p $HERE/runs
for s in 1 2 3 4 5; do
  for f in peer-s$s.json peer-s$s.updates.csv gairl-s$s-eval-sampled.json gairl-s$s-eval-greedy.json; do
    [ -s $SRC/$f ] && cp $SRC/$f $HERE/runs/
  done
  [ -f $SRC/gairl-s$s/summary.json ] && mkdir -p $HERE/runs/gairl-s$s && cp $SRC/gairl-s$s/{summary.json,log.csv,config.toml} $HERE/runs/gairl-s$s/
done
python3 $HERE/summarize.py $HERE/runs
