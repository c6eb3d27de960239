// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A calibration surface built from known smooth functions instead of simulations: for tests
// (the inverse look-up can be checked against the exact function) and for the demo until the
// simulator's surface ships. It is NOT a physical calibration; its provenance says so.
//
// Model, for simulated capillary number Ca and nominal size s = 2 R0 / H:
//   Ta(Ca, s)  = amplitude * s * Ca / (Ca + ca_half)
//   U_cell/U   = vr0 - vr_slope * (s - 0.8) + vr_ca * Ca
//   eps(Ca, s) = s * (1 + eps_growth * Ta)
//   Ca_cell    = Ca * U_cell/U

#include <functional>
#include <vector>

#include "parachute/surface/CalibrationSurface.hpp"

namespace parachute::surface {

struct AnalyticSurfaceModel {
  double amplitude = 0.65;
  double ca_half = 0.35;
  double vr0 = 1.35;
  double vr_slope = 0.25;
  double vr_ca = 0.03;
  double eps_growth = 0.15;
  std::vector<double> capillary_axis;  ///< empty: 14 log-spaced values in [0.04, 3.0]
  std::vector<double> size_axis;       ///< empty: 9 values in [0.7, 1.4]

  double taylor(double ca, double s) const { return amplitude * s * ca / (ca + ca_half); }
  double velocityRatio(double ca, double s) const { return vr0 - vr_slope * (s - 0.8) + vr_ca * ca; }
  double confinement(double ca, double s) const { return s * (1.0 + eps_growth * taylor(ca, s)); }
};

/// Builds the surface of `model` with every node steady. Deterministic.
CalibrationSurface makeAnalyticSurface(const AnalyticSurfaceModel& model = {});

/// The functions of a model of the steady state over (Ca, s): Ta, eps, U_cell/U.
struct SteadyStateFunctions {
  std::function<double(double ca, double s)> taylor, confinement, velocity_ratio;
};

/// A surface whose every node is the functions' value at the grid point (steady, residual 0):
/// the grid is `capillary_axis` x `size_axis`, Ca_cell = Ca * U_cell/U.
CalibrationSurface surfaceFromFunctions(std::vector<double> capillary_axis, std::vector<double> size_axis,
                                        const SteadyStateFunctions& f, SurfaceProvenance provenance);

}  // namespace parachute::surface
