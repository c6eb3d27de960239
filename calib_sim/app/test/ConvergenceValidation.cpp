// SPDX-License-Identifier: GPL-3.0-or-later
// Validation (label `validation`, hours on two cores): rbc_duct at one (Ca, eps) in the middle of
// the surface's range; Ta must change by less than 2 % from 28 to 40 lattice nodes across H and
// from 2562 to 10242 mesh nodes. Each run is also steady. Results are printed for the docs.
#include <parachute/simapp/CaseRunner.hpp>
#include <parachute/simapp/CaseSetup.hpp>

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

namespace parachute::simapp {
namespace {

namespace fs = std::filesystem;

double steadyTa(int resolution, int mesh_nodes) {
  const CaseConfig config = loadCase(fs::path(PARACHUTE_CASES_DIR) / "rbc_duct.toml",
                                     {"capillary_number=0.6", "confinement=1.05",
                                      "resolution=" + std::to_string(resolution),
                                      "mesh_nodes=" + std::to_string(mesh_nodes), "run.max_wall_seconds=36000"});
  const fs::path out = fs::temp_directory_path() /
                       ("parachute_conv_" + std::to_string(::getpid()) + "_" + std::to_string(resolution) + "_" +
                        std::to_string(mesh_nodes));
  RunOptions o;
  o.threads = 2;
  o.snapshots = false;
  const auto s = runCase(makeSetup(config), out, o);
  std::printf("rbc_duct Ca 0.6 eps 1.05, %d across H, %d mesh nodes: Ta %.5f, U_cell/U %.5f, steady %d, %lld steps, %.0f s\n",
              resolution, mesh_nodes, s["taylor_deformation"].get<double>(), s["velocity_ratio"].get<double>(),
              s["steady"].get<bool>() ? 1 : 0, static_cast<long long>(s["steps"].get<std::int64_t>()),
              s["wall_seconds"].get<double>());
  EXPECT_TRUE(s["steady"].get<bool>());
  fs::remove_all(out);
  return s["taylor_deformation"].get<double>();
}

TEST(RbcDuctConvergence, TaChangesByLessThanTwoPercentFrom28To40NodesAcross) {
  const double coarse = steadyTa(28, 2562);
  const double fine = steadyTa(40, 2562);
  EXPECT_NEAR(coarse / fine, 1.0, 0.02);
}

TEST(RbcDuctConvergence, TaChangesByLessThanTwoPercentFrom2562To10242MeshNodes) {
  const double coarse = steadyTa(28, 2562);
  const double fine = steadyTa(28, 10242);
  EXPECT_NEAR(coarse / fine, 1.0, 0.02);
}

TEST(RbcDuctConvergence, ShippedResolutionIsWithinTwoPercentOf28NodesAcross) {
  const CaseConfig shipped_case = loadCase(fs::path(PARACHUTE_CASES_DIR) / "rbc_duct.toml");
  const double shipped = steadyTa(shipped_case.resolution, shipped_case.mesh_nodes);
  const double reference = steadyTa(28, 2562);
  EXPECT_NEAR(shipped / reference, 1.0, 0.02);
}

}  // namespace
}  // namespace parachute::simapp
