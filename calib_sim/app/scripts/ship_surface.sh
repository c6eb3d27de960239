#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Ships a finished sweep as the daemon's default calibration surface:
#   1. parachute-sim surface SWEEP_DIR (refuses a sweep with a missing or unsteady case; never
#      writes a partial surface) into OUT (default data/surfaces/default.h5), via a temporary file
#      so a refusal leaves the old surface in place;
#   2. the shape correction of the surface's own cells, OUT with .shape-correction.json for .h5
#      (parachute-bench-accuracy --fit-correction on a population fitted to the surface; the
#      daemon uses it with that surface, docs/accuracy.md), fitted before anything is moved, so
#      the two files are replaced together; --no-correction ships none and removes an old one;
#   3. parachute-surface info on it;
#   4. the sweep's figures (prefix "sweep") into docs/images (--figures-dir), from the surface's
#      own grid.
#   --exclude-unsteady-after N and --exclude-diverged are passed to step 1: cases still unsteady
#   after N pieces (the sweep's --max-pieces), and cases that diverged past retrying, are left out
#   of the table and named in the surface.
#   --allow-incomplete ships a labelled preview of an unfinished sweep instead of refusing: the
#   surface is named <sweep>-INCOMPLETE-PREVIEW and its description says how many cases are
#   missing or not steady (those stay out of the table); its figures are drawn with the prefix
#   "sweep-preview". It is what the daemon uses by default until the sweep finishes (session 14).
# Then run the re-simulation test against it:  ctest --preset validation -R Resimulation
# Usage: calib_sim/app/scripts/ship_surface.sh SWEEP_DIR [--out FILE] [--build DIR] [--figures-dir DIR | --no-figures] [--no-correction] [--exclude-unsteady-after N] [--exclude-diverged] [--allow-incomplete]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
sweep="" out="$root/data/surfaces/default.h5" build="$root/build/release" figures=1 figures_dir="$root/docs/images" correction=1 prefix="sweep"
surface_options=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --no-figures) figures=0; shift ;;
    --no-correction) correction=0; shift ;;
    --figures-dir) figures_dir="$2"; shift 2 ;;
    --exclude-unsteady-after) surface_options+=(--exclude-unsteady-after "$2"); shift 2 ;;
    --exclude-diverged) surface_options+=(--exclude-diverged); shift ;;
    --allow-incomplete) surface_options+=(--allow-incomplete); prefix="sweep-preview"; shift ;;
    -*) echo "ship_surface.sh: unknown option '$1'" >&2; exit 2 ;;
    *) sweep="$1"; shift ;;
  esac
done
[[ -n "$sweep" ]] || { echo "usage: ship_surface.sh SWEEP_DIR [--out FILE] [--build DIR] [--figures-dir DIR | --no-figures] [--no-correction] [--exclude-unsteady-after N] [--exclude-diverged] [--allow-incomplete]" >&2; exit 2; }
sim="$build/calib_sim/app/parachute-sim" tool="$build/tools/surface/parachute-surface"
bench="$build/tools/accuracy/parachute-bench-accuracy"
needed=("$sim" "$tool")
[[ $correction == 1 ]] && needed+=("$bench")
for b in "${needed[@]}"; do [[ -x "$b" ]] || { echo "ship_surface.sh: no $b (build first)" >&2; exit 1; }; done
mkdir -p "$(dirname "$out")"
tmp="$out.new.$$" corr="${out%.h5}.shape-correction.json"
trap 'rm -f "$tmp" "$tmp.grid.csv" "$tmp.correction.json"' EXIT
"$sim" surface "$sweep" --out "$tmp" "${surface_options[@]}" || { echo "ship_surface.sh: '$sweep' gave no surface; '$out' unchanged" >&2; exit 1; }
if [[ $correction == 1 ]]; then
  "$bench" --surface "$tmp" --scene population=fit --seed 7 --fit-correction "$tmp.correction.json" > /dev/null ||
    { echo "ship_surface.sh: no shape correction could be fitted for the new surface; '$out' unchanged (--no-correction ships it without)" >&2; exit 1; }
fi
mv "$tmp" "$out"
if [[ $correction == 1 ]]; then
  mv "$tmp.correction.json" "$corr"
  echo "shape correction: $corr"
elif [[ -e "$corr" ]]; then
  rm -f "$corr"
  echo "removed $corr: it belonged to the surface replaced"
fi
"$tool" info "$out"
if [[ $figures == 1 ]]; then
  "$tool" grid "$out" --out "$tmp.grid.csv"
  /usr/bin/python3 "$root/calib_sim/app/scripts/plot_sweep.py" "$sweep" --grid "$tmp.grid.csv" \
    --out-dir "$figures_dir" --prefix "$prefix"
fi
echo "shipped: $out   (next: ctest --preset validation -R Resimulation)"
