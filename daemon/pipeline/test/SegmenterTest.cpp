// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/Segmenter.hpp"

#include <gtest/gtest.h>

#include <random>

#include "TestScenes.hpp"

namespace parachute::pipeline {
namespace {

using test::view;

TEST(Segmenter, RejectsObjectsTouchingTheEdgeTooSmallOrTooLargeAndCountsThem) {
  // 0.5 um/px; a cell of semi-axes 8 x 6 px = 4 x 3 um: 37.7 um^2, inside [12, 110].
  cv::Mat bg(50, 300, CV_16U, cv::Scalar(test::kChannelGrey));
  cv::Mat frame = bg.clone();
  test::drawCell(frame, 60, 25, 8, 6);     // accepted
  test::drawCell(frame, 3, 25, 8, 6);      // touches the left edge
  test::drawCell(frame, 296, 25, 8, 6);    // touches the right edge
  test::drawCell(frame, 120, 25, 3, 2);    // 4.7 um^2: debris
  test::drawCell(frame, 200, 25, 20, 12);  // 188 um^2: doublet
  SegmentationConfig c;  // defaults: [12, 110] um^2, opening 1
  Segmenter seg(c, 0.5, 7.0, 300, 50);
  const auto objects = seg.segment(view(frame), view(bg), 500.0);
  int accepted = 0;
  for (const auto& o : objects) {
    if (o.status == ObjectStatus::accepted) {
      ++accepted;
      EXPECT_NEAR(o.shape.centroid_x_px, 60.0, 0.2);
    }
  }
  EXPECT_EQ(accepted, 1);
  EXPECT_EQ(seg.counters().rejected_edge, 2);
  EXPECT_EQ(seg.counters().rejected_small, 1);
  EXPECT_EQ(seg.counters().rejected_large, 1);
}

TEST(Segmenter, IgnoresIsolatedNoisePixelsAfterTheOpening) {
  cv::Mat bg(48, 512, CV_16U, cv::Scalar(test::kChannelGrey));
  cv::Mat frame = bg.clone();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> px(2, 509), py(2, 45);
  for (int i = 0; i < 40; ++i) frame.at<std::uint16_t>(py(rng), px(rng)) = test::kCellGrey;
  SegmentationConfig c;
  Segmenter seg(c, 0.325, 7.0, 512, 48);
  const auto objects = seg.segment(view(frame), view(bg), 500.0);
  EXPECT_EQ(objects.size(), 0u);
  EXPECT_EQ(seg.counters().rejected_small, 0);
}

TEST(Segmenter, FindsSeveralCellsInANoisyFrame) {
  const int w = 2048, h = 48;
  cv::Mat bg = test::channelBackground(w, h, 13, 35, 0);
  cv::Mat frame = bg.clone();
  for (int k = 0; k < 10; ++k) test::drawCell(frame, 100 + 190 * k, 24, 14, 9);
  std::mt19937 rng(1);
  test::addNoise(frame, 200.0, rng);
  SegmentationConfig c;
  Segmenter seg(c, 0.325, 7.0, w, h);
  seg.setBand(10, 38);
  const auto objects = seg.segment(view(frame), view(bg), seg.thresholdFor(200.0));
  int accepted = 0;
  for (const auto& o : objects) {
    if (o.status != ObjectStatus::accepted) continue;
    ++accepted;
    EXPECT_NEAR(o.shape.taylor_deformation, 5.0 / 23.0, 0.02);
  }
  EXPECT_EQ(accepted, 10);
}

// The contract of the two halves: finish() reads no pixels. Prepared, the frame and the
// background are overwritten (the camera has its buffer back, the background moved on); the
// finished objects, runs and shape descriptors are still those of segment() on the original
// images, bit for bit, with edge placement on (the default) and the blurred, noisy cells of a
// real frame.
TEST(Segmenter, FinishReadsNoPixelsAndGivesWhatSegmentGives) {
  const int w = 2048, h = 48;
  cv::Mat bg = test::channelBackground(w, h, 13, 35, 0);
  cv::Mat frame = bg.clone();
  for (int k = 0; k < 10; ++k) test::drawCell(frame, 100 + 190 * k, 24, 14 - k % 3, 9);
  {  // blur the cells, not the channel walls of the background
    cv::Mat f32, b32;
    frame.convertTo(f32, CV_32F);
    bg.convertTo(b32, CV_32F);
    cv::Mat cells = f32 - b32;
    cv::GaussianBlur(cells, cells, cv::Size(5, 5), 1.2);
    cv::Mat blurred = b32 + cells;
    blurred.convertTo(frame, CV_16U);
  }
  std::mt19937 rng(3);
  test::addNoise(frame, 150.0, rng);
  SegmentationConfig c;
  ASSERT_GT(c.edge_fraction, 0.0);
  Segmenter whole(c, 0.325, 7.0, w, h), halves(c, 0.325, 7.0, w, h);
  whole.setBand(10, 38);
  halves.setBand(10, 38);
  const double threshold = whole.thresholdFor(150.0);
  const auto expected = whole.segment(view(frame), view(bg), threshold);
  ASSERT_GE(expected.size(), 10u);

  SegmentHandoff handoff = halves.makeHandoff();
  halves.prepare(view(frame), view(bg), threshold, handoff);
  frame.setTo(cv::Scalar(0));
  bg.setTo(cv::Scalar(65535));  // had finish() read either, every object would change or vanish
  const auto got = halves.finish(handoff);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].status, expected[i].status) << i;
    EXPECT_EQ(got[i].run_count, expected[i].run_count) << i;
    EXPECT_EQ(got[i].shape.area_px2, expected[i].shape.area_px2) << i;
    EXPECT_EQ(got[i].shape.centroid_x_px, expected[i].shape.centroid_x_px) << i;
    EXPECT_EQ(got[i].shape.taylor_deformation, expected[i].shape.taylor_deformation) << i;
  }
  const auto runs_got = halves.runs();
  const auto runs_expected = whole.runs();
  ASSERT_EQ(runs_got.size(), runs_expected.size());
  for (std::size_t k = 0; k < runs_got.size(); ++k) {
    EXPECT_EQ(runs_got[k].y, runs_expected[k].y);
    EXPECT_EQ(runs_got[k].x_begin, runs_expected[k].x_begin);
    EXPECT_EQ(runs_got[k].x_end, runs_expected[k].x_end);
  }
}

TEST(Segmenter, DarkPolarityIgnoresBrightHalos) {
  cv::Mat bg(60, 100, CV_16U, cv::Scalar(test::kChannelGrey));
  cv::Mat frame = bg.clone();
  test::drawCell(frame, 50, 30, 16, 12, 0, 26000);  // bright halo
  test::drawCell(frame, 50, 30, 12, 8);             // dark body
  SegmentationConfig c;
  c.min_area_um2 = 1;
  c.max_area_um2 = 10000;
  c.polarity = Polarity::dark;
  Segmenter dark(c, 1.0, 7.0, 100, 60);
  auto objects = dark.segment(view(frame), view(bg), 500.0);
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_NEAR(objects[0].shape.area_px2, 3.14159 * 96, 0.04 * 3.14159 * 96);
  c.polarity = Polarity::both;
  Segmenter both(c, 1.0, 7.0, 100, 60);
  objects = both.segment(view(frame), view(bg), 500.0);
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_NEAR(objects[0].shape.area_px2, 3.14159 * 192, 0.04 * 3.14159 * 192);
}

TEST(Segmenter, AnObjectCutByTheSearchBandTouchesTheEdge) {
  cv::Mat bg(60, 100, CV_16U, cv::Scalar(test::kChannelGrey));
  cv::Mat frame = bg.clone();
  test::drawCell(frame, 50, 15, 10, 8);
  SegmentationConfig c;
  c.min_area_um2 = 1;
  c.max_area_um2 = 10000;
  Segmenter seg(c, 1.0, 7.0, 100, 60);
  seg.setBand(12, 50);
  const auto objects = seg.segment(view(frame), view(bg), 500.0);
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].status, ObjectStatus::touches_edge);
}

}  // namespace
}  // namespace parachute::pipeline
