// SPDX-License-Identifier: GPL-3.0-or-later
// The throughput tests' common scene: 512 x 32 px frames, 3 cells in view, 600 distinct frames
// rendered once (replayed cyclically by MemoryCamera). Small enough for a test to run thousands
// of frames in a second, large enough that cells enter, settle and leave.
#pragma once

#include "parachute/bench/Workload.hpp"
#include "parachute/surface/CalibrationSurface.hpp"

namespace parachute::throughput_test {

inline bench::RenderedWorkload renderSmallWorkload(const surface::CalibrationSurface& surf) {
  bench::Workload w;
  w.width_px = 512;
  w.height_px = 32;
  w.cells_in_view = 3;
  w.block_frames = 600;
  return bench::renderWorkload(w, surf);
}

}  // namespace parachute::throughput_test
