// SPDX-License-Identifier: GPL-3.0-or-later
// The pixelation/blur correction: the fit recovers a known bias, the correction is the identity
// outside its validity box, and the shipped default is sane.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

#include "parachute/pipeline/ShapeCorrection.hpp"

namespace parachute::pipeline {
namespace {

// A known bias: Ta_m = Ta + 0.004 + 0.01 Ta (10 / r), r_m = r + 0.3 px, plus scatter.
std::vector<ShapeCalibrationSample> knownBias(int n, double scatter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ta(0.1, 0.5), r(9.0, 13.0);
  std::normal_distribution<double> noise(0.0, scatter);
  std::vector<ShapeCalibrationSample> out;
  for (int i = 0; i < n; ++i) {
    ShapeCalibrationSample s;
    s.ta_true = ta(rng);
    s.radius_true_px = r(rng);
    s.radius_measured_px = s.radius_true_px + 0.3 + noise(rng);
    s.ta_measured = s.ta_true + 0.004 + 0.01 * s.ta_true * 10.0 / s.radius_measured_px + noise(rng);
    out.push_back(s);
  }
  return out;
}

TEST(ShapeCorrection, FitRecoversAKnownBiasToWithinItsScatter) {
  const auto samples = knownBias(2000, 0.001, 1);
  const ShapeCorrection c(ShapeCorrection::fit(samples, 0.325, "test"));
  const auto probe = knownBias(200, 0.0, 2);
  for (const auto& s : probe) {
    const double area_um2 = M_PI * std::pow(s.radius_measured_px * 0.325, 2);
    const double eps_m = 1.0;
    const ShapeCorrected out = c.apply(s.ta_measured, eps_m, area_um2);
    if (!out.in_range) continue;
    EXPECT_NEAR(out.taylor_deformation, s.ta_true, 3e-4);
    EXPECT_NEAR(out.confinement, s.radius_true_px / s.radius_measured_px, 5e-4);
  }
  EXPECT_NEAR(c.model().ta_residual_sd, 0.001, 0.0002);
}

TEST(ShapeCorrection, LeavesValuesOutsideItsValidityBoxUnchanged) {
  const ShapeCorrection c(ShapeCorrection::fit(knownBias(500, 0.001, 3), 0.325, "test"));
  const double big_area_um2 = M_PI * std::pow(20.0 * 0.325, 2);  // r = 20 px > 13 px
  const ShapeCorrected out = c.apply(0.3, 1.1, big_area_um2);
  EXPECT_FALSE(out.in_range);
  EXPECT_DOUBLE_EQ(out.taylor_deformation, 0.3);
  EXPECT_DOUBLE_EQ(out.confinement, 1.1);
  const ShapeCorrected low = c.apply(0.01, 1.0, M_PI * std::pow(11.0 * 0.325, 2));
  EXPECT_FALSE(low.in_range);
}

TEST(ShapeCorrection, DefaultConstructedIsTheIdentity) {
  const ShapeCorrection c;
  EXPECT_FALSE(c.enabled());
  const ShapeCorrected out = c.apply(0.3, 1.05, 40.0);
  EXPECT_DOUBLE_EQ(out.taylor_deformation, 0.3);
  EXPECT_DOUBLE_EQ(out.confinement, 1.05);
}

TEST(ShapeCorrection, RejectsAModelWithoutAPixelSizeOrValidityBox) {
  ShapeCorrectionModel m = ShapeCorrection::fit(knownBias(100, 0.001, 4), 0.325, "test");
  m.pixel_size_um = 0.0;
  EXPECT_THROW(ShapeCorrection{m}, std::invalid_argument);
  m.pixel_size_um = 0.325;
  m.ta_max = m.ta_min;
  EXPECT_THROW(ShapeCorrection{m}, std::invalid_argument);
  EXPECT_THROW(ShapeCorrection::fit(knownBias(10, 0.001, 5), 0.325, "too few"), std::invalid_argument);
}

TEST(ShapeCorrection, DefaultForSyntheticOpticsIsSmallAndCoversADonor) {
  const ShapeCorrection c = ShapeCorrection::defaultForSyntheticOptics();
  ASSERT_TRUE(c.enabled());
  EXPECT_NEAR(c.model().pixel_size_um, 0.325, 1e-9);
  // A donor's typical cell (Ta 0.32, eps 1.04 -> r = 11.2 px) is inside, and the correction is
  // a few hundredths at most.
  const double area_um2 = M_PI * std::pow(0.5 * 1.04 * 7.0, 2);
  const ShapeCorrected out = c.apply(0.32, 1.04, area_um2);
  EXPECT_TRUE(out.in_range);
  EXPECT_LT(std::abs(out.taylor_deformation - 0.32), 0.02);
  EXPECT_LT(std::abs(out.confinement - 1.04), 0.03);
  EXPECT_GT(c.model().ta_residual_sd, 0.0);
  EXPECT_LT(c.model().ta_residual_sd, 0.02);
}

TEST(ShapeCorrection, AModelFileReadsBackAndAPipelineUsesItOnlyAtItsPixelSize) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("parachute_shape_model_" +
                                                                               std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  ShapeCorrectionModel m = ShapeCorrection::defaultForSyntheticOptics().model();
  m.ta[1] = 0.0125;
  m.description = "a test model";
  const auto file = dir / "model.json";
  saveShapeCorrectionModel(m, file);
  const ShapeCorrectionModel back = loadShapeCorrectionModel(file);
  EXPECT_EQ(back.ta, m.ta);
  EXPECT_EQ(back.radius, m.radius);
  EXPECT_EQ(back.radius_max_px, m.radius_max_px);
  EXPECT_EQ(back.residual_correlation, m.residual_correlation);
  EXPECT_EQ(back.description, "a test model");
  // A pipeline at the model's pixel size uses it; at another one it refuses, naming the key.
  EXPECT_EQ(shapeCorrectionFor(true, m.pixel_size_um, file.string(), nullptr).model().ta[1], 0.0125);
  try {
    shapeCorrectionFor(true, 2.0 * m.pixel_size_um, file.string(), nullptr);
    ADD_FAILURE() << "used a model for another pixel size";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("measurement.shape_correction_file = " + file.string()), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("geometry.pixel_size_um"), std::string::npos) << e.what();
  }
  // "" and "builtin" are the built-in model; off is off, whatever the file.
  EXPECT_EQ(shapeCorrectionFor(true, m.pixel_size_um, "builtin", nullptr).model().ta,
            ShapeCorrection::defaultForSyntheticOptics().model().ta);
  EXPECT_FALSE(shapeCorrectionFor(false, m.pixel_size_um, file.string(), nullptr).enabled());
  // A file that is not a model names itself and the missing field.
  std::ofstream(dir / "bad.json") << "{\"ta\": [0, 0, 0, 0, 0, 0]}";
  try {
    loadShapeCorrectionModel(dir / "bad.json");
    ADD_FAILURE() << "read a file without radius";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "bad.json").string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("radius"), std::string::npos) << e.what();
  }
  EXPECT_THROW(loadShapeCorrectionModel(dir / "none.json"), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace parachute::pipeline
