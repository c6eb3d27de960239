// SPDX-License-Identifier: GPL-3.0-or-later
// parachute-bench-segment: the analysis thread's stages alone, single-threaded, on the standard
// workload's frames (a profiling and regression tool for issue 4, not a figure of the issue).
//
//   parachute-bench-segment [--frames N] [--block-frames B] [--save-frames F | --load-frames F]
//                           [--dump FILE] [--repeat R]
//
// Runs MedianBackground -> (geometry once) -> Segmenter -> Tracker exactly as the pipeline's
// analysis thread does, on frames rendered once (or loaded from a raw file written by
// --save-frames, so that callgrind need not render). --dump writes every object of every frame
// (status, box, all shape descriptors as hexadecimal floats, the final runs) and the tracker's
// finished tracks: two dumps are identical exactly when the segmentation is bit-identical.
// Prints wall time per frame of each stage (one thread; on a shared machine only a rough
// guide: use callgrind for instruction counts).

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "parachute/bench/Workload.hpp"
#include "parachute/pipeline/ChannelGeometry.hpp"
#include "parachute/pipeline/MedianBackground.hpp"
#include "parachute/pipeline/PipelineConfig.hpp"
#include "parachute/pipeline/Segmenter.hpp"
#include "parachute/pipeline/Tracker.hpp"
#include "parachute/surface/AnalyticSurface.hpp"

namespace {

using namespace parachute;
using Clock = std::chrono::steady_clock;

struct DumpSink final : pipeline::TrackSink {
  std::FILE* out = nullptr;
  std::int64_t ended = 0;
  void trackEnded(const pipeline::FinishedTrack& t) noexcept override {
    ++ended;
    if (out == nullptr) return;
    std::fprintf(out, "track %lld %llu %llu %d %d %lld\n", static_cast<long long>(t.track_id),
                 static_cast<unsigned long long>(t.first_frame), static_cast<unsigned long long>(t.last_frame),
                 t.frames_seen, static_cast<int>(t.end), static_cast<long long>(t.steady ? t.steady->n : -1));
  }
};

std::shared_ptr<bench::FrameBlock> loadFrames(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("--load-frames " + path + ": cannot open");
  auto b = std::make_shared<bench::FrameBlock>();
  std::int64_t hdr[3];
  double fps = 0;
  f.read(reinterpret_cast<char*>(hdr), sizeof hdr);
  f.read(reinterpret_cast<char*>(&fps), sizeof fps);
  b->width = static_cast<int>(hdr[0]);
  b->height = static_cast<int>(hdr[1]);
  b->count = hdr[2];
  b->frame_rate_hz = fps;
  b->pixels.resize(static_cast<std::size_t>(b->count) * b->frameBytes() / 2);
  f.read(reinterpret_cast<char*>(b->pixels.data()), static_cast<std::streamsize>(b->pixels.size() * 2));
  if (!f) throw std::runtime_error("--load-frames " + path + ": truncated");
  return b;
}

void saveFrames(const std::string& path, const bench::FrameBlock& b) {
  std::ofstream f(path, std::ios::binary);
  const std::int64_t hdr[3] = {b.width, b.height, b.count};
  f.write(reinterpret_cast<const char*>(hdr), sizeof hdr);
  f.write(reinterpret_cast<const char*>(&b.frame_rate_hz), sizeof b.frame_rate_hz);
  f.write(reinterpret_cast<const char*>(b.pixels.data()), static_cast<std::streamsize>(b.pixels.size() * 2));
  if (!f) throw std::runtime_error("--save-frames " + path + ": write failed");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"parachute-bench-segment: the analysis stages alone, one thread (profiling, regression dumps)"};
  std::int64_t frames = 4000;
  std::int64_t block_frames = 2000;
  int repeat = 1;
  std::string save, load, dump;
  app.add_option("--frames", frames, "frames analysed (the block is replayed cyclically)");
  app.add_option("--block-frames", block_frames, "distinct frames rendered");
  app.add_option("--save-frames", save, "write the rendered block to this raw file");
  app.add_option("--load-frames", load, "read the block from a file written by --save-frames");
  app.add_option("--dump", dump, "write every object and finished track to this text file");
  app.add_option("--repeat", repeat, "repeat the whole run (timing only; the dump is written once)");
  CLI11_PARSE(app, argc, argv);
  try {
    std::shared_ptr<const bench::FrameBlock> block;
    if (!load.empty()) {
      block = loadFrames(load);
    } else {
      bench::Workload w;
      w.block_frames = block_frames;
      const auto surface = surface::makeAnalyticSurface();
      block = bench::renderWorkload(w, surface).block;
    }
    if (!save.empty()) saveFrames(save, *block);
    std::FILE* out = dump.empty() ? nullptr : std::fopen(dump.c_str(), "w");
    for (int rep = 0; rep < repeat; ++rep) {
      pipeline::PipelineConfig cfg;
      const int w = block->width, h = block->height;
      pipeline::MedianBackground background(cfg.background, w, h);
      pipeline::Segmenter segmenter(cfg.segmentation, cfg.geometry.pixel_size_um, cfg.geometry.channel_size_um, w, h);
      pipeline::Tracker tracker(cfg.tracking, cfg.measurement, pipeline::ChannelGeometry{}, cfg.segmentation.max_objects);
      DumpSink sink;
      sink.out = rep == 0 ? out : nullptr;
      bool geometry = false;
      double t_bg = 0, t_seg = 0, t_track = 0;
      std::int64_t objects = 0, segmented = 0;
      for (std::int64_t k = 0; k < frames; ++k) {
        const pipeline::ImageView16 frame{block->frame(k), w, h, w};
        const auto t0 = Clock::now();
        background.update(frame);
        const auto t1 = Clock::now();
        t_bg += std::chrono::duration<double>(t1 - t0).count();
        if (!background.ready()) continue;
        if (!geometry) {
          std::vector<std::string> warnings;
          const auto g = pipeline::detectChannelGeometry(background.image(), cfg.geometry, cfg.measurement.steady_x_um, warnings);
          const auto [y0, y1] = pipeline::segmentationBand(g, cfg.segmentation.band_margin_px);
          segmenter.setBand(y0, y1);
          background.setRowRange(y0, y1);
          tracker.setGeometry(g);
          geometry = true;
        }
        const auto t2 = Clock::now();
        const auto objs = segmenter.segment(frame, background.image(), segmenter.thresholdFor(background.noiseSigma()));
        const auto t3 = Clock::now();
        camera::FrameInfo info;
        info.frame_id = static_cast<std::uint64_t>(k);
        info.timestamp_ns = static_cast<std::int64_t>(static_cast<double>(k) * 1e9 / block->frame_rate_hz);
        info.width = w;
        info.height = h;
        tracker.update(info, objs, w, sink);
        const auto t4 = Clock::now();
        t_seg += std::chrono::duration<double>(t3 - t2).count();
        t_track += std::chrono::duration<double>(t4 - t3).count();
        ++segmented;
        objects += static_cast<std::int64_t>(objs.size());
        if (sink.out != nullptr) {
          std::fprintf(out, "frame %lld n %zu sigma %a\n", static_cast<long long>(k), objs.size(), background.noiseSigma());
          const auto runs = segmenter.runs();
          for (const auto& o : objs) {
            const auto& s = o.shape;
            std::fprintf(out, " obj %d box %d %d %d %d A %a c %a %a mu %a %a %a ab %a %a o %a ta %a eps %a runs", static_cast<int>(o.status),
                         o.bbox_x0, o.bbox_y0, o.bbox_x1, o.bbox_y1, s.area_px2, s.centroid_x_px, s.centroid_y_px,
                         s.mu20_px2, s.mu11_px2, s.mu02_px2, s.semi_major_px, s.semi_minor_px, s.orientation_rad,
                         s.taylor_deformation, o.confinement);
            for (std::uint32_t r = o.run_begin; r < o.run_begin + o.run_count; ++r)
              std::fprintf(out, " %d:%d-%d", runs[r].y, runs[r].x_begin, runs[r].x_end);
            std::fprintf(out, "\n");
          }
        }
      }
      tracker.finishAll(sink);
      if (sink.out != nullptr) std::fclose(sink.out);
      const auto& c = segmenter.counters();
      std::printf("frames %lld (segmented %lld), objects/frame %.2f, accepted %lld, edge %lld, small %lld, large %lld, tracks %lld\n",
                  static_cast<long long>(frames), static_cast<long long>(segmented),
                  segmented ? static_cast<double>(objects) / static_cast<double>(segmented) : 0.0,
                  static_cast<long long>(c.accepted), static_cast<long long>(c.rejected_edge),
                  static_cast<long long>(c.rejected_small), static_cast<long long>(c.rejected_large),
                  static_cast<long long>(sink.ended));
      std::printf("us/frame: background %.2f, segmentation %.2f, tracking %.2f, total %.2f\n",
                  1e6 * t_bg / static_cast<double>(frames), 1e6 * t_seg / static_cast<double>(std::max<std::int64_t>(1, segmented)),
                  1e6 * t_track / static_cast<double>(std::max<std::int64_t>(1, segmented)),
                  1e6 * (t_bg + t_seg + t_track) / static_cast<double>(frames));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parachute-bench-segment: %s\n", e.what());
    return 2;
  }
  return 0;
}
