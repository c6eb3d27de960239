// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/PipelineConfig.hpp"

#include <gtest/gtest.h>

#include <cstddef>
#include <stdexcept>
#include <string>

namespace parachute::pipeline {
namespace {

std::string messageOf(const PipelineConfig& c, int w = 2048, int h = 48) {
  try {
    c.validate();
    c.validateForFrame(w, h);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(PipelineConfig, DefaultsAreValidForTheStandardFrame) { EXPECT_EQ(messageOf(PipelineConfig{}), ""); }

TEST(PipelineConfig, RejectsANonPositivePixelSizeNamingTheKey) {
  PipelineConfig c;
  c.geometry.pixel_size_um = -0.3;
  EXPECT_NE(messageOf(c).find("geometry.pixel_size_um = -0.3"), std::string::npos) << messageOf(c);
}

TEST(PipelineConfig, AcceptsAutomaticOneOrTwoAnalysisThreadsOnly) {
  PipelineConfig c;
  EXPECT_EQ(c.analysis_threads, 0);  // automatic by default
  EXPECT_EQ(messageOf(c), "");
  c.analysis_threads = -1;
  EXPECT_NE(messageOf(c).find("analysis_threads = -1"), std::string::npos) << messageOf(c);
  c.analysis_threads = 3;
  EXPECT_NE(messageOf(c).find("analysis_threads = 3"), std::string::npos) << messageOf(c);
  c.analysis_threads = 2;
  EXPECT_EQ(messageOf(c), "");
}

TEST(PipelineConfig, TheRingIsAutomaticByDefaultAndOneSlotIsRefused) {
  PipelineConfig c;
  EXPECT_EQ(c.ring.slot_count, 0);
  c.ring.slot_count = 1;
  EXPECT_NE(messageOf(c).find("ring.slot_count = 1"), std::string::npos) << messageOf(c);
  c.ring.slot_count = 2;
  EXPECT_EQ(messageOf(c), "");
}

TEST(PipelineConfig, AnAutomaticRingHoldsTwoHundredMillisecondsOfALiveCamera) {
  const std::size_t standard = 2048 * 48 * 2;  // bytes per slot, the standard workload
  bool capped = true;
  EXPECT_EQ(autoSlotCount(true, 10000.0, standard, &capped), 2000);
  EXPECT_FALSE(capped);
  EXPECT_EQ(autoSlotCount(true, 20000.0, standard), 4000);
  EXPECT_EQ(autoSlotCount(true, 100.0, standard), kAutoRingMinSlots);  // 20 frames: the floor
  EXPECT_EQ(autoSlotCount(false, 10000.0, standard), kAutoRingReplaySlots);  // replay never drops
  EXPECT_EQ(autoSlotCount(false, 0.0, 0), kAutoRingReplaySlots);  // lent frames: slots hold no pixels
  // Replay of large frames: 256 MB of slots at most (2048 x 2048 x 2 bytes: 32), at least 8.
  EXPECT_EQ(autoSlotCount(false, 0.0, std::size_t{2048} * 2048 * 2), 32);
  EXPECT_EQ(autoSlotCount(false, 0.0, std::size_t{1} << 30), kAutoRingReplayMinSlots);
  // Large frames: the memory bound, and the caller is told.
  EXPECT_EQ(autoSlotCount(true, 10000.0, std::size_t{4} << 20, &capped), 256);
  EXPECT_TRUE(capped);
}

TEST(PipelineConfig, RejectsARealtimePriorityOutsideTheFifoRange) {
  PipelineConfig c;
  c.realtime_priority = 99;  // the acquisition thread runs one above: 100 does not exist
  EXPECT_NE(messageOf(c).find("realtime_priority = 99"), std::string::npos) << messageOf(c);
  c.realtime_priority = -1;
  EXPECT_NE(messageOf(c).find("realtime_priority = -1"), std::string::npos) << messageOf(c);
  c.realtime_priority = 0;  // normal scheduling
  EXPECT_EQ(messageOf(c), "");
}

TEST(PipelineConfig, RejectsAZeroChannelSize) {
  PipelineConfig c;
  c.geometry.channel_size_um = 0;
  EXPECT_NE(messageOf(c).find("geometry.channel_size_um"), std::string::npos);
}

TEST(PipelineConfig, RejectsAZeroViscosity) {
  PipelineConfig c;
  c.measurement.viscosity_mPa_s = 0;
  EXPECT_NE(messageOf(c).find("measurement.viscosity_mPa_s = 0"), std::string::npos);
}

TEST(PipelineConfig, RejectsASteadyRegionOutsideTheRoi) {
  PipelineConfig c;
  c.measurement.steady_x_um = 300;
  // 500 px * 0.325 um = 162 um < 300 um.
  EXPECT_NE(messageOf(c, 500, 48).find("measurement.steady_x_um = 300"), std::string::npos) << messageOf(c, 500, 48);
  c.geometry.entrance_x_px = 1500;  // 1500 + 923 px > 2048
  EXPECT_NE(messageOf(c).find("measurement.steady_x_um"), std::string::npos);
}

TEST(PipelineConfig, RejectsAnEvenHistoryAndABadAreaRange) {
  PipelineConfig c;
  c.background.history_frames = 10;
  EXPECT_NE(messageOf(c).find("background.history_frames = 10"), std::string::npos);
  c = PipelineConfig{};
  c.segmentation.max_area_um2 = 5;
  EXPECT_NE(messageOf(c).find("segmentation.max_area_um2 = 5"), std::string::npos);
}

TEST(PipelineConfig, RejectsAZeroSizeFrameAndAFrameLargerThanTheRing) {
  PipelineConfig c;
  EXPECT_NE(messageOf(c, 0, 48).find("zero-size"), std::string::npos);
  c.ring.max_frame_width_px = 1024;
  EXPECT_NE(messageOf(c).find("ring.max_frame_width_px = 1024"), std::string::npos);
}

TEST(PipelineConfig, ParsesPolarityNames) {
  EXPECT_EQ(parsePolarity("dark"), Polarity::dark);
  EXPECT_EQ(parsePolarity("both"), Polarity::both);
  EXPECT_THROW(parsePolarity("grey"), std::invalid_argument);
}

}  // namespace
}  // namespace parachute::pipeline
