#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# run_sweep.sh: the shipped sweep's command carries the flags that define it; a bad --ranks is
# refused naming it; and, in the foreground on one rank, it runs the tiny sweep with those flags
# (every tiny piece ends unsteady, so --extend-unsteady takes each case to 4 pieces; without
# continuation each case is its own claim) from a copy of the binary.
# Usage: run_sweep_test.sh RUN_SWEEP_SH BUILD_DIR TINY_SWEEP_TOML OUT_DIR
set -eu
script=$1 build=$2 sweep=$3 out=$4
rm -rf "$out"
mkdir -p "$out"
fail() { echo "failed: $*"; exit 1; }
cmd=$(bash "$script" --print --build "$build")
echo "$cmd" | grep -q -- "sweep calib_sim/cases/sweep.toml --no-continuation --extend-unsteady --retry-diverged --out calib_sim/sweeps/default" ||
  fail "the shipped sweep's flags are not in: $cmd"
echo "$cmd" | grep -q -- "--confirm case-0000,case-0001,case-0008,case-0009,case-0016,case-0017,case-0024,case-0025,case-0032,case-0033,case-0040,case-0041" ||
  fail "the confirmation list is not in: $cmd"
if bash "$script" --ranks 0 --print > "$out/bad.txt" 2>&1; then fail "--ranks 0 accepted"; fi
grep -q -- "--ranks '0'" "$out/bad.txt" || fail "the refusal does not name --ranks: $(cat "$out/bad.txt")"
bash "$script" --foreground --ranks 1 --confirm "" --build "$build" --sweep "$sweep" --out "$out/tiny" ||
  fail "the tiny sweep exited $?: $(tail -5 "$out/tiny/sweep.log")"
grep -q "done: ran 8 (0 diverged, 6 extended, 0 confirmed, 0 retried" "$out/tiny/sweep.log" ||
  fail "not 2 first pieces and 6 extensions: $(grep 'done:' "$out/tiny/sweep.log")"
test -f "$out/tiny/case-0001/summary-3.json" || fail "case-0001 has no fourth piece"
ls "$out/tiny/.claims/"*/ | grep -q "^case-0000.piece-1$" || fail "not one claim per case (continuation on?)"
ls "$build/sweep-bin/" | grep -q "^parachute-sim-" || fail "no copy of the binary in $build/sweep-bin"
echo "run_sweep ok"
