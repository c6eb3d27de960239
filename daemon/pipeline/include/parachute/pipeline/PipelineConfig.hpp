// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
#include <cstddef>
// Configuration of the measurement pipeline: one plain struct, defaults for the paper's set-up
// (20x/0.95 NA on a 6.5 um sCMOS = 0.325 um/px, 7 um square channel, PBS at room temperature).
//
// The app fills it from TOML (table names = the nested struct names, keys = the field names,
// e.g. [segmentation] threshold_sigma = 5.0) and command-line overrides, then calls validate().
// validate() throws std::invalid_argument with one line naming the key and the value, e.g.
//   "geometry.pixel_size_um = -0.3: must be > 0".
// validateForFrame() additionally checks the values that need the frame size (x_ss inside the
// ROI, overrides inside the frame); Pipeline's constructor calls both.
//
// Conventions: x runs along the flow (cells move towards +x), y across it; pixel (x, y) covers
// [x, x+1) x [y, y+1). Positions in px are frame pixels; lengths in um are object-side.

#include <cstdint>
#include <optional>
#include <string>

namespace parachute::pipeline {

struct GeometryConfig {
  double pixel_size_um = 0.325;    ///< object-side pixel size; > 0
  double channel_size_um = 7.0;    ///< H, width and height of the square channel; > 0
  /// Overrides of the detected geometry (frame pixels). Unset = detect from the background.
  /// If the whole ROI is inside the channel the entrance cannot be seen: entrance_x_px is then
  /// taken from here, or 0 with a warning.
  std::optional<double> entrance_x_px;
  std::optional<double> axis_y_px;
  std::optional<double> wall_top_y_px;     ///< wall at smaller y
  std::optional<double> wall_bottom_y_px;  ///< wall at larger y
  /// Warn when the detected wall distance in px differs from H / pixel size by more than this
  /// fraction. In (0, 1).
  double wall_distance_tolerance = 0.05;
};

struct BackgroundConfig {
  /// Exact per-pixel median over a sparse history of `history_frames` frames, one taken every
  /// `sample_interval_frames` frames; the median is recomputed row by row, spread over the
  /// sample interval, so the background is never more than one interval stale.
  int history_frames = 15;          ///< m, odd, in [3, 63]
  int sample_interval_frames = 32;  ///< k, >= 1
  /// Segmentation starts once the history holds this many samples (median of those so far);
  /// frames before that count as processed without objects. In [1, history_frames].
  int min_samples = 5;
};

/// Which difference to the background is an object pixel.
enum class Polarity : std::uint8_t {
  dark,    ///< background - frame > threshold (the cell body in bright field)
  bright,  ///< frame - background > threshold
  both,    ///< |frame - background| > threshold (body and halo)
};
const char* toString(Polarity p) noexcept;
/// "dark", "bright" or "both"; throws std::invalid_argument naming the value otherwise.
Polarity parsePolarity(const char* text);

/// How two analysis threads share the work (PipelineConfig::analysis_split).
enum class AnalysisSplit : std::uint8_t {
  frames,  ///< each thread segments every other block of consecutive frames
  stages,  ///< one thread the pixel pass of every frame, the other the rest
};
const char* toString(AnalysisSplit s) noexcept;
/// "frames" or "stages"; throws std::invalid_argument naming the value otherwise.
AnalysisSplit parseAnalysisSplit(const char* text);

struct SegmentationConfig {
  /// Threshold = max(threshold_sigma * sigma_noise, threshold_min_grey), where sigma_noise is a
  /// robust (MAD) estimate of the frame-to-background noise, refreshed with the background.
  double threshold_sigma = 5.0;       ///< > 0
  double threshold_min_grey = 2.0;    ///< raw grey levels of the camera's bit depth, >= 0
  /// The cell body in bright field is darker than the background; its bright halo is optics.
  Polarity polarity = Polarity::dark;
  /// The outline of an object lies where its difference to the background crosses this fraction
  /// of the object's median difference (1/2: the half-contrast point of a blurred edge);
  /// 0 = at the detection threshold. In [0, 1).
  double edge_fraction = 0.5;
  double min_area_um2 = 12.0;         ///< smaller: debris, platelets (rejected, counted); >= 0
  /// larger: doublets, clumps (rejected, counted); > min. 75 um^2 is eps = 1.40 at H = 7 um.
  double max_area_um2 = 75.0;
  int opening_radius_px = 1;          ///< morphological opening, square (2r+1)^2; 0 = off; <= 3
  /// Closing (before hole filling) within each object: bridges gaps in textured cells
  /// (leukocytes, bright-field cells with light interiors); 0 = off; <= 3.
  int closing_radius_px = 0;
  bool fill_holes = true;             ///< fill background enclosed by an object
  /// Rows searched for objects: between the walls, widened by this margin (px) on each side.
  /// Negative = the whole frame height.
  int band_margin_px = 3;
  int max_objects = 64;               ///< per frame; more are ignored (counted); in [1, 1024]
};

struct TrackingConfig {
  double position_sd_um = 1.0;          ///< centroid measurement noise; > 0
  double velocity_prior_mm_s = 5.0;     ///< assumed speed of a newly seen cell; >= 0
  double velocity_prior_sd_mm_s = 5.0;  ///< its uncertainty; > 0
  double velocity_sd_mm_s = 1.0;        ///< frame-to-frame speed change of a tracked cell; > 0
  double lateral_sd_um = 1.0;           ///< allowed lateral (y) motion per frame; > 0
  double gate_chi2 = 16.0;              ///< largest chi^2 of an accepted link (2 dof); > 0
  int max_missed_frames = 2;            ///< a track ends after more missed frames; >= 0
  int max_tracks = 64;                  ///< simultaneously open tracks; in [1, 1024]
  int trajectory_capacity = 2048;       ///< points kept per track (thinned evenly beyond); >= 16
};

struct MeasurementConfig {
  double steady_x_um = 300.0;         ///< x_ss past the entrance; frames with x >= x_ss count; >= 0
  int min_frames = 10;                ///< fewer steady frames: kFlagTooFewFrames; >= 2
  double max_ta_sd = 0.05;            ///< frame-to-frame Ta sd above: kFlagUnsteadyShape; > 0
  double max_ta_drift = 0.05;         ///< |Ta change| across the steady region above: unsteady; > 0
  double max_lateral_offset_um = 1.0; ///< |mean y - axis| above: kFlagOffCentre; > 0
  double viscosity_mPa_s = 1.0;       ///< eta of the suspending medium; > 0
  /// Pixelation/blur correction of Ta and eps (ShapeCorrection.hpp, docs/accuracy.md): the
  /// built-in model for the synthetic camera's optics, used only at the pixel size it was fitted
  /// for (otherwise off, with a set-up warning).
  bool shape_correction = true;
  /// With shape_correction: a model fitted for this set-up (`parachute-bench-accuracy
  /// --fit-correction`, loadShapeCorrectionModel) instead of the built-in one; "" or "builtin":
  /// the built-in one.
  /// Its pixel size must be geometry.pixel_size_um.
  std::string shape_correction_file;
  /// Publish every kept trajectory point of a measured cell after its CellResult.
  bool publish_trajectory = true;
};

struct RingConfig {
  /// Preallocated frame slots: in [2, 65536], or 0 = automatic (autoSlotCount): 128 for replay
  /// (fewer for frames over 2 MB: 256 MB of slots, at least 8),
  /// and for a live camera enough for kLiveRingSeconds of frames at its frame rate.
  int slot_count = 0;
  /// Slot capacity in px; 0 = the camera's ROI (or sensor) size at start.
  int max_frame_width_px = 0;
  int max_frame_height_px = 0;
};

/// How much of a live camera's stream an automatic ring holds. On the project's 2-core VM one
/// pipeline thread stood still for 101-107 ms in most 60-s runs; 200 ms of ring lost nothing
/// at 10 kHz (docs/performance.md, session 6).
inline constexpr double kLiveRingSeconds = 0.2;
/// The slots an automatic ring never goes below, and the memory it never goes above.
inline constexpr int kAutoRingMinSlots = 64;
/// The automatic ring of a replay source: four blocks of the frame split's 32 frames
/// (PipelineConfig::analysisBlockFrames); slots of a camera that lends its frames hold no pixels.
/// For large frames, fewer: what kAutoRingReplayBytes holds, at least kAutoRingReplayMinSlots
/// (replay waits for a free slot, so depth costs only speed).
inline constexpr int kAutoRingReplaySlots = 128;
inline constexpr int kAutoRingReplayMinSlots = 8;
inline constexpr std::size_t kAutoRingReplayBytes = std::size_t{256} << 20;
inline constexpr std::size_t kAutoRingMaxBytes = std::size_t{1} << 30;

/// The automatic slot count: kAutoRingReplaySlots for replay, fewer where their slots would need
/// more than kAutoRingReplayBytes (back-pressure: no frame is dropped whatever the ring's depth);
/// for a live source ceil(kLiveRingSeconds * frame_rate_hz) slots, at least kAutoRingMinSlots and at most what kAutoRingMaxBytes holds at `slot_bytes` per
/// slot (and 65536). Sets *capped when the memory bound cut it short of kLiveRingSeconds.
int autoSlotCount(bool live, double frame_rate_hz, std::size_t slot_bytes, bool* capped = nullptr) noexcept;

struct PipelineConfig {
  GeometryConfig geometry;
  BackgroundConfig background;
  SegmentationConfig segmentation;
  TrackingConfig tracking;
  MeasurementConfig measurement;
  RingConfig ring;
  double status_interval_s = 1.0;  ///< how often publishStatus is called; > 0
  /// Live camera only: SCHED_FIFO priority of the analysis thread, the acquisition thread one
  /// above; in [0, 98], 0 = normal scheduling. Refused without CAP_SYS_NICE / RLIMIT_RTPRIO:
  /// the threads then run normally and Pipeline::warnings() says so.
  int realtime_priority = 10;
  /// Threads that analyse the frames, in [0, 2]. 1: one analysis thread does background,
  /// segmentation, tracking and measurement. 2: two threads share that work as analysis_split
  /// says; the same results bit for bit. 0 (default): automatic, resolved by the
  /// Pipeline from the camera: 2 for a replay source when the process may use at least two CPUs
  /// (full-speed replay runs 1.6-1.75x as fast with the frame split at 2048 x 48 on the 2-core
  /// VM), otherwise 1, and 1 for a live camera (less CPU and latency per frame;
  /// docs/performance.md).
  int analysis_threads = 0;
  /// With two analysis threads, how they share the work (the results are the same bit for bit):
  ///  - frames (default): each thread segments every other block of analysisBlockFrames()
  ///    consecutive frames from start to end (background, segmentation, edges, moments); the
  ///    two copies of the median background share one history and compute each recompute
  ///    cycle's median once (SharedMedianCycles); whichever thread finds the tracker free tracks
  ///    the finished frames in frame order. Latency grows by up to two blocks (replay).
  ///  - stages: a pixel thread makes the background update, threshold pass and labelling of
  ///    every frame, the analysis thread the rest (one hand-off per frame; lower latency).
  AnalysisSplit analysis_split = AnalysisSplit::frames;

  /// Frames per block of the frame split: 32 (the default background sample interval: the
  /// blocks take the samples in turn; 3-5 % more frames/s than 16, 2026-12-18), or a quarter of
  /// the ring's slots if that is fewer (at least 1), so that the blocks both threads hold fit
  /// the ring.
  int analysisBlockFrames() const noexcept;

  /// Checks every value that does not need the frame. Throws std::invalid_argument
  /// "<table>.<key> = <value>: <what is wrong>".
  void validate() const;

  /// Checks the values against the frame size (px): x_ss inside the ROI (with the entrance
  /// override, or from x = 0 when the entrance will be detected), overrides inside the frame,
  /// frame within the ring's slot capacity. Throws std::invalid_argument as validate().
  void validateForFrame(int frame_width_px, int frame_height_px) const;
};

}  // namespace parachute::pipeline
