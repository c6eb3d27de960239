// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/FrameRing.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <set>
#include <thread>

#include "detail/SlotQueue.hpp"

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

// The free list's batched wake-up (detail/SlotQueue.hpp). A reader asleep for a batch of 3
// is not woken by the first value (it is still asleep when its timeout ends), but the third
// wakes it, and so does a single value pushed with wake_now. The waits are generous: a
// wake-up that went missing shows as a wait that runs into its 20-s timeout.
TEST(SlotQueue, ASleepingReaderIsWokenByABatchOrByWakeNowNotByEachValue) {
  using namespace std::chrono;
  detail::SlotQueue q(8);
  std::int32_t v = -1;
  EXPECT_FALSE(q.tryPop(v));
  EXPECT_FALSE(q.waitPop(v, microseconds(1000), 3));  // nothing queued: times out

  std::atomic<int> stage{0};
  std::thread writer([&] {
    while (stage.load() == 0) std::this_thread::yield();
    std::this_thread::sleep_for(milliseconds(20));
    q.push(1);  // not enough for the sleeping reader
    std::this_thread::sleep_for(milliseconds(200));
    stage.store(2);
    q.push(2);
    q.push(3);  // the third: wakes it
  });
  stage.store(1);
  const auto t0 = steady_clock::now();
  ASSERT_TRUE(q.waitPop(v, seconds(20), 3));
  const auto waited = steady_clock::now() - t0;
  EXPECT_EQ(v, 1);
  EXPECT_EQ(stage.load(), 2) << "woken by the first value instead of the batch";
  EXPECT_LT(waited, seconds(10)) << "the batch did not wake the reader";
  writer.join();
  ASSERT_TRUE(q.tryPop(v));
  EXPECT_EQ(v, 2);
  ASSERT_TRUE(q.tryPop(v));
  EXPECT_EQ(v, 3);

  std::thread flusher([&] {
    std::this_thread::sleep_for(milliseconds(20));
    q.push(4, /*wake_now=*/true);
  });
  const auto t1 = steady_clock::now();
  ASSERT_TRUE(q.waitPop(v, seconds(20), 8));
  EXPECT_EQ(v, 4);
  EXPECT_LT(steady_clock::now() - t1, seconds(10)) << "wake_now did not wake the reader";
  flusher.join();
}

// Many values through the queue while the reader sleeps for batches of 4 and the writer marks
// every 7th value wake_now (and the last): all arrive, in order, with no wait running into its
// timeout (a lost wake-up would cost 20 s).
TEST(SlotQueue, NoValueIsLostOrHeldBackUnderConcurrentPushesAndWaits) {
  using namespace std::chrono;
  constexpr int kValues = 200000;
  constexpr int kCapacity = 16;
  detail::SlotQueue q(kCapacity);
  detail::SlotQueue back(kCapacity);  // the reader returns capacity, as the ring's consumer does
  for (int i = 0; i < kCapacity; ++i) back.push(i);
  std::thread writer([&] {
    std::int32_t token = -1;
    for (int n = 0; n < kValues; ++n) {
      while (!back.waitPop(token, seconds(20), 2)) {}
      q.push(n, n % 7 == 0 || n + 1 == kValues);
    }
  });
  const auto t0 = steady_clock::now();
  int expected = 0;
  int timeouts = 0;
  while (expected < kValues) {
    std::int32_t v = -1;
    if (!q.waitPop(v, seconds(20), 4)) {
      ++timeouts;
      break;
    }
    ASSERT_EQ(v, expected);
    ++expected;
    back.push(0);
  }
  writer.join();
  EXPECT_EQ(expected, kValues);
  EXPECT_EQ(timeouts, 0);
  EXPECT_LT(steady_clock::now() - t0, seconds(20));
}

}  // namespace
}  // namespace parachute::pipeline
