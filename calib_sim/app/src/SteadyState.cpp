// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/simapp/SteadyState.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace parachute::simapp {

SteadyStateDetector::SteadyStateDetector(std::size_t quantities, double tolerance, double min_periods,
                                         std::vector<bool> absolute)
    : n_(quantities), absolute_(std::move(absolute)), tolerance_(tolerance), min_periods_(min_periods),
      residual_(std::numeric_limits<double>::infinity()),
      residuals_(quantities, std::numeric_limits<double>::infinity()) {
  if (quantities == 0 || !(tolerance > 0.0) || !(min_periods >= 0.0)) {
    throw std::invalid_argument("SteadyStateDetector: need >= 1 quantity, tolerance > 0, min_periods >= 0");
  }
  if (absolute_.empty()) absolute_.assign(n_, false);
  if (absolute_.size() != n_) throw std::invalid_argument("SteadyStateDetector: one absolute flag per quantity");
}

bool SteadyStateDetector::add(double t, const double* q, double period) {
  t_.push_back(t);
  q_.insert(q_.end(), q, q + n_);
  residual_ = std::numeric_limits<double>::infinity();
  std::fill(residuals_.begin(), residuals_.end(), residual_);
  steady_ = false;
  if (!(period > 0.0) || !std::isfinite(period)) return false;
  periods_ = (t - t_.front()) / period;
  const double t_old = t - period;
  if (t_old < t_.front()) return false;
  // Last sample at or before t_old, and the one after it.
  const auto it = std::upper_bound(t_.begin(), t_.end(), t_old);
  const std::size_t hi = static_cast<std::size_t>(it - t_.begin());
  const std::size_t lo = hi - 1;
  const double w = hi < t_.size() && t_[hi] > t_[lo] ? (t_old - t_[lo]) / (t_[hi] - t_[lo]) : 0.0;
  r_t_.push_back(t);
  for (std::size_t k = 0; k < n_; ++k) {
    const double a = q_[lo * n_ + k];
    const double b = hi < t_.size() ? q_[hi * n_ + k] : a;
    const double old = a + w * (b - a);
    const double now = q[k];
    const double scale = absolute_[k] ? 1.0 : std::abs(now);
    double rk = scale > 0.0 ? std::abs(now - old) / scale : (now == old ? 0.0 : 1.0);
    if (!std::isfinite(rk)) rk = std::numeric_limits<double>::infinity();
    r_.push_back(rk);
  }
  // The change over one period must have stayed below the tolerance for a whole period: a
  // drifting or oscillating shape can match its value of one period ago at a single instant.
  const auto first = std::upper_bound(r_t_.begin(), r_t_.end(), t - period);
  const bool full_window = first != r_t_.begin();
  std::fill(residuals_.begin(), residuals_.end(), 0.0);
  for (auto i = static_cast<std::size_t>(first - r_t_.begin()); i < r_t_.size(); ++i) {
    for (std::size_t k = 0; k < n_; ++k) residuals_[k] = std::max(residuals_[k], r_[i * n_ + k]);
  }
  residual_ = *std::max_element(residuals_.begin(), residuals_.end());
  steady_ = periods_ >= min_periods_ && full_window && residual_ < tolerance_;
  return steady_;
}

}  // namespace parachute::simapp
