// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/MedianBackground.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>
#include <thread>

#include "TestScenes.hpp"

namespace parachute::pipeline {
namespace {

using test::view;

double maxAbsDiff(const ImageView16& a, const cv::Mat& b) {
  double m = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      m = std::max(m, std::abs(double(a.row(y)[x]) - double(b.at<std::uint16_t>(y, x))));
  return m;
}

TEST(MedianBackground, ConvergesToTheStaticSceneAndEstimatesTheNoise) {
  const cv::Mat bg = test::channelBackground(256, 48, 13, 35, 40);
  BackgroundConfig c;
  c.history_frames = 15;
  c.sample_interval_frames = 4;
  MedianBackground m(c, 256, 48);
  std::mt19937 rng(3);
  for (int f = 0; f < 15 * 4 + 8; ++f) {
    cv::Mat frame = bg.clone();
    test::addNoise(frame, 100.0, rng);
    m.update(view(frame));
  }
  ASSERT_TRUE(m.ready());
  EXPECT_EQ(m.samples(), 15);
  // Median of 15 samples of N(0, 100): sd about 100 * 1.25 / sqrt(15) = 32; max over 12k pixels.
  EXPECT_LT(maxAbsDiff(m.image(), bg), 200.0);
  EXPECT_NEAR(m.noiseSigma(), 100.0, 15.0);
}

TEST(MedianBackground, IgnoresCellsPassingThrough) {
  const cv::Mat bg = test::channelBackground(512, 48, 13, 35, 0);
  BackgroundConfig c;
  c.history_frames = 9;
  c.sample_interval_frames = 3;
  MedianBackground m(c, 512, 48);
  // Cells 24 px long moving 7 px per frame, spaced 120 px: a pixel is covered a fifth of the time.
  for (int f = 0; f < 400; ++f) {
    cv::Mat frame = bg.clone();
    for (int k = -1; k < 6; ++k) test::drawCell(frame, std::fmod(7.0 * f, 120.0) + 120.0 * k, 24, 12, 9);
    m.update(view(frame));
  }
  EXPECT_EQ(maxAbsDiff(m.image(), bg), 0.0);
}

TEST(MedianBackground, FollowsASlowIlluminationChangeWithinOneHistory) {
  BackgroundConfig c;
  c.history_frames = 5;
  c.sample_interval_frames = 2;
  MedianBackground m(c, 64, 16);
  cv::Mat frame(16, 64, CV_16U, cv::Scalar(1000));
  for (int f = 0; f < 20; ++f) m.update(view(frame));
  frame.setTo(cv::Scalar(1200));
  for (int f = 0; f < 5 * 2 + 2; ++f) m.update(view(frame));
  EXPECT_EQ(m.image().row(8)[30], 1200);
}

TEST(MedianBackground, RefusesFramesOfAnotherSize) {
  BackgroundConfig c;
  MedianBackground m(c, 64, 16);
  cv::Mat other(20, 64, CV_16U, cv::Scalar(5));
  EXPECT_FALSE(m.update(view(other)));
  EXPECT_EQ(m.samples(), 0);
}

TEST(MedianBackground, StackMedianIsThePerPixelMedian) {
  std::vector<cv::Mat> frames;
  for (int v : {5, 1, 9, 7, 3}) frames.emplace_back(4, 6, CV_16U, cv::Scalar(v));
  frames[2].at<std::uint16_t>(1, 1) = 0;
  std::vector<ImageView16> views;
  for (auto& f : frames) views.push_back(view(f));
  const auto med = stackMedian(views);
  EXPECT_EQ(med[0], 5);
  EXPECT_EQ(med[6 + 1], 3);  // {5, 1, 0, 7, 3}
}

// With one sample per frame every update recomputes the whole image from the last m frames, so
// it must equal the exact per-pixel median of those frames: the fixed 15-sample kernel this CPU
// picks (AVX-512BW, AVX2 or the default clone; the vector body and the tail of a row whose width
// is not a multiple of the vector) and the generic network (m = 13, 3).
TEST(MedianBackground, TheImageIsTheExactMedianOfTheLastSamples) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> grey(0, 65535), near(32760, 32775), coin(0, 2);
  for (const int m : {15, 13, 3}) {
    BackgroundConfig c;
    c.history_frames = m;
    c.sample_interval_frames = 1;
    c.min_samples = 1;
    constexpr int kWidth = 100, kHeight = 5;  // 100 = 3 x 32 + 4 = 6 x 16 + 4
    MedianBackground bg(c, kWidth, kHeight);
    std::vector<cv::Mat> frames;
    int compared = 0;
    for (int k = 0; k < m + 6; ++k) {
      cv::Mat f(kHeight, kWidth, CV_16U);
      for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)  // full range, ties, and values around the sign bit
          f.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(coin(rng) == 0 ? grey(rng) : coin(rng) == 0 ? 777 : near(rng));
      frames.push_back(f);
      ASSERT_TRUE(bg.update(view(f)));
      if (static_cast<int>(frames.size()) < m) continue;
      std::vector<ImageView16> last;
      for (std::size_t i = frames.size() - static_cast<std::size_t>(m); i < frames.size(); ++i) last.push_back(view(frames[i]));
      const auto want = stackMedian(last);
      const ImageView16 got = bg.image();
      for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)
          ASSERT_EQ(got.row(y)[x], want[static_cast<std::size_t>(y) * kWidth + x]) << "m " << m << " frame " << k << " at " << x << ", " << y;
      ++compared;
    }
    EXPECT_EQ(compared, 7) << "m " << m;
  }
}

// Shared copies (the frame split): each copy, offered every frame in order and owning every
// other block of frames, has at every frame the image and noise sigma of one private background
// given the same frames: during the warm-up, in full cycles, after the band shrinks (geometry
// detection), across frames of another size (which shift the sample phase against the blocks),
// and for blocks aligned with the sample interval or not.
TEST(MedianBackground, SharedCopiesEqualAPrivateBackgroundAtEveryFrame) {
  constexpr int kWidth = 96, kHeight = 12;
  const cv::Mat scene = test::channelBackground(kWidth, kHeight, 3, 9, 40);
  for (const int interval : {1, 4, 5}) {
    for (const int block : {1, 4, 7}) {
      BackgroundConfig c;
      c.history_frames = 5;
      c.sample_interval_frames = interval;
      c.min_samples = 2;
      MedianBackground serial(c, kWidth, kHeight);
      SharedMedianCycles shared(c, kWidth, kHeight, 2);
      MedianBackground copy0(shared, 0), copy1(shared, 1);
      std::mt19937 rng(static_cast<unsigned>(17 * interval + block));
      const cv::Mat odd(kHeight + 1, kWidth, CV_16U, cv::Scalar(0));
      for (int f = 0; f < 160; ++f) {
        const bool wrong_size = f % 23 == 11;
        cv::Mat frame = scene.clone();
        test::addNoise(frame, 40.0 + f, rng);  // the noise changes: sigma differs from sample to sample
        const ImageView16 v = wrong_size ? view(odd) : view(frame);
        const bool owner0 = (f / block) % 2 == 0;
        // One thread: the owner first (it computes the cycle the other copy waits for).
        const bool s = serial.update(v);
        const bool a = owner0 ? copy0.update(v, true) : copy1.update(v, true);
        const bool b = owner0 ? copy1.update(v, false) : copy0.update(v, false);
        ASSERT_EQ(a, s) << "frame " << f;
        ASSERT_EQ(b, s) << "frame " << f;
        if (f == 40) {  // the band shrinks, as at geometry detection
          serial.setRowRange(2, 10);
          copy0.setRowRange(2, 10);
          copy1.setRowRange(2, 10);
        }
        for (const MedianBackground* m : {&copy0, &copy1}) {
          ASSERT_EQ(m->ready(), serial.ready()) << "frame " << f;
          ASSERT_EQ(m->samples(), serial.samples()) << "frame " << f;
          ASSERT_EQ(m->noiseSigma(), serial.noiseSigma()) << "frame " << f;
          for (int y = 0; y < kHeight; ++y)
            for (int x = 0; x < kWidth; ++x)
              ASSERT_EQ(m->image().row(y)[x], serial.image().row(y)[x])
                  << "interval " << interval << " block " << block << " frame " << f << " at " << x << ", " << y;
        }
      }
      EXPECT_TRUE(serial.ready());
      EXPECT_GT(serial.noiseSigma(), 0.0);
    }
  }
}

// A copy waiting for another copy's sample is released by abandon(): its update fails and
// changes nothing.
TEST(MedianBackground, AbandonReleasesACopyWaitingForAnother) {
  BackgroundConfig c;
  c.history_frames = 3;
  c.sample_interval_frames = 2;
  c.min_samples = 1;
  SharedMedianCycles shared(c, 32, 4, 2);
  MedianBackground copy1(shared, 1);
  const cv::Mat frame(4, 32, CV_16U, cv::Scalar(1000));
  std::thread waiter([&] { EXPECT_FALSE(copy1.update(view(frame), false)); });  // copy 0 owns it, never comes
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  shared.abandon();
  waiter.join();
  EXPECT_TRUE(shared.abandoned());
  EXPECT_EQ(copy1.samples(), 0);
  EXPECT_FALSE(copy1.update(view(frame), false));
}

}  // namespace
}  // namespace parachute::pipeline
