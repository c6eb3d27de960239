// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What the pipeline produces and the sinks consume. Plain values, fixed size, copyable without
// allocation, so they can travel through lock-free queues on the hot path.

#include <array>
#include <cstdint>
#include <string>

namespace parachute::results {

/// Quality flags of a cell result (bitwise OR). Values equal the LCM cell_result_t constants.
enum CellFlag : std::int32_t {
  kFlagTooFewFrames = 1,    ///< fewer steady-region frames than configured minimum
  kFlagOutsideSurface = 2,  ///< (Ta, eps) outside the calibration surface's domain
  kFlagUnsteadyShape = 4,   ///< Ta drifted or scattered beyond the configured bound
  kFlagOffCentre = 8,       ///< mean lateral offset beyond the configured bound
  kFlagNoSteadyRegion = 16, ///< the cell left (or the run ended) before reaching x_ss
};

/// One measured cell: averages over its steady-region frames. NaN where not measurable.
struct CellResult {
  std::int64_t cell_id = 0;
  std::uint64_t first_frame = 0;
  std::uint64_t last_frame = 0;
  std::int32_t frames_used = 0;
  double ta_mean = 0, ta_sd = 0;
  double eps_mean = 0, eps_sd = 0;
  double u_cell_mean_mm_s = 0, u_cell_sd_mm_s = 0;
  double ca_cell = 0;
  double mu_s_uN_m = 0;
  double mu_s_lo_uN_m = 0;           ///< 1-sigma interval
  double mu_s_hi_uN_m = 0;
  double area_um2 = 0;
  double lateral_offset_um = 0;
  std::int32_t flags = 0;
  std::int64_t last_frame_arrival_ns = 0;  ///< steady_clock arrival of the cell's last steady frame
  std::int64_t result_ns = 0;              ///< steady_clock time the result was made
  std::int64_t wall_utime_us = 0;          ///< Unix time, microseconds, when the result was made

  bool valid() const noexcept { return flags == 0; }
};

/// One tracked object in one frame: a row of the per-frame trajectory table.
struct TrajectoryPoint {
  std::int64_t cell_id = 0;
  std::uint64_t frame_id = 0;
  std::int64_t timestamp_ns = 0;    ///< camera time stamp
  double x_um = 0;                  ///< centroid along the flow, from the channel entrance
  double y_um = 0;                  ///< centroid across the flow, from the channel axis
  double area_um2 = 0;
  double taylor_deformation = 0;
  double confinement = 0;
  double orientation_rad = 0;
  bool in_steady_region = false;
};

/// Counters of the daemon since the run started, sampled about once a second.
/// Invariant: frames_in == frames_processed + frames_dropped + frames_corrupt + frames_in_flight.
struct DaemonStatus {
  std::int64_t wall_utime_us = 0;
  std::int64_t frames_in = 0;
  std::int64_t frames_processed = 0;
  std::int64_t frames_dropped = 0;
  std::int64_t frames_corrupt = 0;
  std::int64_t frames_in_flight = 0;
  std::int32_t queue_fill = 0;
  std::int32_t queue_capacity = 0;
  double frames_per_s = 0;
  double latency_p50_us = 0, latency_p90_us = 0, latency_p99_us = 0;
  std::int64_t objects_rejected_edge = 0;
  std::int64_t objects_rejected_small = 0;
  std::int64_t objects_rejected_large = 0;
  std::int64_t cells_total = 0;
  std::array<char, 16> camera_state{};  ///< NUL-terminated: idle, streaming, stopped, end_of_stream, error
};

/// Everything a results file or a subscriber needs to interpret the numbers. Made once, before
/// the first frame; strings allowed (not on the hot path).
struct RunMetadata {
  std::string run_id;
  std::string started_utc;
  std::string software_version;
  std::string git_commit;
  std::string camera_uri;
  std::string camera_model;
  std::string camera_settings_json;
  double pixel_size_um = 0;
  double channel_size_um = 0;
  double viscosity_mPa_s = 0;
  double entrance_x_px = 0;         ///< channel entrance in frame pixels
  double axis_y_px = 0;             ///< channel axis in frame pixels
  double steady_x_um = 0;           ///< x_ss past the entrance
  std::string surface_path;
  std::string surface_name;
  std::string surface_checksum;
  std::string config_toml;          ///< the effective configuration, as TOML
};

/// Where the pipeline hands its results. Implementations must be non-blocking, non-throwing and
/// allocation-free in publish*(): they enqueue and return (a full queue counts a loss rather
/// than blocking the analysis thread). Called by one pipeline thread at a time, never concurrently,
/// each call ordered after the last (the analysis thread, the frame worker that tracks, or at the
/// end of Pipeline::run() its caller).
class ResultPublisher {
 public:
  virtual ~ResultPublisher() = default;
  virtual void publishCell(const CellResult& cell) noexcept = 0;
  virtual void publishTrajectory(const TrajectoryPoint& point) noexcept = 0;
  virtual void publishStatus(const DaemonStatus& status) noexcept = 0;
};

}  // namespace parachute::results
