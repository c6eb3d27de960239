// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/bench/MemoryCamera.hpp"

#include <sys/prctl.h>

#include <cmath>
#include <cstring>
#include <string>
#include <thread>

namespace parachute::bench {

using Clock = std::chrono::steady_clock;

MemoryCamera::MemoryCamera(std::shared_ptr<const FrameBlock> frames, std::int64_t total_frames,
                           double paced_rate_hz, int driver_buffer_frames, bool lend)
    : frames_(std::move(frames)),
      total_(total_frames),
      rate_hz_(paced_rate_hz),
      buffer_frames_(driver_buffer_frames),
      lend_(lend) {
  std::string uri = paced_rate_hz > 0 ? "memory:?paced=" + std::to_string(paced_rate_hz) : "memory:";
  if (!lend) uri += paced_rate_hz > 0 ? "&copy=1" : "?copy=1";
  if (!frames_ || frames_->count < 1 || frames_->width < 1 || frames_->height < 1)
    throw camera::CameraError("camera '" + uri + "': the frame block is empty");
  if (total_frames < 1)
    throw camera::CameraError("camera '" + uri + "': total frames " + std::to_string(total_frames) + " must be >= 1");
  if (!(paced_rate_hz >= 0) || paced_rate_hz > kMaxPacedRateHz)
    throw camera::CameraError("camera '" + uri + "': paced rate " + std::to_string(paced_rate_hz) +
                              " Hz is outside [0, " + std::to_string(kMaxPacedRateHz) +
                              "] (a sleeping pacer cannot keep a shorter period)");
  if (driver_buffer_frames < 1)
    throw camera::CameraError("camera '" + uri + "': driver buffer of " + std::to_string(driver_buffer_frames) +
                              " frames must be >= 1");
  info_.uri = uri;
  info_.model = lend ? "pre-rendered frames in memory (lent, zero-copy)" : "pre-rendered frames in memory (copied)";
  info_.sensor_width = frames_->width;
  info_.sensor_height = frames_->height;
  info_.native_format = camera::PixelFormat::mono16;
  info_.live = paced_rate_hz > 0;
  info_.lends_every_frame = lend;  // every grab lends the block frame (the ring's slots accept it)
  info_.frame_count = total_frames;
  settings_.roi = {0, 0, frames_->width, frames_->height};
  settings_.pixel_format = camera::PixelFormat::mono16;
  settings_.frame_rate_hz = paced_rate_hz > 0 ? paced_rate_hz : frames_->frame_rate_hz;
}

void MemoryCamera::configure(const camera::CameraSettings& s) {
  if (streaming_) throw camera::CameraError("camera '" + info_.uri + "': configure() while streaming");
  const bool whole = (s.roi.width == 0 || s.roi.width == frames_->width) &&
                     (s.roi.height == 0 || s.roi.height == frames_->height) && s.roi.x == 0 && s.roi.y == 0;
  if (!whole)
    throw camera::CameraError("camera '" + info_.uri + "': ROI " + std::to_string(s.roi.width) + "x" +
                              std::to_string(s.roi.height) + "+" + std::to_string(s.roi.x) + "+" +
                              std::to_string(s.roi.y) + " differs from the frames' " +
                              std::to_string(frames_->width) + "x" + std::to_string(frames_->height));
  if (s.pixel_format != camera::PixelFormat::mono16)
    throw camera::CameraError("camera '" + info_.uri + "': pixel format " + std::string(camera::toString(s.pixel_format)) +
                              " is not the frames' mono16");
  settings_ = s;
  settings_.roi = {0, 0, frames_->width, frames_->height};
  settings_.frame_rate_hz = rate_hz_ > 0 ? rate_hz_ : frames_->frame_rate_hz;
}

void MemoryCamera::start() {
  next_ = 0;
  lent_ = 0;
  returned_ = 0;
  overruns_ = 0;
  delivered_ = 0;
  max_late_ns_ = 0;
  slack_set_ = false;
  start_ = Clock::now();
  streaming_ = true;
}

void MemoryCamera::stop() noexcept { streaming_ = false; }

camera::FrameStatus MemoryCamera::grab(camera::FrameSlot& slot, std::chrono::microseconds timeout) noexcept {
  if (!streaming_) return camera::FrameStatus::timeout;
  if (next_ >= total_) return camera::FrameStatus::end_of_stream;
  const FrameBlock& b = *frames_;
  const bool lends = lend_ && slot.accepts_lent;  // a lent frame needs the slot's size, not its storage
  if (b.width > slot.capacity_width || b.height > slot.capacity_height ||
      (!lends && (slot.pixels == nullptr || slot.stride_px < b.width))) {
    slot.info.status = camera::FrameStatus::corrupt;
    slot.info.frame_id = static_cast<std::uint64_t>(next_++);
    return camera::FrameStatus::corrupt;
  }
  std::int64_t due_ns = 0;
  if (rate_hz_ > 0) {
    if (!slack_set_) {  // on the acquisition thread: sleep with 1 us slack, not the default 50 us
      prctl(PR_SET_TIMERSLACK, 1000UL, 0, 0, 0);
      slack_set_ = true;
    }
    const double period_ns = 1e9 / rate_hz_;
    const auto now = Clock::now();
    const std::int64_t now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now - start_).count();
    due_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(next_) * period_ns));
    // Frames older than the driver queue have been overwritten in the camera.
    const auto oldest_kept = static_cast<std::int64_t>(std::floor(static_cast<double>(now_ns) / period_ns)) -
                             buffer_frames_ + 1;
    if (oldest_kept > next_) {
      const std::int64_t lost = std::min(oldest_kept, total_) - next_;
      overruns_.fetch_add(static_cast<std::uint64_t>(lost), std::memory_order_relaxed);
      next_ += lost;
      if (next_ >= total_) return camera::FrameStatus::end_of_stream;
      due_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(next_) * period_ns));
    }
    if (due_ns > now_ns) {
      if (due_ns - now_ns > std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count()) {
        std::this_thread::sleep_for(timeout);
        return camera::FrameStatus::timeout;
      }
      std::this_thread::sleep_until(start_ + std::chrono::nanoseconds(due_ns));
    }
  }
  const std::int64_t k = next_++;
  const std::uint16_t* src = b.frame(k);
  if (lends) {
    // Zero-copy: the frame stays where it is; the reader reads it from the block.
    slot.lent_pixels = src;
    slot.lent_stride_px = b.width;
    slot.lend_token = static_cast<std::uint64_t>(k) + 1;
    lent_.fetch_add(1, std::memory_order_relaxed);
  } else if (slot.stride_px == b.width) {
    std::memcpy(slot.pixels, src, b.frameBytes());
  } else {
    for (int y = 0; y < b.height; ++y)
      std::memcpy(slot.row(y), src + static_cast<std::ptrdiff_t>(y) * b.width, sizeof(std::uint16_t) * b.width);
  }
  const auto arrival = Clock::now();
  slot.info.frame_id = static_cast<std::uint64_t>(k);
  // Scene time, whatever the pacing: cells move per frame as the frames show them.
  const double ts_rate = b.frame_rate_hz > 0 ? b.frame_rate_hz : 1.0;
  slot.info.timestamp_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / ts_rate));
  slot.info.arrival_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(arrival.time_since_epoch()).count();
  slot.info.width = b.width;
  slot.info.height = b.height;
  slot.info.format = camera::PixelFormat::mono16;
  slot.info.status = camera::FrameStatus::ok;
  if (rate_hz_ > 0) {
    const std::int64_t late = std::chrono::duration_cast<std::chrono::nanoseconds>(arrival - start_).count() - due_ns;
    if (late > max_late_ns_.load(std::memory_order_relaxed)) max_late_ns_.store(late, std::memory_order_relaxed);
  }
  delivered_.fetch_add(1, std::memory_order_relaxed);
  return camera::FrameStatus::ok;
}

void MemoryCamera::returnFrame(camera::FrameSlot& slot) noexcept {
  if (!slot.isLent()) return;
  slot.lent_pixels = nullptr;
  slot.lent_stride_px = 0;
  slot.lend_token = 0;
  returned_.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace parachute::bench
