// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/Pipeline.hpp"

#include "detail/SlotQueue.hpp"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>
#include <readerwriterqueue/readerwriterqueue.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <chrono>
#include <condition_variable>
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
        shared_background(cfg.analysis_threads > 1 && cfg.analysis_split == AnalysisSplit::frames
                              ? std::make_unique<SharedMedianCycles>(cfg.background, width, height, 2)
                              : nullptr),
        primary(cfg, width, height, shared_background.get(), 0),
        aggregator(cfg.measurement, surf,
                   shapeCorrectionFor(cfg.measurement.shape_correction, cfg.geometry.pixel_size_um,
                                      cfg.measurement.shape_correction_file, &shape_warning)),
        tracker(cfg.tracking, cfg.measurement, ChannelGeometry{}, cfg.segmentation.max_objects),
        work_free(static_cast<std::size_t>(kMaxHandoffs) + 2),
        work_full(static_cast<std::size_t>(kMaxHandoffs) + 2) {
    const bool split = cfg.analysis_threads > 1;
    int n = 1;  // one thread segments with the segmenter's own hand-off (Segmenter::segment)
    if (split && cfg.analysis_split == AnalysisSplit::frames) {
      secondary.emplace(cfg, width, height, shared_background.get(), 1);
      block_frames = cfg.analysisBlockFrames();
      blocks = std::make_unique<Block[]>(kBlocks);
      const std::size_t objects = static_cast<std::size_t>(block_frames) * static_cast<std::size_t>(cfg.segmentation.max_objects);
      for (int i = 0; i < kBlocks; ++i) {
        blocks[i].frames.resize(static_cast<std::size_t>(block_frames));
        blocks[i].objects.resize(objects);
      }
      slot_readers = std::make_unique<std::atomic<std::uint8_t>[]>(static_cast<std::size_t>(ring.slotCount()));
      for (auto& q : frame_queues) q = std::make_unique<FrameQueue>(static_cast<std::size_t>(ring.slotCount()) + 2);
      n = 0;  // no per-frame hand-offs
    } else if (split) {
      // Up to kMaxHandoffs, no more than the ring's slots, and within kHandoffBudgetBytes (a
      // hand-off is sized for the worst frame: ~2.4 MB at 2048 x 48, far more for large ROIs).
      SegmentHandoff first = primary.segmenter.makeHandoff();
      const std::size_t by_memory = std::max<std::size_t>(2, kHandoffBudgetBytes / std::max<std::size_t>(1, first.bytes()));
      n = static_cast<int>(std::min<std::size_t>({static_cast<std::size_t>(kMaxHandoffs),
                                                  static_cast<std::size_t>(cfg.ring.slot_count), by_memory}));
      work.resize(static_cast<std::size_t>(n));
      work[0].handoff = std::move(first);
      for (int i = 1; i < n; ++i) work[static_cast<std::size_t>(i)].handoff = primary.segmenter.makeHandoff();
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
  // of them. With the frame split each frame worker owns one Analyser, and the tracker, the
  // aggregator and the latency histogram belong to whichever worker holds `tracking_busy`.
  FrameRing ring;
  // Replay under back-pressure: the acquisition thread, finding the ring full, sleeps until a
  // quarter of it is free and then fills that in one go (one wake-up per batch, not per frame).
  // The analysis threads give every slot back without waiting for new frames, so any batch up
  // to the ring's size is reached.
  const int back_pressure_batch = std::max(1, ring.slotCount() / 4);
  // The background and segmenter of one thread that segments frames, and the geometry it
  // detected on its first frame with a ready background.
  struct Analyser {
    Analyser(const PipelineConfig& cfg, int width, int height, SharedMedianCycles* shared, int copy)
        : background(shared != nullptr ? MedianBackground(*shared, copy) : MedianBackground(cfg.background, width, height)),
          segmenter(cfg.segmentation, cfg.geometry.pixel_size_um, cfg.geometry.channel_size_um,
                    std::max(width, cfg.ring.max_frame_width_px), std::max(height, cfg.ring.max_frame_height_px)) {}
    MedianBackground background;
    Segmenter segmenter;
    bool geometry_ready = false;
    ChannelGeometry detected;  // written before the hand-off (or block) that says so
    std::vector<std::string> detected_warnings;
  };
  // The frame split's two backgrounds share their history and their median computation.
  std::unique_ptr<SharedMedianCycles> shared_background;
  Analyser primary;                 // the pixel thread's, the analysis thread's, frame worker 0's
  std::optional<Analyser> secondary;  // frame worker 1's (frame split only)
  CellAggregator aggregator;
  Tracker tracker;             // preallocated; gets the geometry when the background is ready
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

  // --- the frame split: two frame workers, each reading every frame in order (its own queue
  // from the acquisition thread) and segmenting the frames of every other block into a Block;
  // the segmented frames are tracked in order by whichever worker finds the tracker free.
  static constexpr int kBlocks = 4;  // block buffers: a worker may run up to ~3 blocks ahead
  struct BlockFrame {
    camera::FrameInfo info;
    Work::Kind kind = Work::Kind::not_ready;
    bool geometry_now = false;
    std::uint32_t object_count = 0;  // its objects: Block::objects[frame index * max_objects, ...)
    SegmentationCounters counters;   // the owner's segmenter's, after this frame
  };
  struct Block {
    std::vector<BlockFrame> frames;       // block_frames
    std::vector<DetectedObject> objects;  // block_frames * max_objects
    // Frames the owner has finished (owner -> tracker, seq_cst; see drainTracking). It publishes
    // them at the block's end, or earlier when no further frame is waiting (a live camera, the
    // end of a recording): results are then not held back for a full block.
    std::atomic<int> filled{0};
    int tracked = 0;                      // frames tracked (the token holder's)
  };
  using FrameQueue = moodycamel::BlockingReaderWriterQueue<std::int32_t>;
  int block_frames = 0;  // 0: no frame split
  std::unique_ptr<Block[]> blocks;
  std::array<std::unique_ptr<FrameQueue>, 2> frame_queues;  // acquisition -> worker 0 / 1
  std::unique_ptr<std::atomic<std::uint8_t>[]> slot_readers;  // workers yet to finish with a slot
  std::mutex release_mutex;  // the ring's free queue and Camera::returnFrame: one thread at a time
  // The tracker's token: the worker that sets it tracks every published frame in order, then
  // clears it. The five fields after it belong to the holder.
  std::atomic<bool> tracking_busy{false};
  std::int64_t next_block = 0;
  bool tracking_failed = false;
  std::array<SegmentationCounters, 2> worker_counters{};  // each owner's, as of its last tracked frame
  Clock::time_point last_status_time = Clock::now();
  std::int64_t last_status_processed = 0;
  std::atomic<std::int64_t> blocks_tracked{0};  // blocks fully tracked (their buffers are free)
  std::mutex block_mutex;  // with block_freed: a worker waiting for a block buffer
  std::condition_variable block_freed;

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

  // Frames waiting for analysis (approximate while the threads run).
  int queueFill() const noexcept {
    if (block_frames == 0) return ring.fullCount();
    return static_cast<int>(std::max(frame_queues[0]->size_approx(), frame_queues[1]->size_approx()));
  }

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
    s.queue_fill = queueFill();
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
        if (index >= 0) deliver(index);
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
    deliver(FrameRing::kEndOfStream);
  }

  // A full slot (or the end of the stream) to the analysis: the ring's full queue, or with the
  // frame split both workers' queues (capacity for every slot and the end: never fails).
  void deliver(std::int32_t index) noexcept {
    if (block_frames == 0) {
      ring.pushFull(index);
      return;
    }
    if (index >= 0) slot_readers[static_cast<std::size_t>(index)].store(2, std::memory_order_relaxed);
    for (auto& q : frame_queues) q->try_enqueue(index);  // release: the slot's frame and count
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
  void detectGeometry(Analyser& a) {
    std::vector<std::string> found;
    ChannelGeometry g = detectChannelGeometry(a.background.image(), config.geometry, config.measurement.steady_x_um, found);
    const int margin = config.segmentation.band_margin_px;
    if (margin >= 0) {
      const auto [y0, y1] = segmentationBand(g, margin);
      a.segmenter.setBand(y0, y1);
      a.background.setRowRange(y0, y1);  // rows outside the band are never looked at again
    }
    a.detected = g;
    a.detected_warnings = std::move(found);
    a.geometry_ready = true;
  }

  // Analysis thread (or the tracking frame worker), before the first segmented frame is tracked.
  void acceptGeometry(const Analyser& a) {
    tracker.setGeometry(a.detected);
    std::function<void(const ChannelGeometry&)> cb;
    {
      std::lock_guard lock(mutex);
      geometry_snapshot = a.detected;
      warnings.insert(warnings.end(), a.detected_warnings.begin(), a.detected_warnings.end());
      cb = geometry_callback;
    }
    if (cb) cb(a.detected);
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
            failWith(std::current_exception());
            failed = true;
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
  // `owns`: this thread segments the frame (the frame split; always true otherwise).
  bool updateBackground(Analyser& a, const ImageView16& frame, bool& geometry_now, bool owns = true) {
    if (!a.background.update(frame, owns))  // sizes are checked before: only a shared copy fails
      throw std::runtime_error("the other frame worker stopped");
    if (!a.background.ready()) return false;
    if (!a.geometry_ready) {
      detectGeometry(a);
      geometry_now = true;
    }
    return true;
  }

  // Pixel thread: the background and the first half of the segmentation, into the hand-off.
  Work::Kind prepareFrame(const ImageView16& frame, Work& job) {
    if (!updateBackground(primary, frame, job.geometry_now)) return Work::Kind::not_ready;
    primary.segmenter.prepare(frame, primary.background.image(),
                              primary.segmenter.thresholdFor(primary.background.noiseSigma()), job.handoff);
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
          failWith(std::current_exception());
          failed = true;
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
        if (updateBackground(primary, frame, job.geometry_now)) {
          if (job.geometry_now) acceptGeometry(primary);
          trackObjects(job.info, primary.segmenter.segment(frame, primary.background.image(),
                                                           primary.segmenter.thresholdFor(primary.background.noiseSigma())));
        }
      } catch (...) {  // set-up work (geometry, tracker allocation) on the first ready frame
        failWith(std::current_exception());
        failed = true;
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
    if (job.geometry_now) acceptGeometry(primary);
    trackObjects(job.info, primary.segmenter.finish(job.handoff));
  }

  void trackObjects(const camera::FrameInfo& info, std::span<const DetectedObject> objects) {
    storeRejected(primary.segmenter.counters());
    tracker.update(info, objects, frame_width, *this);
  }

  void storeRejected(const SegmentationCounters& c) noexcept {
    rejected_edge.store(c.rejected_edge, std::memory_order_relaxed);
    rejected_small.store(c.rejected_small, std::memory_order_relaxed);
    rejected_large.store(c.rejected_large, std::memory_order_relaxed);
  }

  // --- frame workers (the frame split). Worker `me` reads every frame in order: the frames of
  // the blocks it owns (block b belongs to worker b % 2) it segments into the block's buffer,
  // the others only update its copy of the shared background (reading none of their pixels), so
  // that both copies are the one background of a single thread at every frame.
  void frameWorker(int me) noexcept {
    startThread(me == 0 ? "pc-frames-0" : "pc-frames-1", 0);
    Analyser& a = me == 0 ? primary : *secondary;
    FrameQueue& queue = *frame_queues[static_cast<std::size_t>(me)];
    const int max_objects = config.segmentation.max_objects;
    std::int64_t seq = 0;  // frames read so far (every worker reads the same sequence)
    Block* block = nullptr;  // the owned block being filled
    int in_block = 0;        // its frames done
    bool failed = false;
    for (;;) {
      std::int32_t index = FrameRing::kEndOfStream;
      if (!queue.wait_dequeue_timed(index, kWait)) {
        drainTracking();  // status messages while no frame comes
        continue;
      }
      if (index == FrameRing::kEndOfStream) break;
      const std::int64_t b = seq / block_frames;
      in_block = static_cast<int>(seq % block_frames);
      ++seq;
      camera::FrameSlot& slot = ring.slot(index);
      const ImageView16 frame = viewOf(slot);
      const bool fits = frame.width == frame_width && frame.height == frame_height;
      if (b % 2 == me) {
        if (in_block == 0) block = &claimBlock(b);
        BlockFrame& f = block->frames[static_cast<std::size_t>(in_block)];
        f.info = slot.info;
        f.geometry_now = false;
        f.object_count = 0;
        f.kind = Work::Kind::corrupt;
        if (fits && !failed) {
          try {
            f.kind = Work::Kind::not_ready;
            if (updateBackground(a, frame, f.geometry_now, /*owns=*/true)) {
              const auto objects = a.segmenter.segment(frame, a.background.image(),
                                                       a.segmenter.thresholdFor(a.background.noiseSigma()));
              const std::size_t n = std::min<std::size_t>(objects.size(), static_cast<std::size_t>(max_objects));
              std::copy_n(objects.begin(), n,
                          block->objects.begin() + static_cast<std::ptrdiff_t>(in_block) * max_objects);
              f.object_count = static_cast<std::uint32_t>(n);
              f.kind = Work::Kind::segmented;
            }
          } catch (...) {  // set-up work (geometry) on the first ready frame
            failWith(std::current_exception());
            failed = true;
            shared_background->abandon();  // the other worker must not wait for this one
            f.kind = Work::Kind::failed;
          }
        }
        f.counters = a.segmenter.counters();
        ++in_block;
        if (in_block == block_frames || queue.size_approx() == 0) publishFrames(*block, in_block);
        if (in_block == block_frames) block = nullptr;
      } else if (fits && !failed) {
        try {
          bool ignored = false;
          updateBackground(a, frame, ignored, /*owns=*/false);
        } catch (...) {
          failWith(std::current_exception());
          failed = true;
          shared_background->abandon();
        }
      }
      doneWithSlot(index);
    }
    if (block != nullptr) publishFrames(*block, in_block);  // the last block, short
    drainTracking();
  }

  // A set-up error on a pipeline thread: the first one is what run() rethrows; the run stops.
  void failWith(std::exception_ptr e) noexcept {
    std::lock_guard lock(mutex);
    if (!error) error = e;
    stop.store(true);
  }

  // The buffer for owned block b, once the tracker is done with the block that used it last.
  Block& claimBlock(std::int64_t b) noexcept {
    while (blocks_tracked.load(std::memory_order_acquire) <= b - kBlocks) {
      drainTracking();
      std::unique_lock lock(block_mutex);
      block_freed.wait_for(lock, kWait, [&] { return blocks_tracked.load(std::memory_order_acquire) > b - kBlocks; });
    }
    return blocks[static_cast<std::size_t>(b % kBlocks)];
  }

  // The owner: the first `frames` frames of `block` are done.
  void publishFrames(Block& block, int frames) noexcept {
    if (block.filled.load(std::memory_order_relaxed) == frames) return;
    block.filled.store(frames, std::memory_order_seq_cst);
    drainTracking();
  }

  // The last worker to finish with a slot gives the lent frame back and the slot to the ring.
  void doneWithSlot(std::int32_t index) noexcept {
    if (slot_readers[static_cast<std::size_t>(index)].fetch_sub(1, std::memory_order_acq_rel) != 1) return;
    camera::FrameSlot& slot = ring.slot(index);
    std::lock_guard lock(release_mutex);
    if (slot.isLent()) camera.returnFrame(slot);
    ring.release(index);
  }

  // Tracks every published frame in order, if no other worker is doing so; publishes the status
  // when it is due. No frame is left behind: a worker that publishes frames and finds the token
  // taken relies on the holder's check after clearing it (all four operations seq_cst, so either
  // the holder sees the new frames or the worker's exchange sees the token free).
  void drainTracking() noexcept {
    const auto interval = std::chrono::duration<double>(config.status_interval_s);
    for (;;) {
      bool expected = false;
      if (!tracking_busy.compare_exchange_strong(expected, true, std::memory_order_seq_cst)) return;
      for (;;) {
        Block& block = blocks[static_cast<std::size_t>(next_block % kBlocks)];
        const int filled = block.filled.load(std::memory_order_seq_cst);
        if (filled <= block.tracked) break;
        trackFrames(block, filled, static_cast<int>(next_block % 2));
        if (block.tracked < block_frames) break;
        // The buffer is free for the block kBlocks on.
        block.tracked = 0;
        block.filled.store(0, std::memory_order_relaxed);
        ++next_block;
        blocks_tracked.store(next_block, std::memory_order_seq_cst);
        { std::lock_guard lock(block_mutex); }
        block_freed.notify_all();
      }
      if (Clock::now() - last_status_time >= interval) publishStatusNow(last_status_time, last_status_processed);
      const Block& last = blocks[static_cast<std::size_t>(next_block % kBlocks)];
      const int tracked = last.tracked;
      tracking_busy.store(false, std::memory_order_seq_cst);
      if (last.filled.load(std::memory_order_seq_cst) <= tracked) return;
    }
  }

  // Tracks the block's frames [block.tracked, filled).
  void trackFrames(Block& block, int filled, int owner) noexcept {
    const Analyser& a = owner == 0 ? primary : *secondary;
    std::int64_t processed = 0, corrupt = 0;
    for (int i = block.tracked; i < filled; ++i) {
      const BlockFrame& f = block.frames[static_cast<std::size_t>(i)];
      if (f.kind == Work::Kind::corrupt || tracking_failed) {
        ++corrupt;
        continue;
      }
      ++processed;
      if (f.kind != Work::Kind::segmented) continue;
      try {
        if (f.geometry_now) acceptGeometry(a);
        const auto first = block.objects.begin() + static_cast<std::ptrdiff_t>(i) * config.segmentation.max_objects;
        tracker.update(f.info, std::span<const DetectedObject>(&*first, f.object_count), frame_width, *this);
      } catch (...) {  // set-up work (geometry callback, tracker allocation)
        failWith(std::current_exception());
        tracking_failed = true;
      }
    }
    block.tracked = filled;
    worker_counters[static_cast<std::size_t>(owner)] = block.frames[static_cast<std::size_t>(filled - 1)].counters;
    SegmentationCounters sum = worker_counters[0];
    sum.rejected_edge += worker_counters[1].rejected_edge;
    sum.rejected_small += worker_counters[1].rejected_small;
    sum.rejected_large += worker_counters[1].rejected_large;
    storeRejected(sum);
    if (corrupt > 0) frames_corrupt_ana.fetch_add(corrupt, std::memory_order_release);
    frames_processed.fetch_add(processed, std::memory_order_release);
  }

  // After both workers have ended (the run's thread): the tracks still open, the last status.
  void finishFrameWorkers() noexcept {
    drainTracking();
    tracker.finishAll(*this);
    publishStatusNow(last_status_time, last_status_processed);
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
  std::thread analysis, pixels;
  if (im.block_frames > 0) {
    analysis = std::thread([&im] { im.frameWorker(0); });
    pixels = std::thread([&im] { im.frameWorker(1); });
  } else {
    analysis = std::thread([&im, split] { split ? im.analyse() : im.analyseAlone(); });
    if (split) pixels = std::thread([&im] { im.pixels(); });
  }
  std::thread acquisition([&im] { im.acquire(); });
  acquisition.join();
  if (pixels.joinable()) pixels.join();
  analysis.join();
  if (im.block_frames > 0) im.finishFrameWorkers();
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
