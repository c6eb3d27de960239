// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/MedianBackground.hpp"

#include "detail/VectorClones.hpp"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

namespace parachute::pipeline {
namespace {

// Batcher's odd-even merge sort for the next power of two, with comparators that touch an index
// >= n dropped (those elements act as +infinity), then pruned backwards to the comparators that
// can change element n / 2: the median-selection network.
std::vector<std::uint8_t> medianNetwork(int n) {
  std::vector<std::pair<int, int>> pairs;
  int size = 1;
  while (size < n) size *= 2;
  for (int p = 1; p < size; p *= 2) {
    for (int k = p; k >= 1; k /= 2) {
      for (int j = k % p; j + k < size; j += 2 * k) {
        for (int i = 0; i < std::min(k, size - j - k); ++i) {
          if ((i + j) / (2 * p) == (i + j + k) / (2 * p)) {
            const int a = i + j;
            const int b = i + j + k;
            if (b < n) pairs.emplace_back(a, b);
          }
        }
      }
    }
  }
  std::vector<bool> needed(static_cast<std::size_t>(n), false);
  needed[static_cast<std::size_t>(n / 2)] = true;
  std::vector<std::pair<int, int>> kept;
  for (auto it = pairs.rbegin(); it != pairs.rend(); ++it) {
    if (needed[it->first] || needed[it->second]) {
      needed[it->first] = needed[it->second] = true;
      kept.push_back(*it);
    }
  }
  std::reverse(kept.begin(), kept.end());
  std::vector<std::uint8_t> flat;
  for (auto [a, b] : kept) {
    flat.push_back(static_cast<std::uint8_t>(a));
    flat.push_back(static_cast<std::uint8_t>(b));
  }
  return flat;
}

// The selection network applied across whole rows: for each comparator (a, b), row a <- min and
// row b <- max, element by element. Written so that the compiler vectorises the inner loop; on
// x86-64 an AVX2 clone is chosen at load time when the CPU has it (no -march flag needed).
PARACHUTE_VECTOR_CLONES
void applyNetwork(std::uint16_t* rows, int width, const std::uint8_t* net, std::size_t comparators) noexcept {
  for (std::size_t c = 0; c < comparators; ++c) {
    std::uint16_t* __restrict lo = rows + static_cast<std::size_t>(net[2 * c]) * width;
    std::uint16_t* __restrict hi = rows + static_cast<std::size_t>(net[2 * c + 1]) * width;
    for (int x = 0; x < width; ++x) {
      const std::uint16_t a = lo[x];
      const std::uint16_t b = hi[x];
      lo[x] = a < b ? a : b;
      hi[x] = a < b ? b : a;
    }
  }
}

// The default history (m = 15) has its own kernel: every sample of 16 pixels in a vector register,
// one load per sample and one store of the median per 16 pixels (the generic path makes a pass
// over a row scratch per comparator, and copies the rows in first). The comparators are
// medianNetwork(15)'s 49, in the same order, each reduced to the outputs that later comparators
// or the median read (35 min+max pairs, 14 single min or max): the same median.
constexpr int kFixedSamples = 15;
// The vector helpers are always inlined: no vector crosses a call, whatever the clone (GCC warns
// about the ABI of 32-byte vectors at the clones' dispatcher regardless; not popped for that).
#pragma GCC diagnostic ignored "-Wpsabi"
typedef std::uint16_t Lanes16 __attribute__((vector_size(32)));  // 16 pixels

// The network is spelled out with local macros inside the cloned function, not as helper
// functions: a helper compiled for the default target and called from the AVX2 clone passes
// 32-byte vectors across that ABI boundary, which gave wrong medians at -O0 (the ASan build)
// while -O2 happened to inline it away.
#define PARACHUTE_LANES_MIN(a, b) ((a) < (b) ? (a) : (b))
#define PARACHUTE_LANES_MAX(a, b) ((a) < (b) ? (b) : (a))
#define PARACHUTE_MIN_MAX(a, b)                   \
  do {                                            \
    const auto lo_ = PARACHUTE_LANES_MIN(a, b);    \
    (b) = PARACHUTE_LANES_MAX(a, b);              \
    (a) = lo_;                                    \
  } while (0)
// medianNetwork(15)'s comparators on v0..v14; leaves the median in `out`.
#define PARACHUTE_MEDIAN15(out)                                                                      \
  do {                                                                                               \
    PARACHUTE_MIN_MAX(v0, v1); PARACHUTE_MIN_MAX(v2, v3); PARACHUTE_MIN_MAX(v4, v5);                 \
    PARACHUTE_MIN_MAX(v6, v7); PARACHUTE_MIN_MAX(v8, v9); PARACHUTE_MIN_MAX(v10, v11);               \
    PARACHUTE_MIN_MAX(v12, v13); PARACHUTE_MIN_MAX(v0, v2); PARACHUTE_MIN_MAX(v1, v3);               \
    PARACHUTE_MIN_MAX(v4, v6); PARACHUTE_MIN_MAX(v5, v7); PARACHUTE_MIN_MAX(v8, v10);                \
    PARACHUTE_MIN_MAX(v9, v11); PARACHUTE_MIN_MAX(v12, v14); PARACHUTE_MIN_MAX(v1, v2);              \
    PARACHUTE_MIN_MAX(v5, v6); PARACHUTE_MIN_MAX(v9, v10); PARACHUTE_MIN_MAX(v13, v14);              \
    PARACHUTE_MIN_MAX(v0, v4); PARACHUTE_MIN_MAX(v1, v5); PARACHUTE_MIN_MAX(v2, v6);                 \
    PARACHUTE_MIN_MAX(v3, v7); PARACHUTE_MIN_MAX(v8, v12); PARACHUTE_MIN_MAX(v9, v13);               \
    PARACHUTE_MIN_MAX(v10, v14); PARACHUTE_MIN_MAX(v2, v4); PARACHUTE_MIN_MAX(v3, v5);               \
    PARACHUTE_MIN_MAX(v10, v12); PARACHUTE_MIN_MAX(v11, v13); PARACHUTE_MIN_MAX(v1, v2);             \
    PARACHUTE_MIN_MAX(v3, v4); PARACHUTE_MIN_MAX(v5, v6); PARACHUTE_MIN_MAX(v9, v10);                \
    PARACHUTE_MIN_MAX(v11, v12); PARACHUTE_MIN_MAX(v13, v14);                                        \
    v8 = PARACHUTE_LANES_MAX(v0, v8); v9 = PARACHUTE_LANES_MAX(v1, v9);                              \
    v10 = PARACHUTE_LANES_MAX(v2, v10); v11 = PARACHUTE_LANES_MAX(v3, v11);                          \
    v4 = PARACHUTE_LANES_MIN(v4, v12); v5 = PARACHUTE_LANES_MIN(v5, v13);                            \
    v6 = PARACHUTE_LANES_MIN(v6, v14); v8 = PARACHUTE_LANES_MAX(v4, v8);                             \
    v9 = PARACHUTE_LANES_MAX(v5, v9); v6 = PARACHUTE_LANES_MIN(v6, v10);                             \
    v7 = PARACHUTE_LANES_MIN(v7, v11); v8 = PARACHUTE_LANES_MAX(v6, v8);                             \
    v7 = PARACHUTE_LANES_MIN(v7, v9);                                                                \
    (out) = PARACHUTE_LANES_MIN(v7, v8);                                                             \
  } while (0)

// One vector of medians: out[0, lanes) = the median of p[s * plane + i] over the 15 samples s,
// for the vector type V (lanes = sizeof(V) / 2), one load per sample.
#define PARACHUTE_LOAD(k) __builtin_memcpy(&v##k, p_ + (k) * (plane), sizeof v##k)
#define PARACHUTE_MEDIAN15_BLOCK(V, p, plane, out)                                                  \
  do {                                                                                             \
    const std::uint16_t* p_ = (p);                                                                 \
    V v0, v1, v2, v3, v4, v5, v6, v7, v8, v9, v10, v11, v12, v13, v14, m_;                         \
    PARACHUTE_LOAD(0); PARACHUTE_LOAD(1); PARACHUTE_LOAD(2); PARACHUTE_LOAD(3); PARACHUTE_LOAD(4);   \
    PARACHUTE_LOAD(5); PARACHUTE_LOAD(6); PARACHUTE_LOAD(7); PARACHUTE_LOAD(8); PARACHUTE_LOAD(9);   \
    PARACHUTE_LOAD(10); PARACHUTE_LOAD(11); PARACHUTE_LOAD(12); PARACHUTE_LOAD(13); PARACHUTE_LOAD(14); \
    PARACHUTE_MEDIAN15(m_);                                                                        \
    __builtin_memcpy((out), &m_, sizeof m_);                                                       \
  } while (0)

// median[x] for x in [0, width): the median of first[s * plane + x] over the 15 samples s.
PARACHUTE_VECTOR_CLONES
void medianRow15(const std::uint16_t* first, std::size_t plane, std::uint16_t* median, int width) noexcept {
  int x = 0;
  for (; x + 16 <= width; x += 16) {
    PARACHUTE_MEDIAN15_BLOCK(Lanes16, first + x, plane, median + x);
  }
  for (; x < width; ++x) {  // the last < 16 pixels: one at a time, the same comparators
    const std::uint16_t* p = first + x;
    Lanes16 v0, v1, v2, v3, v4, v5, v6, v7, v8, v9, v10, v11, v12, v13, v14, m;
#define PARACHUTE_BROADCAST(k) v##k = Lanes16{} + p[(k) * plane]
    PARACHUTE_BROADCAST(0); PARACHUTE_BROADCAST(1); PARACHUTE_BROADCAST(2); PARACHUTE_BROADCAST(3);
    PARACHUTE_BROADCAST(4); PARACHUTE_BROADCAST(5); PARACHUTE_BROADCAST(6); PARACHUTE_BROADCAST(7);
    PARACHUTE_BROADCAST(8); PARACHUTE_BROADCAST(9); PARACHUTE_BROADCAST(10); PARACHUTE_BROADCAST(11);
    PARACHUTE_BROADCAST(12); PARACHUTE_BROADCAST(13); PARACHUTE_BROADCAST(14);
#undef PARACHUTE_BROADCAST
    PARACHUTE_MEDIAN15(m);
    median[x] = m[0];
  }
}
#if defined(__x86_64__) && defined(__GNUC__)
// The same network on 32 pixels at a time, for CPUs with AVX-512BW (picked at run time, no
// -march): one 64-byte load per sample per 32 pixels, half the instructions of the AVX2 body.
// The last < 32 pixels of a row go to medianRow15 (only pointers cross that call).
typedef std::uint16_t Lanes32 __attribute__((vector_size(64)));
__attribute__((target("avx512bw"))) void medianRow15Avx512(const std::uint16_t* first, std::size_t plane,
                                                            std::uint16_t* median, int width) noexcept {
  int x = 0;
  for (; x + 32 <= width; x += 32) {
    PARACHUTE_MEDIAN15_BLOCK(Lanes32, first + x, plane, median + x);
  }
  if (x < width) medianRow15(first + x, plane, median + x, width - x);
}

// medianRow15 or, where the CPU has AVX-512BW, medianRow15Avx512 (decided once).
void medianRow15Best(const std::uint16_t* first, std::size_t plane, std::uint16_t* median, int width) noexcept {
  static const bool avx512 = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512bw") != 0;
  }();
  if (avx512) medianRow15Avx512(first, plane, median, width);
  else medianRow15(first, plane, median, width);
}
#else
void medianRow15Best(const std::uint16_t* first, std::size_t plane, std::uint16_t* median, int width) noexcept {
  medianRow15(first, plane, median, width);
}
#endif
#undef PARACHUTE_MEDIAN15_BLOCK
#undef PARACHUTE_LOAD
#undef PARACHUTE_MEDIAN15
#undef PARACHUTE_MIN_MAX
#undef PARACHUTE_LANES_MAX
#undef PARACHUTE_LANES_MIN

// The checks every background (private, shared, or a copy of a shared one) makes on set-up.
void checkBackground(const BackgroundConfig& config, int width_px, int height_px) {
  if (width_px <= 0 || height_px <= 0)
    throw std::invalid_argument("background frame size " + std::to_string(width_px) + "x" +
                                std::to_string(height_px) + ": must be > 0");
  const int m = config.history_frames;
  if (m < 1 || m > 255 || config.sample_interval_frames < 1 || config.min_samples < 1 || config.min_samples > m)
    throw std::invalid_argument("background.history_frames = " + std::to_string(m) +
                                ": history configuration out of range (validate the config first)");
}

}  // namespace

MedianBackground::MedianBackground(const BackgroundConfig& config, int width_px, int height_px)
    : MedianBackground(config, width_px, height_px, nullptr, 0) {}

MedianBackground::MedianBackground(SharedMedianCycles& shared, int copy)
    : MedianBackground(shared.config_, shared.width_, shared.height_, &shared, copy) {}

MedianBackground::MedianBackground(const BackgroundConfig& config, int width_px, int height_px,
                                   SharedMedianCycles* shared, int copy)
    : width_(width_px),
      height_(height_px),
      capacity_(config.history_frames),
      interval_(config.sample_interval_frames),
      min_samples_(config.min_samples),
      shared_(shared),
      copy_(copy) {
  checkBackground(config, width_px, height_px);
  if (shared != nullptr && (copy < 0 || copy >= shared->copies_))
    throw std::invalid_argument("MedianBackground: copy " + std::to_string(copy) + " of a background shared by " +
                                std::to_string(shared->copies_));
  const auto plane = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  if (shared == nullptr) history_.assign(plane * static_cast<std::size_t>(capacity_), 0);
  median_.assign(plane, 0);
  scratch_.assign(static_cast<std::size_t>(width_) * static_cast<std::size_t>(capacity_), 0);
  networks_.resize(static_cast<std::size_t>(capacity_) + 1);
  for (int n = 1; n <= capacity_; ++n) networks_[static_cast<std::size_t>(n)] = medianNetwork(n);
  row_begin_ = 0;
  row_end_ = height_;
  next_row_ = row_end_;
  noise_scratch_.assign(4096, 0);  // the noise grid: at most 4096 samples
}

void MedianBackground::recomputeRows(const std::uint16_t* history, int n, std::uint16_t* out, int row_begin,
                                     int row_end) noexcept {
  const auto& net = networks_[static_cast<std::size_t>(n)];
  const auto plane = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  if (n == kFixedSamples) {
    for (int y = row_begin; y < row_end; ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * width_;
      medianRow15Best(history + row, plane, out + row, width_);
    }
    return;
  }
  for (int y = row_begin; y < row_end; ++y) {
    for (int s = 0; s < n; ++s) {
      std::memcpy(scratch_.data() + static_cast<std::size_t>(s) * width_,
                  history + plane * s + static_cast<std::size_t>(y) * width_,
                  sizeof(std::uint16_t) * static_cast<std::size_t>(width_));
    }
    applyNetwork(scratch_.data(), width_, net.data(), net.size() / 2);
    std::memcpy(out + static_cast<std::size_t>(y) * width_, scratch_.data() + static_cast<std::size_t>(n / 2) * width_,
                sizeof(std::uint16_t) * static_cast<std::size_t>(width_));
  }
}

std::pair<int, int> MedianBackground::nextScheduledRows() noexcept {
  if (next_row_ >= row_end_ || cycle_step_ >= interval_) return {next_row_, next_row_};
  ++cycle_step_;  // the rows of this step: the cycle's rows spread evenly over its frames
  const int rows = row_end_ - row_begin_;
  const int end = row_begin_ + static_cast<int>((static_cast<long>(rows) * cycle_step_ + interval_ - 1) / interval_);
  const int from = next_row_;
  next_row_ = std::min(end, row_end_);
  return {from, next_row_};
}

void MedianBackground::copyRows(const std::uint16_t* from, int row_begin, int row_end) noexcept {
  if (row_end <= row_begin) return;
  const std::size_t first = static_cast<std::size_t>(row_begin) * static_cast<std::size_t>(width_);
  std::memcpy(median_.data() + first, from + first,
              sizeof(std::uint16_t) * static_cast<std::size_t>(row_end - row_begin) * static_cast<std::size_t>(width_));
}

void MedianBackground::estimateNoise(const ImageView16& frame) noexcept {
  // Sparse grid of about 4000 pixels; frame - background differences; MAD.
  const long width = width_;
  const long first = width * row_begin_;
  const long total = width * row_end_;
  const long step = std::max<long>(1, (total - first) / 4000);
  const long start = first + step / 2;
  long y = start / width, x = start % width;  // pixel i = y * width + x, stepped without division
  const long step_y = step / width, step_x = step % width;
  std::uint16_t* samples = noise_scratch_.data();
  const std::size_t capacity = noise_scratch_.size();
  const std::uint16_t* median = median_.data();
  std::size_t n = 0;
  for (long i = start; i < total && n < capacity; i += step) {
    const int d = static_cast<int>(frame.row(static_cast<int>(y))[x]) - static_cast<int>(median[y * width + x]);
    samples[n++] = static_cast<std::uint16_t>(std::min(std::abs(d), 65535));
    y += step_y;
    x += step_x;
    if (x >= width) {
      x -= width;
      ++y;
    }
  }
  if (n == 0) return;
  // The k-th smallest (k = n / 2, what nth_element would put there) by a two-pass radix
  // histogram: high byte, then the low byte within the chosen high byte. Nearly every
  // difference has the high byte 0, so a single histogram would add to one counter 4000 times
  // in a row, each increment waiting for the last (store-to-load forwarding, ~5 cycles); four
  // histograms, taken in turn and summed, break that chain.
  constexpr int kLanes = 4;
  const std::size_t k = n / 2;
  std::array<std::array<std::uint32_t, 256>, kLanes> lanes{};
  for (std::size_t i = 0; i < n; ++i) ++lanes[i % kLanes][samples[i] >> 8];
  std::array<std::uint32_t, 256> count{};
  for (const auto& lane : lanes)
    for (int b = 0; b < 256; ++b) count[b] += lane[b];
  std::size_t below = 0;
  unsigned hi = 0;
  while (below + count[hi] <= k) below += count[hi++];
  for (auto& lane : lanes) lane.fill(0);
  for (std::size_t i = 0; i < n; ++i)  // branch-free: the test would be mispredicted where hi is rare
    lanes[i % kLanes][samples[i] & 0xFF] += static_cast<std::uint32_t>((samples[i] >> 8) == hi);
  count.fill(0);
  for (const auto& lane : lanes)
    for (int b = 0; b < 256; ++b) count[b] += lane[b];
  unsigned lo = 0;
  while (below + count[lo] <= k) below += count[lo++];
  const unsigned mad = (hi << 8) | lo;
  // Integer data: a MAD of 0 means sigma below half a grey level.
  noise_sigma_ = std::max(1.4826 * static_cast<double>(mad), 0.5);
}

bool MedianBackground::update(const ImageView16& frame, bool owns_frame) noexcept {
  if (frame.width != width_ || frame.height != height_ || frame.pixels == nullptr) return false;
  if (shared_ != nullptr) return updateShared(frame, owns_frame);
  ++frames_since_sample_;
  if (frames_since_sample_ == 0 || frames_since_sample_ >= interval_) {
    frames_since_sample_ = 0;
    const bool warm_up = takeSample(frame, history_.data(), next_plane_);
    if (warm_up) {
      ++samples_;
      recomputeRows(row_begin_, row_end_);  // the median of the samples so far, at once
    }
    beginCycle(warm_up);
  }
  const auto [from, to] = nextScheduledRows();
  recomputeRows(from, to);
  return true;
}

bool MedianBackground::takeSample(const ImageView16& frame, std::uint16_t* history, int& next_plane) noexcept {
  if (samples_ > 0) estimateNoise(frame);
  const auto plane = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  std::uint16_t* dst = history + plane * static_cast<std::size_t>(next_plane);
  for (int y = row_begin_; y < row_end_; ++y)
    std::memcpy(dst + static_cast<std::size_t>(y) * width_, frame.row(y), sizeof(std::uint16_t) * width_);
  next_plane = (next_plane + 1) % capacity_;
  return samples_ < capacity_;
}

void MedianBackground::beginCycle(bool warm_up) noexcept {
  next_row_ = warm_up ? row_end_ : row_begin_;  // a new cycle is spread evenly over the interval
  cycle_step_ = warm_up ? interval_ : 0;
}

// The serial update() above, step for step, with the recompute replaced by copies from the
// cycle's shared image (SharedMedianCycles).
bool MedianBackground::updateShared(const ImageView16& frame, bool owns_frame) noexcept {
  SharedMedianCycles& s = *shared_;
  const int frames_since = frames_since_sample_ + 1;
  if (frames_since == 0 || frames_since >= interval_) {
    const std::int64_t c = cycle_ + 1;
    SharedMedianCycles::Cycle& cycle = s.cycles_[static_cast<std::size_t>(c % SharedMedianCycles::kImages)];
    std::uint16_t* image = s.images_[static_cast<std::size_t>(c % SharedMedianCycles::kImages)].data();
    if (owns_frame) {
      const bool free = s.waitUntil([&] {
        if (s.published_.load() < c - 1) return false;
        for (int k = 0; k < s.copies_; ++k)
          if (k != copy_ && s.copy_cycles_[static_cast<std::size_t>(k)].load() < c - SharedMedianCycles::kImages + 1)
            return false;
        return true;
      });
      if (!free) return false;
      // The noise against this copy's image, which holds the previous cycle's median in full.
      cycle.full = takeSample(frame, s.history_.data(), s.next_plane_);
      cycle.samples = cycle.full ? samples_ + 1 : capacity_;
      cycle.noise_sigma = noise_sigma_;
      recomputeRows(s.history_.data(), cycle.samples, image, row_begin_, row_end_);
      s.published_.store(c);
      s.announce();
    } else {
      if (!s.waitUntil([&] { return s.published_.load() >= c; })) return false;
      noise_sigma_ = cycle.noise_sigma;
    }
    frames_since_sample_ = 0;
    samples_ = cycle.samples;
    cycle_ = c;
    cycle_image_ = image;
    const bool full = cycle.full;
    s.copy_cycles_[static_cast<std::size_t>(copy_)].store(c);
    s.announce();
    if (full) copyRows(image, row_begin_, row_end_);  // warm-up: the median of the samples so far
    beginCycle(full);
  } else {
    frames_since_sample_ = frames_since;
  }
  const auto [from, to] = nextScheduledRows();
  copyRows(cycle_image_, from, to);
  return true;
}

SharedMedianCycles::SharedMedianCycles(const BackgroundConfig& config, int width_px, int height_px, int copies)
    : config_(config), width_(width_px), height_(height_px), copies_(copies) {
  checkBackground(config, width_px, height_px);
  if (copies < 1) throw std::invalid_argument("SharedMedianCycles: copies = " + std::to_string(copies) + ": must be >= 1");
  const auto plane = static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  history_.assign(plane * static_cast<std::size_t>(config.history_frames), 0);
  for (auto& image : images_) image.assign(plane, 0);
  copy_cycles_ = std::make_unique<std::atomic<std::int64_t>[]>(static_cast<std::size_t>(copies));
  for (int k = 0; k < copies; ++k) copy_cycles_[static_cast<std::size_t>(k)].store(-1);
}

void SharedMedianCycles::abandon() noexcept {
  abandoned_.store(true);
  announce();
}

void SharedMedianCycles::announce() noexcept {
  { std::lock_guard lock(mutex_); }  // a waiter is either before its check or asleep
  changed_.notify_all();
}

template <class Ready>
bool SharedMedianCycles::waitUntil(Ready ready) noexcept {
  if (ready()) return true;
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return abandoned_.load() || ready(); });
  return !abandoned_.load();
}

void MedianBackground::setRowRange(int row_begin, int row_end) noexcept {
  row_begin_ = std::clamp(row_begin, 0, height_);
  row_end_ = std::clamp(row_end, row_begin_, height_);
  next_row_ = row_end_;
}

void MedianBackground::setImage(const ImageView16& background) noexcept {
  if (background.width != width_ || background.height != height_ || shared_ != nullptr) return;
  const auto plane = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  for (int s = 0; s < capacity_; ++s)
    for (int y = 0; y < height_; ++y)
      std::memcpy(history_.data() + plane * s + static_cast<std::size_t>(y) * width_, background.row(y),
                  sizeof(std::uint16_t) * width_);
  samples_ = capacity_;
  next_plane_ = 0;
  frames_since_sample_ = 0;
  recomputeRows(0, height_);
  next_row_ = height_;
}

std::vector<std::uint16_t> stackMedian(const std::vector<ImageView16>& stack) {
  if (stack.empty()) throw std::invalid_argument("stackMedian: the stack is empty");
  const int w = stack.front().width;
  const int h = stack.front().height;
  for (std::size_t i = 0; i < stack.size(); ++i) {
    if (stack[i].width != w || stack[i].height != h || stack[i].pixels == nullptr)
      throw std::invalid_argument("stackMedian: image " + std::to_string(i) + " is " +
                                  std::to_string(stack[i].width) + "x" + std::to_string(stack[i].height) +
                                  ", the first is " + std::to_string(w) + "x" + std::to_string(h));
  }
  std::vector<std::uint16_t> out(static_cast<std::size_t>(w) * h);
  std::vector<std::uint16_t> values(stack.size());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (std::size_t i = 0; i < stack.size(); ++i) values[i] = stack[i].row(y)[x];
      auto mid = values.begin() + static_cast<long>(values.size() / 2);
      std::nth_element(values.begin(), mid, values.end());
      out[static_cast<std::size_t>(y) * w + x] = *mid;
    }
  }
  return out;
}

}  // namespace parachute::pipeline
