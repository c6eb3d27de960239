// SPDX-License-Identifier: GPL-3.0-or-later
// A paced (live) source through the whole pipeline: no frame is dropped and every frame is
// accounted for -- frames_in == processed + dropped + corrupt + in_flight at every status, and
// at the end nothing is in flight. Counts only; no assertion on speed.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <mutex>

#include "parachute/bench/MemoryCamera.hpp"
#include "parachute/bench/Workload.hpp"
#include "parachute/camera/CameraUri.hpp"
#include "parachute/camera/SyntheticCamera.hpp"
#include "parachute/pipeline/Pipeline.hpp"
#include "parachute/surface/AnalyticSurface.hpp"
#include "SmallWorkload.hpp"

namespace {

using namespace parachute;

// Records every status and whether each one satisfied the invariant.
class CountingPublisher final : public results::ResultPublisher {
 public:
  void publishCell(const results::CellResult&) noexcept override { ++cells; }
  void publishTrajectory(const results::TrajectoryPoint&) noexcept override { ++points; }
  void publishStatus(const results::DaemonStatus& s) noexcept override {
    ++statuses;
    if (s.frames_in != s.frames_processed + s.frames_dropped + s.frames_corrupt + s.frames_in_flight ||
        s.frames_in_flight < 0)
      ++inconsistent;
    std::lock_guard lock(mutex);
    last = s;
  }
  std::atomic<int> cells{0};
  std::atomic<int> points{0};
  std::atomic<int> statuses{0};
  std::atomic<int> inconsistent{0};
  std::mutex mutex;
  results::DaemonStatus last;
};

pipeline::PipelineConfig configFor(double entrance_x_px) {
  pipeline::PipelineConfig cfg;
  cfg.geometry.entrance_x_px = entrance_x_px;  // upstream of the small view
  cfg.ring.slot_count = 2048;                  // about 1 s of frames: rides out a busy machine
  cfg.status_interval_s = 0.25;
  return cfg;
}

void expectAllAccountedFor(const results::DaemonStatus& s, std::int64_t frames_delivered) {
  EXPECT_EQ(s.frames_dropped, 0);
  EXPECT_EQ(s.frames_corrupt, 0);
  EXPECT_EQ(s.frames_in_flight, 0);
  EXPECT_EQ(s.frames_in, s.frames_processed + s.frames_dropped + s.frames_corrupt + s.frames_in_flight);
  EXPECT_EQ(s.frames_in, frames_delivered);
}

TEST(PacedRun, SyntheticCameraAt2000FramesPerSecondDropsNoFrameAndCountersAddUp) {
  const auto surf = surface::makeAnalyticSurface();
  // 256 x 32 px, entrance 1000 px upstream: the whole view is the channel's steady region.
  const auto uri = camera::CameraUri::parse(
      "synthetic:?width=256&height=32&fps=2000&duration_s=3&cells_per_s=50&entrance_x_px=-1000&seed=4&paced=true");
  auto cam = camera::openSyntheticCamera(uri);
  ASSERT_TRUE(cam->info().live);
  auto* synth = dynamic_cast<camera::SyntheticCamera*>(cam.get());
  ASSERT_NE(synth, nullptr);
  CountingPublisher pub;
  pipeline::Pipeline pipe(configFor(-1000), *cam, surf, pub);
  pipe.run();

  const results::DaemonStatus end = pipe.status();
  expectAllAccountedFor(end, static_cast<std::int64_t>(synth->framesDelivered()));
  // Frames the synthetic camera itself could not render in time (a busy machine) are not
  // pipeline drops; with them every frame of the 3 s scene is accounted for.
  EXPECT_EQ(end.frames_in + static_cast<std::int64_t>(synth->framesSkipped()), 6000);
  EXPECT_GT(end.frames_processed, 1000);
  EXPECT_GE(pub.statuses.load(), 1);
  EXPECT_EQ(pub.inconsistent.load(), 0);
  std::lock_guard lock(pub.mutex);
  EXPECT_EQ(pub.last.frames_in, end.frames_in);  // the final status is published after the drain
  EXPECT_EQ(pub.last.frames_in_flight, 0);
}

TEST(PacedRun, PrerenderedFramesPacedAt5000FramesPerSecondDropNoFrameAndCountersAddUp) {
  const auto surf = surface::makeAnalyticSurface();
  const auto rendered = throughput_test::renderSmallWorkload(surf);
  // A camera queue as deep as the test lasts: the camera itself never loses a frame here, so
  // any loss would be the pipeline's.
  bench::MemoryCamera cam(rendered.block, 10000, 5000.0, 10000);
  ASSERT_TRUE(cam.info().live);
  CountingPublisher pub;
  pipeline::Pipeline pipe(configFor(rendered.entrance_x_px), cam, surf, pub);
  pipe.run();

  const results::DaemonStatus end = pipe.status();
  EXPECT_EQ(cam.overruns(), 0u);
  expectAllAccountedFor(end, 10000);
  EXPECT_EQ(pub.inconsistent.load(), 0);
  EXPECT_GT(pub.cells.load(), 0);
  // Zero-copy by default: every frame was lent to the ring and given back.
  EXPECT_TRUE(cam.lends());
  EXPECT_EQ(cam.lent(), 10000u);
  EXPECT_EQ(cam.returned(), 10000u);
}

TEST(PacedRun, ACopyingMemoryCameraLendsNothingAndGivesTheSameCellCount) {
  const auto surf = surface::makeAnalyticSurface();
  const auto rendered = throughput_test::renderSmallWorkload(surf);
  int cells[2] = {0, 0};
  for (int copy = 0; copy < 2; ++copy) {
    bench::MemoryCamera cam(rendered.block, 3000, 0.0, 64, /*lend*/ copy == 0);
    ASSERT_FALSE(cam.info().live);
    CountingPublisher pub;
    pipeline::Pipeline pipe(configFor(rendered.entrance_x_px), cam, surf, pub);
    pipe.run();
    expectAllAccountedFor(pipe.status(), 3000);
    EXPECT_EQ(cam.lent(), copy == 0 ? 3000u : 0u);
    EXPECT_EQ(cam.returned(), cam.lent());
    cells[copy] = pub.cells.load();
  }
  EXPECT_GT(cells[0], 0);
  EXPECT_EQ(cells[0], cells[1]);
}

}  // namespace
