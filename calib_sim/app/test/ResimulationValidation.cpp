// SPDX-License-Identifier: GPL-3.0-or-later
// Validation (label `validation`, minutes): re-simulates two nodes of the shipped surface from
// the resting disc -- without the sweep's continuation along Ca -- and matches the stored Ta and
// U_cell/U within 1 %. It checks that the shipped values are reproducible and do not depend on
// the initial state the sweep used.
#include <parachute/simapp/CaseRunner.hpp>
#include <parachute/simapp/CaseSetup.hpp>
#include <parachute/simapp/SurfaceBuilder.hpp>
#include <parachute/surface/CalibrationSurface.hpp>

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

namespace parachute::simapp {
namespace {

namespace fs = std::filesystem;

void resimulate(std::size_t size_index, std::size_t ca_index) {
  const fs::path file = PARACHUTE_SHIPPED_SURFACE;
  if (!fs::exists(file)) GTEST_SKIP() << "no shipped surface at " << file;
  const auto surface = surface::CalibrationSurface::load(file);
  const auto params = nlohmann::json::parse(surface.provenance().parameters_json);
  ASSERT_TRUE(params.value("complete", false)) << "the shipped surface is an incomplete preview";
  const auto& node = surface.node(size_index, ca_index);
  ASSERT_TRUE(node.steady);
  std::vector<std::string> overrides = params.at("sweep").at("overrides").get<std::vector<std::string>>();
  char buf[64];
  std::snprintf(buf, sizeof buf, "capillary_number=%.17g", node.capillary_number);
  overrides.emplace_back(buf);
  std::snprintf(buf, sizeof buf, "confinement=%.17g", node.size_confinement);
  overrides.emplace_back(buf);
  const CaseConfig config = loadCase(fs::path(PARACHUTE_CASES_DIR) / "rbc_duct.toml", overrides);
  // The shipped case file must still describe the surface's cases.
  nlohmann::json now = toJson(config);
  nlohmann::json then = params.at("case_parameters");
  now.erase("name");
  then.erase("name");
  now.erase("capillary_number");
  then.erase("capillary_number");
  now.erase("confinement");
  then.erase("confinement");
  ASSERT_EQ(now, then) << "rbc_duct.toml changed since the surface was built";
  const fs::path out = fs::temp_directory_path() / ("parachute_resim_" + std::to_string(::getpid()) + "_" +
                                                    std::to_string(size_index) + "_" + std::to_string(ca_index));
  RunOptions o;
  o.threads = 1;
  o.snapshots = false;
  const auto s = runCase(makeSetup(config), out, o);
  ASSERT_TRUE(s.at("steady").get<bool>());
  // The node's Ta as the surface builder takes it from a summary (the mean of the two views).
  const double ta = nodeShapeOf(s).taylor_deformation;
  EXPECT_NEAR(ta / node.taylor_deformation, 1.0, 0.01);
  EXPECT_NEAR(s.at("velocity_ratio").get<double>() / node.velocity_ratio, 1.0, 0.01);
  fs::remove_all(out);
}

TEST(Resimulation, MidCapillaryNumberAtTheMeanFreshCellSizeMatchesTheSurface) { resimulate(2, 4); }
TEST(Resimulation, HighCapillaryNumberAtALargeCellMatchesTheSurface) { resimulate(4, 6); }

}  // namespace
}  // namespace parachute::simapp
