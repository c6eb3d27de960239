#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs the tiny sweep on two MPI ranks and checks that the ranks ran the two cases between them,
# each once (claims; which rank ran which depends on their start), under one run token.
# Usage: mpi_sweep_test.sh MPIRUN PARACHUTE_SIM SWEEP_FILE OUT_DIR
set -eu
mpirun=$1 sim=$2 sweep=$3 out=$4
rm -rf "$out"
"$mpirun" --allow-run-as-root --oversubscribe -np 2 "$sim" --threads 1 sweep "$sweep" --out "$out" \
  --no-snapshots > "$out.log" 2>&1 || { cat "$out.log"; exit 1; }
cat "$out.log"
test -f "$out/case-0000/summary.json"
test -f "$out/case-0001/summary.json"
ran=$(sed -n 's/^\[sweep [01]\/2\] done: ran \([0-9]*\) .*/\1/p' "$out.log" | awk '{s += $1} END {print s}')
test "$ran" = 2 || { echo "the ranks ran $ran cases between them, not 2"; exit 1; }
test "$(grep -c ': started$' "$out.log")" = 2
test "$(ls -d "$out/.claims/"*/ | wc -l)" = 1  # one token folder for both ranks
test "$(ls "$out/.claims/"*/ | wc -l)" = 2     # two claims in it
test -f "$out/.claims/lock"                    # rank 0's folder lock (released at its exit)
# A second run skips both.
"$mpirun" --allow-run-as-root --oversubscribe -np 2 "$sim" --threads 1 sweep "$sweep" --out "$out" \
  --no-snapshots > "$out.log2" 2>&1 || { cat "$out.log2"; exit 1; }
grep -q 'done: ran 0 (0 diverged, 0 extended, 0 confirmed, 0 retried, 0 resumed, 0 refinement runs), skipped 2 of 2' "$out.log2"
echo "mpi sweep: ok"
