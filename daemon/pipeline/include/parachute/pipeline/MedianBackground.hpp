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
// Not thread-safe: one thread (the analysis thread) calls update() and reads image(); with a
// SharedMedianCycles each thread has its own copy (the copies synchronise among themselves).
// The constructors allocate; nothing else does.

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "parachute/pipeline/Image.hpp"
#include "parachute/pipeline/PipelineConfig.hpp"

namespace parachute::pipeline {

class SharedMedianCycles;

class MedianBackground {
 public:
  /// Throws std::invalid_argument on a bad configuration or frame size.
  MedianBackground(const BackgroundConfig& config, int width_px, int height_px);
  /// Copy `copy` (0-based) of a background shared by several threads that each read every
  /// frame (the pipeline's frame workers): see SharedMedianCycles. Its image() and noiseSigma()
  /// are, after every frame, those of one MedianBackground given the same frames.
  MedianBackground(SharedMedianCycles& shared, int copy);

  /// Offers the next frame. Frames of another size are ignored (returns false). Never throws,
  /// never allocates.
  bool update(const ImageView16& frame) noexcept { return update(frame, true); }
  /// The same for a shared copy: every copy is offered every frame, in order; when the frame is
  /// a sample, the copy with `owns_frame` (exactly one per frame) takes it into the shared
  /// history and computes the cycle's median and noise, the others wait for them (they read no
  /// pixels of frames they do not own). False, with nothing changed, for a frame of another
  /// size, or when the shared background was abandoned while this copy waited. Never throws;
  /// allocates nothing. A private background ignores `owns_frame`.
  bool update(const ImageView16& frame, bool owns_frame) noexcept;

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
  /// A private background only.
  void setImage(const ImageView16& background) noexcept;

 private:
  // The median over the first n planes of `history` (m planes of this size) into `out`, rows
  // [row_begin, row_end).
  void recomputeRows(const std::uint16_t* history, int n, std::uint16_t* out, int row_begin, int row_end) noexcept;
  void recomputeRows(int row_begin, int row_end) noexcept {
    recomputeRows(history_.data(), samples_, median_.data(), row_begin, row_end);
  }
  void estimateNoise(const ImageView16& frame) noexcept;
  // Both constructors: a shared copy (shared != nullptr) has no history of its own.
  MedianBackground(const BackgroundConfig& config, int width_px, int height_px, SharedMedianCycles* shared,
                   int copy);
  bool updateShared(const ImageView16& frame, bool owns_frame) noexcept;
  // A sample: the noise estimate against the current image (from the second sample on), the
  // band rows of `frame` into plane `next_plane` of `history`, which then advances. True while
  // the history is filling up (the warm-up: the median is then recomputed at once).
  bool takeSample(const ImageView16& frame, std::uint16_t* history, int& next_plane) noexcept;
  // The recompute cycle that starts at a sample: done already (warm-up) or from the first row.
  void beginCycle(bool warm_up) noexcept;
  void copyRows(const std::uint16_t* from, int row_begin, int row_end) noexcept;
  // The rows [first, second) the current recompute cycle reaches at this frame (empty when the
  // cycle is done); advances the cycle.
  std::pair<int, int> nextScheduledRows() noexcept;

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
  // A shared copy: the shared part, this copy's number, the cycle it is in (one per sample, the
  // first is 0) and that cycle's median image, whose rows it copies on the serial schedule.
  SharedMedianCycles* shared_ = nullptr;
  int copy_ = 0;
  std::int64_t cycle_ = -1;
  const std::uint16_t* cycle_image_ = nullptr;
};

/// The part of a median background that its copies share (PipelineConfig's frame split: two
/// workers, each reading every frame in order and segmenting every other block of them).
///
/// A private MedianBackground recomputes its median row by row, a few rows per frame, over a
/// cycle that runs from one sample to the next; every copy would repeat that work. Here each
/// cycle's full median image (over the segmentation band) is computed once, at the cycle's
/// sample, by the copy that owns the sample frame: it estimates the noise against its own image
/// (which holds the previous cycle's median in full, as the serial schedule has it then), puts
/// the sample into the shared history, computes the median of the history at once, and
/// publishes the image, the noise sigma and the sample count. Every copy then copies the rows of
/// that image into its own image on the serial schedule (at step j of the cycle the rows the
/// serial recompute would have reached), so its image equals the serial one at every frame.
/// The costs per cycle: the recompute once (instead of once per copy) and a row copy per frame
/// and copy.
///
/// Order: the owner of cycle c's sample waits until cycle c - 1 is published (its image is
/// complete and no one reads the history plane that the sample overwrites) and until every copy
/// has entered cycle c - kImages + 1 (no one still copies from the image slot it reuses); any
/// other copy waits at that sample until cycle c is published. Waits sleep (condition variable).
/// abandon() releases them all for good (a worker that stopped), after which updates fail.
class SharedMedianCycles {
 public:
  /// Throws std::invalid_argument like MedianBackground's constructor; `copies` >= 1.
  SharedMedianCycles(const BackgroundConfig& config, int width_px, int height_px, int copies);
  /// Wakes every waiting copy; every later shared wait fails. Thread-safe.
  void abandon() noexcept;
  bool abandoned() const noexcept { return abandoned_.load(); }

 private:
  friend class MedianBackground;
  static constexpr int kImages = 3;
  struct Cycle {
    double noise_sigma = 0.0;
    int samples = 0;    // history samples once this cycle's sample is in
    bool full = false;  // the median was recomputed over every row at once (history filling up)
  };
  // Waits until `ready` holds or abandon(); false when abandoned.
  template <class Ready>
  bool waitUntil(Ready ready) noexcept;
  void announce() noexcept;  // wakes the waiters after a change of the atomics below

  BackgroundConfig config_;
  int width_;
  int height_;
  std::vector<std::uint16_t> history_;  // [m][height][width]
  std::array<std::vector<std::uint16_t>, kImages> images_;  // cycle c's median at c % kImages
  std::array<Cycle, kImages> cycles_;
  int next_plane_ = 0;  // the publishing copy's, handed on with published_
  std::atomic<std::int64_t> published_{-1};  // the last cycle whose image is complete
  std::unique_ptr<std::atomic<std::int64_t>[]> copy_cycles_;  // each copy's current cycle
  int copies_;
  std::atomic<bool> abandoned_{false};
  std::mutex mutex_;
  std::condition_variable changed_;
};

/// Exact per-pixel median of a stack (parachute-measure's "background from the stack's median").
/// All images must have the same size; throws std::invalid_argument otherwise. Allocates.
std::vector<std::uint16_t> stackMedian(const std::vector<ImageView16>& stack);

}  // namespace parachute::pipeline
