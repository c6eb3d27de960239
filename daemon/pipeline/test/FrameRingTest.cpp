// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/FrameRing.hpp"

#include <gtest/gtest.h>

#include <set>
#include <thread>

namespace parachute::pipeline {
namespace {

TEST(FrameRing, HandsOutEverySlotOnceAndThenReportsItFull) {
  FrameRing ring(4, 64, 8);
  std::set<std::int32_t> seen;
  std::int32_t i = -1;
  while (ring.tryAcquireFree(i)) {
    seen.insert(i);
    EXPECT_EQ(ring.slot(i).capacity_width, 64);
    EXPECT_EQ(ring.slot(i).capacity_height, 8);
  }
  EXPECT_EQ(seen.size(), 4u);
  EXPECT_FALSE(ring.waitAcquireFree(i, std::chrono::microseconds(1000)));
  EXPECT_NE(ring.scratch().pixels, nullptr);
}

TEST(FrameRing, ForACameraThatLendsEveryFrameTheSlotsHoldNoPixels) {
  FrameRing copying(4, 64, 8);
  EXPECT_EQ(copying.storageBytes(), 4u * 64u * 8u * 2u);
  FrameRing lent(4, 64, 8, /*slot_storage*/ false);
  EXPECT_EQ(lent.storageBytes(), 0u);
  for (std::int32_t i = 0; i < 4; ++i) {
    EXPECT_EQ(lent.slot(i).pixels, nullptr);
    EXPECT_TRUE(lent.slot(i).accepts_lent);
    EXPECT_EQ(lent.slot(i).capacity_width, 64);
  }
  EXPECT_NE(lent.scratch().pixels, nullptr);
}

TEST(FrameRing, PassesSlotsFromProducerToConsumerInOrder) {
  FrameRing ring(3, 16, 4);
  std::thread producer([&ring] {
    for (int n = 0; n < 100; ++n) {
      std::int32_t i = -1;
      while (!ring.waitAcquireFree(i, std::chrono::microseconds(100000))) {}
      ring.slot(i).info.frame_id = static_cast<std::uint64_t>(n);
      ring.pushFull(i);
    }
    ring.pushFull(FrameRing::kEndOfStream);
  });
  std::uint64_t expected = 0;
  for (;;) {
    std::int32_t i = -1;
    if (!ring.waitPopFull(i, std::chrono::microseconds(100000))) continue;
    if (i == FrameRing::kEndOfStream) break;
    EXPECT_EQ(ring.slot(i).info.frame_id, expected++);
    ring.release(i);
  }
  producer.join();
  EXPECT_EQ(expected, 100u);
}

}  // namespace
}  // namespace parachute::pipeline
