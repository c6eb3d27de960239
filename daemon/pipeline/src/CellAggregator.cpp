// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/CellAggregator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace parachute::pipeline {

void SteadyStats::add(std::uint64_t frame_id, std::int64_t timestamp_ns, std::int64_t arrival_ns, double x_um,
                      double y_um, double ta, double eps, double area_um2) noexcept {
  if (n == 0) {
    first_frame = frame_id;
    t0_ns = timestamp_ns;
    x0_um = x_um;
    x_min_um = x_max_um = x_um;
  }
  ++n;
  last_frame = frame_id;
  last_arrival_ns = arrival_ns;
  const double t = 1e-9 * static_cast<double>(timestamp_ns - t0_ns);
  const double x = x_um - x0_um;
  x_min_um = std::min(x_min_um, x_um);
  x_max_um = std::max(x_max_um, x_um);
  st += t;
  stt += t * t;
  sx += x;
  sxx += x * x;
  stx += t * x;
  sta += ta;
  sta2 += ta * ta;
  sxta += x * ta;
  seps += eps;
  seps2 += eps * eps;
  sy += y_um;
  sarea += area_um2;
}

results::CellResult CellAggregator::measure(std::int64_t cell_id, const SteadyStats& s, std::uint64_t first_frame,
                                            std::uint64_t last_frame) const noexcept {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  results::CellResult r;
  r.cell_id = cell_id;
  r.first_frame = first_frame;
  r.last_frame = last_frame;
  r.frames_used = s.n;
  r.last_frame_arrival_ns = s.last_arrival_ns;
  r.ta_mean = r.ta_sd = r.eps_mean = r.eps_sd = nan;
  r.u_cell_mean_mm_s = r.u_cell_sd_mm_s = r.ca_cell = nan;
  r.mu_s_uN_m = r.mu_s_lo_uN_m = r.mu_s_hi_uN_m = nan;
  r.area_um2 = r.lateral_offset_um = nan;
  if (s.n == 0) {
    r.flags = results::kFlagNoSteadyRegion;
    return r;
  }
  const double n = s.n;
  auto sdOf = [n](double sum, double sum2) {
    if (n < 2) return 0.0;
    const double var = (sum2 - sum * sum / n) / (n - 1.0);
    return std::sqrt(std::max(var, 0.0));
  };
  r.ta_mean = s.sta / n;
  r.ta_sd = sdOf(s.sta, s.sta2);
  r.eps_mean = s.seps / n;
  r.eps_sd = sdOf(s.seps, s.seps2);
  r.area_um2 = s.sarea / n;
  r.lateral_offset_um = s.sy / n;
  const ShapeCorrected shape = correction_.apply(r.ta_mean, r.eps_mean, r.area_um2);
  r.ta_mean = shape.taylor_deformation;
  r.eps_mean = shape.confinement;
  r.area_um2 *= shape.area_scale;
  if (s.n < config_.min_frames) r.flags |= results::kFlagTooFewFrames;

  // U_cell: least squares x(t).
  const double stt_c = s.stt - s.st * s.st / n;
  const double stx_c = s.stx - s.st * s.sx / n;
  const double sxx_c = s.sxx - s.sx * s.sx / n;
  double u_um_s = nan;
  double u_se_um_s = nan;
  if (s.n >= 2 && stt_c > 0.0) {
    u_um_s = stx_c / stt_c;
    if (s.n >= 3) {
      const double rss = std::max(sxx_c - u_um_s * stx_c, 0.0);
      u_se_um_s = std::sqrt(rss / (n - 2.0) / stt_c);
    }
  }
  r.u_cell_mean_mm_s = 1e-3 * u_um_s;
  r.u_cell_sd_mm_s = 1e-3 * u_se_um_s;

  // Shape steadiness: scatter and drift of Ta across the steady region.
  double drift = 0.0;
  if (s.n >= 3 && sxx_c > 0.0) {
    const double sxta_c = s.sxta - s.sx * s.sta / n;
    drift = sxta_c / sxx_c * (s.x_max_um - s.x_min_um);
  }
  if (r.ta_sd > config_.max_ta_sd || std::abs(drift) > config_.max_ta_drift) r.flags |= results::kFlagUnsteadyShape;
  if (std::abs(r.lateral_offset_um) > config_.max_lateral_offset_um) r.flags |= results::kFlagOffCentre;

  const ShearModulusOutcome outcome = measureShearModulus(
      r, *surface_, config_.viscosity_mPa_s, correction_.enabled() ? &correction_.model() : nullptr);
  if (outcome == ShearModulusOutcome::no_velocity) r.flags |= results::kFlagTooFewFrames;
  return r;
}

ShearModulusOutcome measureShearModulus(results::CellResult& r, const surface::CalibrationSurface& surface,
                                        double viscosity_mPa_s,
                                        const ShapeCorrectionModel* systematic) noexcept {
  const surface::SurfaceLookup look = surface.cellCapillaryNumber(r.ta_mean, r.eps_mean);
  if (look.status != surface::LookupStatus::ok || !(look.cell_capillary_number > 0.0)) {
    r.flags |= results::kFlagOutsideSurface;
    return ShearModulusOutcome::outside_surface;
  }
  r.ca_cell = look.cell_capillary_number;
  if (!std::isfinite(r.u_cell_mean_mm_s)) return ShearModulusOutcome::no_velocity;
  r.mu_s_uN_m = r.u_cell_mean_mm_s * viscosity_mPa_s / r.ca_cell;
  // The frame-to-frame spread averages down with the frames used; the systematic shape error of
  // the correction (one value per cell, correlated between Ta and eps) does not.
  // The orientation spread of the surface (which way up the cell entered; one value per cell,
  // like the systematic one) does not average down either.
  const double n = std::max(r.frames_used, 1);
  const double s_ta = systematic ? systematic->ta_residual_sd : 0.0;
  const double s_eps = systematic ? systematic->eps_residual_sd * r.eps_mean : 0.0;
  const double cov = systematic ? systematic->residual_correlation * s_ta * s_eps : 0.0;
  const double var_ta = r.ta_sd * r.ta_sd / n + s_ta * s_ta;
  const double var_eps = r.eps_sd * r.eps_sd / n + s_eps * s_eps;
  const double var_ca = look.caVariance(var_ta, var_eps, cov) + look.orientationCaVariance();
  const double rel_u = std::isfinite(r.u_cell_sd_mm_s) ? r.u_cell_sd_mm_s / std::abs(r.u_cell_mean_mm_s) : 0.0;
  const double rel = std::sqrt(rel_u * rel_u + std::max(var_ca, 0.0) / (r.ca_cell * r.ca_cell));
  r.mu_s_lo_uN_m = std::max(0.0, r.mu_s_uN_m * (1.0 - rel));
  r.mu_s_hi_uN_m = r.mu_s_uN_m * (1.0 + rel);
  return ShearModulusOutcome::ok;
}

}  // namespace parachute::pipeline
