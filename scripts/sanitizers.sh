#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# AddressSanitizer + UBSan build (preset asan, Debug) of the modules whose unit tests run clean
# under it, and those tests. CI runs this before the README's test command.
# Not here yet: parachute_sinks_test (LCM 1.3.1's C++ subscription callback crashes under ASan
# inside lcm-cpp-impl.hpp), and the simulator's solver tests (long in Debug); its application
# tests (cases, sweeps, claims, surface building) are here: 83 tests in 22 s under ASan.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
tests=(
  calib_sim/surface/parachute_surface_test
  camera_drivers/api/parachute_camera_api_test
  camera_drivers/replay/parachute_camera_replay_test
  camera_drivers/synthetic/parachute_camera_synthetic_test
  daemon/pipeline/parachute_pipeline_test
  daemon/app/parachute_daemon_config_test
  calib_sim/app/test/parachute_sim_app_test
)
targets=()
for t in "${tests[@]}"; do targets+=("$(basename "$t")"); done
cmake --preset asan -DPARACHUTE_BUILD_SIM=ON >/dev/null
cmake --build --preset asan --target "${targets[@]}" -- -j"$(nproc)"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
failed=0
for t in "${tests[@]}"; do
  echo "== asan: $t"
  if ! "build/asan/$t" --gtest_brief=1; then failed=$((failed + 1)); fi
done
echo "sanitizers: ${#tests[@]} test programs, $failed failed"
[ "$failed" -eq 0 ]
