// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A ring of preallocated frame slots, handed between the acquisition thread (producer) and the
// analysis thread (consumer) by slot index through two lock-free SPSC queues: `full`
// (producer -> consumer; moodycamel's BlockingReaderWriterQueue, a wake-up per frame) and `free`
// (consumer -> producer; detail::SlotQueue, whose waiting producer is woken once per batch).
// Index kEndOfStream in the full queue tells the consumer that no frame follows.
//
// Waiting sleeps in the OS (full: the queue's semaphore, after a short bounded spin; free: a
// condition variable): no busy-spinning.
// Thread safety: exactly one producer thread calls acquire*/pushFull/scratch, exactly one
// consumer thread calls popFull/release. Allocates in the constructor only.
//
// Every slot (and the scratch slot) accepts lent frames (camera::FrameSlot::accepts_lent): a
// camera that can lend its own buffer (zero-copy) does so, and whoever finishes with the slot
// gives the buffer back with Camera::returnFrame() before the slot is reused. The slots' own
// storage is then not written; it is kept for cameras that copy, and left out for a camera
// that lends every frame.

#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

#include "parachute/camera/Frame.hpp"

namespace parachute::pipeline {

class FrameRing {
 public:
  static constexpr std::int32_t kEndOfStream = -1;

  /// slot_count slots of width x height uint16 pixels, plus one scratch slot for frames that
  /// are dropped. Throws std::invalid_argument on a count < 2 or an empty size. With
  /// `slot_storage` false (a camera that lends every frame: CameraInfo::lends_every_frame) the
  /// slots get no pixel storage (`pixels` null, capacity as given); the scratch slot keeps its.
  FrameRing(int slot_count, int width_px, int height_px, bool slot_storage = true);
  ~FrameRing();
  FrameRing(const FrameRing&) = delete;
  FrameRing& operator=(const FrameRing&) = delete;

  int slotCount() const noexcept { return static_cast<int>(slots_.size()); }
  /// Bytes of pixel storage held by the slots (0 without slot storage), scratch not counted.
  std::size_t storageBytes() const noexcept { return pixels_.size() * sizeof(std::uint16_t); }
  camera::FrameSlot& slot(std::int32_t index) noexcept { return slots_[static_cast<std::size_t>(index)]; }
  /// The producer's slot for a live frame that finds the ring full (its pixels are discarded).
  camera::FrameSlot& scratch() noexcept { return scratch_; }

  // Producer.
  bool tryAcquireFree(std::int32_t& index) noexcept;
  /// Blocks up to `timeout` for a free slot (back-pressure). False on timeout. Finding none, it
  /// sleeps until `wake_at_free` slots are free (a batch: one wake-up per batch, not per slot);
  /// the caller keeps that at most the slots the consumer gives back without new frames.
  bool waitAcquireFree(std::int32_t& index, std::chrono::microseconds timeout, int wake_at_free = 1) noexcept;
  void pushFull(std::int32_t index) noexcept;

  // Consumer.
  /// Blocks up to `timeout` for a full slot (or kEndOfStream). False on timeout.
  bool waitPopFull(std::int32_t& index, std::chrono::microseconds timeout) noexcept;
  void release(std::int32_t index) noexcept;

  /// Slots waiting for analysis (approximate while both threads run).
  int fullCount() const noexcept;

 private:
  struct Queues;
  std::vector<std::uint16_t> pixels_;
  std::vector<camera::FrameSlot> slots_;
  std::vector<std::uint16_t> scratch_pixels_;
  camera::FrameSlot scratch_;
  std::unique_ptr<Queues> queues_;
};

}  // namespace parachute::pipeline
