// SPDX-License-Identifier: GPL-3.0-or-later
// The whole pipeline on a drawn camera: ring policy, counters, results, stop and drain.
#include "parachute/pipeline/Pipeline.hpp"

#include <gtest/gtest.h>
#include <sched.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "TestScenes.hpp"
#include "parachute/surface/AnalyticSurface.hpp"

namespace parachute::pipeline {
namespace {

constexpr int kWidth = 1024;
constexpr int kHeight = 48;
constexpr double kFps = 2000.0;
constexpr double kPixelUm = 0.325;

// Cells 14 x 9 px, entering at the left every `spacing` frames at `u_mm_s`, drawn on a channel
// between rows 13 and 35 (the whole ROI inside the channel).
// With `lend_buffers` > 0 the camera draws into a pool of its own buffers and lends them to slots
// that accept lent frames (zero-copy, as a DMA driver would), checking that each comes back once.
class DrawnCamera final : public camera::Camera {
 public:
  DrawnCamera(bool live, int frames, int cells, int spacing, double u_mm_s, int lend_buffers = 0)
      : frames_(frames),
        cells_(cells),
        spacing_(spacing),
        u_px_per_frame_(u_mm_s * 1000.0 / kPixelUm / kFps),
        pool_(static_cast<std::size_t>(lend_buffers)),
        busy_(static_cast<std::size_t>(lend_buffers)) {
    for (auto& b : pool_) b.create(kHeight, kWidth, CV_16U);
    info_.uri = "drawn:";
    info_.model = "test drawing";
    info_.sensor_width = kWidth;
    info_.sensor_height = kHeight;
    info_.live = live;
    info_.lends_every_frame = lend_buffers > 0;  // the ring then gives its slots no storage
    info_.frame_count = frames;
    bg_ = test::channelBackground(kWidth, kHeight, 13, 35, -1);
  }
  const camera::CameraInfo& info() const noexcept override { return info_; }
  void configure(const camera::CameraSettings& s) override { settings_ = s; }
  const camera::CameraSettings& settings() const noexcept override { return settings_; }
  void start() override {}
  void stop() noexcept override {}
  camera::FrameStatus grab(camera::FrameSlot& slot, std::chrono::microseconds) noexcept override {
    if (next_ >= frames_) return camera::FrameStatus::end_of_stream;
    if (slot.isLent()) lent_slot_reused_.fetch_add(1);  // the owner must give it back first
    cv::Mat img;
    if (!pool_.empty() && slot.accepts_lent) {
      std::size_t b = 0;
      while (b < busy_.size() && busy_[b].load()) ++b;
      if (b == busy_.size()) {  // every buffer is out: the consumer holds more than it may
        pool_exhausted_.fetch_add(1);
        return camera::FrameStatus::timeout;
      }
      busy_[b].store(true);
      img = pool_[b];
      slot.lent_pixels = pool_[b].ptr<std::uint16_t>();
      slot.lent_stride_px = kWidth;
      slot.lend_token = b + 1;
      lent_.fetch_add(1);
    } else {
      img = cv::Mat(kHeight, kWidth, CV_16U, slot.pixels, static_cast<std::size_t>(slot.stride_px) * 2);
    }
    bg_.copyTo(img);
    for (int k = 0; k < cells_; ++k) {
      const double x = cellX(k, next_);
      if (x > -20 && x < kWidth + 20) test::drawCell(img, x, 24.0, 14.0, 9.0);
    }
    slot.info.frame_id = static_cast<std::uint64_t>(next_);
    slot.info.timestamp_ns = static_cast<std::int64_t>(std::llround(next_ * 1e9 / kFps));
    slot.info.arrival_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
    slot.info.width = kWidth;
    slot.info.height = kHeight;
    slot.info.status = camera::FrameStatus::ok;
    ++next_;
    return camera::FrameStatus::ok;
  }
  void returnFrame(camera::FrameSlot& slot) noexcept override {
    if (!slot.isLent()) return;
    const std::size_t b = slot.lend_token - 1;
    if (b >= busy_.size() || !busy_[b].exchange(false)) bad_returns_.fetch_add(1);
    returned_.fetch_add(1);
    slot.lent_pixels = nullptr;
    slot.lent_stride_px = 0;
    slot.lend_token = 0;
  }
  int lent() const { return lent_.load(); }
  int returned() const { return returned_.load(); }
  int badReturns() const { return bad_returns_.load(); }
  int poolExhausted() const { return pool_exhausted_.load(); }
  int lentSlotReused() const { return lent_slot_reused_.load(); }
  int outstanding() const {
    int n = 0;
    for (const auto& b : busy_) n += b.load() ? 1 : 0;
    return n;
  }
  // Cells enter after the background warm-up (frame 40).
  double cellX(int k, int frame) const { return -20.0 + u_px_per_frame_ * (frame - 40 - k * spacing_); }
  int firstSteadyFrame(int k, double steady_x_um) const {
    return static_cast<int>(std::ceil((steady_x_um / kPixelUm + 20.0) / u_px_per_frame_)) + 40 + k * spacing_;
  }

 private:
  camera::CameraInfo info_;
  camera::CameraSettings settings_;
  cv::Mat bg_;
  int frames_, cells_, spacing_;
  double u_px_per_frame_;
  int next_ = 0;
  std::vector<cv::Mat> pool_;
  std::vector<std::atomic<bool>> busy_;
  std::atomic<int> lent_{0}, returned_{0}, bad_returns_{0}, pool_exhausted_{0}, lent_slot_reused_{0};
};

struct Collector final : results::ResultPublisher {
  std::mutex mutex;
  std::vector<results::CellResult> cells;
  std::vector<results::TrajectoryPoint> points;
  std::vector<results::DaemonStatus> statuses;
  std::chrono::milliseconds cell_delay{0};
  std::function<void()> on_cell;
  void publishCell(const results::CellResult& c) noexcept override {
    {
      std::lock_guard lock(mutex);
      cells.push_back(c);
    }
    if (cell_delay.count() > 0) std::this_thread::sleep_for(cell_delay);  // a deliberately slow consumer
    if (on_cell) on_cell();
  }
  void publishTrajectory(const results::TrajectoryPoint& p) noexcept override {
    std::lock_guard lock(mutex);
    points.push_back(p);
  }
  void publishStatus(const results::DaemonStatus& s) noexcept override {
    std::lock_guard lock(mutex);
    statuses.push_back(s);
  }
};

PipelineConfig testConfig() {
  PipelineConfig c;
  c.geometry.entrance_x_px = 0.0;
  c.background.sample_interval_frames = 4;
  c.measurement.steady_x_um = 100.0;
  c.ring.slot_count = 8;
  return c;
}

const surface::CalibrationSurface& analytic() {
  static const surface::CalibrationSurface s = surface::makeAnalyticSurface();
  return s;
}

TEST(Pipeline, ReplayNeverDropsAndMeasuresEveryCellThatCrossedTheSteadyRegion) {
  DrawnCamera cam(/*live*/ false, 400, 6, 40, 5.0);
  Collector pub;
  Pipeline p(testConfig(), cam, analytic(), pub);
  p.run();
  const results::DaemonStatus s = p.status();
  EXPECT_EQ(s.frames_in, 400);
  EXPECT_EQ(s.frames_processed, 400);
  EXPECT_EQ(s.frames_dropped, 0);
  EXPECT_EQ(s.frames_in_flight, 0);
  ASSERT_EQ(pub.cells.size(), 6u);
  const double ta = 5.0 / 23.0;
  const double eps = 2.0 * std::sqrt(14.0 * 9.0) * kPixelUm / 7.0;
  for (const auto& c : pub.cells) {
    EXPECT_EQ(c.flags, 0) << "cell " << c.cell_id;
    EXPECT_NEAR(c.ta_mean, ta, 0.01);
    EXPECT_NEAR(c.eps_mean, eps, 0.01);
    EXPECT_NEAR(c.u_cell_mean_mm_s, 5.0, 0.02);
    EXPECT_GT(c.frames_used, 50);
    EXPECT_TRUE(std::isfinite(c.mu_s_uN_m));
  }
  EXPECT_FALSE(pub.points.empty());
  EXPECT_FALSE(pub.statuses.empty());  // the final status at least
  EXPECT_EQ(pub.statuses.back().cells_total, 6);
  const ChannelGeometry g = p.geometry();
  EXPECT_TRUE(g.valid);
  EXPECT_NEAR(g.axis_y_px, 24.0, 0.6);
}

TEST(Pipeline, AnAutomaticRingIsSizedForTheSource) {
  PipelineConfig c = testConfig();
  c.ring.slot_count = 0;
  Collector pub;
  DrawnCamera live(/*live*/ true, 10, 1, 40, 5.0);
  const Pipeline p_live(c, live, analytic(), pub);
  EXPECT_EQ(p_live.status().queue_capacity,
            static_cast<std::int32_t>(std::ceil(kLiveRingSeconds * live.settings().frame_rate_hz)));
  DrawnCamera replay(/*live*/ false, 10, 1, 40, 5.0);
  const Pipeline p_replay(c, replay, analytic(), pub);
  EXPECT_EQ(p_replay.status().queue_capacity, static_cast<std::int32_t>(kAutoRingReplaySlots));
}

TEST(Pipeline, AutomaticAnalysisThreadsAreTwoForReplayAndOneForALiveCamera) {
  PipelineConfig c = testConfig();
  c.analysis_threads = 0;
  Collector pub;
  DrawnCamera live(/*live*/ true, 10, 1, 40, 5.0);
  EXPECT_EQ(Pipeline(c, live, analytic(), pub).config().analysis_threads, 1);
  DrawnCamera replay(/*live*/ false, 10, 1, 40, 5.0);
  cpu_set_t cpus;  // two threads only where the process may run on two CPUs
  CPU_ZERO(&cpus);
  ASSERT_EQ(sched_getaffinity(0, sizeof cpus, &cpus), 0);
  EXPECT_EQ(Pipeline(c, replay, analytic(), pub).config().analysis_threads, CPU_COUNT(&cpus) >= 2 ? 2 : 1);
  c.analysis_threads = 1;  // an explicit choice stays
  EXPECT_EQ(Pipeline(c, replay, analytic(), pub).config().analysis_threads, 1);
}

TEST(Pipeline, ARingLargerThanTheMachinesMemoryIsRefusedNamingTheKey) {
  PipelineConfig c = testConfig();
  c.ring.slot_count = 65536;
  c.ring.max_frame_width_px = 8192;  // 128 MB a slot: 8.8 TB in all
  c.ring.max_frame_height_px = 8192;
  Collector pub;
  DrawnCamera cam(/*live*/ false, 10, 1, 40, 5.0);
  try {
    Pipeline p(c, cam, analytic(), pub);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("ring.slot_count = 65536"), std::string::npos) << what;
    EXPECT_NE(what.find("more than this machine's"), std::string::npos) << what;
  }
}

TEST(Pipeline, ALiveSourceDropsFramesWhenTheRingIsFullAndTheCountersAddUp) {
  DrawnCamera cam(/*live*/ true, 1500, 6, 40, 5.0);
  Collector pub;
  pub.cell_delay = std::chrono::milliseconds(30);
  PipelineConfig c = testConfig();
  c.ring.slot_count = 2;
  Pipeline p(c, cam, analytic(), pub);
  p.run();
  const results::DaemonStatus s = p.status();
  EXPECT_EQ(s.frames_in, 1500);
  EXPECT_GT(s.frames_dropped, 0);
  EXPECT_EQ(s.frames_in, s.frames_processed + s.frames_dropped + s.frames_corrupt + s.frames_in_flight);
  EXPECT_EQ(s.frames_in_flight, 0);
}

TEST(Pipeline, StopDrainsTheRingAndPublishesEveryCellInTheSteadyRegion) {
  DrawnCamera cam(/*live*/ false, 2000, 20, 40, 5.0);
  Collector pub;
  PipelineConfig c = testConfig();
  Pipeline p(c, cam, analytic(), pub);
  pub.on_cell = [&p, &pub] {
    std::lock_guard lock(pub.mutex);
    if (pub.cells.size() == 2) p.requestStop();
  };
  p.run();
  const results::DaemonStatus s = p.status();
  EXPECT_EQ(s.frames_in, s.frames_processed);  // drained: nothing left in flight
  EXPECT_LT(s.frames_in, 2000);
  // Every cell that reached the steady region by the last processed frame has a result.
  const int last = static_cast<int>(s.frames_processed) - 1;
  std::size_t expected = 0;
  for (int k = 0; k < 20; ++k) expected += cam.firstSteadyFrame(k, c.measurement.steady_x_um) <= last ? 1 : 0;
  EXPECT_GE(expected, 3u);
  std::size_t measured = 0;
  for (const auto& cell : pub.cells) {
    if (cell.frames_used > 0) ++measured;
    else EXPECT_EQ(cell.flags, results::kFlagNoSteadyRegion);  // seen, stopped before x_ss
  }
  EXPECT_EQ(measured, expected);
  EXPECT_EQ(s.cells_total, static_cast<std::int64_t>(pub.cells.size()));
}

TEST(Pipeline, ReadsLentFramesInPlaceAndGivesEachBackOnceWithTheSameResultsAsCopiedFrames) {
  DrawnCamera copying(/*live*/ false, 400, 6, 40, 5.0);
  Collector copied;
  Pipeline(testConfig(), copying, analytic(), copied).run();

  // Ring of 8 slots + scratch: the pipeline never holds more than 9 lent buffers at once.
  DrawnCamera lending(/*live*/ false, 400, 6, 40, 5.0, /*lend_buffers*/ 9);
  Collector lent;
  Pipeline p(testConfig(), lending, analytic(), lent);
  p.run();
  EXPECT_EQ(p.status().frames_processed, 400);
  EXPECT_EQ(lending.lent(), 400);
  EXPECT_EQ(lending.returned(), 400);
  EXPECT_EQ(lending.outstanding(), 0);
  EXPECT_EQ(lending.badReturns(), 0);
  EXPECT_EQ(lending.poolExhausted(), 0);
  EXPECT_EQ(lending.lentSlotReused(), 0);
  ASSERT_EQ(lent.cells.size(), copied.cells.size());
  ASSERT_EQ(lent.cells.size(), 6u);
  for (std::size_t k = 0; k < lent.cells.size(); ++k) {
    EXPECT_EQ(lent.cells[k].ta_mean, copied.cells[k].ta_mean);
    EXPECT_EQ(lent.cells[k].eps_mean, copied.cells[k].eps_mean);
    EXPECT_EQ(lent.cells[k].u_cell_mean_mm_s, copied.cells[k].u_cell_mean_mm_s);
    EXPECT_EQ(lent.cells[k].frames_used, copied.cells[k].frames_used);
  }
  EXPECT_EQ(lent.points.size(), copied.points.size());
}

// How the frames are analysed: one thread, or two split by stages or by blocks of frames.
struct Layout {
  int threads;
  AnalysisSplit split;
};
void PrintTo(const Layout& l, std::ostream* os) { *os << l.threads << " thread(s), split " << toString(l.split); }
std::string layoutName(const ::testing::TestParamInfo<Layout>& info) {
  return info.param.threads == 1 ? std::string("OneThread") : std::string("TwoThreadsBy_") + toString(info.param.split);
}

class PipelineThreads : public ::testing::TestWithParam<Layout> {
 protected:
  // testConfig() in this test's layout.
  static PipelineConfig layoutConfig() {
    PipelineConfig c = testConfig();
    c.analysis_threads = GetParam().threads;
    c.analysis_split = GetParam().split;
    return c;
  }
};

TEST_P(PipelineThreads, GivesBackLentFramesThatItDropsAndTheCountersStillAddUp) {
  DrawnCamera cam(/*live*/ true, 1500, 6, 40, 5.0, /*lend_buffers*/ 3);
  Collector pub;
  pub.cell_delay = std::chrono::milliseconds(30);
  PipelineConfig c = layoutConfig();
  c.ring.slot_count = 2;  // the frame split then alternates single frames
  Pipeline p(c, cam, analytic(), pub);
  p.run();
  const results::DaemonStatus s = p.status();
  EXPECT_EQ(s.frames_in, 1500);
  EXPECT_GT(s.frames_dropped, 0);
  EXPECT_EQ(s.frames_in, s.frames_processed + s.frames_dropped + s.frames_corrupt + s.frames_in_flight);
  EXPECT_EQ(s.frames_in_flight, 0);
  EXPECT_EQ(cam.lent(), 1500);
  EXPECT_EQ(cam.returned(), 1500);
  EXPECT_EQ(cam.outstanding(), 0);
  EXPECT_EQ(cam.badReturns(), 0);
  EXPECT_EQ(cam.poolExhausted(), 0);
}

TEST_P(PipelineThreads, ReplayMeasuresEveryCellAndGivesBackEveryLentFrame) {
  DrawnCamera cam(/*live*/ false, 400, 6, 40, 5.0, /*lend_buffers*/ 9);
  Collector pub;
  Pipeline p(layoutConfig(), cam, analytic(), pub);
  p.run();
  const results::DaemonStatus s = p.status();
  EXPECT_EQ(s.frames_in, 400);
  EXPECT_EQ(s.frames_processed, 400);
  EXPECT_EQ(s.frames_in_flight, 0);
  EXPECT_EQ(cam.returned(), 400);
  EXPECT_EQ(cam.outstanding(), 0);
  EXPECT_EQ(cam.badReturns(), 0);
  EXPECT_EQ(pub.cells.size(), 6u);
  EXPECT_TRUE(p.geometry().valid);
}

// A set-up error on a pipeline thread (here the geometry callback, which runs where the first
// segmented frame is tracked) stops the run: run() drains, rethrows it, publishes no cell, and
// every frame is accounted for (frames after the error count as corrupt) and every lent frame
// given back.
TEST_P(PipelineThreads, AnErrorOnAPipelineThreadStopsTheRunAndIsRethrownAfterTheDrain) {
  DrawnCamera cam(/*live*/ false, 400, 6, 40, 5.0, /*lend_buffers*/ 9);
  Collector pub;
  Pipeline p(layoutConfig(), cam, analytic(), pub);
  p.onGeometry([](const ChannelGeometry&) { throw std::runtime_error("geometry callback failed"); });
  try {
    p.run();
    ADD_FAILURE() << "run() returned without the callback's error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "geometry callback failed");
  }
  const results::DaemonStatus s = p.status();
  EXPECT_EQ(s.frames_in, s.frames_processed + s.frames_dropped + s.frames_corrupt + s.frames_in_flight);
  EXPECT_EQ(s.frames_in_flight, 0);
  // The camera was stopped: a replay is never more than the ring's 8 slots ahead of the analysis,
  // and the error comes with the first segmented frame (~20).
  EXPECT_LT(s.frames_in, 100);
  EXPECT_EQ(cam.returned(), cam.lent());
  EXPECT_EQ(cam.outstanding(), 0);
  EXPECT_EQ(cam.badReturns(), 0);
  EXPECT_TRUE(pub.cells.empty());
}

INSTANTIATE_TEST_SUITE_P(AnalysisThreads, PipelineThreads,
                         ::testing::Values(Layout{1, AnalysisSplit::frames}, Layout{2, AnalysisSplit::stages},
                                           Layout{2, AnalysisSplit::frames}),
                         layoutName);

TEST(Pipeline, RefusesASteadyRegionOutsideTheRoiAtConstruction) {
  DrawnCamera cam(false, 10, 1, 40, 5.0);
  Collector pub;
  PipelineConfig c = testConfig();
  c.measurement.steady_x_um = 400.0;  // the ROI is 333 um long
  EXPECT_THROW(Pipeline(c, cam, analytic(), pub), std::invalid_argument);
}

}  // namespace
}  // namespace parachute::pipeline
