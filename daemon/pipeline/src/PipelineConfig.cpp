// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/PipelineConfig.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>

namespace parachute::pipeline {
namespace {

template <typename T>
[[noreturn]] void fail(const char* key, T value, const std::string& what) {
  std::ostringstream s;
  s << key << " = " << value << ": " << what;
  throw std::invalid_argument(s.str());
}

void requirePositive(const char* key, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) fail(key, v, "must be a finite number > 0");
}
void requireNonNegative(const char* key, double v) {
  if (!(v >= 0.0) || !std::isfinite(v)) fail(key, v, "must be a finite number >= 0");
}
void requireRange(const char* key, long v, long lo, long hi) {
  if (v < lo || v > hi) fail(key, v, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

}  // namespace

const char* toString(Polarity p) noexcept {
  switch (p) {
    case Polarity::dark: return "dark";
    case Polarity::bright: return "bright";
    case Polarity::both: return "both";
  }
  return "?";
}

Polarity parsePolarity(const char* text) {
  if (text != nullptr) {
    if (std::strcmp(text, "dark") == 0) return Polarity::dark;
    if (std::strcmp(text, "bright") == 0) return Polarity::bright;
    if (std::strcmp(text, "both") == 0) return Polarity::both;
  }
  fail("segmentation.polarity", text ? text : "(null)", "must be one of dark, bright, both");
}

const char* toString(AnalysisSplit s) noexcept {
  switch (s) {
    case AnalysisSplit::frames: return "frames";
    case AnalysisSplit::stages: return "stages";
  }
  return "?";
}

AnalysisSplit parseAnalysisSplit(const char* text) {
  if (text != nullptr) {
    if (std::strcmp(text, "frames") == 0) return AnalysisSplit::frames;
    if (std::strcmp(text, "stages") == 0) return AnalysisSplit::stages;
  }
  fail("analysis_split", text ? text : "(null)", "must be one of frames, stages");
}

int PipelineConfig::analysisBlockFrames() const noexcept {
  constexpr int kBlockFrames = 32;
  return std::max(1, std::min(kBlockFrames, ring.slot_count / 4));
}

void PipelineConfig::validate() const {
  const auto& g = geometry;
  requirePositive("geometry.pixel_size_um", g.pixel_size_um);
  requirePositive("geometry.channel_size_um", g.channel_size_um);
  if (!(g.wall_distance_tolerance > 0.0 && g.wall_distance_tolerance < 1.0))
    fail("geometry.wall_distance_tolerance", g.wall_distance_tolerance, "must be in (0, 1)");
  if (g.entrance_x_px && !std::isfinite(*g.entrance_x_px))
    fail("geometry.entrance_x_px", *g.entrance_x_px, "must be finite");
  if (g.axis_y_px && !std::isfinite(*g.axis_y_px)) fail("geometry.axis_y_px", *g.axis_y_px, "must be finite");
  if (g.wall_top_y_px.has_value() != g.wall_bottom_y_px.has_value())
    fail("geometry.wall_top_y_px", g.wall_top_y_px.value_or(g.wall_bottom_y_px.value_or(0)),
         "wall_top_y_px and wall_bottom_y_px must be given together");
  if (g.wall_top_y_px && !(*g.wall_bottom_y_px > *g.wall_top_y_px))
    fail("geometry.wall_bottom_y_px", *g.wall_bottom_y_px, "must be > geometry.wall_top_y_px");

  const auto& b = background;
  requireRange("background.history_frames", b.history_frames, 3, 63);
  if (b.history_frames % 2 == 0) fail("background.history_frames", b.history_frames, "must be odd");
  requireRange("background.sample_interval_frames", b.sample_interval_frames, 1, 1000000);
  requireRange("background.min_samples", b.min_samples, 1, b.history_frames);

  const auto& s = segmentation;
  requirePositive("segmentation.threshold_sigma", s.threshold_sigma);
  requireNonNegative("segmentation.threshold_min_grey", s.threshold_min_grey);
  if (!(s.edge_fraction >= 0.0 && s.edge_fraction < 1.0))
    fail("segmentation.edge_fraction", s.edge_fraction, "must be in [0, 1)");
  requireNonNegative("segmentation.min_area_um2", s.min_area_um2);
  requirePositive("segmentation.max_area_um2", s.max_area_um2);
  if (!(s.max_area_um2 > s.min_area_um2))
    fail("segmentation.max_area_um2", s.max_area_um2, "must be > segmentation.min_area_um2");
  requireRange("segmentation.opening_radius_px", s.opening_radius_px, 0, 3);
  requireRange("segmentation.closing_radius_px", s.closing_radius_px, 0, 3);
  requireRange("segmentation.band_margin_px", s.band_margin_px, -1, 1000);
  requireRange("segmentation.max_objects", s.max_objects, 1, 1024);

  const auto& t = tracking;
  requirePositive("tracking.position_sd_um", t.position_sd_um);
  requireNonNegative("tracking.velocity_prior_mm_s", t.velocity_prior_mm_s);
  requirePositive("tracking.velocity_prior_sd_mm_s", t.velocity_prior_sd_mm_s);
  requirePositive("tracking.velocity_sd_mm_s", t.velocity_sd_mm_s);
  requirePositive("tracking.lateral_sd_um", t.lateral_sd_um);
  requirePositive("tracking.gate_chi2", t.gate_chi2);
  requireRange("tracking.max_missed_frames", t.max_missed_frames, 0, 1000);
  requireRange("tracking.max_tracks", t.max_tracks, 1, 1024);
  requireRange("tracking.trajectory_capacity", t.trajectory_capacity, 16, 1 << 20);

  const auto& m = measurement;
  requireNonNegative("measurement.steady_x_um", m.steady_x_um);
  requireRange("measurement.min_frames", m.min_frames, 2, 1 << 20);
  requirePositive("measurement.max_ta_sd", m.max_ta_sd);
  requirePositive("measurement.max_ta_drift", m.max_ta_drift);
  requirePositive("measurement.max_lateral_offset_um", m.max_lateral_offset_um);
  requirePositive("measurement.viscosity_mPa_s", m.viscosity_mPa_s);

  if (ring.slot_count != 0) requireRange("ring.slot_count", ring.slot_count, 2, 65536);
  requireRange("ring.max_frame_width_px", ring.max_frame_width_px, 0, 1 << 16);
  requireRange("ring.max_frame_height_px", ring.max_frame_height_px, 0, 1 << 16);
  requirePositive("status_interval_s", status_interval_s);
  requireRange("realtime_priority", realtime_priority, 0, 98);
  requireRange("analysis_threads", analysis_threads, 0, 2);
}

int autoSlotCount(bool live, double frame_rate_hz, std::size_t slot_bytes, bool* capped) noexcept {
  if (capped) *capped = false;
  if (!live || !(frame_rate_hz > 0.0)) {
    if (slot_bytes == 0) return kAutoRingReplaySlots;
    const std::size_t by_memory = kAutoRingReplayBytes / slot_bytes;
    return static_cast<int>(std::clamp<std::size_t>(by_memory, kAutoRingReplayMinSlots, kAutoRingReplaySlots));
  }
  const double wanted = std::ceil(kLiveRingSeconds * frame_rate_hz);
  const double by_memory = slot_bytes > 0 ? std::floor(static_cast<double>(kAutoRingMaxBytes) / static_cast<double>(slot_bytes))
                                          : 65536.0;
  const double bound = std::min(65536.0, by_memory);
  if (wanted > bound && capped) *capped = true;
  return static_cast<int>(std::max<double>(kAutoRingMinSlots, std::min(wanted, bound)));
}

void PipelineConfig::validateForFrame(int frame_width_px, int frame_height_px) const {
  if (frame_width_px <= 0 || frame_height_px <= 0) {
    fail("frame size", std::to_string(frame_width_px) + "x" + std::to_string(frame_height_px),
         "the camera reports a zero-size frame");
  }
  if (ring.max_frame_width_px > 0 && frame_width_px > ring.max_frame_width_px)
    fail("ring.max_frame_width_px", ring.max_frame_width_px,
         "smaller than the camera's frame width " + std::to_string(frame_width_px));
  if (ring.max_frame_height_px > 0 && frame_height_px > ring.max_frame_height_px)
    fail("ring.max_frame_height_px", ring.max_frame_height_px,
         "smaller than the camera's frame height " + std::to_string(frame_height_px));
  const auto& g = geometry;
  const double w = frame_width_px;
  const double h = frame_height_px;
  if (g.entrance_x_px && (*g.entrance_x_px < -1e6 || *g.entrance_x_px > w))
    fail("geometry.entrance_x_px", *g.entrance_x_px, "is outside the frame width " + std::to_string(frame_width_px));
  if (g.axis_y_px && (*g.axis_y_px < 0 || *g.axis_y_px > h))
    fail("geometry.axis_y_px", *g.axis_y_px, "is outside the frame height " + std::to_string(frame_height_px));
  if (g.wall_top_y_px && (*g.wall_top_y_px < -0.5 || *g.wall_bottom_y_px > h + 0.5))
    fail("geometry.wall_top_y_px", *g.wall_top_y_px, "walls outside the frame height " + std::to_string(frame_height_px));
  // The steady region must begin inside the ROI. Without an entrance override the entrance is
  // at x >= 0, so x_ss must at least fit from the left edge.
  const double entrance = g.entrance_x_px.value_or(0.0);
  const double x_ss_px = entrance + measurement.steady_x_um / g.pixel_size_um;
  if (x_ss_px >= w) {
    std::ostringstream what;
    what << "the steady region starts at x = " << x_ss_px << " px, outside the ROI of width "
         << frame_width_px << " px (entrance " << entrance << " px, pixel size " << g.pixel_size_um
         << " um)";
    fail("measurement.steady_x_um", measurement.steady_x_um, what.str());
  }
}

}  // namespace parachute::pipeline
