// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A frame slot: pixel storage that the pipeline allocates once and a camera fills in place.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace parachute::camera {

enum class PixelFormat : std::uint8_t { mono8, mono12, mono16 };

/// Bits of real data per pixel (8, 12 or 16). Pixels are always stored as uint16 in a slot.
constexpr int bitDepth(PixelFormat f) noexcept {
  return f == PixelFormat::mono8 ? 8 : f == PixelFormat::mono12 ? 12 : 16;
}
constexpr std::string_view toString(PixelFormat f) noexcept {
  return f == PixelFormat::mono8 ? "mono8" : f == PixelFormat::mono12 ? "mono12" : "mono16";
}

/// What happened to one frame. Per-frame outcome is data, never an exception.
enum class FrameStatus : std::uint8_t {
  ok,             ///< pixels and metadata are valid
  timeout,        ///< no frame arrived within the grab's timeout; the slot is untouched
  end_of_stream,  ///< a replay source has no more frames; the slot is untouched
  corrupt,        ///< a frame arrived but could not be decoded (truncated page, wrong size, ...)
  dropped,        ///< set by the pipeline: a live frame for which no slot was free
};
constexpr std::string_view toString(FrameStatus s) noexcept {
  switch (s) {
    case FrameStatus::ok: return "ok";
    case FrameStatus::timeout: return "timeout";
    case FrameStatus::end_of_stream: return "end_of_stream";
    case FrameStatus::corrupt: return "corrupt";
    case FrameStatus::dropped: return "dropped";
  }
  return "?";
}

/// Metadata of one frame, filled by the camera together with the pixels.
struct FrameInfo {
  std::uint64_t frame_id = 0;      ///< camera's frame counter (replay: page index from 0)
  std::int64_t timestamp_ns = 0;   ///< hardware (or recorded) exposure time stamp, monotonic
  std::int64_t arrival_ns = 0;     ///< steady_clock time at which the driver delivered it
  int width = 0;                   ///< pixels actually written (<= slot capacity)
  int height = 0;
  PixelFormat format = PixelFormat::mono16;
  FrameStatus status = FrameStatus::ok;
};

/// A non-owning view of one preallocated slot. Row-major, uint16 per pixel, `stride_px` >= width.
/// The camera writes at most `capacity_width` x `capacity_height` pixels; it never reallocates.
///
/// Zero-copy delivery (optional, both sides opt in). The slot's owner sets `accepts_lent` when
/// it can take a frame that stays in the camera's own memory (a driver's DMA buffers, a recording
/// already in memory). A camera that can lend then leaves `pixels` untouched and points
/// `lent_pixels` (row stride `lent_stride_px`) at its buffer, filling `info` as usual; it lends
/// only with FrameStatus::ok. The lent buffer stays valid and unchanged until the owner gives it
/// back with Camera::returnFrame(slot), exactly once per lent frame. `lent_pixels == nullptr`:
/// the frame is in `pixels` (every camera that does not lend, and every slot that does not accept).
/// Readers use data() / dataStridePx(), which are right in both cases.
struct FrameSlot {
  std::uint16_t* pixels = nullptr;
  int capacity_width = 0;
  int capacity_height = 0;
  int stride_px = 0;
  FrameInfo info{};
  bool accepts_lent = false;                  ///< set by the slot's owner
  const std::uint16_t* lent_pixels = nullptr; ///< set by a lending camera's grab()
  int lent_stride_px = 0;
  std::uint64_t lend_token = 0;               ///< the camera's own handle on the lent buffer

  std::uint16_t* row(int y) noexcept { return pixels + static_cast<std::ptrdiff_t>(y) * stride_px; }
  const std::uint16_t* row(int y) const noexcept {
    return pixels + static_cast<std::ptrdiff_t>(y) * stride_px;
  }
  /// The frame's pixels, wherever they are (lent buffer or `pixels`).
  const std::uint16_t* data() const noexcept { return lent_pixels != nullptr ? lent_pixels : pixels; }
  int dataStridePx() const noexcept { return lent_pixels != nullptr ? lent_stride_px : stride_px; }
  bool isLent() const noexcept { return lent_pixels != nullptr; }
};

}  // namespace parachute::camera
