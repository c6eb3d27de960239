#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# usage: replay_tiff_avi.sh PARACHUTE_SYNTH PARACHUTED CHECK WORKDIR
set -euo pipefail
synth=$1 daemon=$2 check=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
fps=1000
# A clean scene (no clutter) of 16 cells at the paper's magnification, 4-7 mm/s.
"$synth" --out "$work/scene.tif" --avi "$work/scene.avi" --truth "$work/truth.json" \
  --cells 16 --cells-per-s 40 --fps $fps --seed 7 --bit-depth 16 --clutter 0 \
  --width 1536 --height 48 --u-min 4 --u-max 7
for kind in tiff avi; do
  if [ $kind = tiff ]; then uri="tiff:$work/scene.tif"; else uri="avi:$work/scene.avi?rate_hz=$fps"; fi
  # The scene's own surface (parachute-synth's default): the cells must be measured with the
  # calibration that shaped them, whatever surface ships as the daemon's default.
  "$daemon" --camera "$uri" --surface analytic: --output "$work/$kind.h5" --lcm-url memq:// --set console.progress=false
done
"$check" --truth "$work/truth.json" --results "$work/tiff.h5" --results "$work/avi.h5"
