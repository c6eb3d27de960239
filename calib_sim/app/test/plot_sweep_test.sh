#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# plot_sweep.py draws the tiny MPI sweep's figures (skipped, exit 77, without matplotlib:
# scripts/install-deps.sh --plots), and refuses a folder without sweep.json naming the file.
# Usage: plot_sweep_test.sh PLOT_SWEEP_PY SWEEP_DIR OUT_DIR
set -eu
script=$1 sweep=$2 out=$3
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
if "$script" "$out" --out-dir "$out/none" 2> "$out/err.txt"; then fail "a folder without sweep.json accepted"; fi
grep -q "$out/sweep.json" "$out/err.txt" || fail "the error does not name sweep.json: $(cat "$out/err.txt")"
echo "plot_sweep ok"
