// SPDX-License-Identifier: GPL-3.0-or-later
// The optimised Segmenter (bit-packed threshold, word-wise runs, one-word clean-up, integer
// moments; issue 4) against a straightforward implementation of the same definition, pixel by
// pixel on a byte image: the masks must be identical and the moments equal.
#include "parachute/pipeline/Segmenter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <random>
#include <span>
#include <vector>

#include "TestScenes.hpp"
#include "detail/SmallSelect.hpp"
#include "detail/ThresholdBits.hpp"

namespace parachute::pipeline {
namespace {

using test::view;

struct RefObject {
  ObjectStatus status = ObjectStatus::accepted;
  std::vector<PixelRun> runs;  // final mask, rows ascending, left to right
  surface::ShapeDescriptors shape;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

int differenceOf(const ImageView16& f, const ImageView16& b, int x, int y, Polarity p) {
  const int fv = f.row(y)[x], bv = b.row(y)[x];
  switch (p) {
    case Polarity::dark: return bv - fv;
    case Polarity::bright: return fv - bv;
    case Polarity::both: return std::abs(fv - bv);
  }
  return 0;
}

// A box image of 0/1 bytes with helpers; everything outside reads as 0.
struct Box {
  int w = 0, h = 0;
  std::vector<std::uint8_t> px;
  std::uint8_t at(int x, int y) const { return x < 0 || y < 0 || x >= w || y >= h ? 0 : px[static_cast<std::size_t>(y) * w + x]; }
  std::uint8_t& ref(int x, int y) { return px[static_cast<std::size_t>(y) * w + x]; }
  void morph(bool erode) {  // 3x3 square
    Box out = *this;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        bool all = true, any = false;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            all = all && at(x + dx, y + dy);
            any = any || at(x + dx, y + dy);
          }
        out.ref(x, y) = erode ? all : any;
      }
    *this = out;
  }
  void fillHoles() {  // background not 4-connected to the border becomes object
    std::vector<std::uint8_t> outside(px.size(), 0);
    std::deque<std::pair<int, int>> todo;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if ((x == 0 || y == 0 || x == w - 1 || y == h - 1) && !at(x, y)) {
          outside[static_cast<std::size_t>(y) * w + x] = 1;
          todo.emplace_back(x, y);
        }
    while (!todo.empty()) {
      const auto [x, y] = todo.front();
      todo.pop_front();
      const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
      for (int k = 0; k < 4; ++k) {
        if (nx[k] < 0 || ny[k] < 0 || nx[k] >= w || ny[k] >= h || at(nx[k], ny[k])) continue;
        auto& o = outside[static_cast<std::size_t>(ny[k]) * w + nx[k]];
        if (!o) {
          o = 1;
          todo.emplace_back(nx[k], ny[k]);
        }
      }
    }
    for (std::size_t i = 0; i < px.size(); ++i) px[i] = outside[i] ? 0 : 1;
  }
};

// The Segmenter's definition, written the plain way.
std::vector<RefObject> referenceSegment(const ImageView16& frame, const ImageView16& bg, double threshold_grey,
                                        const SegmentationConfig& c, double pixel_size_um, int band0, int band1) {
  const int w = frame.width, h = frame.height;
  const int t = static_cast<int>(std::floor(threshold_grey));
  const int y0 = std::clamp(band0, 0, h), y1 = std::clamp(band1, y0, h);
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(w) * h, 0);
  for (int y = y0; y < y1; ++y)
    for (int x = 0; x < w; ++x) mask[static_cast<std::size_t>(y) * w + x] = std::max(0, differenceOf(frame, bg, x, y, c.polarity)) > t;
  // 8-connected components by flood fill, numbered in raster order of their first pixel.
  std::vector<int> label(mask.size(), -1);
  std::vector<RefObject> out;
  const double pixel_area = pixel_size_um * pixel_size_um;
  int components = 0;
  for (int sy = y0; sy < y1; ++sy)
    for (int sx = 0; sx < w; ++sx) {
      if (!mask[static_cast<std::size_t>(sy) * w + sx] || label[static_cast<std::size_t>(sy) * w + sx] >= 0) continue;
      const int id = components++;
      std::vector<std::pair<int, int>> pixels;
      std::deque<std::pair<int, int>> todo{{sx, sy}};
      label[static_cast<std::size_t>(sy) * w + sx] = id;
      while (!todo.empty()) {
        const auto [x, y] = todo.front();
        todo.pop_front();
        pixels.emplace_back(x, y);
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = x + dx, ny = y + dy;
            if (nx < 0 || ny < y0 || nx >= w || ny >= y1) continue;
            const std::size_t i = static_cast<std::size_t>(ny) * w + nx;
            if (mask[i] && label[i] < 0) {
              label[i] = id;
              todo.emplace_back(nx, ny);
            }
          }
      }
      if (pixels.size() < 3) continue;  // noise
      if (static_cast<int>(out.size()) >= c.max_objects) continue;
      // Runs of the component, rows ascending, left to right.
      std::sort(pixels.begin(), pixels.end(), [](auto a, auto b) { return a.second != b.second ? a.second < b.second : a.first < b.first; });
      std::vector<PixelRun> runs;
      for (const auto& [x, y] : pixels) {
        if (!runs.empty() && runs.back().y == y && runs.back().x_end == x) ++runs.back().x_end;
        else runs.push_back(PixelRun{y, x, x + 1});
      }
      RefObject o;
      o.x0 = w, o.y0 = h, o.x1 = 0, o.y1 = 0;
      bool multi = false;
      for (std::size_t k = 0; k < runs.size(); ++k) {
        o.x0 = std::min(o.x0, runs[k].x_begin);
        o.x1 = std::max(o.x1, runs[k].x_end);
        o.y0 = std::min(o.y0, runs[k].y);
        o.y1 = std::max(o.y1, runs[k].y + 1);
        if (k > 0 && runs[k - 1].y == runs[k].y) multi = true;
      }
      // Edge at edge_fraction of the median difference over every stride-th pixel (<= 64).
      if (c.edge_fraction > 0.0) {
        const std::size_t stride = std::max<std::size_t>(1, pixels.size() / 49);
        std::vector<int> samples;
        for (std::size_t i = 0; i < pixels.size() && samples.size() < 64; i += stride)
          samples.push_back(differenceOf(frame, bg, pixels[i].first, pixels[i].second, c.polarity));
        std::sort(samples.begin(), samples.end());
        const int level = std::max(t, static_cast<int>(c.edge_fraction * samples[samples.size() / 2]));
        if (level > t && level <= 65535) {
          std::vector<PixelRun> refined;
          for (PixelRun r : runs) {
            while (r.x_begin < r.x_end && differenceOf(frame, bg, r.x_begin, r.y, c.polarity) <= level) ++r.x_begin;
            while (r.x_end > r.x_begin && differenceOf(frame, bg, r.x_end - 1, r.y, c.polarity) <= level) --r.x_end;
            if (r.x_end > r.x_begin) refined.push_back(r);
          }
          runs = refined;
        }
      }
      // Clean-up on the padded box.
      const int pad = std::max(c.opening_radius_px, c.closing_radius_px) + 1;
      Box box;
      box.w = o.x1 - o.x0 + 2 * pad;
      box.h = o.y1 - o.y0 + 2 * pad;
      box.px.assign(static_cast<std::size_t>(box.w) * box.h, 0);
      for (const auto& r : runs)
        for (int x = r.x_begin; x < r.x_end; ++x) box.ref(x - o.x0 + pad, r.y - o.y0 + pad) = 1;
      for (int k = 0; k < c.closing_radius_px; ++k) box.morph(false);
      for (int k = 0; k < c.closing_radius_px; ++k) box.morph(true);
      if (c.fill_holes && (multi || c.closing_radius_px > 0)) box.fillHoles();
      for (int k = 0; k < c.opening_radius_px; ++k) box.morph(true);
      for (int k = 0; k < c.opening_radius_px; ++k) box.morph(false);
      surface::RawMoments m;
      for (int y = 0; y < box.h; ++y)
        for (int x = 0; x < box.w; ++x)
          if (box.at(x, y)) {
            const int fx = x + o.x0 - pad, fy = y + o.y0 - pad;
            m.addPixel(fx, fy);
            if (!o.runs.empty() && o.runs.back().y == fy && o.runs.back().x_end == fx) ++o.runs.back().x_end;
            else o.runs.push_back(PixelRun{fy, fx, fx + 1});
          }
      if (m.m00 <= 0.0) continue;  // opened away
      o.shape = surface::describe(m);
      const bool edge = o.x0 <= 0 || o.x1 >= w || o.y0 <= y0 || o.y1 >= y1;
      o.status = edge ? ObjectStatus::touches_edge
                      : o.shape.area_px2 < c.min_area_um2 / pixel_area ? ObjectStatus::too_small
                      : o.shape.area_px2 > c.max_area_um2 / pixel_area ? ObjectStatus::too_large
                                                                       : ObjectStatus::accepted;
      out.push_back(std::move(o));
    }
  return out;
}

// Frames with what makes the fast paths branch: cells of many sizes and angles, cells with a
// pale centre (holes), touching pairs, specks, cells cut by the band, a box wider than 64 px,
// noise.
cv::Mat drawScene(int w, int h, const cv::Mat& bg, std::mt19937& rng, double noise) {
  cv::Mat f = bg.clone();
  std::uniform_real_distribution<double> ux(0.0, w), uy(0.0, h), ua(3.0, 16.0), uang(-60.0, 60.0), u01(0.0, 1.0);
  const int cells = 6 + static_cast<int>(rng() % 8);
  for (int k = 0; k < cells; ++k) {
    const double a = ua(rng), b = std::max(2.0, a * (0.5 + 0.5 * u01(rng)));
    const double cx = ux(rng), cy = uy(rng);
    test::drawCell(f, cx, cy, a, b, uang(rng));
    if (u01(rng) < 0.4) test::drawCell(f, cx, cy, a * 0.4, b * 0.4, 0.0, test::kChannelGrey);  // a hole
    if (u01(rng) < 0.2) test::drawCell(f, cx + 0.3 * a, cy, a * 0.2, b * 0.6, 0.0, test::kChannelGrey + 2000);
  }
  if (u01(rng) < 0.5) test::drawCell(f, ux(rng), h / 2.0, 45.0, 6.0);  // wider than one word
  std::uniform_int_distribution<int> px(0, w - 1), py(0, h - 1);
  for (int i = 0; i < 30; ++i) f.at<std::uint16_t>(py(rng), px(rng)) = test::kCellGrey;  // specks
  test::addNoise(f, noise, rng);
  return f;
}

void expectSame(const std::vector<RefObject>& ref, std::span<const DetectedObject> got, std::span<const PixelRun> runs,
                int frame) {
  ASSERT_EQ(got.size(), ref.size()) << "frame " << frame;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const DetectedObject& o = got[i];
    const RefObject& r = ref[i];
    EXPECT_EQ(o.status, r.status) << "frame " << frame << " object " << i;
    EXPECT_EQ(o.bbox_x0, r.x0);
    EXPECT_EQ(o.bbox_y0, r.y0);
    EXPECT_EQ(o.bbox_x1, r.x1);
    EXPECT_EQ(o.bbox_y1, r.y1);
    ASSERT_EQ(o.run_count, r.runs.size()) << "frame " << frame << " object " << i;
    for (std::size_t k = 0; k < r.runs.size(); ++k) {
      const PixelRun& a = runs[o.run_begin + k];
      EXPECT_EQ(a.y, r.runs[k].y);
      EXPECT_EQ(a.x_begin, r.runs[k].x_begin);
      EXPECT_EQ(a.x_end, r.runs[k].x_end) << "frame " << frame << " object " << i << " run " << k;
    }
    // Exact sums (half-integer pixel centres): the same doubles, not just close ones.
    EXPECT_EQ(o.shape.area_px2, r.shape.area_px2);
    EXPECT_EQ(o.shape.centroid_x_px, r.shape.centroid_x_px);
    EXPECT_EQ(o.shape.centroid_y_px, r.shape.centroid_y_px);
    EXPECT_EQ(o.shape.mu20_px2, r.shape.mu20_px2);
    EXPECT_EQ(o.shape.mu11_px2, r.shape.mu11_px2);
    EXPECT_EQ(o.shape.mu02_px2, r.shape.mu02_px2);
    EXPECT_EQ(o.shape.taylor_deformation, r.shape.taylor_deformation);
  }
}

// Returns the number of objects compared.
int runComparison(SegmentationConfig c, int frames, std::uint32_t seed, int w = 700, int h = 48) {
  std::mt19937 rng(seed);
  const cv::Mat bg = test::channelBackground(w, h, 10, 38, 0);
  Segmenter seg(c, 0.325, 7.0, w, h);
  seg.setBand(7, 41);
  int compared = 0;
  for (int k = 0; k < frames; ++k) {
    const cv::Mat f = drawScene(w, h, bg, rng, 150.0);
    const double threshold = 900.0 + 37.0 * k;
    const auto objects = seg.segment(view(f), view(bg), threshold);
    const auto ref = referenceSegment(view(f), view(bg), threshold, c, 0.325, 7, 41);
    expectSame(ref, objects, seg.runs(), k);
    compared += static_cast<int>(ref.size());
  }
  return compared;
}

TEST(SegmenterReference, MasksAndMomentsEqualAPlainPixelByPixelImplementation) {
  const int objects = runComparison(SegmentationConfig{}, 40, 11);
  EXPECT_GT(objects, 5 * 40);  // the scenes really have objects
}

TEST(SegmenterReference, AlsoWithClosingWithoutEdgeRefinementAndForEachPolarity) {
  SegmentationConfig c;
  c.closing_radius_px = 2;
  c.opening_radius_px = 2;
  EXPECT_GT(runComparison(c, 15, 12), 15);
  c = SegmentationConfig{};
  c.edge_fraction = 0.0;
  c.opening_radius_px = 0;
  runComparison(c, 15, 13);
  c = SegmentationConfig{};
  c.fill_holes = false;
  runComparison(c, 10, 14);
  c = SegmentationConfig{};
  c.polarity = Polarity::both;
  runComparison(c, 10, 15);
  c.polarity = Polarity::bright;  // nothing is brighter here but noise and the pale spots
  std::mt19937 rng(16);
  const cv::Mat bg = test::channelBackground(640, 48, 10, 38, 0);
  Segmenter seg(c, 0.325, 7.0, 640, 48);
  const cv::Mat f = drawScene(640, 48, bg, rng, 150.0);
  expectSame(referenceSegment(view(f), view(bg), 900.0, c, 0.325, 0, 48), seg.segment(view(f), view(bg), 900.0), seg.runs(), 0);
}

TEST(SegmenterReference, RowWidthsThatAreNotAMultipleOf64) {
  for (int w : {61, 64, 127, 130, 333}) runComparison(SegmentationConfig{}, 3, 20 + static_cast<std::uint32_t>(w), w, 40);
}

// A random 0/1 mask as a frame (dark object pixels on a flat background): rows of every kind the
// labelling branches on: scattered pixels (diagonal contacts), runs that start or end on both
// sides of a 64-px word boundary or at the row's ends, full rows, empty rows.
cv::Mat drawMask(int w, int h, std::mt19937& rng) {
  cv::Mat f(h, w, CV_16U, cv::Scalar(test::kChannelGrey));
  std::vector<int> edges{0, 1, 2, w - 2, w - 1, w};
  for (int b = 64; b < w; b += 64)
    for (int d = -2; d <= 2; ++d) edges.push_back(b + d);
  auto put = [&](int y, int x0, int x1) {
    for (int x = std::max(0, x0); x < std::min(w, x1); ++x) f.at<std::uint16_t>(y, x) = test::kCellGrey;
  };
  for (int y = 0; y < h; ++y) {
    switch (rng() % 6) {
      case 0: break;  // empty
      case 1: put(y, 0, w); break;
      case 2: {  // scattered pixels and short runs
        const unsigned p = 2 + rng() % 6;
        for (int x = 0; x < w; ++x)
          if (rng() % 10 < p) put(y, x, x + 1);
        break;
      }
      default: {  // a few runs with their ends at word boundaries and row ends
        const int k = 1 + static_cast<int>(rng() % 5);
        for (int i = 0; i < k; ++i) {
          int a = edges[rng() % edges.size()], b = edges[rng() % edges.size()];
          if (rng() % 3 == 0) b = a + 1 + static_cast<int>(rng() % 3);
          put(y, std::min(a, b), std::max(a, b));
        }
      }
    }
  }
  return f;
}

TEST(SegmenterReference, LabelsRandomMasksLikeAFloodFillAtWordBoundariesAndBandEdges) {
  // No edge placement and no opening: the objects are the labelled components themselves (only
  // those under 3 px left out as noise), their runs the detected runs.
  int compared = 0;
  for (bool fill : {false, true}) {  // filling also checks the rows-with-several-runs flag
    SegmentationConfig c;
    c.edge_fraction = 0.0;
    c.opening_radius_px = 0;
    c.fill_holes = fill;
    c.min_area_um2 = 0.0;
    c.max_area_um2 = 1e9;
    c.max_objects = 1024;
    std::mt19937 rng(fill ? 11 : 7);
    for (int w : {63, 64, 65, 128, 130, 200, 333}) {
      const int h = 24;
      const cv::Mat bg(h, w, CV_16U, cv::Scalar(test::kChannelGrey));
      Segmenter seg(c, 0.325, 7.0, w, h);
      for (auto [b0, b1] : {std::pair{0, h}, std::pair{3, h - 2}, std::pair{5, 6}, std::pair{0, 1}, std::pair{h - 1, h}}) {
        seg.setBand(b0, b1);
        for (int k = 0; k < 12; ++k) {
          const cv::Mat f = drawMask(w, h, rng);
          const auto objects = seg.segment(view(f), view(bg), 100.0);
          const auto ref = referenceSegment(view(f), view(bg), 100.0, c, 0.325, b0, b1);
          ASSERT_NO_FATAL_FAILURE(expectSame(ref, objects, seg.runs(), k)) << "width " << w << " band " << b0 << "-" << b1;
          compared += static_cast<int>(ref.size());
        }
      }
    }
  }
  EXPECT_GT(compared, 3000);
}

TEST(SmallSelect, EveryVersionGivesTheValueOfNthElement) {
  std::mt19937 rng(5);
  const detail::KthSmallestFn avx2 = detail::kthSmallestAvx2();
  std::vector<detail::KthSmallestFn> versions{&detail::kthSmallestPortable, detail::kthSmallestKernel()};
  if (avx2 != nullptr) versions.push_back(avx2);
  std::array<std::uint16_t, detail::kSelectBlock> block{};
  int checked = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int n = 1 + trial % detail::kSelectBlock;
    const int kind = trial % 5;  // wide range, narrow range (ties), extremes, all equal, near 2^15
    for (int i = 0; i < n; ++i) {
      const unsigned v = kind == 0 ? rng() % 65536
                       : kind == 1 ? 1000 + rng() % 8
                       : kind == 2 ? (rng() % 2 ? 65535u : rng() % 2)
                       : kind == 3 ? 777u
                                   : 32766 + rng() % 4;
      block[static_cast<std::size_t>(i)] = static_cast<std::uint16_t>(v);
    }
    std::fill(block.begin() + n, block.end(), std::uint16_t{65535});
    std::vector<std::uint16_t> sorted(block.begin(), block.begin() + n);
    std::sort(sorted.begin(), sorted.end());
    for (int k = 0; k < n; ++k)
      for (const auto f : versions) {
        ASSERT_EQ(f(block.data(), n, k), sorted[static_cast<std::size_t>(k)]) << "n " << n << " k " << k << " kind " << kind;
        ++checked;
      }
  }
  EXPECT_GT(checked, 100000);
#if defined(__x86_64__) && defined(__AVX2__)
  EXPECT_NE(avx2, nullptr);
#endif
}

TEST(ThresholdBits, EveryInstructionSetGivesThePortableBits) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> grey(0, 65535), near(19000, 21000), coin(0, 3);
  std::vector<std::uint16_t> f(400), b(400);
  std::vector<std::uint64_t> want(8), got(8);
  int kernels = 0;
  for (Polarity p : {Polarity::dark, Polarity::bright, Polarity::both}) {
    const auto portable = detail::thresholdBitsKernelFor(p, detail::Isa::portable);
    ASSERT_NE(portable, nullptr);
    for (detail::Isa isa : {detail::Isa::sse2, detail::Isa::avx2, detail::Isa::avx512bw}) {
      const auto kernel = detail::thresholdBitsKernelFor(p, isa);
      if (kernel == nullptr) continue;  // not on this CPU / build
      ++kernels;
      for (int trial = 0; trial < 300; ++trial) {
        const int n = 1 + static_cast<int>(rng() % 400);
        for (int x = 0; x < n; ++x) {  // extremes, near-threshold values, anything
          const int kind = coin(rng);
          f[x] = static_cast<std::uint16_t>(kind == 0 ? grey(rng) : kind == 1 ? (rng() % 2 ? 0 : 65535) : near(rng));
          b[x] = static_cast<std::uint16_t>(kind == 3 ? grey(rng) : near(rng));
        }
        const auto t = static_cast<std::uint16_t>(trial % 7 == 0 ? (trial % 2 ? 0 : 65535) : rng() % 3000);
        std::fill(want.begin(), want.end(), 0xDEADBEEFULL);
        std::fill(got.begin(), got.end(), 0xDEADBEEFULL);
        portable(f.data(), b.data(), want.data(), n, t);
        kernel(f.data(), b.data(), got.data(), n, t);
        const int words = (n + 63) / 64;
        for (int k = 0; k < words; ++k) ASSERT_EQ(got[k], want[k]) << toString(isa) << " n " << n << " word " << k;
        EXPECT_EQ(got[words], 0xDEADBEEFULL) << "wrote past ceil(n / 64) words";
        if (n % 64 != 0) {
          EXPECT_EQ(want[words - 1] >> (n % 64), 0u) << "bits past n";
        }
      }
    }
  }
#if defined(__x86_64__)
  EXPECT_GE(kernels, 3);  // x86-64 always has SSE2
#endif
}

}  // namespace
}  // namespace parachute::pipeline
