// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/Segmenter.hpp"

#include "detail/SmallSelect.hpp"
#include "detail/ThresholdBits.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace parachute::pipeline {
namespace {

constexpr int kMaxWords = 8;          // bit-mask rows up to 512 px wide
constexpr double kNoiseAreaPx = 3.0;  // smaller raw components are noise, silently ignored

// Calls emit(begin, end) for every run of set bits in bits[0, words) (bit x % 64 of word x / 64
// is pixel x; bits past the row's end are zero), left to right. bits[words] is scratch: it holds
// a sentinel that ends the skip over empty words (most of a row) without a bound check. A run
// may cross words.
template <typename Emit>
inline void scanBitRuns(std::uint64_t* bits, int words, Emit&& emit) noexcept {
  bits[words] = 1;
  int k = 0;
  for (;;) {
    while (bits[k] == 0) ++k;
    if (k >= words) return;
    std::uint64_t v = bits[k];
    while (v != 0) {
      const int b = std::countr_zero(v);
      const int len = std::countr_one(v >> b);
      if (b + len < 64) {
        emit((k << 6) + b, (k << 6) + b + len);
        v &= ~0ULL << (b + len);
        continue;
      }
      // The run reaches the word's last bit: it goes on through the full words after it.
      const int start = (k << 6) + b;
      ++k;
      while (k < words && bits[k] == ~0ULL) ++k;
      if (k >= words) {
        emit(start, words << 6);
        return;
      }
      const int ones = std::countr_one(bits[k]);  // < 64
      emit(start, (k << 6) + ones);
      v = bits[k] & (~0ULL << ones);
    }
    ++k;
  }
}

// RawMoments::addRun in integers. Every term addRun adds is a multiple of 1/4 far below 2^50 (pixel
// centres are half-integers, frames at most 65536 px wide), so its double sums are exact and
// equal these integer sums, kept in quarters and converted once: the same RawMoments, bit for
// bit, at a third of the cost. The sum of (2x + 1)^2 over a run is a difference of two entries
// of a prefix table (Segmenter::odd_square_sums_).
struct QuarterMoments {
  std::int64_t n = 0;     // m00
  std::int64_t sx2 = 0;   // 2 m10
  std::int64_t sy2 = 0;   // 2 m01
  std::int64_t sxx4 = 0;  // 4 m20
  std::int64_t sxy4 = 0;  // 4 m11
  std::int64_t syy4 = 0;  // 4 m02
  // odd_square_sums[x] = sum over i < x of (2 i + 1)^2; 0 <= x_begin, x_end < its size.
  void addRun(const std::int64_t* odd_square_sums, int y, int x_begin, int x_end) noexcept {
    if (x_end <= x_begin) return;
    const std::int64_t len = x_end - x_begin;
    const std::int64_t cy2 = 2 * static_cast<std::int64_t>(y) + 1;                     // 2 (y + 0.5)
    const std::int64_t sc2 = len * (static_cast<std::int64_t>(x_begin) + x_end);       // 2 sum of (x + 0.5)
    n += len;
    sx2 += sc2;
    sy2 += len * cy2;
    sxx4 += odd_square_sums[x_end] - odd_square_sums[x_begin];                        // 4 sum of (x + 0.5)^2
    sxy4 += sc2 * cy2;
    syy4 += len * cy2 * cy2;
  }
  surface::RawMoments raw() const noexcept {
    surface::RawMoments m;
    m.m00 = static_cast<double>(n);
    m.m10 = 0.5 * static_cast<double>(sx2);
    m.m01 = 0.5 * static_cast<double>(sy2);
    m.m20 = 0.25 * static_cast<double>(sxx4);
    m.m11 = 0.25 * static_cast<double>(sxy4);
    m.m02 = 0.25 * static_cast<double>(syy4);
    return m;
  }
};

// The runs of `free_bits` (one 64-bit row) that contain a bit of `seed` (seed within free_bits):
// a seed's carry clears its run upwards (x + s), the same on the reversed word downwards.
inline std::uint64_t reverseBits(std::uint64_t x) noexcept {
  x = __builtin_bswap64(x);
  x = ((x >> 4) & 0x0F0F0F0F0F0F0F0FULL) | ((x & 0x0F0F0F0F0F0F0F0FULL) << 4);
  x = ((x >> 2) & 0x3333333333333333ULL) | ((x & 0x3333333333333333ULL) << 2);
  x = ((x >> 1) & 0x5555555555555555ULL) | ((x & 0x5555555555555555ULL) << 1);
  return x;
}
inline std::uint64_t spreadUp(std::uint64_t seed, std::uint64_t free_bits) noexcept {
  return (((free_bits + seed) ^ free_bits) & free_bits) | seed;
}
inline std::uint64_t runsContaining(std::uint64_t seed, std::uint64_t free_bits) noexcept {
  const std::uint64_t up = spreadUp(seed, free_bits);
  const std::uint64_t down = reverseBits(spreadUp(reverseBits(seed), reverseBits(free_bits)));
  return up | down;
}

// Multi-word row shifts: bit c of the result holds bit c-1 (shiftUp) or c+1 (shiftDown) of `in`.
inline std::uint64_t shiftUp(const std::uint64_t* in, int w) noexcept {
  return (in[w] << 1) | (w > 0 ? in[w - 1] >> 63 : 0);
}
inline std::uint64_t shiftDown(const std::uint64_t* in, int w, int words) noexcept {
  return (in[w] >> 1) | (w + 1 < words ? in[w + 1] << 63 : 0);
}

// A pixel's difference to the background in the polarity: for a detected pixel (above the
// threshold) it is positive and fits 16 bits, the value prepare() stores.
template <Polarity P>
inline int differenceOf(std::uint16_t f, std::uint16_t b) noexcept {
  if constexpr (P == Polarity::dark) return static_cast<int>(b) - static_cast<int>(f);
  else if constexpr (P == Polarity::bright) return static_cast<int>(f) - static_cast<int>(b);
  else return std::abs(static_cast<int>(f) - static_cast<int>(b));
}
inline void setBits(std::uint64_t* row, int c0, int c1) noexcept {
  for (int c = c0; c < c1;) {
    const int w = c >> 6;
    const int b = c & 63;
    const int n = std::min(64 - b, c1 - c);
    const std::uint64_t mask = n == 64 ? ~0ULL : (((1ULL << n) - 1) << b);
    row[w] |= mask;
    c += n;
  }
}

}  // namespace

const char* toString(ObjectStatus s) noexcept {
  switch (s) {
    case ObjectStatus::accepted: return "accepted";
    case ObjectStatus::touches_edge: return "touches_edge";
    case ObjectStatus::too_small: return "too_small";
    case ObjectStatus::too_large: return "too_large";
  }
  return "?";
}

Segmenter::Segmenter(const SegmentationConfig& config, double pixel_size_um, double channel_size_um,
                     int max_width_px, int max_height_px)
    : config_(config),
      pixel_area_um2_(pixel_size_um * pixel_size_um),
      channel_size_um_(channel_size_um),
      max_width_(max_width_px),
      max_height_(max_height_px) {
  if (max_width_px <= 0 || max_height_px <= 0)
    throw std::invalid_argument("segmenter frame size " + std::to_string(max_width_px) + "x" +
                                std::to_string(max_height_px) + ": must be > 0");
  if (!(pixel_size_um > 0.0)) throw std::invalid_argument("geometry.pixel_size_um = " + std::to_string(pixel_size_um) + ": must be > 0");
  if (!(channel_size_um > 0.0)) throw std::invalid_argument("geometry.channel_size_um = " + std::to_string(channel_size_um) + ": must be > 0");
  if (config.opening_radius_px < 0 || config.opening_radius_px > 3)
    throw std::invalid_argument("segmentation.opening_radius_px = " + std::to_string(config.opening_radius_px) + ": must be in [0, 3]");
  if (config.max_objects < 1)
    throw std::invalid_argument("segmentation.max_objects = " + std::to_string(config.max_objects) + ": must be >= 1");
  min_area_px_ = config.min_area_um2 / pixel_area_um2_;
  max_area_px_ = config.max_area_um2 / pixel_area_um2_;
  const std::size_t w = static_cast<std::size_t>(max_width_px);
  const std::size_t h = static_cast<std::size_t>(max_height_px);
  row_kernel_ = detail::thresholdBitsKernel(config.polarity);
  row_bits_.assign((w + 63) / 64 + 1, 0);
  odd_square_sums_.resize(w + 1);
  odd_square_sums_[0] = 0;
  for (std::size_t x = 0; x < w; ++x) {
    const auto odd = static_cast<std::int64_t>(2 * x + 1);
    odd_square_sums_[x + 1] = odd_square_sums_[x] + odd * odd;
  }
  const std::size_t run_capacity = h * (w / 2 + 1);
  raw_runs_.resize(run_capacity);
  refined_runs_.resize(run_capacity);
  parent_.resize(run_capacity);
  root_stats_.resize(run_capacity);
  roots_.resize(run_capacity);
  objects_.resize(static_cast<std::size_t>(config.max_objects));
  final_runs_.resize(2 * run_capacity + 64);
  median_scratch_.assign(detail::kSelectBlock, 0);
  select_kernel_ = detail::kthSmallestKernel();
  const std::size_t bit_rows = h + 2 * (static_cast<std::size_t>(config.opening_radius_px) + 1) + 2;
  bits_.assign(bit_rows * kMaxWords, 0);
  bits_tmp_.assign(bit_rows * kMaxWords, 0);
  bits_reach_.assign(bit_rows * kMaxWords, 0);
  handoff_ = makeHandoff();
}

SegmentHandoff Segmenter::makeHandoff() const {
  SegmentHandoff h;
  // Edge placement never splits a run, so a frame's kept runs are at most its detected runs;
  // every kept component has at least kNoiseAreaPx pixels.
  const std::size_t w = static_cast<std::size_t>(max_width_);
  const std::size_t hh = static_cast<std::size_t>(max_height_);
  const std::size_t run_capacity = hh * (w / 2 + 1);
  h.runs_.resize(run_capacity);
  h.diffs_.resize(w * hh);  // every pixel of the largest frame could be detected
  h.components_.resize(std::min(run_capacity, w * hh / static_cast<std::size_t>(kNoiseAreaPx) + 1));
  return h;
}

void Segmenter::setBand(int y_begin, int y_end) noexcept {
  band_begin_ = std::max(0, y_begin);
  band_end_ = std::max(band_begin_, y_end);
}

double Segmenter::thresholdFor(double noise_sigma) const noexcept {
  return std::max(config_.threshold_sigma * noise_sigma, config_.threshold_min_grey);
}

// The threshold pass and the labelling in one sweep down the band: each row's bits come from
// the row kernel, its runs are read off the words and each run is joined at once to the runs of
// the previous row that it touches (8-connectivity), by union-find in which the smaller index
// is the root, so a component's root is its first run in raster order. The statistics of a
// component (box, area, runs, rows with more than one run) are kept at its root and merged when
// two roots join. Then one forward pass over the runs, in which parent_[i] < i for every
// non-root, finds each run's root and puts the run at its component's place in the hand-off.
namespace {
constexpr int kPrefetchRowsAhead = 2;
// The row is thresholded in chunks of this many pixels (a multiple of 64: whole words of
// bits), each after asking for the same stretch of the row after next, so that the prefetches
// are spread over the row instead of filling the memory queue in one burst (which stalled).
constexpr int kChunkPx = 512;
void prefetchStretch(const std::uint16_t* row, int n_px) noexcept {
  constexpr int kLinePx = 64 / static_cast<int>(sizeof(std::uint16_t));
  for (int x = 0; x < n_px; x += kLinePx) __builtin_prefetch(row + x);
}
}  // namespace

void Segmenter::labelBand(const ImageView16& frame, const ImageView16& background, int threshold,
                          SegmentHandoff& out) noexcept {
  const int w = frame.width;
  const int words = (w + 63) / 64;
  const int y0 = std::min(band_begin_, frame.height);
  const int y1 = std::min(band_end_, frame.height);
  const auto t = static_cast<std::uint16_t>(std::clamp(threshold, 0, 65535));
  std::uint64_t* bits = row_bits_.data();
  PixelRun* runs = raw_runs_.data();
  std::int32_t* parent = parent_.data();
  RootStats* stats = root_stats_.data();
  std::int32_t* roots = roots_.data();
  std::int32_t n = 0;        // runs so far
  std::int32_t n_roots = 0;  // components created (merged ones included)
  auto find = [parent](std::int32_t i) {
    while (parent[i] != i) {
      parent[i] = parent[parent[i]];
      i = parent[i];
    }
    return i;
  };
  std::int32_t prev_begin = 0, prev_end = 0;  // runs of row y - 1 (none before the band)
  for (int y = y0; y < y1; ++y) {
    // A frame comes from main memory (a camera's DMA buffer, lent: nobody copied it into a
    // cache). A row of a 2048-px frame is one 4 KiB page, and the hardware prefetchers stop at
    // page ends, so each row would start with a stall: ask for the row after next while this
    // one is thresholded.
    {
      const std::uint16_t* ahead = y + kPrefetchRowsAhead < y1 ? frame.row(y + kPrefetchRowsAhead) : nullptr;
      const std::uint16_t* fr = frame.row(y);
      const std::uint16_t* br = background.row(y);
      for (int x0 = 0; x0 < w; x0 += kChunkPx) {
        const int chunk = std::min(kChunkPx, w - x0);
        if (ahead != nullptr) prefetchStretch(ahead + x0, chunk);
        row_kernel_(fr + x0, br + x0, bits + x0 / 64, chunk, t);
      }
    }
    const std::int32_t cur_begin = n;
    std::int32_t p = prev_begin;
    scanBitRuns(bits, words, [&](int xb, int xe) {
      const std::int32_t i = n++;
      runs[i] = PixelRun{y, xb, xe};
      // [p0, p1) of row y - 1 touches [xb, xe) when p0 <= xe and xb <= p1.
      while (p < prev_end && runs[p].x_end < xb) ++p;
      std::int32_t root = -1;
      for (std::int32_t q = p; q < prev_end && runs[q].x_begin <= xe; ++q) {
        const std::int32_t rq = find(q);
        if (root < 0) {
          root = rq;
        } else if (rq != root) {
          // Two components meet: each has a run in row y - 1, so the union has a row of two runs.
          const std::int32_t lo = std::min(root, rq), hi = std::max(root, rq);
          RootStats& a = stats[lo];
          const RootStats& b = stats[hi];
          a.x0 = std::min(a.x0, b.x0);
          a.x1 = std::max(a.x1, b.x1);
          a.last_row = std::max(a.last_row, b.last_row);
          a.area += b.area;
          a.run_count += b.run_count;
          a.multi_run_rows = true;
          parent[hi] = lo;
          root = lo;
        }
      }
      if (root < 0) {
        parent[i] = i;
        stats[i] = RootStats{xb, xe, y, xe - xb, 1, 0, false};
        roots[n_roots++] = i;
      } else {
        parent[i] = root;
        RootStats& s = stats[root];
        s.x0 = std::min(s.x0, xb);
        s.x1 = std::max(s.x1, xe);
        s.multi_run_rows |= s.last_row == y;
        s.last_row = y;
        s.area += xe - xb;
        ++s.run_count;
      }
    });
    prev_begin = cur_begin;
    prev_end = n;
  }
  // Components in order of their first run (top-left first); noise (< kNoiseAreaPx) is left out.
  // Every component big enough to be kept goes to the hand-off: which of them finish() keeps
  // within max_objects depends on the clean-up, so the cap is applied there.
  const int band_top = y0;
  const int band_bottom = y1;
  std::int32_t placed = 0;
  for (std::int32_t k = 0; k < n_roots; ++k) {
    const std::int32_t r = roots[k];
    RootStats& s = stats[r];
    if (parent[r] != r || s.area < kNoiseAreaPx) {
      s.next = -1;  // merged into another root (its runs follow that root), or noise
      continue;
    }
    SegmentHandoff::Component& h = out.components_[out.component_count_++];
    h.x0 = s.x0;
    h.y0 = runs[r].y;
    h.x1 = s.x1;
    h.y1 = s.last_row + 1;
    h.run_begin = static_cast<std::uint32_t>(placed);
    h.run_count = static_cast<std::uint32_t>(s.run_count);
    h.raw_area_px = s.area;
    h.touches_edge = h.x0 <= 0 || h.x1 >= w || h.y0 <= band_top || h.y1 >= band_bottom;
    h.multi_run_rows = s.multi_run_rows;
    s.next = placed;
    placed += s.run_count;
  }
  PixelRun* dst = out.runs_.data();
  for (std::int32_t i = 0; i < n; ++i) {
    const std::int32_t r = parent[parent[i]];  // parent[i] < i is final already, or i is a root
    parent[i] = r;
    const std::int32_t at = stats[r].next;
    if (at >= 0) {
      dst[at] = runs[i];
      stats[r].next = at + 1;
    }
  }
  out.run_count_ = static_cast<std::size_t>(placed);
}

// Each detected pixel's difference to the background, in the object's polarity, run after run:
// all that edge placement reads, stored while the frame's rows are still in this core's cache
// so that finish() (maybe on another core) reads no pixels.
void Segmenter::storeDifferences(const ImageView16& frame, const ImageView16& background,
                                 SegmentHandoff& out) noexcept {
  switch (config_.polarity) {
    case Polarity::dark: storeDifferencesFor<Polarity::dark>(frame, background, out); break;
    case Polarity::bright: storeDifferencesFor<Polarity::bright>(frame, background, out); break;
    case Polarity::both: storeDifferencesFor<Polarity::both>(frame, background, out); break;
  }
}

template <Polarity P>
void Segmenter::storeDifferencesFor(const ImageView16& frame, const ImageView16& background,
                                    SegmentHandoff& out) noexcept {
  std::uint16_t* d = out.diffs_.data();
  std::uint32_t n = 0;
  for (std::size_t k = 0; k < out.component_count_; ++k) {
    SegmentHandoff::Component& c = out.components_[k];
    c.diff_begin = n;
    const PixelRun* runs = out.runs_.data() + c.run_begin;
    for (std::uint32_t i = 0; i < c.run_count; ++i) {
      const PixelRun& r = runs[i];
      const std::uint16_t* fr = frame.row(r.y);
      const std::uint16_t* br = background.row(r.y);
      std::uint16_t* dst = d + n;
      const int len = r.x_end - r.x_begin;
      // Every pixel of a run is above the threshold, so the difference is positive and fits.
      for (int x = 0; x < len; ++x)
        dst[x] = static_cast<std::uint16_t>(differenceOf<P>(fr[r.x_begin + x], br[r.x_begin + x]));
      n += static_cast<std::uint32_t>(len);
    }
  }
}

// Where edge placement reads a component's differences, run after run: restart() goes back to
// its first run, enter(run) moves to the next run, at(j) is the difference of the run's j-th
// pixel.
// - Stored by prepare() in the hand-off (finish(): the frame may be gone).
struct Segmenter::StoredDifferences {
  const std::uint16_t* first;
  const std::uint16_t* next = nullptr;
  const std::uint16_t* run = nullptr;
  void restart() noexcept { next = first; }
  void enter(const PixelRun& r) noexcept {
    run = next;
    next += r.x_end - r.x_begin;
  }
  int at(int j) const noexcept { return run[j]; }
};
// - Taken from the frame and the background themselves (segment(): both are at hand, and the
//   band was just read, so these reads hit the cache; nothing is copied).
template <Polarity P>
struct Segmenter::FrameDifferences {
  const ImageView16& frame;
  const ImageView16& background;
  const std::uint16_t* f = nullptr;
  const std::uint16_t* b = nullptr;
  void restart() noexcept {}
  void enter(const PixelRun& r) noexcept {
    f = frame.row(r.y) + r.x_begin;
    b = background.row(r.y) + r.x_begin;
  }
  int at(int j) const noexcept { return differenceOf<P>(f[j], b[j]); }
};

// Moves the object's edge to where its difference to the background crosses edge_fraction of
// the object's median difference: for a blurred edge that is where the true outline
// lies, whatever the detection threshold. Keeps only pixels of the detected component.
template <class Differences>
const PixelRun* Segmenter::placeEdges(const SegmentHandoff::Component& c, const PixelRun* comp_runs,
                                      std::size_t& comp_run_count, Differences diffs, int threshold) noexcept {
  // Every sample is a detected pixel, so its difference lies in (threshold, 65535]: it fits the
  // 16-bit block of the exact selection (detail/SmallSelect.hpp), which gives the value
  // std::nth_element would.
  // The object's level: the median of its differences over a subsample of about 48 pixels,
  // which for a compact object lies on the body's plateau, not on its blurred rim (48 samples
  // of a body with 15 % texture and noise give the level to about 3 %).
  const auto area = static_cast<std::size_t>(c.raw_area_px);
  const std::size_t stride = std::max<std::size_t>(1, area / 49);
  // Every stride-th pixel of the runs taken in order.
  std::size_t m = 0;
  std::size_t next = 0;   // index of the next sample among the component's pixels
  std::size_t first = 0;  // index of the current run's first pixel
  diffs.restart();
  for (std::size_t k = 0; k < comp_run_count && m < median_scratch_.size(); ++k) {
    const PixelRun& r = comp_runs[k];
    const auto len = static_cast<std::size_t>(r.x_end - r.x_begin);
    diffs.enter(r);
    for (; next < first + len && m < median_scratch_.size(); next += stride)
      median_scratch_[m++] = static_cast<std::uint16_t>(diffs.at(static_cast<int>(next - first)));
    first += len;
  }
  if (m == 0) return comp_runs;
  std::fill(median_scratch_.begin() + static_cast<long>(m), median_scratch_.end(), std::uint16_t{65535});
  const int median = select_kernel_(median_scratch_.data(), static_cast<int>(m), static_cast<int>(m / 2));
  const int level = std::max(threshold, static_cast<int>(config_.edge_fraction * median));
  if (level <= threshold || level > 65535) return comp_runs;
  // Move each run's ends inwards to the first pixel beyond `level`: only the rim is read. Pixels
  // inside a run that dip below the level stay (they would be filled as holes anyway), so runs
  // never split and the interior texture of a cell cannot fragment it.
  std::size_t out = 0;
  diffs.restart();
  for (std::size_t k = 0; k < comp_run_count; ++k) {
    const PixelRun& r = comp_runs[k];
    const int len = r.x_end - r.x_begin;
    diffs.enter(r);
    int lo = 0;
    int hi = len;
    while (lo < hi && diffs.at(lo) <= level) ++lo;
    while (hi > lo && diffs.at(hi - 1) <= level) --hi;
    if (hi > lo) refined_runs_[out++] = PixelRun{r.y, r.x_begin + lo, r.x_begin + hi};
  }
  comp_run_count = out;
  return refined_runs_.data();
}

bool Segmenter::cleanUp(const SegmentHandoff::Component& c, const PixelRun* comp_runs, std::size_t comp_run_count,
                        DetectedObject& out) noexcept {
  QuarterMoments moments;
  out.run_begin = static_cast<std::uint32_t>(final_run_count_);
  out.run_count = 0;
  auto emit = [&](int y, int xb, int xe) {
    moments.addRun(odd_square_sums_.data(), y, xb, xe);
    if (final_run_count_ < final_runs_.size()) {
      final_runs_[final_run_count_++] = PixelRun{y, xb, xe};
      ++out.run_count;
    }
  };
  const int r = config_.opening_radius_px;
  const int rc = config_.closing_radius_px;
  const bool need_fill = config_.fill_holes && (c.multi_run_rows || rc > 0);
  if (r == 0 && rc == 0 && !need_fill) {
    for (std::size_t k = 0; k < comp_run_count; ++k) emit(comp_runs[k].y, comp_runs[k].x_begin, comp_runs[k].x_end);
    out.shape = surface::describe(moments.raw());
    return moments.n > 0;
  }
  const int pad = std::max(r, rc) + 1;
  const int bw = c.x1 - c.x0 + 2 * pad;
  const int bh = c.y1 - c.y0 + 2 * pad;
  const int words = (bw + 63) / 64;
  if (words > kMaxWords) {
    // Far larger than any cell: measure the runs as they are, it will be rejected as too large.
    for (std::size_t k = 0; k < comp_run_count; ++k) emit(comp_runs[k].y, comp_runs[k].x_begin, comp_runs[k].x_end);
    out.shape = surface::describe(moments.raw());
    return moments.n > 0;
  }
  if (words == 1) {
    // Every cell: the box row is one word; the same operations, on registers.
    std::uint64_t* bits = bits_.data();
    std::fill(bits, bits + bh, 0ULL);
    for (std::size_t k = 0; k < comp_run_count; ++k) {
      const PixelRun& run = comp_runs[k];
      const int c0 = run.x_begin - c.x0 + pad;
      const int n = run.x_end - run.x_begin;
      bits[run.y - c.y0 + pad] |= (n >= 64 ? ~0ULL : ((1ULL << n) - 1)) << c0;
    }
    cleanUpOneWord(bw, bh, need_fill);
    const int ox = c.x0 - pad;
    const int oy = c.y0 - pad;
    for (int y = 0; y < bh; ++y) {
      std::uint64_t v = bits[y];
      while (v != 0) {
        const int b = std::countr_zero(v);
        const int len = std::countr_one(v >> b);
        emit(oy + y, ox + b, ox + b + len);
        v = b + len >= 64 ? 0 : v & (~0ULL << (b + len));
      }
    }
    out.shape = surface::describe(moments.raw());
    return moments.n > 0;
  }
  std::uint64_t* bits = bits_.data();
  std::uint64_t* tmp = bits_tmp_.data();
  std::fill(bits, bits + static_cast<std::size_t>(bh) * words, 0ULL);
  for (std::size_t k = 0; k < comp_run_count; ++k) {
    const PixelRun& run = comp_runs[k];
    setBits(bits + static_cast<std::size_t>(run.y - c.y0 + pad) * words, run.x_begin - c.x0 + pad,
            run.x_end - c.x0 + pad);
  }
  auto row = [words](std::uint64_t* base, int y) { return base + static_cast<std::size_t>(y) * words; };
  // One 3x3 erosion or dilation of the whole box (separable: along the row, then across rows).
  auto morph = [&](bool erode) {
    for (int y = 0; y < bh; ++y) {
      std::uint64_t* in = row(bits, y);
      std::uint64_t* o = row(tmp, y);
      for (int w = 0; w < words; ++w) {
        const std::uint64_t up = shiftUp(in, w);
        const std::uint64_t dn = shiftDown(in, w, words);
        o[w] = erode ? (in[w] & up & dn) : (in[w] | up | dn);
      }
    }
    for (int y = 0; y < bh; ++y) {
      std::uint64_t* o = row(bits, y);
      const std::uint64_t* mid = row(tmp, y);
      for (int w = 0; w < words; ++w) {
        const std::uint64_t a = y > 0 ? row(tmp, y - 1)[w] : 0;
        const std::uint64_t b = y + 1 < bh ? row(tmp, y + 1)[w] : 0;
        o[w] = erode ? (a & mid[w] & b) : (a | mid[w] | b);
      }
    }
  };
  // Closing (bridges gaps, before the holes are filled), with a (2 rc + 1)^2 square.
  for (int k = 0; k < rc; ++k) morph(false);
  for (int k = 0; k < rc; ++k) morph(true);
  if (need_fill) {
    // Background 4-connected to the box border (the padding is background) is outside; the rest
    // of the background inside the box is a hole and becomes object.
    std::uint64_t* reach = bits_reach_.data();
    std::uint64_t valid_last = (bw % 64) == 0 ? ~0ULL : ((1ULL << (bw % 64)) - 1);
    auto freeWord = [&](int y, int w) {
      const std::uint64_t v = ~row(bits, y)[w];
      return w + 1 == words ? (v & valid_last) : v;
    };
    for (int y = 0; y < bh; ++y) {
      std::uint64_t* re = row(reach, y);
      for (int w = 0; w < words; ++w) re[w] = 0;
      if (y == 0 || y == bh - 1) {
        for (int w = 0; w < words; ++w) re[w] = freeWord(y, w);
      } else {
        re[0] |= freeWord(y, 0) & 1ULL;
        re[(bw - 1) >> 6] |= freeWord(y, (bw - 1) >> 6) & (1ULL << ((bw - 1) & 63));
      }
    }
    auto relax = [&](int y, int from) {
      std::uint64_t* re = row(reach, y);
      const std::uint64_t* src = row(reach, from);
      bool changed = false;
      for (int w = 0; w < words; ++w) {
        const std::uint64_t v = re[w] | (src[w] & freeWord(y, w));
        if (v != re[w]) { re[w] = v; changed = true; }
      }
      // Spread along the row until stable.
      bool grew = true;
      while (grew) {
        grew = false;
        for (int w = 0; w < words; ++w) {
          const std::uint64_t v = (re[w] | shiftUp(re, w) | shiftDown(re, w, words)) & freeWord(y, w);
          if (v != re[w]) { re[w] = v; grew = true; changed = true; }
        }
      }
      return changed;
    };
    for (int y = 0; y < bh; ++y) relax(y, y);
    bool changed = true;
    while (changed) {
      changed = false;
      for (int y = 1; y < bh; ++y) changed |= relax(y, y - 1);
      for (int y = bh - 2; y >= 0; --y) changed |= relax(y, y + 1);
    }
    for (int y = 0; y < bh; ++y)
      for (int w = 0; w < words; ++w) row(bits, y)[w] = ~row(reach, y)[w] & (w + 1 == words ? valid_last : ~0ULL);
  }
  // Opening with a (2r+1)^2 square: removes spurs and specks attached to the object.
  for (int k = 0; k < r; ++k) morph(true);
  for (int k = 0; k < r; ++k) morph(false);
  // Runs of the cleaned mask, back in frame coordinates.
  const int ox = c.x0 - pad;
  const int oy = c.y0 - pad;
  for (int y = 0; y < bh; ++y) {
    const std::uint64_t* rw = row(bits, y);
    int col = 0;
    const int end = words * 64;
    while (col < end) {
      // next set bit
      int w = col >> 6;
      std::uint64_t v = rw[w] & (~0ULL << (col & 63));
      while (v == 0 && ++w < words) v = rw[w];
      if (w >= words) break;
      const int start = (w << 6) + std::countr_zero(v);
      // next clear bit from start
      w = start >> 6;
      std::uint64_t z = ~rw[w] & (~0ULL << (start & 63));
      while (z == 0 && ++w < words) z = ~rw[w];
      const int stop = w >= words ? end : (w << 6) + std::countr_zero(z);
      emit(oy + y, ox + start, ox + stop);
      col = stop;
    }
  }
  out.shape = surface::describe(moments.raw());
  return moments.n > 0;
}

// cleanUp() for boxes of one word per row (bw <= 64), on bits_[0, bh): closing, hole filling,
// opening exactly as the multi-word code does them (bits at >= bw stay clear: the padding
// keeps every dilation inside the box).
void Segmenter::cleanUpOneWord(int bw, int bh, bool need_fill) noexcept {
  std::uint64_t* bits = bits_.data();
  // One 3x3 erosion or dilation in a single pass: the row operation of rows y - 1, y, y + 1
  // (0 outside the box) rolls along, so each row is read once and written in place.
  auto morph = [bits, bh](bool erode) {
    auto along = [erode](std::uint64_t in) {
      return erode ? (in & (in << 1) & (in >> 1)) : (in | (in << 1) | (in >> 1));
    };
    std::uint64_t prev = 0;
    std::uint64_t cur = along(bits[0]);
    for (int y = 0; y < bh; ++y) {
      const std::uint64_t next = y + 1 < bh ? along(bits[y + 1]) : 0;
      bits[y] = erode ? (prev & cur & next) : (prev | cur | next);
      prev = cur;
      cur = next;
    }
  };
  const int r = config_.opening_radius_px;
  const int rc = config_.closing_radius_px;
  for (int k = 0; k < rc; ++k) morph(false);
  for (int k = 0; k < rc; ++k) morph(true);
  if (need_fill && bh > 2) {
    // Outside = background 4-connected to the box border. In a row, the background runs at
    // either end of the row are outside; the top and bottom rows are outside altogether. Only
    // the gaps between a row's runs can be holes: they join the outside through a vertical
    // neighbour that is outside, repeated until nothing changes.
    const std::uint64_t valid = bw >= 64 ? ~0ULL : ((1ULL << bw) - 1);
    std::uint64_t* reach = bits_reach_.data();
    bool gaps = false;
    for (int y = 1; y + 1 < bh; ++y) {
      const std::uint64_t free_bits = ~bits[y] & valid;
      const std::uint64_t object = bits[y] & valid;
      std::uint64_t re = free_bits;
      if (object != 0) {
        const int first = std::countr_zero(object);
        const int last = 63 - std::countl_zero(object);
        const std::uint64_t inner = (last >= 63 ? ~0ULL : ((2ULL << last) - 1)) & (~0ULL << first);
        re = free_bits & ~inner;
        gaps |= (free_bits & inner) != 0;
      }
      reach[y] = re;
    }
    if (gaps) {
      reach[0] = ~bits[0] & valid;
      reach[bh - 1] = ~bits[bh - 1] & valid;
      auto relax = [&](int y) {
        const std::uint64_t free_bits = ~bits[y] & valid;
        const std::uint64_t seed = (reach[y - 1] | reach[y + 1]) & free_bits & ~reach[y];
        if (seed == 0) return false;
        reach[y] |= runsContaining(seed, free_bits);
        return true;
      };
      bool changed = true;
      while (changed) {
        changed = false;
        for (int y = 1; y + 1 < bh; ++y) changed |= relax(y);
        for (int y = bh - 2; y >= 1; --y) changed |= relax(y);
      }
      for (int y = 1; y + 1 < bh; ++y) bits[y] = ~reach[y] & valid;
      bits[0] &= ~reach[0];
      bits[bh - 1] &= ~reach[bh - 1];
    }
  }
  for (int k = 0; k < r; ++k) morph(true);
  for (int k = 0; k < r; ++k) morph(false);
}

std::span<const DetectedObject> Segmenter::finish(const SegmentHandoff& in) noexcept {
  return finishFrom(in, nullptr, nullptr);
}

std::span<const DetectedObject> Segmenter::finishFrom(const SegmentHandoff& in, const ImageView16* frame,
                                                      const ImageView16* background) noexcept {
  object_count_ = 0;
  final_run_count_ = 0;
  ++counters_.frames;
  if (!in.valid_) return {};
  for (std::size_t k = 0; k < in.component_count_; ++k) {
    const SegmentHandoff::Component& c = in.components_[k];
    if (object_count_ >= objects_.size()) {
      ++counters_.objects_overflow;
      continue;
    }
    DetectedObject& o = objects_[object_count_];
    o.bbox_x0 = c.x0;
    o.bbox_y0 = c.y0;
    o.bbox_x1 = c.x1;
    o.bbox_y1 = c.y1;
    std::size_t run_count = c.run_count;
    const PixelRun* runs = in.runs_.data() + c.run_begin;
    if (config_.edge_fraction > 0.0) {
      const int t = in.threshold_;
      if (frame == nullptr) {
        runs = placeEdges(c, runs, run_count, StoredDifferences{in.diffs_.data() + c.diff_begin}, t);
      } else {
        switch (config_.polarity) {
          case Polarity::dark:
            runs = placeEdges(c, runs, run_count, FrameDifferences<Polarity::dark>{*frame, *background}, t);
            break;
          case Polarity::bright:
            runs = placeEdges(c, runs, run_count, FrameDifferences<Polarity::bright>{*frame, *background}, t);
            break;
          case Polarity::both:
            runs = placeEdges(c, runs, run_count, FrameDifferences<Polarity::both>{*frame, *background}, t);
            break;
        }
      }
    }
    if (!cleanUp(c, runs, run_count, o)) {
      final_run_count_ = o.run_begin;  // noise: opened away completely
      continue;
    }
    o.area_um2 = o.shape.area_px2 * pixel_area_um2_;
    o.confinement = surface::confinementFromArea(o.area_um2, channel_size_um_);
    if (c.touches_edge) {
      o.status = ObjectStatus::touches_edge;
      ++counters_.rejected_edge;
    } else if (o.shape.area_px2 < min_area_px_) {
      o.status = ObjectStatus::too_small;
      ++counters_.rejected_small;
    } else if (o.shape.area_px2 > max_area_px_) {
      o.status = ObjectStatus::too_large;
      ++counters_.rejected_large;
    } else {
      o.status = ObjectStatus::accepted;
      ++counters_.accepted;
    }
    ++object_count_;
  }
  return {objects_.data(), object_count_};
}

bool Segmenter::prepareRuns(const ImageView16& frame, const ImageView16& background, double threshold_grey,
                            SegmentHandoff& out) noexcept {
  out.component_count_ = 0;
  out.run_count_ = 0;
  out.valid_ = false;
  if (frame.empty() || frame.width > max_width_ || frame.height > max_height_ ||
      background.width != frame.width || background.height != frame.height) {
    return false;
  }
  out.valid_ = true;
  const int t = static_cast<int>(std::floor(threshold_grey));
  out.threshold_ = t;
  labelBand(frame, background, t, out);
  return true;
}

void Segmenter::prepare(const ImageView16& frame, const ImageView16& background, double threshold_grey,
                        SegmentHandoff& out) noexcept {
  if (prepareRuns(frame, background, threshold_grey, out) && config_.edge_fraction > 0.0)
    storeDifferences(frame, background, out);
}

std::span<const DetectedObject> Segmenter::segment(const ImageView16& frame, const ImageView16& background,
                                                   double threshold_grey) noexcept {
  // Both halves here, with the frame at hand: edge placement reads the differences from the
  // frame and the background (still in the cache from the threshold pass) instead of a copy.
  prepareRuns(frame, background, threshold_grey, handoff_);
  return finishFrom(handoff_, &frame, &background);
}

}  // namespace parachute::pipeline
