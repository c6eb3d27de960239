// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/FrameRing.hpp"

#include "detail/SlotQueue.hpp"

#include <readerwriterqueue/readerwriterqueue.h>

#include <stdexcept>
#include <string>

namespace parachute::pipeline {

struct FrameRing::Queues {
  explicit Queues(std::size_t n) : free(n), full(n) {}
  detail::SlotQueue free;  // consumer -> producer: batched wake-ups under back-pressure
  moodycamel::BlockingReaderWriterQueue<std::int32_t> full;  // producer -> consumer: one per frame
};

FrameRing::FrameRing(int slot_count, int width_px, int height_px, bool slot_storage) {
  if (slot_count < 2) throw std::invalid_argument("ring.slot_count = " + std::to_string(slot_count) + ": must be >= 2");
  if (width_px <= 0 || height_px <= 0)
    throw std::invalid_argument("ring slot size " + std::to_string(width_px) + "x" + std::to_string(height_px) +
                                ": must be > 0");
  const std::size_t plane = static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  if (slot_storage) pixels_.assign(plane * static_cast<std::size_t>(slot_count), 0);
  scratch_pixels_.assign(plane, 0);
  // Capacity for every index plus the end marker, so that try_enqueue never fails or allocates.
  queues_ = std::make_unique<Queues>(static_cast<std::size_t>(slot_count) + 2);
  slots_.resize(static_cast<std::size_t>(slot_count));
  for (int i = 0; i < slot_count; ++i) {
    camera::FrameSlot& s = slots_[static_cast<std::size_t>(i)];
    s.pixels = slot_storage ? pixels_.data() + plane * static_cast<std::size_t>(i) : nullptr;
    s.capacity_width = width_px;
    s.capacity_height = height_px;
    s.stride_px = width_px;
    s.accepts_lent = true;  // the pipeline reads frames where they are and gives them back
    queues_->free.push(i);
  }
  scratch_.pixels = scratch_pixels_.data();
  scratch_.capacity_width = width_px;
  scratch_.capacity_height = height_px;
  scratch_.stride_px = width_px;
  scratch_.accepts_lent = true;
}

FrameRing::~FrameRing() = default;

bool FrameRing::tryAcquireFree(std::int32_t& index) noexcept { return queues_->free.tryPop(index); }

bool FrameRing::waitAcquireFree(std::int32_t& index, std::chrono::microseconds timeout, int wake_at_free) noexcept {
  return queues_->free.waitPop(index, timeout, wake_at_free);
}

void FrameRing::pushFull(std::int32_t index) noexcept { queues_->full.try_enqueue(index); }

bool FrameRing::waitPopFull(std::int32_t& index, std::chrono::microseconds timeout) noexcept {
  return queues_->full.wait_dequeue_timed(index, timeout);
}

void FrameRing::release(std::int32_t index) noexcept { queues_->free.push(index); }

int FrameRing::fullCount() const noexcept { return static_cast<int>(queues_->full.size_approx()); }

}  // namespace parachute::pipeline
