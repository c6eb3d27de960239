// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Steady-state criterion: a run is steady when the observables (Ta and U_cell for rbc_duct)
// change by less than a relative tolerance over one characteristic time -- one cell transit,
// the time the cell takes to travel its own length -- at every sample of the last such time,
// and at least `min_periods` of those have elapsed. The change at a sample is
// max_k |q_k(t) - q_k(t - T)| / |q_k(t)|, with q_k(t - T) linearly interpolated between the
// stored samples (or |q_k(t) - q_k(t - T)| for a quantity marked absolute); the residual is the
// largest change over the last period T (so an oscillation
// or a drift that matches its value of one period ago at one instant is not steady).
//
// Thread safety: one object per run. add() allocates (the sample history grows).

#include <cstddef>
#include <vector>

namespace parachute::simapp {

class SteadyStateDetector {
 public:
  /// `quantities`: how many observables are tracked (e.g. 2: Ta and U_cell). `absolute`: per
  /// quantity, whether its change is compared with the tolerance as it is (for a dimensionless
  /// quantity that can pass near zero, such as Ta of a parachute as wide as it is long) rather
  /// than relative to its value; empty = all relative.
  SteadyStateDetector(std::size_t quantities, double tolerance, double min_periods,
                      std::vector<bool> absolute = {});

  /// Adds a sample at time t (any unit, increasing) with the observables `q` (quantities
  /// entries) and the current characteristic time `period` (same unit as t). Returns steady().
  bool add(double t, const double* q, double period);

  /// Largest change over one period among the samples of the last period (infinity until one
  /// full period of history exists).
  double residual() const noexcept { return residual_; }
  /// The same per quantity (in the order of add()'s `q`); residual() is their largest.
  const std::vector<double>& residuals() const noexcept { return residuals_; }
  bool steady() const noexcept { return steady_; }
  /// Elapsed time in periods (time since the first sample over the current period).
  double periods() const noexcept { return periods_; }

 private:
  std::size_t n_;
  std::vector<bool> absolute_;
  double tolerance_;
  double min_periods_;
  std::vector<double> t_;
  std::vector<double> q_;  // n_ per sample
  std::vector<double> r_t_, r_;  // change over one period (n_ per entry of r_t_), at the samples that have one
  double residual_;
  std::vector<double> residuals_;
  double periods_ = 0.0;
  bool steady_ = false;
};

}  // namespace parachute::simapp
