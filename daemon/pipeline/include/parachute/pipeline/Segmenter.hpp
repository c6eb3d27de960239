// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Segmentation of one frame against a background, usable standalone (parachute-measure) and in
// the pipeline's analysis thread.
//
// One fused pass over the rows of the search band computes the thresholded difference and packs
// it straight into bits, 64 pixels per word (SSE2 on every x86-64, AVX2 where the CPU has it,
// picked at construction; portable C++ elsewhere; identical bits); row runs are read off the
// words with countr_zero (empty words are stepped over) and labelled into 8-connected
// components by union-find. The detection threshold finds objects; their outline is then placed
// where the difference crosses edge_fraction (default 1/2) of the object's median difference
// (over ~48 of its pixels): each run's ends move inwards to the first pixel beyond that level,
// so only the rim is read again. This puts the mask edge on the half-contrast point of a blurred
// edge whatever the noise level. Then, on a bit mask over the object's bounding box (one machine
// word covers 64 px of a row; boxes up to 64 px wide, i.e. every cell, take a one-word path):
// optional closing, hole filling (background not 4-connected to the box border; only gaps
// between the runs of a row are candidates, and only they are propagated) and an opening with
// small square structuring elements; moments are summed run by run with RawMoments::addRun.
// Rejected: objects touching the frame or band edge, too small (debris, platelets), too large
// (doublets, clumps), each counted. Components that the opening removes completely are noise
// and are not counted.
//
// No allocation after construction; segment() never throws. Not thread-safe (one instance per
// thread).

#include <cstdint>
#include <span>
#include <vector>

#include "parachute/pipeline/Image.hpp"
#include "parachute/pipeline/PipelineConfig.hpp"
#include "parachute/surface/ShapeMoments.hpp"

namespace parachute::pipeline {

enum class ObjectStatus : std::uint8_t { accepted, touches_edge, too_small, too_large };
const char* toString(ObjectStatus s) noexcept;

/// A run of object pixels x in [x_begin, x_end) of row y (frame pixels).
struct PixelRun {
  std::int32_t y = 0;
  std::int32_t x_begin = 0;
  std::int32_t x_end = 0;
};

struct DetectedObject {
  ObjectStatus status = ObjectStatus::accepted;
  surface::ShapeDescriptors shape;  ///< frame pixels (centroid, moments, a >= b, Ta, orientation)
  double area_um2 = 0;
  double confinement = 0;           ///< eps = 2 sqrt(A / pi) / H
  int bbox_x0 = 0, bbox_y0 = 0;     ///< bounding box [x0, x1) x [y0, y1) before clean-up
  int bbox_x1 = 0, bbox_y1 = 0;
  /// The final mask (after opening and hole filling) as runs in Segmenter::runs().
  std::uint32_t run_begin = 0;
  std::uint32_t run_count = 0;
};

struct SegmentationCounters {
  std::int64_t frames = 0;
  std::int64_t accepted = 0;
  std::int64_t rejected_edge = 0;
  std::int64_t rejected_small = 0;
  std::int64_t rejected_large = 0;
  std::int64_t objects_overflow = 0;  ///< components beyond max_objects in a frame (ignored)
};

class Segmenter;

/// The first half of one frame's segmentation (Segmenter::prepare: the threshold pass over the
/// band and the labelling), handed to the second half (Segmenter::finish: edge placement,
/// clean-up, moments, statuses): the frame's components in top-left order with their detected
/// runs, each detected pixel's difference to the background (all that edge placement reads), and
/// the threshold used. finish() never reads the frame or the background. Preallocated for the largest frame of the segmenter that made it
/// (Segmenter::makeHandoff); nothing is allocated per frame. Not thread-safe; hand it from one
/// thread to another through a queue (release/acquire).
class SegmentHandoff {
 public:
  SegmentHandoff() = default;
  std::size_t componentCount() const noexcept { return component_count_; }
  /// Memory it holds (its arrays, sized for the segmenter's largest frame), bytes.
  std::size_t bytes() const noexcept {
    return components_.capacity() * sizeof(Component) + runs_.capacity() * sizeof(PixelRun) +
           diffs_.capacity() * sizeof(std::uint16_t);
  }

 private:
  friend class Segmenter;
  struct Component {
    int x0, y0, x1, y1;           // bounding box of the detected component (before clean-up)
    std::uint32_t run_begin;      // its detected runs: runs_[run_begin, run_begin + run_count)
    std::uint32_t run_count;
    std::uint32_t diff_begin;     // their pixels' differences, run after run: diffs_[diff_begin, ...)
    double raw_area_px;           // pixels of the detected runs
    bool touches_edge;
    bool multi_run_rows;          // some row has more than one detected run (hole candidates)
  };
  std::vector<Component> components_;
  std::size_t component_count_ = 0;
  std::vector<PixelRun> runs_;
  std::size_t run_count_ = 0;
  std::vector<std::uint16_t> diffs_;  // |frame - background| in the object's polarity (> threshold_)
  int threshold_ = 0;             // grey levels, as used by the threshold pass
  bool valid_ = false;            // false: the frame did not fit the segmenter (no objects)
};

class Segmenter {
 public:
  /// Preallocates for frames up to max_width x max_height. Throws std::invalid_argument on a
  /// bad size or configuration.
  Segmenter(const SegmentationConfig& config, double pixel_size_um, double channel_size_um,
            int max_width_px, int max_height_px);

  /// Rows searched: [y_begin, y_end), clipped to the frame. Default: the whole frame.
  /// An object touching a band row that is not a frame row counts as touching the edge.
  void setBand(int y_begin, int y_end) noexcept;
  int bandBegin() const noexcept { return band_begin_; }
  int bandEnd() const noexcept { return band_end_; }

  /// The grey-level threshold for a given background noise sigma:
  /// max(threshold_sigma * sigma, threshold_min_grey).
  double thresholdFor(double noise_sigma) const noexcept;

  /// Segments `frame` against `background` (same size, <= the preallocated size; otherwise no
  /// objects). Returns every object that survived the clean-up, accepted or not (see status);
  /// the span and runs() stay valid until the next call. Never throws, never allocates.
  std::span<const DetectedObject> segment(const ImageView16& frame, const ImageView16& background,
                                          double threshold_grey) noexcept;

  /// segment() in two halves, for a pipeline that runs them on two threads: prepare() makes the
  /// threshold pass over the band, labels the runs and stores each detected pixel's difference
  /// to the background (read while the rows are still in this core's cache) into `out`;
  /// finish() places the edges from those differences, cleans up, measures and counts, and
  /// returns what segment() would have returned for that frame, bit for bit. finish() reads no
  /// pixels: once prepare() has returned, the frame may go back to the camera and the background
  /// may move on. Hand-offs are finished in the order they were prepared.
  /// Thread safety: prepare() and setBand() on one thread and finish() (and runs(), counters())
  /// on another may run at the same time; they touch disjoint state. Neither throws nor
  /// allocates.
  void prepare(const ImageView16& frame, const ImageView16& background, double threshold_grey,
               SegmentHandoff& out) noexcept;
  std::span<const DetectedObject> finish(const SegmentHandoff& in) noexcept;
  /// A hand-off sized for this segmenter's largest frame (allocates; at set-up).
  SegmentHandoff makeHandoff() const;

  std::span<const PixelRun> runs() const noexcept { return {final_runs_.data(), final_run_count_}; }
  const SegmentationCounters& counters() const noexcept { return counters_; }
  const SegmentationConfig& config() const noexcept { return config_; }

 private:
  // prepare(): threshold pass, runs and labelling in one sweep; fills `out`.
  void labelBand(const ImageView16& frame, const ImageView16& background, int threshold,
                 SegmentHandoff& out) noexcept;
  // prepare(): every detected pixel's difference to the background, into out.diffs_.
  void storeDifferences(const ImageView16& frame, const ImageView16& background, SegmentHandoff& out) noexcept;
  template <Polarity P>
  void storeDifferencesFor(const ImageView16& frame, const ImageView16& background, SegmentHandoff& out) noexcept;
  // prepare() without storing the differences; false (and `out` invalid) when the frame does
  // not fit.
  bool prepareRuns(const ImageView16& frame, const ImageView16& background, double threshold_grey,
                   SegmentHandoff& out) noexcept;
  // finish() with the differences read from `frame` and `background` when given (segment()),
  // else from the hand-off.
  std::span<const DetectedObject> finishFrom(const SegmentHandoff& in, const ImageView16* frame,
                                             const ImageView16* background) noexcept;
  // Where edge placement reads the differences (Segmenter.cpp): stored, or from the frame.
  struct StoredDifferences;
  template <Polarity P>
  struct FrameDifferences;
  // Edge placement of one component: returns the runs to use (`runs` itself when they stay,
  // else refined_runs_) and their count in `count`.
  template <class Differences>
  const PixelRun* placeEdges(const SegmentHandoff::Component& c, const PixelRun* runs, std::size_t& count,
                             Differences diffs, int threshold) noexcept;
  bool cleanUp(const SegmentHandoff::Component& c, const PixelRun* runs, std::size_t run_count,
               DetectedObject& out) noexcept;
  void cleanUpOneWord(int bw, int bh, bool need_fill) noexcept;

  SegmentationConfig config_;
  double pixel_area_um2_;
  double channel_size_um_;
  double min_area_px_;
  double max_area_px_;
  int max_width_;
  int max_height_;
  int band_begin_ = 0;
  int band_end_ = 1 << 30;
  SegmentationCounters counters_;

  // The row kernel (detail/ThresholdBits.hpp) for the configured polarity and this CPU.
  using RowKernel = void (*)(const std::uint16_t*, const std::uint16_t*, std::uint64_t*, int, std::uint16_t) noexcept;
  RowKernel row_kernel_ = nullptr;
  std::vector<std::uint64_t> row_bits_;    // one row's object bits, ceil(max_width / 64) words + a sentinel
  std::vector<std::int64_t> odd_square_sums_;  // [x] = sum over i < x of (2 i + 1)^2, x in [0, max_width]
  std::vector<PixelRun> raw_runs_;          // the band's runs in raster order
  std::vector<std::int32_t> parent_;       // union-find over raw runs; a root is its component's first run
  // A component's statistics, at its root's index (valid while it is a root).
  struct RootStats {
    int x0, x1;             // columns [x0, x1) of its runs
    int last_row;           // its lowest row so far
    std::int32_t area;      // pixels
    std::int32_t run_count;
    std::int32_t next;      // at the end: where its next run goes in the hand-off (-1: dropped)
    bool multi_run_rows;    // some row has more than one of its runs
  };
  std::vector<RootStats> root_stats_;
  std::vector<std::int32_t> roots_;        // run indices that started a component, ascending
  std::vector<DetectedObject> objects_;
  std::size_t object_count_ = 0;
  std::vector<PixelRun> refined_runs_;     // finish(): scratch of placeEdges
  // finish(): sampled differences (edge level), a block of detail::kSelectBlock, padded with 65535.
  std::vector<std::uint16_t> median_scratch_;
  using SelectKernel = std::uint16_t (*)(const std::uint16_t*, int, int) noexcept;
  SelectKernel select_kernel_ = nullptr;  // detail/SmallSelect.hpp, for this CPU
  std::vector<PixelRun> final_runs_;
  std::size_t final_run_count_ = 0;
  // Bit-mask scratch of one component: rows x words (64 px per word).
  std::vector<std::uint64_t> bits_, bits_tmp_, bits_reach_;
  SegmentHandoff handoff_;                 // segment()'s own, between its two halves
  // State of prepare() (row_bits_, raw_runs_ to roots_, the band) and of finish() (counters_,
  // objects_, refined_runs_, median_scratch_, final_runs_, the bit masks) is disjoint; the
  // kernels and odd_square_sums_ are set at construction and only read after.
};

}  // namespace parachute::pipeline
