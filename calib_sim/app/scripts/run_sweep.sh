#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Starts (or resumes: the same command every time) the shipped calibration sweep in the
# background, with the flags that define it, so that no session restarts it differently:
#   every case from the resting disc (--no-continuation: the re-simulation test starts from rest
#   too), unsteady cases extended piece after piece (--extend-unsteady, 4 pieces), the steady
#   nodes at the two lowest Ca run on (--confirm, session 13; every case at those two Ca
#   named since session 14, each confirmed once it is steady, and since session 15 again while
#   a confirmation moves it by more than --confirm-tolerance, 1 %), a case that diverged after a
#   progress shape tried once more from it (--retry-diverged, session 13), 2 MPI ranks x 1 thread.
# The binary is copied first (to BUILD/sweep-bin/parachute-sim-COMMIT, the commit it was built
# from), so rebuilding while the sweep runs does not change the program under it. Its output
# goes to OUT/sweep.log. A second start while one runs stops at once (the sweep holds
# OUT/.claims/lock).
# Usage: calib_sim/app/scripts/run_sweep.sh [--ranks N] [--build DIR] [--sweep FILE --out DIR]   (paths
#        relative to the repository root, or absolute)
#                                           [--confirm LIST] [--foreground] [--print]
#   --foreground  run in this shell and return its exit status (tests); default: nohup, background
#   --print       print the command and run nothing
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
# Run from the repository root, with the paths relative to it that every earlier start used
# (the summaries record the case file's path as given).
cd "$root"
ranks=2 build="build/release" sweep="calib_sim/cases/sweep.toml" out="calib_sim/sweeps/default"
confirm="case-0000,case-0001,case-0008,case-0009,case-0016,case-0017,case-0024,case-0025,case-0032,case-0033,case-0040,case-0041" foreground=0 print=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --ranks) ranks="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --sweep) sweep="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --confirm) confirm="$2"; shift 2 ;;
    --foreground) foreground=1; shift ;;
    --print) print=1; shift ;;
    *) echo "run_sweep.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[[ "$ranks" =~ ^[1-9][0-9]*$ ]] || { echo "run_sweep.sh: --ranks '$ranks' is not a positive whole number" >&2; exit 2; }
[[ -f "$sweep" ]] || { echo "run_sweep.sh: no sweep file '$sweep'" >&2; exit 2; }
sim="$build/calib_sim/app/parachute-sim"
[[ -x "$sim" ]] || { echo "run_sweep.sh: no $sim (build first: cmake --build $build)" >&2; exit 1; }
mpirun=$(command -v mpirun || true)
[[ -n "$mpirun" || "$ranks" == 1 ]] || { echo "run_sweep.sh: no mpirun for --ranks $ranks (apt install openmpi-bin, or --ranks 1)" >&2; exit 1; }

# Named by the commit the binary was built from, as it reports it ("0.1.0 (7d2885b67c65)").
built=$("$sim" --version | sed -n 's/.*(\(.*\)).*/\1/p')
bin="$build/sweep-bin/parachute-sim-${built:-unknown}"
args=(--threads 1 sweep "$sweep" --no-continuation --extend-unsteady --retry-diverged --out "$out")
[[ -n "$confirm" ]] && args+=(--confirm "$confirm")
if [[ "$ranks" == 1 ]]; then
  cmd=("$bin" "${args[@]}")
else
  as_root=()
  [[ $EUID == 0 ]] && as_root=(--allow-run-as-root)
  cmd=("$mpirun" "${as_root[@]}" --oversubscribe -np "$ranks" "$bin" "${args[@]}")
fi
if [[ $print == 1 ]]; then
  echo "OMP_NUM_THREADS=1 nice -n 19 ${cmd[*]} >> $out/sweep.log 2>&1"
  exit 0
fi
mkdir -p "$(dirname "$bin")" "$out"
cp "$sim" "$bin.new.$$" && mv "$bin.new.$$" "$bin"
echo "run_sweep.sh: $(date -u +%FT%TZ) starting ${cmd[*]}" >> "$out/sweep.log"
if [[ $foreground == 1 ]]; then
  OMP_NUM_THREADS=1 nice -n 19 "${cmd[@]}" >> "$out/sweep.log" 2>&1
  exit $?
fi
OMP_NUM_THREADS=1 nohup nice -n 19 "${cmd[@]}" >> "$out/sweep.log" 2>&1 < /dev/null &
pid=$!
sleep 3
if ! kill -0 "$pid" 2>/dev/null; then
  echo "run_sweep.sh: the sweep stopped at once; the end of $out/sweep.log:" >&2
  tail -5 "$out/sweep.log" >&2
  exit 1
fi
echo "sweep running (pid $pid, binary $bin); log: $out/sweep.log"
echo "  where it stands: $sim status $out      stop it: kill $pid (it resumes from its progress shapes)"
