// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/simapp/SteadyState.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace parachute::simapp {
namespace {

TEST(SteadyState, ConstantSignalIsSteadyOnlyAfterTheMinimumNumberOfPeriods) {
  SteadyStateDetector d(2, 1e-3, 3.0);
  const double q[2] = {0.3, 1.2};
  bool steady_at_2 = true;
  for (int t = 0; t <= 400; ++t) {
    d.add(t, q, 100.0);
    if (t == 200) steady_at_2 = d.steady();
  }
  EXPECT_FALSE(steady_at_2);
  EXPECT_TRUE(d.steady());
  EXPECT_NEAR(d.residual(), 0.0, 1e-15);
  EXPECT_NEAR(d.periods(), 4.0, 1e-12);
}

TEST(SteadyState, ExponentialApproachBecomesSteadyWhenTheChangePerPeriodFallsBelowTolerance) {
  SteadyStateDetector d(1, 1e-3, 1.0);
  double first_steady = -1.0;
  for (int t = 0; t <= 5000; t += 5) {
    const double q = 0.3 * (1.0 - 0.5 * std::exp(-t / 100.0));
    if (d.add(t, &q, 100.0) && first_steady < 0.0) first_steady = t;
  }
  // Relative change over one period: 0.5 e^{-t/100} (e - 1) / (1 - 0.5 e^{-t/100}) < 1e-3
  // first at t ~ 100 ln(859) ~ 676 (sampled every 5), and it must stay below for one more
  // period: steady from t ~ 776.
  EXPECT_NEAR(first_steady, 776.0, 6.0);
}

TEST(SteadyState, EitherQuantityChangingPreventsSteadiness) {
  SteadyStateDetector d(2, 1e-3, 1.0);
  for (int t = 0; t <= 1000; ++t) {
    const double q[2] = {0.3, 1.0 + 0.01 * std::sin(t / 50.0)};
    d.add(t, q, 100.0);
  }
  EXPECT_FALSE(d.steady());
  EXPECT_GT(d.residual(), 1e-3);
}

TEST(SteadyState, ReportsTheResidualOfEachQuantityAndTheLargestAsTheResidual) {
  // Quantity 0 constant, 1 drifting by 0.2 % per period, 2 by 0.05 %: only 1 keeps it unsteady.
  SteadyStateDetector d(3, 1e-3, 1.0);
  for (int t = 0; t <= 1000; ++t) {
    const double q[3] = {0.3, 1.0 * std::exp(0.002 * t / 100.0), 0.8 * std::exp(-0.0005 * t / 100.0)};
    d.add(t, q, 100.0);
  }
  ASSERT_EQ(d.residuals().size(), 3u);
  EXPECT_NEAR(d.residuals()[0], 0.0, 1e-15);
  EXPECT_NEAR(d.residuals()[1], 1.0 - std::exp(-0.002), 1e-6);
  EXPECT_NEAR(d.residuals()[2], std::exp(0.0005) - 1.0, 1e-6);
  EXPECT_EQ(d.residual(), d.residuals()[1]);
  EXPECT_FALSE(d.steady());
}

TEST(SteadyState, AnOscillationThatMatchesItsValueOfOnePeriodAgoIsNeverSteady) {
  // Period 100 * 2 pi / 1.5: the change over 100 passes through zero twice per cycle.
  SteadyStateDetector d(1, 1e-3, 1.0);
  int steady_samples = 0, near_zero_changes = 0;
  for (int t = 0; t <= 4000; ++t) {
    const double q = 1.0 + 0.05 * std::sin(t / 66.7);
    if (d.add(t, &q, 100.0)) ++steady_samples;
    const double q_old = 1.0 + 0.05 * std::sin((t - 100) / 66.7);
    if (t >= 100 && std::abs(q - q_old) / q < 1e-3) ++near_zero_changes;
  }
  EXPECT_GT(near_zero_changes, 0);  // the old point-wise criterion would have fired
  EXPECT_EQ(steady_samples, 0);
}

TEST(SteadyState, AnAbsoluteQuantityNearZeroIsJudgedByItsChangeNotItsRelativeChange) {
  // Ta ~ 0.01 changing by 2e-4 per period: 2 % relative, but 2e-4 absolute.
  SteadyStateDetector relative(1, 1e-3, 1.0), absolute(1, 1e-3, 1.0, {true});
  for (int t = 0; t <= 400; ++t) {
    const double q = 0.01 + 2e-6 * t;
    relative.add(t, &q, 100.0);
    absolute.add(t, &q, 100.0);
  }
  EXPECT_FALSE(relative.steady());
  EXPECT_TRUE(absolute.steady());
  EXPECT_NEAR(absolute.residual(), 2e-4, 1e-12);
  EXPECT_THROW(SteadyStateDetector(2, 1e-3, 1.0, {true}), std::invalid_argument);
}

TEST(SteadyState, NoResidualBeforeOnePeriodOfHistory) {
  SteadyStateDetector d(1, 1e-3, 0.0);
  const double q = 1.0;
  d.add(0.0, &q, 100.0);
  d.add(50.0, &q, 100.0);
  EXPECT_TRUE(std::isinf(d.residual()));
  EXPECT_FALSE(d.steady());
}

}  // namespace
}  // namespace parachute::simapp
