// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/bench/PipelineRun.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <thread>

#include "parachute/bench/ReferencePipeline.hpp"
#include "parachute/pipeline/Pipeline.hpp"
#include "parachute/sinks/Hdf5Sink.hpp"
#include "parachute/sinks/LcmSink.hpp"
#include "parachute/sinks/SinkHub.hpp"

namespace parachute::bench {
namespace {

using Clock = std::chrono::steady_clock;

// Forwards everything to the hub; records each cell's latency into a preallocated buffer.
class LatencyTap final : public results::ResultPublisher {
 public:
  LatencyTap(results::ResultPublisher& next, std::size_t capacity) : next_(next) { latencies_us_.resize(capacity); }
  void publishCell(const results::CellResult& cell) noexcept override {
    cells_.fetch_add(1, std::memory_order_relaxed);
    if (cell.last_frame_arrival_ns > 0 && cell.frames_used > 0 && count_ < latencies_us_.size())
      latencies_us_[count_++] = 1e-3 * static_cast<double>(cell.result_ns - cell.last_frame_arrival_ns);
    next_.publishCell(cell);
  }
  void publishTrajectory(const results::TrajectoryPoint& p) noexcept override { next_.publishTrajectory(p); }
  void publishStatus(const results::DaemonStatus& s) noexcept override { next_.publishStatus(s); }
  std::int64_t cells() const noexcept { return cells_.load(std::memory_order_relaxed); }
  std::vector<double> latencies() const { return {latencies_us_.begin(), latencies_us_.begin() + static_cast<std::ptrdiff_t>(count_)}; }

 private:
  results::ResultPublisher& next_;
  std::vector<double> latencies_us_;
  std::size_t count_ = 0;  // analysis thread only
  std::atomic<std::int64_t> cells_{0};
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(std::min<double>(static_cast<double>(v.size() - 1), q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// CPU seconds (user + system) of this process's threads, summed by thread name prefix.
struct ThreadCpu {
  double acquire = 0, pixels = 0, analysis = 0, sinks = 0;
  double workers[2] = {0, 0};  // the frame split's two frame workers
};
ThreadCpu threadCpu() {
  ThreadCpu t;
  const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    std::FILE* f = std::fopen((e.path() / "stat").c_str(), "r");
    if (!f) continue;
    char buf[1024];
    const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
    std::fclose(f);
    buf[n] = '\0';
    // pid (comm) state ... field 14 utime, 15 stime
    char* open = std::strchr(buf, '(');
    char* close = std::strrchr(buf, ')');
    if (!open || !close) continue;
    const std::string comm(open + 1, close);
    unsigned long utime = 0, stime = 0;
    if (std::sscanf(close + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &utime, &stime) != 2) continue;
    const double cpu = static_cast<double>(utime + stime) / tick;
    if (comm.rfind("pc-acquire", 0) == 0) t.acquire += cpu;
    else if (comm.rfind("pc-pixels", 0) == 0) t.pixels += cpu;
    else if (comm.rfind("pc-analysis", 0) == 0) t.analysis += cpu;
    else if (comm == "pc-frames-0") t.workers[0] += cpu;
    else if (comm == "pc-frames-1") t.workers[1] += cpu;
    else if (comm.rfind("sink", 0) == 0) t.sinks += cpu;
  }
  return t;
}

}  // namespace

double residentMb() noexcept {
  long pages_total = 0, pages_resident = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages_total, &pages_resident) != 2) pages_resident = 0;
    std::fclose(f);
  }
  return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1e6;
}

int PipelineRunOptions::ringSlots(int w, int h) const noexcept {
  if (ring_slots != 0) return ring_slots;
  const auto slot_bytes = static_cast<std::size_t>(std::max(w, ring_slot_width_px)) *
                          static_cast<std::size_t>(std::max(h, ring_slot_height_px)) * sizeof(std::uint16_t);
  return pipeline::autoSlotCount(paced_rate_hz > 0, paced_rate_hz, slot_bytes);
}

int PipelineRunOptions::driverBufferFrames(int w, int h) const noexcept {
  if (driver_buffer_frames != 0) return driver_buffer_frames;
  PipelineRunOptions automatic = *this;
  automatic.ring_slots = 0;
  return automatic.ringSlots(w, h);
}

void PipelineRunOptions::validate(int w, int h) const {
  if (frames < 1) throw std::invalid_argument("--frames = " + std::to_string(frames) + ": must be >= 1");
  if (realtime_priority < 0 || realtime_priority > 98)
    throw std::invalid_argument("--realtime-priority = " + std::to_string(realtime_priority) + ": must be in [0, 98]");
  if (analysis_threads < 0 || analysis_threads > 2)
    throw std::invalid_argument("--analysis-threads = " + std::to_string(analysis_threads) +
                                ": must be 0 (automatic, as the daemon), 1 or 2");
  if (analysis_split != "frames" && analysis_split != "stages")
    throw std::invalid_argument("--analysis-split = " + analysis_split + ": must be frames or stages");
  if (ring_slots != 0 && (ring_slots < 2 || ring_slots > 65536))
    throw std::invalid_argument("--ring-slots = " + std::to_string(ring_slots) + ": must be 0 (automatic) or in [2, 65536]");
  if (driver_buffer_frames < 0)
    throw std::invalid_argument("--camera-queue = " + std::to_string(driver_buffer_frames) + ": must be 0 (automatic) or >= 1");
  if ((ring_slot_width_px > 0 && w > ring_slot_width_px) || (ring_slot_height_px > 0 && h > ring_slot_height_px))
    throw std::invalid_argument("--ring-slot = " + std::to_string(ring_slot_width_px) + "x" +
                                std::to_string(ring_slot_height_px) + ": the workload's " + std::to_string(w) +
                                "x" + std::to_string(h) + " px frame is larger than the ring slot");
  if (paced_rate_hz < 0 || paced_rate_hz > MemoryCamera::kMaxPacedRateHz)
    throw std::invalid_argument("paced rate " + std::to_string(paced_rate_hz) + " Hz: outside [0, " +
                                std::to_string(MemoryCamera::kMaxPacedRateHz) + "]");
}

void checkSinks(const PipelineRunOptions& o) {
  if (o.lcm) {
    sinks::LcmSinkOptions lo;
    lo.url = o.lcm_url;
    sinks::LcmSink probe(lo, "memory:");
  }
}

PipelineRunResult runPipeline(std::shared_ptr<const FrameBlock> block, const surface::CalibrationSurface& surface,
                              const PipelineRunOptions& o) {
  o.validate(block->width, block->height);
  MemoryCamera cam(block, o.frames, o.paced_rate_hz, o.driverBufferFrames(block->width, block->height), !o.copy_frames);

  pipeline::PipelineConfig cfg;
  cfg.ring.slot_count = o.ring_slots;
  cfg.realtime_priority = o.realtime_priority;
  cfg.analysis_threads = o.analysis_threads;
  cfg.analysis_split = pipeline::parseAnalysisSplit(o.analysis_split.c_str());
  cfg.ring.max_frame_width_px = o.ring_slot_width_px;
  cfg.ring.max_frame_height_px = o.ring_slot_height_px;
  if (o.entrance_x_px < 0) cfg.geometry.entrance_x_px = o.entrance_x_px;
  cfg.measurement.publish_trajectory = o.trajectory;

  sinks::SinkHubOptions hub_options;
  sinks::SinkHub hub(hub_options);
  // Room for one latency per cell even if every frame ended a track.
  LatencyTap tap(hub, static_cast<std::size_t>(std::min<std::int64_t>(o.frames, 1 << 22)) + 1024);
  pipeline::Pipeline pipe(cfg, cam, surface, tap);

  results::RunMetadata md;
  md.run_id = "bench-" + std::to_string(::getpid());
  md.started_utc = "1970-01-01T00:00:00Z";
  md.software_version = "bench";
  md.camera_uri = cam.info().uri;
  md.camera_model = cam.info().model;
  md.camera_settings_json = "{}";
  md.entrance_x_px = std::numeric_limits<double>::quiet_NaN();
  md.axis_y_px = std::numeric_limits<double>::quiet_NaN();
  pipe.fillRunMetadata(md);
  md.surface_path = "analytic:";
  md.surface_name = surface.provenance().name;
  md.surface_checksum = surface.checksum();

  std::filesystem::path h5 = o.hdf5_path;
  const bool temp_h5 = h5.empty();
  if (temp_h5) h5 = std::filesystem::temp_directory_path() / ("parachute-bench-" + std::to_string(::getpid()) + ".h5");
  if (o.lcm) {
    sinks::LcmSinkOptions lo;
    lo.url = o.lcm_url;
    hub.add(std::make_unique<sinks::LcmSink>(lo, cam.info().uri));
  }
  if (o.hdf5) {
    sinks::Hdf5SinkOptions ho;
    ho.path = h5;
    ho.write_trajectory = o.trajectory;
    ho.histogram = hub_options.histogram;
    hub.add(std::make_unique<sinks::Hdf5Sink>(ho, md));
  }
  pipe.onGeometry([&hub](const pipeline::ChannelGeometry& g) {
    sinks::GeometryRow row;
    row.entrance_x_px = g.entrance_x_px;
    row.axis_y_px = g.axis_y_px;
    row.wall_top_y_px = g.wall_top_y_px;
    row.wall_bottom_y_px = g.wall_bottom_y_px;
    row.pixel_size_um = g.pixel_size_um;
    row.channel_size_um = g.channel_size_um;
    row.entrance_visible = g.entrance_visible ? 1 : 0;
    row.walls_detected = g.walls_detected ? 1 : 0;
    hub.publishGeometry(row);
  });
  hub.start();

  PipelineRunResult r;
  r.frames_expected = o.frames;
  std::atomic<bool> done{false};
  double rss_warm = 0, rss_max = 0;
  std::array<double, 5> trace{};
  double cpu_acquire = 0, cpu_pixels = 0, cpu_analysis = 0, cpu_sinks = 0, cpu_workers[2] = {0, 0};
  std::int64_t cpu_frames = 0;
  int next_mark = 0;
  std::thread monitor([&] {
    const auto warm_frames = static_cast<std::int64_t>(o.warmup_fraction * static_cast<double>(o.frames));
    while (!done.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const auto s = pipe.status();
      if (s.camera_state[0] == 's' && s.camera_state[1] == 't' && s.camera_state[2] == 'r') {  // streaming
        const ThreadCpu c = threadCpu();
        cpu_acquire = c.acquire;
        cpu_pixels = c.pixels;
        cpu_analysis = c.analysis;
        cpu_workers[0] = c.workers[0];
        cpu_workers[1] = c.workers[1];
        cpu_sinks = c.sinks;
        cpu_frames = s.frames_processed;
      }
      if (s.frames_in >= warm_frames) {
        const double rss = residentMb();
        if (rss_warm == 0) rss_warm = rss;
        rss_max = std::max(rss_max, rss);
      }
      // RSS at every further fifth of the run (the trend, not just two points).
      while (next_mark < 5 && s.frames_in >= static_cast<std::int64_t>(0.2 * (next_mark + 1) * static_cast<double>(o.frames))) {
        trace[static_cast<std::size_t>(next_mark)] = residentMb();
        ++next_mark;
      }
    }
  });
  const double cpu0 = processCpuS();
  const auto t0 = Clock::now();
  std::exception_ptr err;
  try {
    pipe.run();
  } catch (...) {
    err = std::current_exception();
  }
  r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  r.cpu_s = processCpuS() - cpu0;
  done.store(true);
  monitor.join();
  r.rss_end_mb = residentMb();
  for (int k = 0; k < next_mark; ++k) r.rss_trace_mb.push_back(trace[static_cast<std::size_t>(k)]);
  r.rss_warm_mb = rss_warm > 0 ? rss_warm : r.rss_end_mb;
  r.rss_max_after_warm_mb = std::max(rss_max, r.rss_end_mb);
  r.status = pipe.status();
  if (cpu_frames > 0) {
    const double per = 1e6 / static_cast<double>(cpu_frames);
    r.cpu_acquire_us_per_frame = cpu_acquire * per;
    r.cpu_pixels_us_per_frame = cpu_pixels * per;
    r.cpu_analysis_us_per_frame = cpu_analysis * per;
    r.cpu_worker0_us_per_frame = cpu_workers[0] * per;
    r.cpu_worker1_us_per_frame = cpu_workers[1] * per;
    r.cpu_sinks_us_per_frame = cpu_sinks * per;
  }
  r.cells = tap.cells();
  const auto lat = tap.latencies();
  r.latency_samples = static_cast<std::int64_t>(lat.size());
  r.latency_p50_us = quantile(lat, 0.50);
  r.latency_p99_us = quantile(lat, 0.99);
  r.latency_max_us = lat.empty() ? 0 : *std::max_element(lat.begin(), lat.end());
  r.copy_frames = o.copy_frames;
  r.frames_lent = cam.lent();
  r.frames_returned = cam.returned();
  r.camera_overruns = cam.overruns();
  r.camera_max_late_us = 1e-3 * static_cast<double>(cam.maxLateNs());
  r.warnings = pipe.warnings();
  for (const auto& rep : hub.close()) {
    r.sink_losses += rep.losses.total();
    r.sink_cell_losses += rep.losses.cells;
    r.sink_trajectory_losses += rep.losses.trajectory;
    if (rep.failure) r.sink_failures.push_back(rep.name + ": " + *rep.failure);
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  r.peak_rss_mb = static_cast<double>(ru.ru_maxrss) * 1024.0 / 1e6;  // ru_maxrss is in KiB
  if (temp_h5) {
    std::error_code ec;
    std::filesystem::remove(h5, ec);
  }
  if (err) std::rethrow_exception(err);
  return r;
}

}  // namespace parachute::bench
