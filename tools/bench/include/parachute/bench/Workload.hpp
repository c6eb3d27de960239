// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The benchmark's workload: a synthetic scene (parachute::synthetic) rendered into memory once,
// before anything is timed.
//
// Standard workload (issue 4): 2048 x 48 px, 16-bit, 0.325 um/px, about 10 cells in view at
// 2-10 mm/s. The cell rate is chosen so that the mean number of cells in view is
// cells_in_view: rate = cells_in_view / mean transit time, with the transit time averaged over
// U_cell uniform in [u_min, u_max] (mean of 1/U = ln(u_max/u_min) / (u_max - u_min)).
// Views narrower than 2048 px keep the right-hand part of the standard view (the entrance moves
// upstream, out of the view); wider ones extend downstream.
// The block starts once the view has filled (the slowest cell's transit after t = 0).

#include <cstdint>
#include <memory>
#include <string>

#include "parachute/bench/MemoryCamera.hpp"
#include "parachute/surface/CalibrationSurface.hpp"
#include "parachute/synthetic/SceneConfig.hpp"

namespace parachute::bench {

struct Workload {
  int width_px = 2048;
  int height_px = 48;
  double pixel_size_um = 0.325;
  double channel_size_um = 7.0;
  double cells_in_view = 10.0;     ///< mean cells in view; > 0
  double u_min_mm_s = 2.0;
  double u_max_mm_s = 10.0;
  double scene_fps = 2000.0;       ///< the scene's frame rate (motion per frame)
  std::int64_t block_frames = 2000;  ///< distinct frames rendered, replayed cyclically
  std::uint64_t seed = 1;
  double max_block_mb = 2048.0;    ///< refuse blocks larger than this (memory)

  /// Throws std::invalid_argument "--<option> = <value>: <what is wrong>".
  void validate() const;
  /// Channel entrance in view pixels (negative: upstream of the view).
  double entranceXPx() const noexcept;
  /// Length of the view inside the channel, um.
  double channelViewUm() const noexcept;
  /// Cells per second entering the channel.
  double cellsPerS() const noexcept;
  double blockMb() const noexcept;
  std::string describe() const;
};

struct RenderedWorkload {
  std::shared_ptr<const FrameBlock> block;
  double entrance_x_px = 0;
  double cells_per_s = 0;
  double objects_per_frame = 0;  ///< mean objects drawn per frame (cells and clutter), measured
  std::int64_t first_scene_frame = 0;
  double render_s = 0;
};

/// The synthetic scene of a workload and the scene frame its block starts at (once the view has
/// filled). Throws std::invalid_argument (validate()) or synthetic::SceneError.
struct WorkloadScene {
  synthetic::SceneConfig config;
  std::int64_t first_frame = 0;
};
WorkloadScene workloadScene(const Workload& workload);

/// Generates the scene and renders the block. Throws std::invalid_argument (validate()) or
/// synthetic::SceneError.
RenderedWorkload renderWorkload(const Workload& workload, const surface::CalibrationSurface& surface);

}  // namespace parachute::bench
