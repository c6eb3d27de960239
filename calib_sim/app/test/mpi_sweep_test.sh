#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs the tiny sweep on two MPI ranks and checks that each rank ran one case and both finished.
# Usage: mpi_sweep_test.sh MPIRUN PARACHUTE_SIM SWEEP_FILE OUT_DIR
set -eu
mpirun=$1 sim=$2 sweep=$3 out=$4
rm -rf "$out"
"$mpirun" --allow-run-as-root --oversubscribe -np 2 "$sim" --threads 1 sweep "$sweep" --out "$out" \
  --no-snapshots > "$out.log" 2>&1 || { cat "$out.log"; exit 1; }
cat "$out.log"
test -f "$out/case-0000/summary.json"
test -f "$out/case-0001/summary.json"
grep -q '^\[sweep 0/2\] done: ran 1 ' "$out.log"
grep -q '^\[sweep 1/2\] done: ran 1 ' "$out.log"
# A second run skips both.
"$mpirun" --allow-run-as-root --oversubscribe -np 2 "$sim" --threads 1 sweep "$sweep" --out "$out" \
  --no-snapshots > "$out.log2" 2>&1 || { cat "$out.log2"; exit 1; }
grep -q 'done: ran 0 (0 diverged, 0 extended, 0 resumed, 0 refinement runs), skipped 2 of 2' "$out.log2"
echo "mpi sweep: ok"
