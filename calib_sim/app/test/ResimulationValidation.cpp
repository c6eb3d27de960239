// SPDX-License-Identifier: GPL-3.0-or-later
// Validation (label `validation`, tens of minutes each): re-simulates two nodes of the shipped
// surface (or of its preview, while the sweep is unfinished) from the resting disc in one run and
// matches the stored Ta and U_cell/U within 1 %. It
// checks that the shipped values are reproducible and do not depend on how the sweep got there.
// The nodes are ones the sweep finished in a single piece (no --extend-unsteady continuation,
// which one run from rest cannot reproduce within the case's transit limit); the run gets a
// day of wall time, so that a loaded machine does not end it at the case's piece limit, and 150
// transits, so that a node that became steady just inside the case's 60 is not failed by the
// limit rather than by its values.
#include <parachute/simapp/CaseRunner.hpp>
#include <parachute/simapp/CaseSetup.hpp>
#include <parachute/simapp/SurfaceBuilder.hpp>
#include <parachute/surface/CalibrationSurface.hpp>

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

namespace parachute::simapp {
namespace {

namespace fs = std::filesystem;

void resimulate(std::size_t size_index, std::size_t ca_index) {
  const fs::path file = PARACHUTE_SHIPPED_SURFACE;
  if (!fs::exists(file)) GTEST_SKIP() << "no shipped surface at " << file;
  const auto surface = surface::CalibrationSurface::load(file);
  const auto params = nlohmann::json::parse(surface.provenance().parameters_json);
  // Until the sweep is finished the shipped surface is its labelled preview (ship_surface.sh
  // --allow-incomplete); its steady nodes are the sweep's own results and are checked the same way.
  if (!params.value("complete", false)) std::printf("note: the shipped surface is an incomplete preview\n");
  const auto& node = surface.node(size_index, ca_index);
  ASSERT_TRUE(node.steady);
  const auto& record = params.at("nodes").at(size_index * surface.capillaryAxis().size() + ca_index);
  ASSERT_EQ(record.value("pieces", 0), 1) << record.value("folder", std::string("?"))
                                          << " took several pieces: pick a node the sweep finished in one";
  std::vector<std::string> overrides = params.at("sweep").at("overrides").get<std::vector<std::string>>();
  char buf[64];
  std::snprintf(buf, sizeof buf, "capillary_number=%.17g", node.capillary_number);
  overrides.emplace_back(buf);
  std::snprintf(buf, sizeof buf, "confinement=%.17g", node.size_confinement);
  overrides.emplace_back(buf);
  overrides.emplace_back("run.max_wall_seconds=86400");
  // Nor the transit limit: when a run becomes steady depends on rounding (a commit that changes
  // the order of a sum) as much as on the physics, and a node the sweep called steady at 57.6 of
  // its 60 transits (case-0014), re-simulated when two threads still rounded differently, reached
  // 60.07 transits with a residual of 2.2e-3 and its Ta and U_cell/U within 0.8 % and 0.12 %
  // (session 14). Since session 15 the result does not depend on the thread count, and both
  // nodes come back bit for bit.
  overrides.emplace_back("run.max_transits=150");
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
  for (const char* budget : {"max_wall_seconds", "max_transits"}) {  // how long a piece may go, not what it computes
    now["run"].erase(budget);
    then["run"].erase(budget);
  }
  ASSERT_EQ(now, then) << "rbc_duct.toml changed since the surface was built";
  const fs::path out = fs::temp_directory_path() / ("parachute_resim_" + std::to_string(::getpid()) + "_" +
                                                    std::to_string(size_index) + "_" + std::to_string(ca_index));
  RunOptions o;
  o.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  o.snapshots = false;
  const auto s = runCase(makeSetup(config), out, o);
  ASSERT_TRUE(s.at("steady").get<bool>());
  // The node's Ta as the surface builder takes it from a summary (the mean of the two views).
  const double ta = nodeShapeOf(s).taylor_deformation;
  const double velocity_ratio = s.at("velocity_ratio").get<double>();
  std::printf("%s: Ta %.5f against the surface's %.5f (%+.3f %%), U_cell/U %.5f against %.5f (%+.3f %%), "
              "%.1f transits, %lld steps, %.0f s\n",
              record.value("folder", std::string("?")).c_str(), ta, node.taylor_deformation,
              100.0 * (ta / node.taylor_deformation - 1.0), velocity_ratio, node.velocity_ratio,
              100.0 * (velocity_ratio / node.velocity_ratio - 1.0), s.value("transits", 0.0),
              static_cast<long long>(s.value("steps", std::int64_t{0})), s.value("wall_seconds", 0.0));
  EXPECT_NEAR(ta / node.taylor_deformation, 1.0, 0.01);
  EXPECT_NEAR(velocity_ratio / node.velocity_ratio, 1.0, 0.01);
  fs::remove_all(out);
}

TEST(Resimulation, MidCapillaryNumberAtTheMeanFreshCellSizeMatchesTheSurface) { resimulate(2, 4); }
TEST(Resimulation, HighCapillaryNumberAtASmallCellMatchesTheSurface) { resimulate(1, 6); }

}  // namespace
}  // namespace parachute::simapp
