// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/CellAggregator.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "parachute/surface/AnalyticSurface.hpp"

namespace parachute::pipeline {
namespace {

const surface::CalibrationSurface& analytic() {
  static const surface::CalibrationSurface s = surface::makeAnalyticSurface();
  return s;
}

// A cell at exactly u_mm_s, with Ta and eps alternating +-d around their means.
SteadyStats steadyCell(int n, double u_mm_s, double ta, double eps, double d_ta = 0.0, double d_eps = 0.0,
                       double y_um = 0.0) {
  SteadyStats s;
  for (int i = 0; i < n; ++i) {
    const double t_s = i * 5e-4;
    const double sign = (i % 2 == 0) ? 1.0 : -1.0;
    s.add(static_cast<std::uint64_t>(100 + i), static_cast<std::int64_t>(std::llround(t_s * 1e9)), 1000 + i,
          300.0 + u_mm_s * 1000.0 * t_s, y_um, ta + sign * d_ta, eps + sign * d_eps, 40.0);
  }
  return s;
}

TEST(CellAggregator, ComputesTheShearModulusFromTheAnalyticSurface) {
  MeasurementConfig c;
  c.viscosity_mPa_s = 1.0;
  CellAggregator agg(c, analytic());
  const SteadyStats s = steadyCell(20, 5.0, 0.30, 1.05);
  const results::CellResult r = agg.measure(7, s, 90, 130);
  const surface::SurfaceLookup look = analytic().cellCapillaryNumber(0.30, 1.05);
  ASSERT_EQ(look.status, surface::LookupStatus::ok);
  EXPECT_EQ(r.flags, 0);
  EXPECT_EQ(r.cell_id, 7);
  EXPECT_EQ(r.frames_used, 20);
  EXPECT_EQ(r.first_frame, 90u);
  EXPECT_NEAR(r.ta_mean, 0.30, 1e-12);
  EXPECT_NEAR(r.eps_mean, 1.05, 1e-12);
  EXPECT_NEAR(r.u_cell_mean_mm_s, 5.0, 1e-9);
  EXPECT_NEAR(r.ca_cell, look.cell_capillary_number, 1e-12);
  // mu_s = U eta / Ca: 5 mm/s * 1 mPa s / Ca in uN/m.
  EXPECT_NEAR(r.mu_s_uN_m, 5.0 / look.cell_capillary_number, 1e-9);
  EXPECT_NEAR(r.mu_s_lo_uN_m, r.mu_s_uN_m, 1e-6 * r.mu_s_uN_m);  // no spread: no interval
}

TEST(CellAggregator, ScalesTheShearModulusWithTheViscosity) {
  MeasurementConfig c;
  c.viscosity_mPa_s = 2.5;
  CellAggregator agg(c, analytic());
  const results::CellResult r = agg.measure(1, steadyCell(20, 4.0, 0.25, 1.0), 0, 0);
  const double ca = analytic().cellCapillaryNumber(0.25, 1.0).cell_capillary_number;
  EXPECT_NEAR(r.mu_s_uN_m, 4.0 * 2.5 / ca, 1e-9);
}

TEST(CellAggregator, PropagatesTheFrameToFrameSpreadThroughTheSurfaceGradient) {
  MeasurementConfig c;
  CellAggregator agg(c, analytic());
  const int n = 20;
  const results::CellResult r = agg.measure(1, steadyCell(n, 5.0, 0.30, 1.05, 0.02, 0.01), 0, 0);
  const surface::SurfaceLookup look = analytic().cellCapillaryNumber(0.30, 1.05);
  const double sd_ta = 0.02 * std::sqrt(n / (n - 1.0));
  const double sd_eps = 0.01 * std::sqrt(n / (n - 1.0));
  EXPECT_NEAR(r.ta_sd, sd_ta, 1e-9);
  EXPECT_NEAR(r.eps_sd, sd_eps, 1e-9);
  const double sigma_ca = std::hypot(look.dca_dta * sd_ta / std::sqrt(n), look.dca_deps * sd_eps / std::sqrt(n));
  const double rel = sigma_ca / look.cell_capillary_number;  // U is exact here
  EXPECT_NEAR(r.mu_s_hi_uN_m, r.mu_s_uN_m * (1 + rel), 1e-9);
  EXPECT_NEAR(r.mu_s_lo_uN_m, r.mu_s_uN_m * (1 - rel), 1e-9);
  EXPECT_GT(rel, 0.001);
}

TEST(CellAggregator, AddsTheSurfacesOrientationSpreadToTheIntervalWithoutAveragingItDown) {
  // Which way up a cell entered is one draw per cell: the surface's spread enters the variance
  // of Ta and eps whole, with its correlation, however many frames the cell has.
  auto nodes = analytic().nodes();
  for (auto& node : nodes) {
    node.taylor_orientation_sd = 0.01;
    node.confinement_orientation_sd = 0.015;
    node.orientation_correlation = -1.0;
  }
  const auto spread = surface::CalibrationSurface::fromNodes(analytic().capillaryAxis(), analytic().sizeAxis(),
                                                             nodes, analytic().provenance());
  MeasurementConfig c;
  const int n = 20;
  const results::CellResult plain = CellAggregator(c, analytic()).measure(1, steadyCell(n, 5.0, 0.30, 1.05, 0.02, 0.01), 0, 0);
  const results::CellResult r = CellAggregator(c, spread).measure(1, steadyCell(n, 5.0, 0.30, 1.05, 0.02, 0.01), 0, 0);
  const surface::SurfaceLookup look = spread.cellCapillaryNumber(0.30, 1.05);
  ASSERT_NEAR(look.taylor_orientation_sd, 0.01, 1e-12);
  EXPECT_DOUBLE_EQ(r.mu_s_uN_m, plain.mu_s_uN_m);
  const double var_ta = r.ta_sd * r.ta_sd / n + 0.01 * 0.01;
  const double var_eps = r.eps_sd * r.eps_sd / n + 0.015 * 0.015;
  const double var_ca = look.dca_dta * look.dca_dta * var_ta + look.dca_deps * look.dca_deps * var_eps -
                        2.0 * look.dca_dta * look.dca_deps * 0.01 * 0.015;
  const double rel = std::sqrt(var_ca) / look.cell_capillary_number;
  EXPECT_NEAR(r.mu_s_hi_uN_m, r.mu_s_uN_m * (1 + rel), 1e-9);
  EXPECT_GT(r.mu_s_hi_uN_m - r.mu_s_lo_uN_m, 2.0 * (plain.mu_s_hi_uN_m - plain.mu_s_lo_uN_m));
}

TEST(CellAggregator, FlagsTooFewFramesOffCentreAndUnsteadyCells) {
  MeasurementConfig c;
  c.min_frames = 10;
  CellAggregator agg(c, analytic());
  EXPECT_EQ(agg.measure(1, steadyCell(5, 5.0, 0.3, 1.05), 0, 0).flags, results::kFlagTooFewFrames);
  EXPECT_EQ(agg.measure(1, steadyCell(20, 5.0, 0.3, 1.05, 0.0, 0.0, 1.5), 0, 0).flags, results::kFlagOffCentre);
  EXPECT_EQ(agg.measure(1, steadyCell(20, 5.0, 0.3, 1.05, 0.08), 0, 0).flags, results::kFlagUnsteadyShape);
  EXPECT_EQ(agg.measure(1, SteadyStats{}, 0, 0).flags, results::kFlagNoSteadyRegion);
}

TEST(CellAggregator, FlagsAShapeOutsideTheSurfaceAndReportsNoModulus) {
  MeasurementConfig c;
  CellAggregator agg(c, analytic());
  const results::CellResult r = agg.measure(1, steadyCell(20, 5.0, 0.95, 1.05), 0, 0);
  EXPECT_TRUE(r.flags & results::kFlagOutsideSurface);
  EXPECT_TRUE(std::isnan(r.mu_s_uN_m));
}

TEST(CellAggregator, FlagsATaylorDeformationDriftingAcrossTheSteadyRegion) {
  MeasurementConfig c;
  CellAggregator agg(c, analytic());
  SteadyStats s;
  for (int i = 0; i < 30; ++i)
    s.add(i, i * 500000, 0, 300.0 + 2.5 * i, 0.0, 0.22 + 0.003 * i, 1.05, 40.0);  // Ta 0.22 -> 0.307
  const results::CellResult r = agg.measure(1, s, 0, 0);
  EXPECT_TRUE(r.flags & results::kFlagUnsteadyShape);
}

}  // namespace
}  // namespace parachute::pipeline
