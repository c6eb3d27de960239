#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# plot_sweep.py draws the tiny MPI sweep's figures (skipped, exit 77, without matplotlib:
# scripts/install-deps.sh --plots), and refuses a folder without sweep.json naming the file;
# with PARACHUTE_SURFACE, also the surface and orientation panels from a grid it writes.
# Usage: plot_sweep_test.sh PLOT_SWEEP_PY SWEEP_DIR OUT_DIR [PARACHUTE_SURFACE]
set -eu
script=$1 sweep=$2 out=$3 surface_tool=${4:-}
if ! /usr/bin/python3 -c "import matplotlib, numpy" 2>/dev/null; then
  echo "matplotlib not installed: skipped"
  exit 77
fi
rm -rf "$out"
mkdir -p "$out"
fail() { echo "failed: $*"; exit 1; }
"$script" "$sweep" --out-dir "$out" --prefix tiny > "$out/list.txt" || fail "plot_sweep.py exited $?"
for f in ta-vs-eps velocity-ratio-vs-eps silhouettes; do
  test -s "$out/tiny-$f.png" || fail "no $out/tiny-$f.png"
  grep -q "tiny-$f.png" "$out/list.txt" || fail "tiny-$f.png not listed"
done
test ! -e "$out/tiny-surface.png" || fail "a surface figure without --grid"
if [ -n "$surface_tool" ]; then
  # Any surface's grid will do for the drawing (the analytic one has no orientation spread: 0 %).
  "$surface_tool" analytic --out "$out/analytic.h5" > /dev/null
  "$surface_tool" grid "$out/analytic.h5" --n-ta 21 --n-eps 11 --out "$out/grid.csv" 2> /dev/null
  "$script" "$sweep" --grid "$out/grid.csv" --out-dir "$out" --prefix grid > "$out/list-grid.txt" || fail "with --grid: exited $?"
  for f in surface orientation sensitivity; do
    test -s "$out/grid-$f.png" || fail "no $out/grid-$f.png"
  done
fi
if "$script" "$out" --out-dir "$out/none" 2> "$out/err.txt"; then fail "a folder without sweep.json accepted"; fi
grep -q "$out/sweep.json" "$out/err.txt" || fail "the error does not name sweep.json: $(cat "$out/err.txt")"
echo "plot_sweep ok"
