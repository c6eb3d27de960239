#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Ships a finished sweep as the daemon's default calibration surface:
#   1. parachute-sim surface SWEEP_DIR (refuses a sweep with a missing or unsteady case; never
#      writes a partial surface) into OUT (default data/surfaces/default.h5), via a temporary file
#      so a refusal leaves the old surface in place;
#   2. parachute-surface info on it;
#   3. the sweep's figures (prefix "sweep") into docs/images (--figures-dir), from the surface's
#      own grid.
# Then run the re-simulation test against it:  ctest --preset validation -R Resimulation
# Usage: calib_sim/app/scripts/ship_surface.sh SWEEP_DIR [--out FILE] [--build DIR] [--figures-dir DIR | --no-figures]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
sweep="" out="$root/data/surfaces/default.h5" build="$root/build/release" figures=1 figures_dir="$root/docs/images"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --no-figures) figures=0; shift ;;
    --figures-dir) figures_dir="$2"; shift 2 ;;
    -*) echo "ship_surface.sh: unknown option '$1'" >&2; exit 2 ;;
    *) sweep="$1"; shift ;;
  esac
done
[[ -n "$sweep" ]] || { echo "usage: ship_surface.sh SWEEP_DIR [--out FILE] [--build DIR] [--figures-dir DIR | --no-figures]" >&2; exit 2; }
sim="$build/calib_sim/app/parachute-sim" tool="$build/tools/surface/parachute-surface"
for b in "$sim" "$tool"; do [[ -x "$b" ]] || { echo "ship_surface.sh: no $b (build first)" >&2; exit 1; }; done
mkdir -p "$(dirname "$out")"
tmp="$out.new.$$"
trap 'rm -f "$tmp" "$tmp.grid.csv"' EXIT
"$sim" surface "$sweep" --out "$tmp" || { echo "ship_surface.sh: '$sweep' gave no surface; '$out' unchanged" >&2; exit 1; }
mv "$tmp" "$out"
"$tool" info "$out"
if [[ $figures == 1 ]]; then
  "$tool" grid "$out" --out "$tmp.grid.csv"
  /usr/bin/python3 "$root/calib_sim/app/scripts/plot_sweep.py" "$sweep" --grid "$tmp.grid.csv" \
    --out-dir "$figures_dir" --prefix sweep
fi
echo "shipped: $out   (next: ctest --preset validation -R Resimulation)"
