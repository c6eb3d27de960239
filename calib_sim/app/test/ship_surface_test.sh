#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# ship_surface.sh on an unfinished sweep: exits non-zero, says the old file is unchanged, and
# the file it would replace keeps its bytes (no partial surface is ever shipped); with
# --allow-incomplete it ships a preview that says it is one, in its name and description.
# Usage: ship_surface_test.sh SHIP_SURFACE_SH SWEEP_DIR BUILD_DIR OUT_DIR
set -eu
script=$1 sweep=$2 build=$3 out=$4
rm -rf "$out"
mkdir -p "$out"
fail() { echo "failed: $*"; exit 1; }
echo "old surface" > "$out/default.h5"
if bash "$script" "$sweep" --out "$out/default.h5" --build "$build" --no-figures > "$out/log" 2>&1; then
  # The committed sweep was finished after all: then the surface must be a complete one.
  "$build/tools/surface/parachute-surface" info "$out/default.h5" | grep -q INCOMPLETE && fail "shipped a preview"
  echo "the sweep is complete: shipped"; exit 0
fi
grep -q "unchanged" "$out/log" || fail "no 'unchanged' in: $(cat "$out/log")"
grep -q "incomplete" "$out/log" || fail "the refusal does not say the sweep is incomplete: $(cat "$out/log")"
test "$(cat "$out/default.h5")" = "old surface" || fail "the old file was touched"
ls "$out" | grep -q "new" && fail "a temporary file was left: $(ls "$out")"
echo "ship_surface refusal ok"
bash "$script" "$sweep" --out "$out/default.h5" --build "$build" --no-figures --no-correction --allow-incomplete \
  --exclude-diverged > "$out/log" 2>&1 || fail "--allow-incomplete exited $?: $(tail -3 "$out/log")"
info=$("$build/tools/surface/parachute-surface" info "$out/default.h5") || fail "the preview does not open"
echo "$info" | grep -q "^name .*-INCOMPLETE-PREVIEW" || fail "the preview is not named as one: $info"
echo "$info" | grep -q "^description .*INCOMPLETE PREVIEW, not a calibration" || fail "the preview's description does not say so: $info"
echo "ship_surface preview ok"
