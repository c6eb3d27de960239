#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# ship_surface.sh on a finished sweep: a 4 Ca x 2 size block of the committed sweep's steady
# cases (their summary.json files, under a sweep.json cut to that block) is shipped into OUT_DIR.
# The surface and its shape correction replace the old pair together, the surface is complete
# and carries the sweep's name, no temporary file is left; a case unsteady after four pieces is
# refused, then left out and named with --exclude-unsteady-after 4; --no-correction removes the
# old correction. Figures are drawn when matplotlib is there (scripts/install-deps.sh --plots).
# Usage: ship_surface_success_test.sh SHIP_SURFACE_SH SWEEP_DIR BUILD_DIR OUT_DIR TOOLS_BUILT(0|1)
set -eu
script=$1 sweep=$2 build=$3 out=$4 tools_built=$5
if [ "$tools_built" != 1 ]; then echo "parachute-surface or parachute-bench-accuracy not in this build: skipped"; exit 77; fi
rm -rf "$out"
mkdir -p "$out"
fail() { echo "failed: $*"; exit 1; }
# The block: sizes 0.9 and 0.98 (indices 0, 1), Ca 0.36 ... 0.88 (indices 2 ... 5), steady
# since session 8 with Ta rising along Ca in both columns.
/usr/bin/python3 - "$sweep" "$out/sweep" <<'EOF' || fail "could not cut the block out of $sweep"
import json, os, shutil, sys
src, dst = sys.argv[1], sys.argv[2]
sweep = json.load(open(os.path.join(src, "sweep.json")))
sizes, cas = [0, 1], [2, 3, 4, 5]
cases = []
for c in sweep["cases"]:
    if c["size_index"] in sizes and c["ca_index"] in cas:
        summary = json.load(open(os.path.join(src, c["folder"], "summary.json")))
        if not summary.get("steady"):
            sys.exit(f"{c['folder']} of {src} is not steady")
        os.makedirs(os.path.join(dst, c["folder"]))
        shutil.copy(os.path.join(src, c["folder"], "summary.json"), os.path.join(dst, c["folder"]))
        cases.append(dict(c, size_index=sizes.index(c["size_index"]), ca_index=cas.index(c["ca_index"])))
sweep["cases"] = cases
sweep["capillary_axis"] = [sweep["capillary_axis"][i] for i in cas]
sweep["size_axis"] = [sweep["size_axis"][i] for i in sizes]
json.dump(sweep, open(os.path.join(dst, "sweep.json"), "w"), indent=1)
EOF
echo "old surface" > "$out/default.h5"
echo "old correction" > "$out/default.shape-correction.json"
figures="--no-figures"
if /usr/bin/python3 -c "import matplotlib, numpy" 2>/dev/null; then figures="--figures-dir $out/figures"; fi
# shellcheck disable=SC2086  # $figures is one option or an option and its value
bash "$script" "$out/sweep" --out "$out/default.h5" --build "$build" $figures > "$out/log" 2>&1 ||
  fail "exited $?: $(tail -5 "$out/log")"
info=$("$build/tools/surface/parachute-surface" info "$out/default.h5") || fail "the shipped surface does not open"
echo "$info" | grep -q INCOMPLETE && fail "shipped a preview"
echo "$info" | grep -q "steady nodes *8 of 8" || fail "not 8 of 8 steady nodes: $info"
echo "$info" | grep -q "name *rbc-default" || fail "the surface does not carry the sweep's name: $info"
/usr/bin/python3 -c "import json, sys; json.load(open(sys.argv[1]))" "$out/default.shape-correction.json" 2>/dev/null ||
  fail "the shape correction is not the fitted one: $(head -c 80 "$out/default.shape-correction.json")"
ls "$out" | grep -q "new" && fail "a temporary file was left: $(ls "$out")"
if [ "$figures" != "--no-figures" ]; then
  for f in ta-vs-eps velocity-ratio-vs-eps silhouettes surface orientation sensitivity; do
    test -s "$out/figures/sweep-$f.png" || fail "no $out/figures/sweep-$f.png"
  done
fi
# Again, with one case turned unsteady after four pieces: refused as it stands, shipped with it
# left out under --exclude-unsteady-after 4, and --no-correction removes the old correction.
/usr/bin/python3 - "$out/sweep/case-0004/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s.update(steady=False, status="unsteady", residual=2.1e-3, earlier_runs=[{"piece": k} for k in (1, 2, 3)])
json.dump(s, open(sys.argv[1], "w"))
PY
if bash "$script" "$out/sweep" --out "$out/default.h5" --build "$build" --no-figures --no-correction > "$out/log2" 2>&1; then
  fail "shipped a sweep with an unsteady case"
fi
bash "$script" "$out/sweep" --out "$out/default.h5" --build "$build" --no-figures --no-correction \
  --exclude-unsteady-after 4 > "$out/log3" 2>&1 || fail "--exclude-unsteady-after 4 exited $?: $(tail -5 "$out/log3")"
info=$("$build/tools/surface/parachute-surface" info "$out/default.h5")
echo "$info" | grep -q "steady nodes *7 of 8" || fail "not 7 of 8 steady nodes: $info"
echo "$info" | grep -q "left out, unsteady after the sweep's whole piece budget: case-0004" || fail "case-0004 not named: $info"
test ! -e "$out/default.shape-correction.json" || fail "--no-correction left the old correction beside the new surface"
echo "ship_surface success path ok ($figures)"
