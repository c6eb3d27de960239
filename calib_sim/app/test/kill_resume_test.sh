#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# Kills a sweep with SIGKILL once its first case has written a progress shape, runs the sweep
# again and checks that the case went on from there (not from rest) and finished.
# Usage: kill_resume_test.sh PARACHUTE_SIM SWEEP_FILE OUT_DIR
set -eu
sim=$1 sweep=$2 out=$3
rm -rf "$out"
mkdir -p "$out"
sets="--set run.max_steps=1500"
"$sim" --threads 1 sweep "$sweep" --out "$out" $sets --no-snapshots --progress-every 0.02 > "$out.log1" 2>&1 &
pid=$!
i=0
until test -f "$out/case-0000/progress_shape.json"; do
  i=$((i + 1))
  if [ $i -gt 600 ]; then echo "no progress shape after 60 s"; kill -9 $pid; cat "$out.log1"; exit 1; fi
  if ! kill -0 $pid 2>/dev/null; then echo "the sweep ended before it wrote a progress shape"; cat "$out.log1"; exit 1; fi
  sleep 0.1
done
kill -9 $pid
wait $pid 2>/dev/null || true
test ! -f "$out/case-0000/summary.json"
test -f "$out/case-0000/timeseries.h5"  # the series so far, saved with the progress shape
"$sim" --threads 1 sweep "$sweep" --out "$out" $sets --no-snapshots --progress-every 0.02 > "$out.log2" 2>&1 || {
  cat "$out.log2"; exit 1; }
cat "$out.log2"
grep -q 'case-0000 (Ca 0.6, eps 0.6): resumed after' "$out.log2"
grep -q ' 1 resumed, ' "$out.log2"
test -f "$out/case-0000/summary.json"
test ! -f "$out/case-0000/progress_shape.json"
grep -q '"resumed"' "$out/case-0000/summary.json"
test -f "$out/case-0000/timeseries-part-1.h5"
grep -q 'the run was interrupted and resumes' "$out/case-0000/run.log"
echo "kill and resume: ok"
