// SPDX-License-Identifier: GPL-3.0-or-later
// How crowded a channel the median background survives (docs/performance.md, session 9,
// "Crowded scenes"): the benchmark's scene at 2-3 mm/s with 10 and with 40 cells in view, the
// pipeline's MedianBackground fed every frame, compared with the renderer's empty, noise-free
// channel at the last frame. Where the median is darker than the empty channel by more than the
// detection threshold, a dark cell there is not detected whole.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <vector>

#include "parachute/bench/Workload.hpp"
#include "parachute/pipeline/MedianBackground.hpp"
#include "parachute/pipeline/Segmenter.hpp"
#include "parachute/surface/AnalyticSurface.hpp"
#include "parachute/synthetic/FrameRenderer.hpp"
#include "parachute/synthetic/Scene.hpp"

namespace parachute {
namespace {

struct BackgroundError {
  double wrong_fraction;  // channel pixels where empty - median > the detection threshold
  double threshold_grey;
};

BackgroundError backgroundErrorAt(double cells_in_view) {
  bench::Workload w;
  w.cells_in_view = cells_in_view;
  w.u_min_mm_s = 2.0;
  w.u_max_mm_s = 3.0;  // the scaling table's 40-cell point (they cannot enter faster one by one)
  constexpr int kFrames = 640;  // 20 samples at the default interval: the 15-sample history is full
  w.block_frames = kFrames;
  const auto setup = bench::workloadScene(w);
  const auto scene = synthetic::Scene::generate(setup.config, surface::makeAnalyticSurface());
  synthetic::FrameRenderer cells(scene);
  synthetic::RenderSettings empty_settings;
  empty_settings.draw_objects = false;
  empty_settings.noise = false;
  synthetic::FrameRenderer empty(scene, empty_settings);

  pipeline::BackgroundConfig config;  // the daemon's defaults
  pipeline::MedianBackground background(config, w.width_px, w.height_px);
  std::vector<std::uint16_t> frame(static_cast<std::size_t>(w.width_px) * w.height_px);
  for (int k = 0; k < kFrames; ++k) {
    cells.render(setup.first_frame + k, frame.data(), w.width_px);
    background.update(pipeline::ImageView16{frame.data(), w.width_px, w.height_px, w.width_px});
  }
  EXPECT_TRUE(background.ready());
  std::vector<std::uint16_t> truth(frame.size());
  empty.render(setup.first_frame + kFrames - 1, truth.data(), w.width_px);

  pipeline::SegmentationConfig seg;
  const double threshold = std::max(seg.threshold_sigma * background.noiseSigma(), seg.threshold_min_grey);
  // The channel's inside, clear of the walls' edges: axis +- 0.4 H.
  const double axis = setup.config.channelAxisPx();
  const double half = 0.4 * setup.config.channelSizePx();
  const auto image = background.image();
  long wrong = 0, total = 0;
  for (int y = static_cast<int>(std::ceil(axis - half)); y < static_cast<int>(axis + half); ++y) {
    for (int x = 0; x < w.width_px; ++x) {
      const double error = static_cast<double>(truth[static_cast<std::size_t>(y) * w.width_px + x]) -
                           static_cast<double>(image.row(y)[x]);
      wrong += error > threshold ? 1 : 0;
      ++total;
    }
  }
  return {static_cast<double>(wrong) / static_cast<double>(total), threshold};
}

TEST(CrowdedChannel, TheMedianBackgroundHoldsAtTenCellsInViewAndFailsAtForty) {
  const BackgroundError sparse = backgroundErrorAt(10);
  const BackgroundError dense = backgroundErrorAt(40);
  std::printf("background darker than the empty channel by more than the threshold: "
              "10 cells in view %.2f %% (threshold %.0f grey), 40 cells %.2f %% (threshold %.0f grey)\n",
              100 * sparse.wrong_fraction, sparse.threshold_grey, 100 * dense.wrong_fraction, dense.threshold_grey);
  EXPECT_LT(sparse.wrong_fraction, 0.01);
  EXPECT_GT(dense.wrong_fraction, 0.05);
}

}  // namespace
}  // namespace parachute
