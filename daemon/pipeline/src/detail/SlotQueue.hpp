// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A queue of free slot indices handed from one thread (the writer, which gives slots back) to
// another (the reader, which fills them), whose reader, when it finds the queue empty, sleeps
// until a given number of slots are back ("wake_at") rather than until the first one.
// Private to parachute::pipeline.
//
// Why: under back-pressure (replay at full speed) the filling thread is faster than the one
// that gives slots back, so it finds the queue empty after every slot. A semaphore per slot then
// costs a futex wake-up, an inter-processor interrupt and a context switch per frame on both
// threads (measured: ~14 us of kernel time per frame together, docs/performance.md). Waking the
// reader once per `wake_at` slots divides that by `wake_at`; the reader then fills them in one
// go. Where the reader never waits (a live camera takes a free slot or drops the frame) nothing
// changes.
//
// The same queue carries prepared frames from the pixel thread to the analysis thread, where
// the reader is the faster one: there the writer says when to wake it at once (`wake_now`: it
// has nothing more coming right away), so the reader is woken per batch while frames stream in
// and at once when they stop (no latency added beyond the batch being prepared).
//
// Contract: one reader thread and one writer thread; the values pushed never exceed the
// capacity given at construction (the caller owns that many slots), so push never fails or
// allocates. The reader must choose wake_at no larger than the number of slots the writer is
// sure to give back without waiting for the reader; otherwise waitPop returns only at its
// timeout (still correct, only slow).

#include <readerwriterqueue/readerwriterqueue.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace parachute::pipeline::detail {

class SlotQueue {
 public:
  explicit SlotQueue(std::size_t capacity) : queue_(capacity), capacity_(static_cast<int>(capacity)) {}

  /// Writer: gives a slot back. Wakes the reader if it sleeps and enough slots are back, or
  /// whatever is queued when `wake_now`.
  void push(std::int32_t value, bool wake_now = false) noexcept {
    queue_.try_enqueue(value);
    ++pushed_;
    // Which push must wake the reader; published after the value, before the count, so a reader
    // that misses the notify below sees it in its wait predicate.
    if (wake_now) wake_through_.store(pushed_, std::memory_order_seq_cst);
    const int queued = count_.fetch_add(1, std::memory_order_seq_cst) + 1;
    const int wanted = wanted_.load(std::memory_order_seq_cst);
    if (wanted > 0 && (queued >= wanted || wake_now)) {
      std::lock_guard<std::mutex> lock(mutex_);
      woken_.notify_one();
    }
  }

  /// Reader: a slot if one is queued.
  bool tryPop(std::int32_t& value) noexcept {
    if (!queue_.try_dequeue(value)) return false;
    ++popped_;
    count_.fetch_sub(1, std::memory_order_relaxed);
    return true;
  }

  /// Reader: a slot, waiting up to `timeout` if none is queued; having to wait, it sleeps until
  /// `wake_at` slots are queued (clamped to [1, capacity]). False on timeout with none queued.
  bool waitPop(std::int32_t& value, std::chrono::microseconds timeout, int wake_at = 1) noexcept {
    if (tryPop(value)) return true;
    const int want = std::clamp(wake_at, 1, std::max(1, capacity_));
    {
      std::unique_lock<std::mutex> lock(mutex_);
      // Published before the count is read (both sequentially consistent): either the writer
      // sees `wanted_` and notifies under the lock, or this thread sees the writer's count.
      wanted_.store(want, std::memory_order_seq_cst);
      woken_.wait_for(lock, timeout, [&] {
        // Enough queued, or a value pushed with wake_now that is not popped yet.
        return count_.load(std::memory_order_seq_cst) >= want ||
               wake_through_.load(std::memory_order_seq_cst) > popped_;
      });
      wanted_.store(0, std::memory_order_seq_cst);
    }
    return tryPop(value);
  }

 private:
  moodycamel::ReaderWriterQueue<std::int32_t> queue_;
  int capacity_;
  std::atomic<int> count_{0};   // pushed minus popped (may dip below 0 between a pop and its decrement)
  std::atomic<int> wanted_{0};  // > 0 while the reader sleeps: the count that wakes it
  std::atomic<std::uint64_t> wake_through_{0};  // number (1-based) of the last push with wake_now
  std::uint64_t pushed_ = 0;  // writer only: values pushed so far
  std::uint64_t popped_ = 0;  // reader only: values popped so far
  std::mutex mutex_;
  std::condition_variable woken_;
};

}  // namespace parachute::pipeline::detail
