#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# parachute-surface grid: the header, n_ta x n_eps rows, and at a point inside the domain the
# same Ca_cell as `query`; a grid file that cannot be written is an error naming --out.
# Usage: grid_test.sh PARACHUTE_SURFACE OUT_DIR
set -eu
tool=$1 out=$2
rm -rf "$out"
mkdir -p "$out"
fail() { echo "failed: $*"; exit 1; }
"$tool" analytic --out "$out/analytic.h5" > /dev/null
"$tool" grid "$out/analytic.h5" --n-ta 7 --n-eps 5 --out "$out/grid.csv" 2> "$out/grid.log"
test "$(head -n 1 "$out/grid.csv")" = "taylor_deformation,confinement,cell_capillary_number,velocity_ratio,taylor_orientation_sd,confinement_orientation_sd,orientation_correlation,orientation_relative_sd" || fail "header"
test "$(wc -l < "$out/grid.csv")" -eq 36 || fail "expected 35 rows and a header, got $(wc -l < "$out/grid.csv") lines"
# A row with a value: the look-up at its (Ta, eps) (as printed, to 6 decimals) gives the same
# Ca_cell to 1e-4.
row=$(awk -F, 'NR > 1 && $3 != "" { print; exit }' "$out/grid.csv")
test -n "$row" || fail "no grid point inside the analytic surface's domain"
ta=$(echo "$row" | cut -d, -f1) eps=$(echo "$row" | cut -d, -f2) ca=$(echo "$row" | cut -d, -f3)
got=$("$tool" query "$out/analytic.h5" --ta "$ta" --eps "$eps" | sed -n 's/.*Ca_cell \([^ ]*\) .*/\1/p')
awk -v a="$got" -v b="$ca" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-4 * b) }' ||
  fail "query at Ta $ta eps $eps gives '$got', the grid $ca"
grep -q "7 x 5 points" "$out/grid.log" || fail "summary line"
if "$tool" grid "$out/analytic.h5" --out "$out/no/such/dir/grid.csv" 2> "$out/err.log"; then fail "unwritable --out accepted"; fi
grep -q -- "--out $out/no/such/dir/grid.csv" "$out/err.log" || fail "error does not name --out"
echo "grid ok: $row"
