// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Non-owning views of 16-bit images, the pipeline's currency (a FrameSlot, a cv::Mat of CV_16U,
// a background buffer). Row-major, stride in pixels.

#include <cstddef>
#include <cstdint>

#include "parachute/camera/Frame.hpp"

namespace parachute::pipeline {

struct ImageView16 {
  const std::uint16_t* pixels = nullptr;
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride_px = 0;

  const std::uint16_t* row(int y) const noexcept { return pixels + y * stride_px; }
  bool empty() const noexcept { return pixels == nullptr || width <= 0 || height <= 0; }
};

/// The pixels a camera wrote into a slot, or lent with it (zero-copy).
inline ImageView16 viewOf(const camera::FrameSlot& slot) noexcept {
  return ImageView16{slot.data(), slot.info.width, slot.info.height, slot.dataStridePx()};
}

}  // namespace parachute::pipeline
