// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Per-cell measurement: running sums over a track's steady-region frames (x >= x_ss), and the
// CellResult made from them when the track ends.
//
//   Ta, eps:   means (sd = frame-to-frame spread, SE = sd / sqrt(n))
//   U_cell:    least-squares slope of centroid x against frame time stamp, mm/s; its standard
//              error is reported as u_cell_sd_mm_s
//   Ca_cell:   CalibrationSurface::cellCapillaryNumber(Ta mean, eps mean)
//   mu_s:      U_cell * eta / Ca_cell; with U in mm/s and eta in mPa s this is directly uN/m
//   shape:     the means of Ta and eps (and the area) are corrected for pixelation and blur
//              (ShapeCorrection) before anything is computed from them
//   1-sigma:   relative error sqrt((SE_U/U)^2 + (sigma_Ca/Ca)^2) with
//              sigma_Ca^2 = g_Ta^2 var_Ta + g_eps^2 var_eps + 2 g_Ta g_eps cov (g: the surface's
//              local gradient), var_Ta = SE_Ta^2 + s_Ta^2, var_eps = SE_eps^2 + (eps s_eps)^2,
//              cov = rho s_Ta eps s_eps: the standard errors of the means plus the per-cell
//              systematic scatter of the shape measurement that the correction's fit left
//              (s_Ta, s_eps, rho; 0 without a correction); interval mu_s * (1 -/+ rel), the
//              lower end clamped at 0
//   flags:     results::CellFlag (too few frames, outside the surface, unsteady, off-centre,
//              no steady region)
//
// Never allocates, never throws.

#include <cstdint>
#include <utility>

#include "parachute/pipeline/PipelineConfig.hpp"
#include "parachute/pipeline/ShapeCorrection.hpp"
#include "parachute/results/Results.hpp"
#include "parachute/surface/CalibrationSurface.hpp"

namespace parachute::pipeline {

/// Exact running sums over steady frames; time and x relative to the first steady frame so that
/// the sums do not lose precision.
struct SteadyStats {
  std::int32_t n = 0;
  std::uint64_t first_frame = 0;
  std::uint64_t last_frame = 0;
  std::int64_t t0_ns = 0;
  double x0_um = 0;
  double x_min_um = 0, x_max_um = 0;
  double st = 0, stt = 0, sx = 0, sxx = 0, stx = 0;  // t in s, x in um (relative)
  double sta = 0, sta2 = 0, sxta = 0;                // Ta, Ta^2, x * Ta
  double seps = 0, seps2 = 0;
  double sy = 0, sarea = 0;
  std::int64_t last_arrival_ns = 0;

  void add(std::uint64_t frame_id, std::int64_t timestamp_ns, std::int64_t arrival_ns, double x_um,
           double y_um, double ta, double eps, double area_um2) noexcept;
};

class CellAggregator {
 public:
  /// Borrows the surface (must outlive the aggregator); copies the correction (default: none).
  CellAggregator(const MeasurementConfig& config, const surface::CalibrationSurface& surface,
                 ShapeCorrection correction = {})
      : config_(config), surface_(&surface), correction_(std::move(correction)) {}

  /// The result of one cell. first_frame / last_frame are the track's (not only the steady
  /// frames'); result_ns / wall_utime_us are left for the caller to stamp.
  results::CellResult measure(std::int64_t cell_id, const SteadyStats& steady, std::uint64_t first_frame,
                              std::uint64_t last_frame) const noexcept;

  const MeasurementConfig& config() const noexcept { return config_; }
  const ShapeCorrection& shapeCorrection() const noexcept { return correction_; }

 private:
  MeasurementConfig config_;
  const surface::CalibrationSurface* surface_;
  ShapeCorrection correction_;
};

enum class ShearModulusOutcome : std::uint8_t { ok, outside_surface, no_velocity };

/// The last step of a cell's measurement, shared by the daemon and the accuracy benchmark:
/// looks up Ca_cell at (r.ta_mean, r.eps_mean), sets r.ca_cell and mu_s = U_cell * eta / Ca_cell,
/// and the 1-sigma interval [mu_s_lo, mu_s_hi] propagated from the standard errors of Ta, eps
/// (r.*_sd / sqrt(r.frames_used)), the U_cell fit (r.u_cell_sd_mm_s) and, when `systematic` is
/// given, the per-cell systematic shape scatter of the correction model, and the surface's
/// orientation spread at that point (SurfaceLookup: which way up the cell entered), through the
/// surface's local gradient. Outside the surface: sets kFlagOutsideSurface. Pure; never allocates.
ShearModulusOutcome measureShearModulus(results::CellResult& r, const surface::CalibrationSurface& surface,
                                        double viscosity_mPa_s,
                                        const ShapeCorrectionModel* systematic) noexcept;

}  // namespace parachute::pipeline
