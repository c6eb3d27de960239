// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A moving time-median background (the paper's method), cheap enough for 20,000 frames/s.
//
// Exact per-pixel median over a sparse history: every k-th frame is copied into a ring of m
// history planes; the median image is recomputed row by row, height / k rows per frame,
// with a median-selection network applied across whole rows (vectorised by the compiler), so
// the work per frame is about m/k of a frame's worth of min/max and the median is never more
// than one sample interval stale. Until the history is full every new sample triggers a full
// recompute over the samples so far. A cell covering a pixel in fewer than half of the samples
// does not move that pixel's median.
//
// Also keeps a robust estimate of the frame-to-background noise (1.4826 * MAD over a sparse
// pixel grid, refreshed at every sample), for thresholds in units of sigma.
//
// Not thread-safe: one thread (the analysis thread) calls update() and reads image().
// The constructor allocates; nothing else does.

#include <cstdint>
#include <utility>
#include <vector>

#include "parachute/pipeline/Image.hpp"
#include "parachute/pipeline/PipelineConfig.hpp"

namespace parachute::pipeline {

class MedianBackground {
 public:
  /// Throws std::invalid_argument on a bad configuration or frame size.
  MedianBackground(const BackgroundConfig& config, int width_px, int height_px);

  /// Offers the next frame. Frames of another size are ignored (returns false). Never throws,
  /// never allocates.
  bool update(const ImageView16& frame) noexcept;

  /// True once the history holds at least min_samples samples.
  bool ready() const noexcept { return samples_ >= min_samples_; }
  int samples() const noexcept { return samples_; }
  /// The current median image (width x height). Valid (all zeros) before the first sample.
  ImageView16 image() const noexcept {
    return ImageView16{median_.data(), width_, height_, width_};
  }
  /// Robust noise sigma of frame - background, grey levels; 0 before the second sample.
  double noiseSigma() const noexcept { return noise_sigma_; }
  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }

  /// Restricts sampling and recomputation to rows [row_begin, row_end) (the segmentation band);
  /// rows outside keep their last median. Default: every row. Never allocates.
  void setRowRange(int row_begin, int row_end) noexcept;

  /// Replaces the history with one image (a given background, e.g. for parachute-measure).
  void setImage(const ImageView16& background) noexcept;

 private:
  void recomputeRows(int row_begin, int row_end) noexcept;
  void estimateNoise(const ImageView16& frame) noexcept;

  int width_;
  int height_;
  int capacity_;           // m
  int interval_;           // k
  int min_samples_;
  int samples_ = 0;        // filled history planes, <= m
  int next_plane_ = 0;     // plane the next sample overwrites
  int frames_since_sample_ = -1;
  int row_begin_ = 0;      // rows kept current
  int row_end_ = 0;
  int next_row_ = 0;       // row recomputation cursor within a cycle; == row_end_ when idle
  int cycle_step_ = 0;     // frames into the current recompute cycle
  double noise_sigma_ = 0.0;

  std::vector<std::uint16_t> history_;   // [m][height][width]
  std::vector<std::uint16_t> median_;    // [height][width]
  std::vector<std::uint16_t> scratch_;   // [m][width]: one row of every sample, sorted in place
  // Median-selection networks for n = 1..m samples: comparator pairs (i < j), flattened.
  std::vector<std::vector<std::uint8_t>> networks_;
  std::vector<std::uint16_t> noise_scratch_;
};

/// Exact per-pixel median of a stack (parachute-measure's "background from the stack's median").
/// All images must have the same size; throws std::invalid_argument otherwise. Allocates.
std::vector<std::uint16_t> stackMedian(const std::vector<ImageView16>& stack);

}  // namespace parachute::pipeline
