#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# Kills a sweep with SIGKILL once its first case has written a progress shape, runs the sweep
# again and checks that the case went on from there (not from rest) and finished.
# Usage: kill_resume_test.sh PARACHUTE_SIM SWEEP_FILE OUT_DIR
set -eu
sim=$1 sweep=$2 out=$3
rm -rf "$out"
mkdir -p "$out"
# Long enough (about a second here) that the case cannot finish between the first progress shape
# and the kill; at 1500 steps it sometimes did (CI, 2026-12-18: summary.json already there).
sets="--set run.max_steps=20000"
"$sim" --threads 1 sweep "$sweep" --out "$out" $sets --no-snapshots --progress-every 0.02 > "$out.log1" 2>&1 &
pid=$!
i=0
until test -f "$out/case-0000/progress_shape.json"; do
  i=$((i + 1))
  if [ $i -gt 3000 ]; then echo "no progress shape after 60 s"; kill -9 $pid; cat "$out.log1"; exit 1; fi
  if ! kill -0 $pid 2>/dev/null; then echo "the sweep ended before it wrote a progress shape"; cat "$out.log1"; exit 1; fi
  sleep 0.02
done
kill -9 $pid
wait $pid 2>/dev/null || true
check() { if ! "$@"; then echo "failed: $*"; cat "$out.log1"; exit 1; fi; }
check test ! -f "$out/case-0000/summary.json"
check test -f "$out/case-0000/timeseries.h5"  # the series so far, saved with the progress shape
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
