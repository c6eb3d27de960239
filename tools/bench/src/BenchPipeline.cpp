// SPDX-License-Identifier: GPL-3.0-or-later
// parachute-bench-pipeline: throughput and latency of the full daemon pipeline (issue 4).
//
//   parachute-bench-pipeline [--frames N] [--json FILE] ...     standard workload, the figures
//   parachute-bench-pipeline --paced-live 10000 --seconds 60     no-drop check at a live rate
//   parachute-bench-pipeline --sweep                             scaling table
//
// Frames are rendered into memory first (not timed). Exit status: 0 done (and, for
// --paced-live, no frame lost); 1 --paced-live lost frames or a sink lost results; 2 set-up
// error (one line on stderr).

#include <sys/utsname.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "parachute/bench/MemoryCamera.hpp"
#include "parachute/bench/PipelineRun.hpp"
#include "parachute/bench/ReferencePipeline.hpp"
#include "parachute/bench/Workload.hpp"
#include "parachute/surface/AnalyticSurface.hpp"

namespace {

using namespace parachute;
using nlohmann::json;

std::string cpuModel() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) {
      const auto c = line.find(':');
      return c == std::string::npos ? line : line.substr(c + 2);
    }
  return "unknown";
}

std::string loadAverage() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

json machineJson() {
  return {{"cpu", cpuModel()}, {"cpus_online", std::thread::hardware_concurrency()}, {"load_average", loadAverage()}};
}

json runJson(const bench::PipelineRunResult& r) {
  return {{"frames_processed", r.status.frames_processed},
          {"frames_in", r.status.frames_in},
          {"frames_dropped", r.status.frames_dropped},
          {"frames_corrupt", r.status.frames_corrupt},
          {"frames_in_flight", r.status.frames_in_flight},
          {"camera_copies_frames", r.copy_frames},
          {"frames_lent", r.frames_lent},
          {"frames_returned", r.frames_returned},
          {"camera_overruns", r.camera_overruns},
          {"camera_max_late_us", r.camera_max_late_us},
          {"wall_s", r.wall_s},
          {"frames_per_s", r.framesPerS()},
          {"cells", r.cells},
          {"cells_per_s", r.wall_s > 0 ? static_cast<double>(r.cells) / r.wall_s : 0.0},
          {"cpu_s", r.cpu_s},
          {"cpu_us_per_frame", r.cpuUsPerFrame()},
          {"cpu_acquire_us_per_frame", r.cpu_acquire_us_per_frame},
          {"cpu_pixels_us_per_frame", r.cpu_pixels_us_per_frame},
          {"cpu_analysis_us_per_frame", r.cpu_analysis_us_per_frame},
          {"cpu_frame_worker_0_us_per_frame", r.cpu_worker0_us_per_frame},
          {"cpu_frame_worker_1_us_per_frame", r.cpu_worker1_us_per_frame},
          {"cpu_sinks_us_per_frame", r.cpu_sinks_us_per_frame},
          {"latency_samples", r.latency_samples},
          {"latency_p50_us", r.latency_p50_us},
          {"latency_p99_us", r.latency_p99_us},
          {"latency_max_us", r.latency_max_us},
          {"rss_after_warmup_mb", r.rss_warm_mb},
          {"rss_max_after_warmup_mb", r.rss_max_after_warm_mb},
          {"rss_end_mb", r.rss_end_mb},
          {"rss_trace_mb", r.rss_trace_mb},
          {"peak_rss_mb", r.peak_rss_mb},
          {"sink_losses", r.sink_losses},
          {"sink_cell_losses", r.sink_cell_losses},
          {"sink_trajectory_losses", r.sink_trajectory_losses},
          {"sink_failures", r.sink_failures}};
}

void printRun(const char* title, const bench::PipelineRunResult& r) {
  const auto& s = r.status;
  std::printf("%s\n", title);
  std::printf("  frames          %lld processed, %lld dropped, %lld corrupt, %lld in flight (in: %lld)\n",
              static_cast<long long>(s.frames_processed), static_cast<long long>(s.frames_dropped),
              static_cast<long long>(s.frames_corrupt), static_cast<long long>(s.frames_in_flight),
              static_cast<long long>(s.frames_in));
  if (r.copy_frames)
    std::printf("  camera          copies every frame into a ring slot\n");
  else
    std::printf("  camera          zero-copy: %llu frames lent to the ring, %llu given back\n",
                static_cast<unsigned long long>(r.frames_lent), static_cast<unsigned long long>(r.frames_returned));
  std::printf("  throughput      %.0f frames/s, %.0f cells/s (%lld cells in %.2f s)\n", r.framesPerS(),
              r.wall_s > 0 ? static_cast<double>(r.cells) / r.wall_s : 0.0, static_cast<long long>(r.cells), r.wall_s);
  std::printf("  CPU             %.1f us per processed frame (all threads, getrusage)\n", r.cpuUsPerFrame());
  if (r.cpu_worker0_us_per_frame > 0 || r.cpu_worker1_us_per_frame > 0) {
    std::printf("  CPU by thread   acquisition %.1f, frame workers %.1f + %.1f, sinks %.1f us per frame\n",
                r.cpu_acquire_us_per_frame, r.cpu_worker0_us_per_frame, r.cpu_worker1_us_per_frame,
                r.cpu_sinks_us_per_frame);
  } else {
    std::printf("  CPU by thread   acquisition %.1f, pixels %.1f, analysis %.1f, sinks %.1f us per frame\n",
                r.cpu_acquire_us_per_frame, r.cpu_pixels_us_per_frame, r.cpu_analysis_us_per_frame,
                r.cpu_sinks_us_per_frame);
  }
  std::printf("  latency         p50 %.0f us, p99 %.0f us, max %.0f us (%lld cells)\n", r.latency_p50_us,
              r.latency_p99_us, r.latency_max_us, static_cast<long long>(r.latency_samples));
  std::printf("  memory          RSS %.1f MB after warm-up, %.1f MB max after, %.1f MB at the end; peak %.1f MB\n",
              r.rss_warm_mb, r.rss_max_after_warm_mb, r.rss_end_mb, r.peak_rss_mb);
  if (!r.rss_trace_mb.empty()) {
    std::printf("  RSS trend       ");
    for (std::size_t k = 0; k < r.rss_trace_mb.size(); ++k)
      std::printf("%s%d %%: %.1f MB", k ? ", " : "", static_cast<int>(20 * (k + 1)), r.rss_trace_mb[k]);
    std::printf("\n");
  }
  if (r.camera_overruns > 0 || r.camera_max_late_us > 0)
    std::printf("  camera          %llu frames overrun in the camera queue, latest delivery %.0f us late\n",
                static_cast<unsigned long long>(r.camera_overruns), r.camera_max_late_us);
  if (r.sink_losses > 0)
    std::printf("  sinks           %llu events lost (%llu cell results, %llu trajectory points; summed over the sinks)\n",
                static_cast<unsigned long long>(r.sink_losses), static_cast<unsigned long long>(r.sink_cell_losses),
                static_cast<unsigned long long>(r.sink_trajectory_losses));
  for (const auto& f : r.sink_failures) std::printf("  sink failed     %s\n", f.c_str());
  for (const auto& w : r.warnings)
    if (w.rfind("thread ", 0) == 0) std::printf("  scheduling      %s\n", w.c_str());
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

struct Args {
  bench::Workload workload;
  bench::PipelineRunOptions run;
  std::int64_t reference_frames = -1;  // -1: = frames
  bool reference = true;
  double latency_rate_hz = 20000;
  double latency_seconds = 2;
  double paced_live_hz = 0;
  double seconds = 60;
  bool sweep = false;
  std::int64_t sweep_frames = 6000;
  std::string json_path;
  bool also_copy = false;  // standard run: the pipeline once more with a copying camera
};

void writeJson(const std::string& path, const json& j) {
  if (path.empty()) return;
  std::ofstream f(path);
  if (!f) throw std::runtime_error("--json " + path + ": cannot be written");
  f << j.dump(2) << "\n";
}

void checkPaceableRate(double rate_hz, const char* option) {
  if (!(rate_hz > 0) || rate_hz > bench::MemoryCamera::kMaxPacedRateHz)
    throw std::invalid_argument(std::string(option) + " = " + num(rate_hz) + ": must be in (0, " +
                                num(bench::MemoryCamera::kMaxPacedRateHz) + "] frames/s");
}

// Set-up check of what the pacer can represent: one frame must be copied well within a period.
void checkPaceable(const bench::FrameBlock& block, double rate_hz, const char* option) {
  if (!(rate_hz > 0) || rate_hz > bench::MemoryCamera::kMaxPacedRateHz)
    throw std::invalid_argument(std::string(option) + " = " + num(rate_hz) + ": must be in (0, " +
                                num(bench::MemoryCamera::kMaxPacedRateHz) + "] frames/s");
  // The best of many copies: what the machine can do when the camera thread runs (a busy
  // machine slows some copies down; that shows up as late frames, not as a refusal).
  std::vector<std::uint16_t> dst(block.frameBytes() / 2, 1);
  double copy_s = 1e9;
  for (int k = 0; k < 50; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    std::memcpy(dst.data(), block.frame(k), block.frameBytes());
    copy_s = std::min(copy_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  if (copy_s * 2.0 > 1.0 / rate_hz)
    throw std::invalid_argument(std::string(option) + " = " + num(rate_hz) +
                                ": the camera cannot pace it (copying one " + std::to_string(block.width) + "x" +
                                std::to_string(block.height) + " frame takes " + num(copy_s * 1e6) +
                                " us, more than half the period)");
}

int runPacedLive(const Args& a, const surface::CalibrationSurface& surf) {
  const auto w = bench::renderWorkload(a.workload, surf);
  checkPaceable(*w.block, a.paced_live_hz, "--paced-live");
  if (!(a.seconds > 0) || a.seconds > 3600)
    throw std::invalid_argument("--seconds = " + num(a.seconds) + ": must be in (0, 3600]");
  bench::PipelineRunOptions o = a.run;
  o.paced_rate_hz = a.paced_live_hz;
  o.frames = static_cast<std::int64_t>(std::llround(a.paced_live_hz * a.seconds));
  o.entrance_x_px = w.entrance_x_px;
  std::printf("parachute-bench-pipeline --paced-live: %s; %lld frames at %.0f frames/s (%.0f s), ring %d slots, "
              "camera queue %d frames\n",
              a.workload.describe().c_str(), static_cast<long long>(o.frames), o.paced_rate_hz, a.seconds,
              o.ringSlots(a.workload.width_px, a.workload.height_px),
              o.driverBufferFrames(a.workload.width_px, a.workload.height_px));
  std::printf("machine: %s, %u CPUs, load %s\n", cpuModel().c_str(), std::thread::hardware_concurrency(),
              loadAverage().c_str());
  std::fflush(stdout);
  const auto r = bench::runPipeline(w.block, surf, o);
  printRun("paced live run", r);
  const auto& s = r.status;
  const bool adds_up = s.frames_in == s.frames_processed + s.frames_dropped + s.frames_corrupt + s.frames_in_flight &&
                       s.frames_in_flight == 0;
  const std::int64_t lost = s.frames_dropped + static_cast<std::int64_t>(r.camera_overruns);
  const bool ok = lost == 0 && adds_up && s.frames_in == o.frames;
  std::printf("result: %s (%lld frames lost: %lld dropped by the pipeline, %llu overrun in the camera; counters %s)\n",
              ok ? "PASS, no frame lost" : "FAIL", static_cast<long long>(lost),
              static_cast<long long>(s.frames_dropped), static_cast<unsigned long long>(r.camera_overruns),
              adds_up ? "add up" : "do NOT add up");
  json j = {{"mode", "paced_live"}, {"machine", machineJson()}, {"workload", a.workload.describe()},
            {"rate_hz", o.paced_rate_hz}, {"seconds", a.seconds}, {"frames_expected", o.frames},
            {"run", runJson(r)}, {"pass", ok}};
  writeJson(a.json_path, j);
  return ok ? 0 : 1;
}

int runStandard(const Args& a, const surface::CalibrationSurface& surf) {
  std::printf("parachute-bench-pipeline: %s\n", a.workload.describe().c_str());
  std::printf("machine: %s, %u CPUs, load %s\n", cpuModel().c_str(), std::thread::hardware_concurrency(),
              loadAverage().c_str());
  std::fflush(stdout);
  const auto w = bench::renderWorkload(a.workload, surf);
  std::printf("rendered %lld distinct frames (%.0f MB) in %.1f s, replayed cyclically; %.2f objects drawn per frame, "
              "%.1f cells/s into the channel at the scene's %.0f frames/s\n",
              static_cast<long long>(w.block->count), a.workload.blockMb(), w.render_s, w.objects_per_frame,
              w.cells_per_s, a.workload.scene_fps);
  const std::int64_t n = a.run.frames;
  json j = {{"mode", "standard"}, {"machine", machineJson()}, {"workload", a.workload.describe()},
            {"frames", n}, {"block_frames", w.block->count}, {"objects_per_frame", w.objects_per_frame}};

  // (b) the machine's limit.
  const auto stream = bench::streamingRead(*w.block, n);
  const double stream_fps = static_cast<double>(stream.frames) / stream.wall_s;
  std::printf("machine limit   streaming read (sum of pixels): %.0f frames/s, %.2f GB/s (checksum %llu)\n", stream_fps,
              stream.bytes_per_s / 1e9, static_cast<unsigned long long>(stream.checksum % 1000));
  j["streaming_read"] = {{"frames_per_s", stream_fps}, {"bytes_per_s", stream.bytes_per_s}};
  std::fflush(stdout);

  // (a) the OpenCV reference, run just before and just after the pipeline: the development VM
  // changes speed from one run to the next (the reference 66 us per frame before a pipeline run
  // and 88.5 us after it; docs/performance.md, session 10), so the ratio is taken against the
  // mean time per frame of the two, and against each is printed too.
  std::unique_ptr<bench::ReferencePipeline> ref;
  const std::int64_t rn = a.reference_frames > 0 ? a.reference_frames : n;
  const auto runReference = [&](const char* label, const char* key) {
    const auto rr = ref->run(rn);
    const double fps = static_cast<double>(rr.frames) / rr.wall_s;
    const double cpu_us = 1e6 * rr.cpu_s / static_cast<double>(rr.frames);
    std::printf("%s OpenCV absdiff/threshold/findContours/moments/NN, 1 thread: %.0f frames/s, "
                "%.1f us CPU per frame, %lld cells (threshold %.0f grey)\n",
                label, fps, cpu_us, static_cast<long long>(rr.cells), rr.threshold_grey);
    j[key] = {{"frames", rr.frames}, {"frames_per_s", fps}, {"cpu_us_per_frame", cpu_us},
              {"cells", rr.cells}, {"objects", rr.objects}};
    std::fflush(stdout);
    return std::pair{fps, cpu_us};
  };
  double ref_before_fps = 0, ref_after_fps = 0, ref_cpu_us = 0;
  if (a.reference) {
    ref = std::make_unique<bench::ReferencePipeline>(*w.block);
    std::tie(ref_before_fps, ref_cpu_us) = runReference("reference      ", "reference");
  }

  // The pipeline at full speed.
  bench::PipelineRunOptions o = a.run;
  o.entrance_x_px = w.entrance_x_px;
  const auto r = bench::runPipeline(w.block, surf, o);
  printRun("pipeline        full daemon pipeline, replay at full speed (LCM + HDF5 sinks):", r);
  std::printf("  note: at full speed the ring is always full (back-pressure), so this latency is queueing time\n");
  j["pipeline"] = runJson(r);
  double ref_fps = 0;
  if (a.reference) {
    const auto [after_fps, after_cpu_us] = runReference("reference again", "reference_after");
    ref_after_fps = after_fps;
    // The mean time per frame of the two runs, as a rate; CPU likewise.
    ref_fps = 2.0 / (1.0 / ref_before_fps + 1.0 / ref_after_fps);
    ref_cpu_us = 0.5 * (ref_cpu_us + after_cpu_us);
  }

  // The same pipeline with a camera that copies each frame (the driver cost zero-copy removes).
  double copy_fps = 0;
  if (a.also_copy) {
    bench::PipelineRunOptions co = o;
    co.copy_frames = !o.copy_frames;
    const auto cr = bench::runPipeline(w.block, surf, co);
    printRun(co.copy_frames ? "pipeline        the same, camera copying each frame into the ring:"
                            : "pipeline        the same, camera lending each frame (zero-copy):",
             cr);
    j["pipeline_other_camera"] = runJson(cr);
    copy_fps = cr.framesPerS();
  }

  // Latency at a live rate.
  if (a.latency_seconds > 0) {
    checkPaceable(*w.block, a.latency_rate_hz, "--latency-rate-hz");
    bench::PipelineRunOptions lo = o;
    lo.paced_rate_hz = a.latency_rate_hz;
    lo.frames = static_cast<std::int64_t>(std::llround(a.latency_rate_hz * a.latency_seconds));
    const auto lr = bench::runPipeline(w.block, surf, lo);
    char title[160];
    std::snprintf(title, sizeof title, "pipeline        paced live at %.0f frames/s for %.1f s (latency):",
                  a.latency_rate_hz, a.latency_seconds);
    printRun(title, lr);
    j["paced_latency"] = runJson(lr);
    j["paced_latency"]["rate_hz"] = a.latency_rate_hz;
  }

  const double fps = r.framesPerS();
  std::printf("ratios          pipeline / reference = %.1f x (reference before the pipeline %.1f x, after it %.1f x); "
              "pipeline / streaming read = %.3f\n",
              ref_fps > 0 ? fps / ref_fps : 0.0, ref_before_fps > 0 ? fps / ref_before_fps : 0.0,
              ref_after_fps > 0 ? fps / ref_after_fps : 0.0, fps / stream_fps);
  if (ref_cpu_us > 0) {
    std::printf("CPU ratios      reference CPU per frame / pipeline CPU per frame = %.2f (all threads), %.2f (busiest "
                "analysis thread alone)\n",
                ref_cpu_us / r.cpuUsPerFrame(),
                r.busiestAnalysisUsPerFrame() > 0 ? ref_cpu_us / r.busiestAnalysisUsPerFrame() : 0.0);
    j["cpu_ratio_reference_vs_pipeline"] = ref_cpu_us / r.cpuUsPerFrame();
    j["cpu_ratio_reference_vs_analysis_thread"] =
        r.busiestAnalysisUsPerFrame() > 0 ? ref_cpu_us / r.busiestAnalysisUsPerFrame() : 0.0;
  }
  if (a.also_copy && ref_fps > 0) {
    std::printf("                the other camera mode: %.0f frames/s = %.1f x the reference\n", copy_fps,
                copy_fps / ref_fps);
    j["ratio_other_camera_vs_reference"] = copy_fps / ref_fps;
  }
  j["ratio_vs_reference"] = ref_fps > 0 ? fps / ref_fps : 0.0;
  j["ratio_vs_reference_before"] = ref_before_fps > 0 ? fps / ref_before_fps : 0.0;
  j["ratio_vs_reference_after"] = ref_after_fps > 0 ? fps / ref_after_fps : 0.0;
  j["ratio_vs_streaming_read"] = fps / stream_fps;
  writeJson(a.json_path, j);
  return r.sink_losses == 0 && r.sink_failures.empty() ? 0 : 1;
}

int runSweep(const Args& a, const surface::CalibrationSurface& surf) {
  // Frame size at the standard cell density (10 per 2048 px), then cells in view at 2048 x 48.
  // 40 cells in view cannot enter the channel one by one at 2-10 mm/s (the scene refuses them
  // at the entrance); that point uses slower, more uniform cells, 2-3 mm/s.
  struct Point { int w, h; double cells, u_min, u_max; };
  const std::vector<Point> points = {{512, 32, 2.5, 2, 10}, {1024, 32, 5, 2, 10}, {2048, 48, 10, 2, 10},
                                     {4096, 64, 20, 2, 10}, {2048, 48, 1, 2, 10}, {2048, 48, 5, 2, 10},
                                     {2048, 48, 20, 2, 10}, {2048, 48, 40, 2, 3}};
  std::printf("parachute-bench-pipeline --sweep: %lld frames per point, full pipeline at full speed\n",
              static_cast<long long>(a.sweep_frames));
  std::printf("machine: %s, %u CPUs, load %s\n", cpuModel().c_str(), std::thread::hardware_concurrency(),
              loadAverage().c_str());
  std::printf("%-10s %6s %7s %10s %9s %9s %9s %10s %9s %10s %8s %8s\n", "frame", "cells", "obj/fr", "frames/s",
              "CPU us/f", "ana us/f", "CPU ns/px", "ref fr/s", "ref us/f", "read fr/s", "vs ref", "CPU ref/");
  std::fflush(stdout);
  json rows = json::array();
  for (const auto& p : points) {
    bench::Workload wl = a.workload;
    wl.width_px = p.w;
    wl.height_px = p.h;
    wl.cells_in_view = p.cells;
    wl.u_min_mm_s = p.u_min;
    wl.u_max_mm_s = p.u_max;
    wl.block_frames = std::min<std::int64_t>(wl.block_frames, 1000);
    const auto w = bench::renderWorkload(wl, surf);
    const auto stream = bench::streamingRead(*w.block, a.sweep_frames);
    const double stream_fps = static_cast<double>(stream.frames) / stream.wall_s;
    bench::ReferencePipeline ref(*w.block);
    const auto rr = ref.run(std::min<std::int64_t>(a.sweep_frames, 2000));
    const double ref_fps = static_cast<double>(rr.frames) / rr.wall_s;
    bench::PipelineRunOptions o = a.run;
    o.frames = a.sweep_frames;
    o.entrance_x_px = w.entrance_x_px;
    const auto r = bench::runPipeline(w.block, surf, o);
    const double ns_px = 1e3 * r.cpuUsPerFrame() / (static_cast<double>(p.w) * p.h);
    char frame[24];
    std::snprintf(frame, sizeof frame, "%dx%d", p.w, p.h);
    const double ref_cpu_us = 1e6 * rr.cpu_s / static_cast<double>(rr.frames);
    std::printf("%-10s %6.1f %7.2f %10.0f %9.1f %9.1f %9.2f %10.0f %9.1f %10.0f %7.1fx %7.2fx\n", frame, p.cells,
                w.objects_per_frame, r.framesPerS(), r.cpuUsPerFrame(), r.busiestAnalysisUsPerFrame(), ns_px, ref_fps,
                ref_cpu_us, stream_fps, r.framesPerS() / ref_fps, ref_cpu_us / r.cpuUsPerFrame());
    std::fflush(stdout);
    rows.push_back({{"width", p.w}, {"height", p.h}, {"cells_in_view", p.cells},
                    {"objects_per_frame", w.objects_per_frame}, {"frames_per_s", r.framesPerS()},
                    {"cpu_us_per_frame", r.cpuUsPerFrame()}, {"cpu_ns_per_px", ns_px},
                    {"cpu_analysis_us_per_frame", r.busiestAnalysisUsPerFrame()},
                    {"reference_cpu_us_per_frame", 1e6 * rr.cpu_s / static_cast<double>(rr.frames)},
                    {"reference_frames_per_s", ref_fps}, {"streaming_read_frames_per_s", stream_fps},
                    {"cells", r.cells}, {"frames_dropped", r.status.frames_dropped}});
  }
  writeJson(a.json_path, {{"mode", "sweep"}, {"machine", machineJson()}, {"rows", rows}});
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"parachute-bench-pipeline: throughput and latency of the full daemon pipeline (background, "
               "segmentation, tracking, measurement, surface look-up, LCM and HDF5 sinks) on synthetic frames "
               "rendered into memory beforehand, with an OpenCV reference pipeline and a streaming read "
               "of the same frames for comparison."};
  Args a;
  auto& wl = a.workload;
  app.add_option("--width", wl.width_px, "frame width, px")->capture_default_str();
  app.add_option("--height", wl.height_px, "frame height, px")->capture_default_str();
  app.add_option("--pixel-size-um", wl.pixel_size_um, "object-side pixel size, um")->capture_default_str();
  app.add_option("--cells-in-view", wl.cells_in_view, "mean cells in view (> 0)")->capture_default_str();
  app.add_option("--u-min-mm-s", wl.u_min_mm_s, "slowest cell speed, mm/s")->capture_default_str();
  app.add_option("--u-max-mm-s", wl.u_max_mm_s, "fastest cell speed, mm/s")->capture_default_str();
  app.add_option("--scene-fps", wl.scene_fps, "frame rate of the rendered scene (motion per frame)")->capture_default_str();
  app.add_option("--block-frames", wl.block_frames, "distinct frames rendered (replayed cyclically)")->capture_default_str();
  app.add_option("--max-block-mb", wl.max_block_mb, "refuse larger frame blocks")->capture_default_str();
  app.add_option("--seed", wl.seed, "scene seed")->capture_default_str();
  app.add_option("--frames", a.run.frames, "frames through the pipeline (and the yardsticks)")->capture_default_str();
  app.add_option("--reference-frames", a.reference_frames, "frames through the OpenCV reference (default: --frames)");
  app.add_flag("!--no-reference", a.reference, "skip the OpenCV reference");
  app.add_option("--ring-slots", a.run.ring_slots, "pipeline ring slots (0: automatic, as the daemon)")->capture_default_str();
  app.add_flag("--copy-frames", a.run.copy_frames,
               "the camera copies each frame into a ring slot (default: lends it, zero-copy)");
  app.add_option("--analysis-threads", a.run.analysis_threads,
                 "0: automatic, as the daemon (2 at full speed, 1 paced live); 1: one analysis thread; "
                 "2: two threads, shared as --analysis-split says")->capture_default_str();
  app.add_option("--analysis-split", a.run.analysis_split,
                 "with two analysis threads: frames (each segments every other block of frames) or "
                 "stages (a pixel thread and an analysis thread)")->capture_default_str();
  app.add_flag("--also-copy", a.also_copy,
               "standard run: the pipeline once more with the other camera mode (copying / lending)");
  std::string ring_slot;
  app.add_option("--ring-slot", ring_slot, "ring slot capacity WxH px (default: the frame size)");
  app.add_option("--camera-queue", a.run.driver_buffer_frames, "paced camera's own frame queue (0: as deep as the automatic ring)")->capture_default_str();
  app.add_option("--realtime-priority", a.run.realtime_priority,
                 "paced runs: SCHED_FIFO priority of the pipeline threads, 0 = normal scheduling")->capture_default_str();
  app.add_flag("!--no-lcm", a.run.lcm, "no LCM sink");
  app.add_option("--lcm-url", a.run.lcm_url, "LCM URL")->capture_default_str();
  app.add_flag("!--no-hdf5", a.run.hdf5, "no HDF5 sink");
  app.add_option("--hdf5", a.run.hdf5_path, "keep the HDF5 results file here (default: temporary, removed)");
  app.add_flag("!--no-trajectory", a.run.trajectory, "no per-frame trajectory rows");
  app.add_option("--latency-rate-hz", a.latency_rate_hz, "paced live rate of the latency run")->capture_default_str();
  app.add_option("--latency-seconds", a.latency_seconds, "length of the latency run (0 = skip)")->capture_default_str();
  app.add_option("--paced-live", a.paced_live_hz, "only the no-drop check: frames paced live at this rate")->type_name("HZ");
  app.add_option("--seconds", a.seconds, "length of --paced-live")->capture_default_str();
  app.add_flag("--sweep", a.sweep, "the scaling table (frame size, cells in view)");
  app.add_option("--sweep-frames", a.sweep_frames, "frames per sweep point")->capture_default_str();
  app.add_option("--json", a.json_path, "also write the results as JSON")->type_name("FILE");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "parachute-bench-pipeline: error: %s (see --help)\n", e.what());
    return 2;
  }
  try {
    if (!ring_slot.empty()) {
      int sw = 0, sh = 0;
      char x = 0;
      if (std::sscanf(ring_slot.c_str(), "%d%c%d", &sw, &x, &sh) != 3 || x != 'x' || sw < 1 || sh < 1)
        throw std::invalid_argument("--ring-slot = " + ring_slot + ": expected WxH, e.g. 2048x48");
      a.run.ring_slot_width_px = sw;
      a.run.ring_slot_height_px = sh;
    }
    a.workload.validate();
    a.run.validate(a.workload.width_px, a.workload.height_px);
    if (app.count("--paced-live") && !(a.paced_live_hz > 0))
      throw std::invalid_argument("--paced-live = " + num(a.paced_live_hz) + ": must be > 0 frames/s");
    if (app.count("--paced-live")) checkPaceableRate(a.paced_live_hz, "--paced-live");
    if (!a.sweep && !app.count("--paced-live") && a.latency_seconds > 0)
      checkPaceableRate(a.latency_rate_hz, "--latency-rate-hz");
    bench::checkSinks(a.run);  // a bad LCM URL fails here, before minutes of rendering
    const auto surf = surface::makeAnalyticSurface();
    if (a.sweep) return runSweep(a, surf);
    if (a.paced_live_hz > 0) return runPacedLive(a, surf);
    return runStandard(a, surf);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parachute-bench-pipeline: error: %s\n", e.what());
    return 2;
  }
}
