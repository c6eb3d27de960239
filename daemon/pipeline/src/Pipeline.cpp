// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/Pipeline.hpp"

#include "detail/SlotQueue.hpp"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>
#include <readerwriterqueue/readerwriterqueue.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <exception>
#include <new>
#include <optional>
#include <stdexcept>
#include <thread>

#include "parachute/pipeline/CellAggregator.hpp"
#include "parachute/pipeline/FrameRing.hpp"
#include "parachute/pipeline/LatencyHistogram.hpp"
#include "parachute/pipeline/MedianBackground.hpp"
#include "parachute/pipeline/Segmenter.hpp"
#include "parachute/pipeline/Tracker.hpp"

namespace parachute::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::chrono::microseconds kWait{100000};  // wake-up period of the threads when idle
// Segmentation hand-offs between the pixel and analysis threads. More than 8 let the pixel thread
// run on while the analysis thread works through a batch: 32 gave 6-20 % more frames/s than 8 at
// full speed (64 no more than 32), for ~2.4 MB of preallocated hand-off each (performance.md).
constexpr int kMaxHandoffs = 32;
constexpr std::size_t kHandoffBudgetBytes = std::size_t{128} << 20;  // all hand-offs together
constexpr std::int32_t kEndOfWork = -1;

std::int64_t steadyNowNs() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}
std::int64_t wallNowUs() noexcept {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}
void nameThisThread(const char* name) noexcept { pthread_setname_np(pthread_self(), name); }

// Puts the calling thread under SCHED_FIFO at `priority` (1..99). Needs CAP_SYS_NICE or an
// RLIMIT_RTPRIO of at least `priority` (e.g. systemd LimitRTPRIO=, limits.conf rtprio); without
// them the thread keeps the normal policy. Returns 0 or the error number.
int raiseToRealtime(int priority) noexcept {
  sched_param p{};
  p.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
}

void setState(std::array<char, 16>& dst, const char* s) noexcept {
  dst.fill('\0');
  std::strncpy(dst.data(), s, dst.size() - 1);
}

// CPUs this process may run on (its affinity mask; taskset, cgroups), at least 1.
int usableCpuCount() noexcept {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 1;
  return std::max(1, CPU_COUNT(&set));
}

// Frame size the camera will deliver: its ROI, else the sensor.
std::pair<int, int> cameraFrameSize(const camera::Camera& cam) {
  const auto& roi = cam.settings().roi;
  const auto& info = cam.info();
  const int w = roi.width > 0 ? roi.width : info.sensor_width;
  const int h = roi.height > 0 ? roi.height : info.sensor_height;
  return {w, h};
}

}  // namespace

struct Pipeline::Impl final : TrackSink {
  Impl(const PipelineConfig& cfg, camera::Camera& cam, const surface::CalibrationSurface& surf,
       results::ResultPublisher& pub, int width, int height)
      : config(cfg),
        camera(cam),
        publisher(pub),
        frame_width(width),
        frame_height(height),
        ring(cfg.ring.slot_count, std::max(width, cfg.ring.max_frame_width_px),
             std::max(height, cfg.ring.max_frame_height_px), !cam.info().lends_every_frame),
        background(cfg.background, width, height),
        segmenter(cfg.segmentation, cfg.geometry.pixel_size_um, cfg.geometry.channel_size_um,
                  std::max(width, cfg.ring.max_frame_width_px), std::max(height, cfg.ring.max_frame_height_px)),
        aggregator(cfg.measurement, surf,
                   shapeCorrectionFor(cfg.measurement.shape_correction, cfg.geometry.pixel_size_um, &shape_warning)),
        tracker(cfg.tracking, cfg.measurement, ChannelGeometry{}, cfg.segmentation.max_objects),
        work_free(static_cast<std::size_t>(kMaxHandoffs) + 2),
        work_full(static_cast<std::size_t>(kMaxHandoffs) + 2) {
    const bool split = cfg.analysis_threads > 1;
    int n = 1;  // one thread segments with the segmenter's own hand-off (Segmenter::segment)
    if (split) {
      // Up to kMaxHandoffs, no more than the ring's slots, and within kHandoffBudgetBytes (a
      // hand-off is sized for the worst frame: ~2.4 MB at 2048 x 48, far more for large ROIs).
      SegmentHandoff first = segmenter.makeHandoff();
      const std::size_t by_memory = std::max<std::size_t>(2, kHandoffBudgetBytes / std::max<std::size_t>(1, first.bytes()));
      n = static_cast<int>(std::min<std::size_t>({static_cast<std::size_t>(kMaxHandoffs),
                                                  static_cast<std::size_t>(cfg.ring.slot_count), by_memory}));
      work.resize(static_cast<std::size_t>(n));
      work[0].handoff = std::move(first);
      for (int i = 1; i < n; ++i) work[static_cast<std::size_t>(i)].handoff = segmenter.makeHandoff();
    } else {
      work.resize(1);
    }
    for (int i = 0; i < n; ++i) work_free.push(i);
  }

  // --- configuration and borrowed parts
  std::string shape_warning;  // set while the aggregator is built (declared before it)
  PipelineConfig config;
  camera::Camera& camera;
  results::ResultPublisher& publisher;
  int frame_width;
  int frame_height;

  // --- stages. The pixel thread owns the background, the segmenter's first half (prepare,
  // setBand), geometry detection and the ring's consumer side; the analysis thread the
  // segmenter's second half (finish, counters), the tracker, the aggregator and the latency
  // histogram. With analysis_threads = 1 there is no pixel thread: the analysis thread owns all
  // of them.
  FrameRing ring;
  // Replay under back-pressure: the acquisition thread, finding the ring full, sleeps until a
  // quarter of it is free and then fills that in one go (one wake-up per batch, not per frame).
  // The analysis threads give every slot back without waiting for new frames, so any batch up
  // to the ring's size is reached.
  const int back_pressure_batch = std::max(1, ring.slotCount() / 4);
  MedianBackground background;
  Segmenter segmenter;
  CellAggregator aggregator;
  Tracker tracker;             // preallocated; gets the geometry when the background is ready
  bool geometry_ready = false; // pixel thread
  ChannelGeometry detected;    // written by the pixel thread before the hand-off that says so
  std::vector<std::string> detected_warnings;
  LatencyHistogram latency;

  // --- one frame between the pixel thread and the analysis thread: what the camera said about
  // it and its prepared segmentation (objects found, edges placed). It holds no pixels: the pixel
  // thread has given the slot back (and a lent frame to the camera) before handing it on.
  struct Work {
    enum class Kind : std::uint8_t { not_ready, segmented, corrupt, failed } kind = Kind::not_ready;
    bool geometry_now = false;  // the geometry was detected on this frame
    camera::FrameInfo info;
    SegmentHandoff handoff;
  };
  std::vector<Work> work;  // preallocated; indices travel through the two queues below
  detail::SlotQueue work_free;  // analysis -> pixel thread (batched wake-ups, as the ring's free slots)
  // pixel -> analysis thread. The analysis thread is the faster one: asleep, it is woken once
  // per half of the hand-offs while frames stream in, and at once when the pixel thread has no
  // further frame waiting (so a live frame's result is never held back for a batch).
  detail::SlotQueue work_full;

  // --- shared state
  std::atomic<bool> stop{false};
  std::atomic<std::int64_t> frames_in{0};          // acquisition
  std::atomic<std::int64_t> frames_dropped{0};     // acquisition
  std::atomic<std::int64_t> frames_corrupt_acq{0}; // acquisition
  std::atomic<std::int64_t> frames_corrupt_ana{0}; // analysis (wrong size)
  std::atomic<std::int64_t> frames_processed{0};   // analysis
  std::atomic<std::int64_t> cells_total{0};
  std::atomic<std::int64_t> tracks_discarded{0};
  std::atomic<std::int64_t> rejected_edge{0}, rejected_small{0}, rejected_large{0};
  std::atomic<int> camera_state{0};  // 0 idle, 1 streaming, 2 stopped, 3 end_of_stream, 4 error

  mutable std::mutex mutex;  // guards the fields below (set-up and 1 Hz data only)
  ChannelGeometry geometry_snapshot;
  std::vector<std::string> warnings;
  double latency_p50 = 0, latency_p90 = 0, latency_p99 = 0, fps = 0;
  std::function<void(const ChannelGeometry&)> geometry_callback;
  std::exception_ptr error;

  results::DaemonStatus snapshot() const noexcept {
    results::DaemonStatus s;
    s.wall_utime_us = wallNowUs();
    // Read the consumer-side counters first: in_flight is then never negative.
    s.frames_processed = frames_processed.load(std::memory_order_acquire);
    const std::int64_t corrupt_ana = frames_corrupt_ana.load(std::memory_order_acquire);
    s.frames_in = frames_in.load(std::memory_order_acquire);
    s.frames_dropped = frames_dropped.load(std::memory_order_acquire);
    s.frames_corrupt = frames_corrupt_acq.load(std::memory_order_acquire) + corrupt_ana;
    s.frames_in_flight = std::max<std::int64_t>(0, s.frames_in - s.frames_processed - s.frames_dropped - s.frames_corrupt);
    s.frames_in = s.frames_processed + s.frames_dropped + s.frames_corrupt + s.frames_in_flight;
    s.queue_fill = ring.fullCount();
    s.queue_capacity = ring.slotCount();
    s.objects_rejected_edge = rejected_edge.load(std::memory_order_relaxed);
    s.objects_rejected_small = rejected_small.load(std::memory_order_relaxed);
    s.objects_rejected_large = rejected_large.load(std::memory_order_relaxed);
    s.cells_total = cells_total.load(std::memory_order_relaxed);
    {
      std::lock_guard lock(mutex);
      s.latency_p50_us = latency_p50;
      s.latency_p90_us = latency_p90;
      s.latency_p99_us = latency_p99;
      s.frames_per_s = fps;
    }
    static constexpr const char* kStates[] = {"idle", "streaming", "stopped", "end_of_stream", "error"};
    setState(s.camera_state, kStates[std::clamp(camera_state.load(), 0, 4)]);
    return s;
  }

  // --- acquisition thread
  // Set-up of a pipeline thread, in the thread itself: name, and for a live camera real-time
  // priority (the acquisition thread above the analysis thread) where the system permits it.
  void startThread(const char* name, int priority_offset) noexcept {
    nameThisThread(name);
    const int base = config.realtime_priority;
    if (base <= 0 || !camera.info().live) return;
    const int priority = std::min(99, base + priority_offset);
    const int rc = raiseToRealtime(priority);
    if (rc == 0) return;
    try {
      std::string w = std::string("thread ") + name + " keeps normal scheduling: SCHED_FIFO priority " +
                      std::to_string(priority) + " refused (" + std::strerror(rc) +
                      "; grant CAP_SYS_NICE or RLIMIT_RTPRIO, or set realtime_priority = 0)";
      std::lock_guard lock(mutex);
      warnings.push_back(std::move(w));
    } catch (...) {  // a warning is not worth failing the run
    }
  }

  void acquire() noexcept {
    startThread("pc-acquire", 1);
    const bool live = camera.info().live;
    // A slot whose grab gave no frame stays with the producer for the next grab: only the
    // consumer ever enqueues onto the free queue (single producer).
    std::int32_t held = -1;
    while (!stop.load(std::memory_order_relaxed)) {
      std::int32_t index = held;
      held = -1;
      if (index < 0) {
        if (live) {
          if (!ring.tryAcquireFree(index)) index = -1;
        } else if (!ring.waitAcquireFree(index, kWait, back_pressure_batch)) {
          continue;  // back-pressure; re-check stop
        }
      }
      camera::FrameSlot& slot = index >= 0 ? ring.slot(index) : ring.scratch();
      const camera::FrameStatus st = camera.grab(slot, kWait);
      if (st == camera::FrameStatus::ok) {
        if (index < 0) {
          frames_dropped.fetch_add(1, std::memory_order_relaxed);
          if (slot.isLent()) camera.returnFrame(slot);  // dropped: nobody reads it
        }
        frames_in.fetch_add(1, std::memory_order_release);
        if (index >= 0) ring.pushFull(index);
        continue;
      }
      if (slot.isLent()) camera.returnFrame(slot);  // a camera lends only with ok; never keep one
      held = index;
      if (st == camera::FrameStatus::corrupt) {
        frames_corrupt_acq.fetch_add(1, std::memory_order_relaxed);
        frames_in.fetch_add(1, std::memory_order_release);
      } else if (st == camera::FrameStatus::end_of_stream) {
        camera_state.store(3);
        break;
      }
      // timeout: try again
    }
    if (camera_state.load() == 1) camera_state.store(2);
    ring.pushFull(FrameRing::kEndOfStream);
  }


  // --- analysis thread
  void trackEnded(const FinishedTrack& f) noexcept override {
    const SteadyStats& steady = *f.steady;
    // A track without steady frames is a result only when the run ended under it (the cell had
    // no time to reach x_ss); otherwise it is a fragment (noise, or a track lost in the inlet
    // and picked up again) and is not reported.
    if (steady.n == 0 && (f.end != TrackEnd::end_of_run || f.frames_seen < config.measurement.min_frames)) {
      tracks_discarded.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    const std::int64_t id = cells_total.fetch_add(1, std::memory_order_relaxed) + 1;
    results::CellResult r = aggregator.measure(id, steady, f.first_frame, f.last_frame);
    r.result_ns = steadyNowNs();
    r.wall_utime_us = wallNowUs();
    publisher.publishCell(r);
    if (steady.n > 0 && r.last_frame_arrival_ns > 0)
      latency.add(1e-3 * static_cast<double>(r.result_ns - r.last_frame_arrival_ns));
    if (config.measurement.publish_trajectory) {
      for (results::TrajectoryPoint p : f.points) {
        p.cell_id = id;
        publisher.publishTrajectory(p);
      }
    }
  }

  // Pixel thread, on the first frame with a ready background: the band the segmenter and the
  // background keep to from now on. The analysis thread takes the geometry over with the
  // hand-off of this frame (acceptGeometry).
  void detectGeometry() {
    std::vector<std::string> found;
    ChannelGeometry g = detectChannelGeometry(background.image(), config.geometry, config.measurement.steady_x_um, found);
    const int margin = config.segmentation.band_margin_px;
    if (margin >= 0) {
      const auto [y0, y1] = segmentationBand(g, margin);
      segmenter.setBand(y0, y1);
      background.setRowRange(y0, y1);  // rows outside the band are never looked at again
    }
    detected = g;
    detected_warnings = std::move(found);
    geometry_ready = true;
  }

  // Analysis thread, before the first segmented frame is tracked.
  void acceptGeometry() {
    tracker.setGeometry(detected);
    std::function<void(const ChannelGeometry&)> cb;
    {
      std::lock_guard lock(mutex);
      geometry_snapshot = detected;
      warnings.insert(warnings.end(), detected_warnings.begin(), detected_warnings.end());
      cb = geometry_callback;
    }
    if (cb) cb(detected);
  }

  void publishStatusNow(Clock::time_point& last, std::int64_t& last_processed) noexcept {
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - last).count();
    const std::int64_t processed = frames_processed.load(std::memory_order_relaxed);
    {
      std::lock_guard lock(mutex);
      latency_p50 = latency.quantile(0.50);
      latency_p90 = latency.quantile(0.90);
      latency_p99 = latency.quantile(0.99);
      if (dt > 0) fps = static_cast<double>(processed - last_processed) / dt;
    }
    last = now;
    last_processed = processed;
    publisher.publishStatus(snapshot());
  }

  // --- pixel thread: background update, threshold pass over the band, labelling, the detected
  // pixels' differences; the slot goes back to the ring and the prepared frame on to the
  // analysis thread.
  void pixels() noexcept {
    startThread("pc-pixels", 0);
    bool failed = false;
    for (;;) {
      std::int32_t index = -1;
      if (!ring.waitPopFull(index, kWait)) continue;  // the acquisition thread always ends the stream
      std::int32_t w = kEndOfWork;
      if (index != FrameRing::kEndOfStream) {
        while (!work_free.waitPop(w, kWait, std::max(1, static_cast<int>(work.size()) / 2))) {
        }  // back-pressure: the ring fills behind us
        camera::FrameSlot& slot = ring.slot(index);
        Work& job = work[static_cast<std::size_t>(w)];
        job.info = slot.info;
        job.geometry_now = false;
        const ImageView16 frame = viewOf(slot);
        if (frame.width != frame_width || frame.height != frame_height || failed) {
          job.kind = Work::Kind::corrupt;
        } else {
          try {
            job.kind = prepareFrame(frame, job);
          } catch (...) {  // set-up work (geometry) on the first ready frame
            std::lock_guard lock(mutex);
            error = std::current_exception();
            failed = true;
            stop.store(true);
            job.kind = Work::Kind::failed;
          }
        }
        // The frame's pixels are read for the last time: a lent buffer goes back to the camera
        // now (a driver's buffer pool must not wait for the analysis), and the slot to the ring.
        if (slot.isLent()) camera.returnFrame(slot);
        ring.release(index);
      }
      // Capacity for every index and the end marker: never fails.
      work_full.push(w, /*wake_now=*/w == kEndOfWork || ring.fullCount() == 0);
      if (w == kEndOfWork) break;
    }
  }

  // The background takes the frame; on the first frame with a ready background the geometry is
  // detected (job.geometry_now). False while the background is not ready (nothing to segment).
  bool updateBackground(const ImageView16& frame, Work& job) {
    background.update(frame);
    if (!background.ready()) return false;
    if (!geometry_ready) {
      detectGeometry();
      job.geometry_now = true;
    }
    return true;
  }

  // Pixel thread: the background and the first half of the segmentation, into the hand-off.
  Work::Kind prepareFrame(const ImageView16& frame, Work& job) {
    if (!updateBackground(frame, job)) return Work::Kind::not_ready;
    segmenter.prepare(frame, background.image(), segmenter.thresholdFor(background.noiseSigma()), job.handoff);
    return Work::Kind::segmented;
  }

  // --- analysis thread: the rest of the segmentation (edge placement from the stored
  // differences, clean-up, moments), tracking, measurement, publishing. It reads no pixels (the
  // pixel thread gave the slot back).
  void analyse() noexcept {
    startThread("pc-analysis", 0);
    auto last_status = Clock::now();
    std::int64_t last_processed = 0;
    const auto interval = std::chrono::duration<double>(config.status_interval_s);
    bool failed = false;
    for (;;) {
      std::int32_t w = kEndOfWork;
      const bool got = work_full.waitPop(w, kWait, std::max(1, static_cast<int>(work.size()) / 2));
      if (Clock::now() - last_status >= interval) publishStatusNow(last_status, last_processed);
      if (!got) continue;
      if (w == kEndOfWork) break;
      Work& job = work[static_cast<std::size_t>(w)];
      const bool corrupt = job.kind == Work::Kind::corrupt || failed;
      if (!corrupt && job.kind == Work::Kind::segmented) {
        try {
          finishFrame(job);
        } catch (...) {  // set-up work (tracker allocation) on the first segmented frame
          std::lock_guard lock(mutex);
          error = std::current_exception();
          failed = true;
          stop.store(true);
        }
      }
      work_free.push(w);
      if (corrupt) frames_corrupt_ana.fetch_add(1, std::memory_order_release);
      else frames_processed.fetch_add(1, std::memory_order_release);
    }
    tracker.finishAll(*this);
    publishStatusNow(last_status, last_processed);
  }

  // The analysis thread alone (analysis_threads = 1): both halves of every frame, one after the
  // other, against the background as it is.
  void analyseAlone() noexcept {
    startThread("pc-analysis", 0);
    auto last_status = Clock::now();
    std::int64_t last_processed = 0;
    const auto interval = std::chrono::duration<double>(config.status_interval_s);
    bool failed = false;
    Work& job = work.front();
    for (;;) {
      std::int32_t index = -1;
      const bool got = ring.waitPopFull(index, kWait);
      if (Clock::now() - last_status >= interval) publishStatusNow(last_status, last_processed);
      if (!got) continue;
      if (index == FrameRing::kEndOfStream) break;
      camera::FrameSlot& slot = ring.slot(index);
      const ImageView16 frame = viewOf(slot);
      if (frame.width != frame_width || frame.height != frame_height || failed) {
        if (slot.isLent()) camera.returnFrame(slot);
        frames_corrupt_ana.fetch_add(1, std::memory_order_release);
        ring.release(index);
        continue;
      }
      try {
        job.geometry_now = false;
        job.info = slot.info;
        // Both halves of the segmentation at once (Segmenter::segment): edge placement reads
        // the frame and the background, still in the cache, instead of a copy of the differences.
        if (updateBackground(frame, job)) {
          if (job.geometry_now) acceptGeometry();
          trackObjects(job.info, segmenter.segment(frame, background.image(),
                                                   segmenter.thresholdFor(background.noiseSigma())));
        }
      } catch (...) {  // set-up work (geometry, tracker allocation) on the first ready frame
        std::lock_guard lock(mutex);
        error = std::current_exception();
        failed = true;
        stop.store(true);
      }
      // The last read of the frame's pixels is over: a lent buffer goes back to the camera now,
      // not when the slot is next grabbed into (a driver's buffer pool must not wait for that).
      if (slot.isLent()) camera.returnFrame(slot);
      ring.release(index);
      frames_processed.fetch_add(1, std::memory_order_release);
    }
    tracker.finishAll(*this);
    publishStatusNow(last_status, last_processed);
  }

  // Analysis thread (two threads): the second half of the segmentation, then tracking.
  void finishFrame(const Work& job) {
    if (job.geometry_now) acceptGeometry();
    trackObjects(job.info, segmenter.finish(job.handoff));
  }

  void trackObjects(const camera::FrameInfo& info, std::span<const DetectedObject> objects) {
    const auto& c = segmenter.counters();
    rejected_edge.store(c.rejected_edge, std::memory_order_relaxed);
    rejected_small.store(c.rejected_small, std::memory_order_relaxed);
    rejected_large.store(c.rejected_large, std::memory_order_relaxed);
    tracker.update(info, objects, frame_width, *this);
  }
};

Pipeline::Pipeline(const PipelineConfig& config, camera::Camera& camera, const surface::CalibrationSurface& surface,
                   results::ResultPublisher& publisher)
    : config_(config) {
  config_.validate();
  if (config_.analysis_threads == 0) {  // automatic: two threads pay only for a replay with two cores
    config_.analysis_threads = camera.info().live || usableCpuCount() < 2 ? 1 : 2;
  }
  const auto [w, h] = cameraFrameSize(camera);
  config_.validateForFrame(w, h);
  bool ring_capped = false;
  const int slot_w = std::max(w, config_.ring.max_frame_width_px), slot_h = std::max(h, config_.ring.max_frame_height_px);
  // A camera that lends every frame keeps the frames in its own buffers: the slots hold none.
  const auto slot_bytes = camera.info().lends_every_frame
                              ? std::size_t{0}
                              : static_cast<std::size_t>(slot_w) * static_cast<std::size_t>(slot_h) * sizeof(std::uint16_t);
  if (config_.ring.slot_count == 0) {
    config_.ring.slot_count =
        autoSlotCount(camera.info().live, camera.settings().frame_rate_hz, slot_bytes, &ring_capped);
  }
  // A ring that cannot fit is bad input, said before anything is allocated or measured.
  const double ring_mb = static_cast<double>(config_.ring.slot_count) * static_cast<double>(slot_bytes) / 1e6;
  const std::string ring_what = "ring.slot_count = " + std::to_string(config_.ring.slot_count) + ": " +
                                std::to_string(config_.ring.slot_count) + " slots of " + std::to_string(slot_w) +
                                " x " + std::to_string(slot_h) + " px need " + std::to_string(std::lround(ring_mb)) +
                                " MB";
  const double memory_mb = static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / 1e6;
  if (memory_mb > 0 && ring_mb > memory_mb) {
    throw std::invalid_argument(ring_what + ", more than this machine's " + std::to_string(std::lround(memory_mb)) +
                                " MB of memory");
  }
  try {
    impl_ = std::make_unique<Impl>(config_, camera, surface, publisher, w, h);
  } catch (const std::bad_alloc&) {
    throw std::invalid_argument(ring_what + " (with the other buffers), which could not be allocated");
  }
  if (ring_capped) {
    impl_->warnings.push_back("ring.slot_count = 0 (automatic): " + std::to_string(config_.ring.slot_count) +
                              " slots, the most that 1 GiB holds, are less than " +
                              std::to_string(static_cast<int>(kLiveRingSeconds * 1000)) + " ms of frames at " +
                              std::to_string(camera.settings().frame_rate_hz) + " Hz; a stall that long drops frames");
  }
  if (!impl_->shape_warning.empty()) impl_->warnings.push_back(impl_->shape_warning);
  const double cam_px = camera.info().pixel_size_um;
  if (cam_px > 0 && std::abs(cam_px - config_.geometry.pixel_size_um) > 0.01 * config_.geometry.pixel_size_um) {
    impl_->warnings.push_back("camera reports a pixel size of " + std::to_string(cam_px) +
                              " um, the configuration says geometry.pixel_size_um = " +
                              std::to_string(config_.geometry.pixel_size_um) + " um; using the configuration");
  }
}

Pipeline::~Pipeline() = default;

void Pipeline::run() {
  Impl& im = *impl_;
  im.camera.start();  // throws CameraError: nothing measured yet
  im.camera_state.store(1);
  const bool split = im.config.analysis_threads > 1;
  std::thread analysis([&im, split] { split ? im.analyse() : im.analyseAlone(); });
  std::thread pixels;
  if (split) pixels = std::thread([&im] { im.pixels(); });
  std::thread acquisition([&im] { im.acquire(); });
  acquisition.join();
  if (pixels.joinable()) pixels.join();
  analysis.join();
  im.camera.stop();
  std::exception_ptr err;
  {
    std::lock_guard lock(im.mutex);
    err = im.error;
  }
  if (err) {
    im.camera_state.store(4);
    std::rethrow_exception(err);
  }
}

void Pipeline::requestStop() noexcept { impl_->stop.store(true, std::memory_order_relaxed); }

results::DaemonStatus Pipeline::status() const noexcept { return impl_->snapshot(); }

ChannelGeometry Pipeline::geometry() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->geometry_snapshot;
}

void Pipeline::onGeometry(std::function<void(const ChannelGeometry&)> callback) {
  std::lock_guard lock(impl_->mutex);
  impl_->geometry_callback = std::move(callback);
}

void Pipeline::fillRunMetadata(results::RunMetadata& m) const {
  m.pixel_size_um = config_.geometry.pixel_size_um;
  m.channel_size_um = config_.geometry.channel_size_um;
  m.viscosity_mPa_s = config_.measurement.viscosity_mPa_s;
  m.steady_x_um = config_.measurement.steady_x_um;
  const ChannelGeometry g = geometry();
  if (g.valid) {
    m.entrance_x_px = g.entrance_x_px;
    m.axis_y_px = g.axis_y_px;
  }
}

std::vector<std::string> Pipeline::warnings() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->warnings;
}

}  // namespace parachute::pipeline
