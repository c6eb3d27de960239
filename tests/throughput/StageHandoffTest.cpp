// SPDX-License-Identifier: GPL-3.0-or-later
// The pipeline, with one analysis thread or two (split by stages: a pixel and an analysis
// thread; or by blocks of frames: two frame workers, each with its own copy of the background),
// gives the results of running its stages one after the other on one thread: the same
// trajectory points, bit for bit, and the same cells. The frames are the benchmark's (noise,
// drift: the background median changes as it is resampled, here every 4 frames, so inside every
// block), the ring is short and the camera lends its frames, so with the stage split the pixel
// thread runs ahead of the analysis thread with the background already moved on (the pixel
// thread places the edges and gives the frame back before the analysis thread sees the hand-off;
// reading pixels after that would fail this test), and with the frame split a worker's copy of
// the background that missed or repeated one update, or blocks tracked out of order, would.
#include <gtest/gtest.h>

#include <cmath>
#include <mutex>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "parachute/bench/MemoryCamera.hpp"
#include "parachute/bench/Workload.hpp"
#include "parachute/pipeline/MedianBackground.hpp"
#include "parachute/pipeline/Pipeline.hpp"
#include "parachute/pipeline/Segmenter.hpp"
#include "parachute/pipeline/Tracker.hpp"
#include "parachute/surface/AnalyticSurface.hpp"
#include "SmallWorkload.hpp"

namespace {

using namespace parachute;
using Point = std::tuple<std::uint64_t, double, double, double, double, double>;

Point key(const results::TrajectoryPoint& p) {
  return {p.frame_id, p.x_um, p.y_um, p.area_um2, p.taylor_deformation, p.orientation_rad};
}

class PointCollector final : public results::ResultPublisher {
 public:
  void publishCell(const results::CellResult&) noexcept override { ++cells; }
  void publishTrajectory(const results::TrajectoryPoint& p) noexcept override {
    std::lock_guard lock(mutex);
    points.insert(key(p));
  }
  void publishStatus(const results::DaemonStatus&) noexcept override {}
  std::mutex mutex;
  std::set<Point> points;
  int cells = 0;
};

// The tracks the pipeline would publish (its rule: steady frames, or the run ended under a
// track seen on enough frames), from a single-threaded run of the same stages.
class ReferenceSink final : public pipeline::TrackSink {
 public:
  explicit ReferenceSink(int min_frames) : min_frames_(min_frames) {}
  void trackEnded(const pipeline::FinishedTrack& f) noexcept override {
    if (f.steady->n == 0 && (f.end != pipeline::TrackEnd::end_of_run || f.frames_seen < min_frames_)) return;
    ++cells;
    for (const auto& p : f.points) points.insert(key(p));
  }
  std::set<Point> points;
  int cells = 0;

 private:
  int min_frames_;
};

// How the frames are analysed: threads, how two share the work, ring slots (the frame split's
// blocks are a quarter of them, at most 16 frames).
struct Layout {
  int threads;
  pipeline::AnalysisSplit split;
  int ring_slots;
};
void PrintTo(const Layout& l, std::ostream* os) {
  *os << l.threads << " thread(s), split " << pipeline::toString(l.split) << ", " << l.ring_slots << " slots";
}
std::string layoutName(const ::testing::TestParamInfo<Layout>& info) {
  const auto& p = info.param;
  return (p.threads == 1 ? std::string("OneThread") : std::string("TwoThreadsBy_") + pipeline::toString(p.split)) +
         "_" + std::to_string(p.ring_slots) + "Slots";
}

class StageHandoff : public ::testing::TestWithParam<Layout> {};

TEST_P(StageHandoff, GivesTheSingleThreadedTrajectoryPointsBitForBit) {
  const auto surf = surface::makeAnalyticSurface();
  const auto rendered = throughput_test::renderSmallWorkload(surf);
  const auto& block = *rendered.block;
  constexpr std::int64_t kFrames = 3000;

  pipeline::PipelineConfig cfg;
  cfg.geometry.entrance_x_px = rendered.entrance_x_px;
  cfg.background.sample_interval_frames = 4;  // the median changes every few frames
  cfg.ring.slot_count = GetParam().ring_slots;
  cfg.analysis_threads = GetParam().threads;
  cfg.analysis_split = GetParam().split;

  bench::MemoryCamera cam(rendered.block, kFrames, 0.0);
  PointCollector pub;
  pipeline::Pipeline pipe(cfg, cam, surf, pub);
  pipe.run();
  ASSERT_EQ(pipe.status().frames_processed, kFrames);
  EXPECT_EQ(cam.lent(), static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(cam.returned(), cam.lent());

  pipeline::MedianBackground background(cfg.background, block.width, block.height);
  pipeline::Segmenter segmenter(cfg.segmentation, cfg.geometry.pixel_size_um, cfg.geometry.channel_size_um,
                                block.width, block.height);
  pipeline::Tracker tracker(cfg.tracking, cfg.measurement, pipeline::ChannelGeometry{}, cfg.segmentation.max_objects);
  ReferenceSink ref(cfg.measurement.min_frames);
  bool geometry = false;
  for (std::int64_t k = 0; k < kFrames; ++k) {
    const pipeline::ImageView16 frame{block.frame(k), block.width, block.height, block.width};
    background.update(frame);
    if (!background.ready()) continue;
    if (!geometry) {
      std::vector<std::string> warnings;
      const auto g =
          pipeline::detectChannelGeometry(background.image(), cfg.geometry, cfg.measurement.steady_x_um, warnings);
      const auto [y0, y1] = pipeline::segmentationBand(g, cfg.segmentation.band_margin_px);
      segmenter.setBand(y0, y1);
      background.setRowRange(y0, y1);
      tracker.setGeometry(g);
      geometry = true;
    }
    const auto objects = segmenter.segment(frame, background.image(), segmenter.thresholdFor(background.noiseSigma()));
    camera::FrameInfo info;
    info.frame_id = static_cast<std::uint64_t>(k);
    info.timestamp_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / block.frame_rate_hz));
    info.width = block.width;
    info.height = block.height;
    tracker.update(info, objects, block.width, ref);
  }
  tracker.finishAll(ref);

  EXPECT_GT(ref.cells, 10);
  EXPECT_GT(ref.points.size(), 1000u);
  EXPECT_EQ(pub.cells, ref.cells);
  EXPECT_EQ(pub.points.size(), ref.points.size());
  EXPECT_TRUE(pub.points == ref.points);
}

INSTANTIATE_TEST_SUITE_P(AnalysisThreads, StageHandoff,
                         ::testing::Values(Layout{1, pipeline::AnalysisSplit::frames, 8},
                                           Layout{2, pipeline::AnalysisSplit::stages, 8},
                                           Layout{2, pipeline::AnalysisSplit::frames, 8},
                                           Layout{2, pipeline::AnalysisSplit::frames, 128}),
                         layoutName);

}  // namespace
