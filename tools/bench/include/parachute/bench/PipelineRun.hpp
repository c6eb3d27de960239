// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One run of the full daemon pipeline over a FrameBlock: MemoryCamera (lending or copying the
// frames) -> Pipeline (acquisition
// and analysis threads) -> SinkHub -> LcmSink (udpm) + Hdf5Sink, measured from outside:
// wall time, process CPU time (getrusage: every thread), latency of each cell result (result
// time minus the arrival of the cell's last steady frame, measured in a publisher wrapper),
// resident memory sampled during the run.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "parachute/bench/MemoryCamera.hpp"
#include "parachute/results/Results.hpp"
#include "parachute/surface/CalibrationSurface.hpp"

namespace parachute::bench {

struct PipelineRunOptions {
  std::int64_t frames = 20000;
  double paced_rate_hz = 0;          ///< 0: full speed (replay, back-pressure); > 0: live, paced
  /// Paced: the camera's own queue (a driver's buffer count); 0 = as deep as the automatic ring
  /// (pipeline::autoSlotCount), since a driver is given its buffers the same way.
  int driver_buffer_frames = 0;
  int ring_slots = 0;                ///< PipelineConfig ring.slot_count; 0 = automatic
  /// The camera queue this run uses (driver_buffer_frames, or the automatic depth).
  int driverBufferFrames(int width_px, int height_px) const noexcept;
  /// The ring slots the pipeline will use (ring_slots, or pipeline::autoSlotCount).
  int ringSlots(int width_px, int height_px) const noexcept;
  /// false (default): the camera lends each block frame to the ring (zero-copy, as a driver
  /// whose DMA buffers hold the frames); true: it copies each frame into a ring slot.
  bool copy_frames = false;
  int analysis_threads = 0;          ///< PipelineConfig::analysis_threads (0 automatic, 1 or 2)
  std::string analysis_split = "frames";  ///< PipelineConfig::analysis_split: frames or stages
  /// Paced (live) runs: SCHED_FIFO priority of the pipeline threads (PipelineConfig's
  /// realtime_priority, whose default this is); 0 = normal scheduling.
  int realtime_priority = 10;
  int ring_slot_width_px = 0;        ///< 0: the frame size
  int ring_slot_height_px = 0;
  double entrance_x_px = 48;         ///< the workload's channel entrance (override when < 0)
  bool lcm = true;
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  bool hdf5 = true;
  std::string hdf5_path;             ///< empty: a temporary file, removed afterwards
  bool trajectory = true;            ///< publish and write per-frame trajectory rows
  double warmup_fraction = 0.2;      ///< RSS "after warm-up" is taken at this fraction of frames
  /// Throws std::invalid_argument naming the option.
  void validate(int frame_width_px, int frame_height_px) const;
};

struct PipelineRunResult {
  std::int64_t frames_expected = 0;
  results::DaemonStatus status;      ///< the pipeline's final counters
  double wall_s = 0;
  double cpu_s = 0;                  ///< all threads of the process during the run
  /// Per thread, from /proc/self/task (clock ticks: 10 ms resolution), sampled while streaming.
  double cpu_acquire_us_per_frame = 0;   ///< the camera's grab (a copy into the ring when it copies), waits
  double cpu_pixels_us_per_frame = 0;    ///< pixel thread: background, threshold, labelling, edge placement
  double cpu_analysis_us_per_frame = 0;  ///< analysis thread: clean-up, moments, tracking, measurement
  double cpu_sinks_us_per_frame = 0;     ///< LCM and HDF5 sink threads
  double cpu_worker0_us_per_frame = 0;   ///< frame split: frame worker 0 (all of a frame's analysis)
  double cpu_worker1_us_per_frame = 0;   ///< frame split: frame worker 1
  /// The analysis thread's CPU per frame, or the busier frame worker's with the frame split.
  double busiestAnalysisUsPerFrame() const noexcept {
    return cpu_analysis_us_per_frame > 0 ? cpu_analysis_us_per_frame
                                         : (cpu_worker0_us_per_frame > cpu_worker1_us_per_frame ? cpu_worker0_us_per_frame
                                                                                                 : cpu_worker1_us_per_frame);
  }
  std::int64_t cells = 0;            ///< CellResults published
  std::int64_t latency_samples = 0;
  double latency_p50_us = 0, latency_p99_us = 0, latency_max_us = 0;
  double rss_warm_mb = 0;            ///< resident set after warm-up
  double rss_end_mb = 0;             ///< at the end of the run (before the sinks close)
  double rss_max_after_warm_mb = 0;
  std::vector<double> rss_trace_mb; ///< RSS at 20 %, 40 %, ... 100 % of the frames in
  double peak_rss_mb = 0;            ///< getrusage ru_maxrss (whole process so far)
  bool copy_frames = false;          ///< the camera copied (true) or lent (false) the frames
  std::uint64_t frames_lent = 0;     ///< zero-copy: frames the camera lent ...
  std::uint64_t frames_returned = 0; ///< ... and got back (equal after every run)
  std::uint64_t camera_overruns = 0; ///< paced: frames the camera's queue lost
  double camera_max_late_us = 0;
  std::uint64_t sink_losses = 0;     ///< events lost by any sink (queue full)
  std::uint64_t sink_cell_losses = 0;        ///< of which cell results
  std::uint64_t sink_trajectory_losses = 0;  ///< of which trajectory points
  std::vector<std::string> sink_failures;
  std::vector<std::string> warnings;

  double framesPerS() const noexcept { return wall_s > 0 ? static_cast<double>(status.frames_processed) / wall_s : 0; }
  double cpuUsPerFrame() const noexcept {
    return status.frames_processed > 0 ? 1e6 * cpu_s / static_cast<double>(status.frames_processed) : 0;
  }
};

/// Opens the sinks' external resources once (the LCM URL), so that a bad one fails at set-up.
/// Throws sinks::SinkError.
void checkSinks(const PipelineRunOptions& options);

/// Runs the pipeline once. Throws std::invalid_argument / std::runtime_error on set-up errors.
PipelineRunResult runPipeline(std::shared_ptr<const FrameBlock> block, const surface::CalibrationSurface& surface,
                              const PipelineRunOptions& options);

/// Resident set size now, MB (/proc/self/statm).
double residentMb() noexcept;

}  // namespace parachute::bench
