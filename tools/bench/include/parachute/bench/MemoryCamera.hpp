// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A camera over frames rendered into memory beforehand, for benchmarks that must not time the
// rendering. The frames are a block of `count` frames replayed cyclically: frame k of the
// stream is block frame k mod count (frame ids and time stamps keep counting up).
//
// Delivery: by default (lend = true) the camera lends the block frame itself to a slot that
// accepts lent frames (camera::FrameSlot::accepts_lent), as a driver whose DMA buffers are the
// frames' memory would: no copy; the reader then reads the frame from the block in main memory
// (2000 frames = 393 MB at the standard workload, far beyond any cache), and gives it back with
// returnFrame(). With lend = false, or into a slot that does not accept, grab() copies the frame
// into the slot (a driver that copies: 196 KB per standard frame).
//
// Two modes:
//   full speed (paced_rate_hz == 0): info().live = false, grab() delivers the next frame at once;
//     the pipeline applies back-pressure and never drops.
//   paced (paced_rate_hz > 0): info().live = true, frame k is due at start + k / rate; grab()
//     sleeps (no spinning) until it is due. The camera models a driver queue of
//     `driver_buffer_frames` frames: a frame delivered more than that many periods late has been
//     overwritten in the camera and is skipped and counted (overruns()), as a real camera would.
//
// Time stamps are scene time (k / FrameBlock::frame_rate_hz) in both modes, so the tracker sees
// the cells' real speeds even when the frames are paced faster than they were rendered; arrival
// time stamps are the steady_clock time of delivery.
//
// Threading: configure/start/stop from the control thread, grab() from one acquisition thread.
// grab() never allocates and never throws. The frames are shared read-only.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

#include "parachute/camera/Camera.hpp"

namespace parachute::bench {

/// A block of frames, row-major, stride = width. Immutable once built.
struct FrameBlock {
  int width = 0;
  int height = 0;
  std::int64_t count = 0;
  double frame_rate_hz = 0;            ///< the scene's frame rate (time stamps)
  std::vector<std::uint16_t> pixels;   ///< count * width * height

  const std::uint16_t* frame(std::int64_t k) const noexcept {
    return pixels.data() + static_cast<std::size_t>(k % count) * static_cast<std::size_t>(width) *
                               static_cast<std::size_t>(height);
  }
  std::size_t frameBytes() const noexcept {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * sizeof(std::uint16_t);
  }
};

class MemoryCamera final : public camera::Camera {
 public:
  /// Fastest pacing rate: below a 5 us period the sleep-based pacer cannot keep the clock.
  static constexpr double kMaxPacedRateHz = 200000.0;

  /// `total_frames` frames are delivered, then end_of_stream. Throws camera::CameraError when
  /// the block is empty, total_frames < 1, the rate is negative or above kMaxPacedRateHz, or
  /// driver_buffer_frames < 1.
  MemoryCamera(std::shared_ptr<const FrameBlock> frames, std::int64_t total_frames, double paced_rate_hz,
               int driver_buffer_frames = 64, bool lend = true);

  const camera::CameraInfo& info() const noexcept override { return info_; }
  /// Accepts only settings that match the block (ROI = whole frame, mono16); the frame rate is
  /// the pacing rate when paced.
  void configure(const camera::CameraSettings& settings) override;
  const camera::CameraSettings& settings() const noexcept override { return settings_; }
  void start() override;
  void stop() noexcept override;
  camera::FrameStatus grab(camera::FrameSlot& slot, std::chrono::microseconds timeout) noexcept override;
  /// Thread-safe with grab(); counts the return.
  void returnFrame(camera::FrameSlot& slot) noexcept override;

  /// Frames lent (zero-copy) and given back so far; equal once the reader is done.
  std::uint64_t lent() const noexcept { return lent_.load(std::memory_order_relaxed); }
  std::uint64_t returned() const noexcept { return returned_.load(std::memory_order_relaxed); }
  bool lends() const noexcept { return lend_; }

  /// Paced mode: frames lost because the acquisition thread fetched them more than
  /// driver_buffer_frames periods late.
  std::uint64_t overruns() const noexcept { return overruns_.load(std::memory_order_relaxed); }
  std::uint64_t delivered() const noexcept { return delivered_.load(std::memory_order_relaxed); }
  /// Largest lateness of a delivered frame behind its due time, ns (paced mode).
  std::int64_t maxLateNs() const noexcept { return max_late_ns_.load(std::memory_order_relaxed); }

 private:
  std::shared_ptr<const FrameBlock> frames_;
  std::int64_t total_;
  double rate_hz_;
  int buffer_frames_;
  bool lend_;
  camera::CameraInfo info_{};
  camera::CameraSettings settings_{};
  bool streaming_ = false;
  bool slack_set_ = false;
  std::int64_t next_ = 0;
  std::chrono::steady_clock::time_point start_{};
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<std::uint64_t> delivered_{0};
  std::atomic<std::int64_t> max_late_ns_{0};
  std::atomic<std::uint64_t> lent_{0};
  std::atomic<std::uint64_t> returned_{0};
};

}  // namespace parachute::bench
