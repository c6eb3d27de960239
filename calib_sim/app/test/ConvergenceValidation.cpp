// SPDX-License-Identifier: GPL-3.0-or-later
// Validation (label `validation`, many hours on two cores): rbc_duct at one (Ca, eps) in the
// middle of the surface's range (Ca 0.656, resting size 1.0: the point of simulator-log.md, "Mesh
// and lattice at Ca 0.656"). The surface node's Ta -- the mean of the two views, as the surface
// builder takes it (nodeShapeOf) -- must change by less than 2 % from 28 to 40 lattice nodes
// across H and from 2562 to 10242 mesh nodes, and the shipped discretisation must be within 2 %
// of the finest one run here. Every run starts from rest with the run limits of the
// convergence study (60 to 100 transits) and must be steady. Each configuration runs once per
// process (the tests share the runs); the results are printed for the docs.
#include <parachute/simapp/CaseRunner.hpp>
#include <parachute/simapp/CaseSetup.hpp>
#include <parachute/simapp/SurfaceBuilder.hpp>

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <utility>

namespace parachute::simapp {
namespace {

namespace fs = std::filesystem;

struct SteadyNode {
  double taylor_deformation = 0.0;  // mean of the two views
  double velocity_ratio = 0.0;
  bool steady = false;
};

const SteadyNode& steadyNode(int resolution, int mesh_nodes) {
  static std::map<std::pair<int, int>, SteadyNode> runs;
  const auto key = std::make_pair(resolution, mesh_nodes);
  if (const auto it = runs.find(key); it != runs.end()) return it->second;
  const CaseConfig config = loadCase(fs::path(PARACHUTE_CASES_DIR) / "rbc_duct.toml",
                                     {"capillary_number=0.656", "confinement=1.0",
                                      "resolution=" + std::to_string(resolution),
                                      "mesh_nodes=" + std::to_string(mesh_nodes), "run.min_transits=60",
                                      "run.max_transits=100", "run.max_wall_seconds=86400"});
  const fs::path out = fs::temp_directory_path() /
                       ("parachute_conv_" + std::to_string(::getpid()) + "_" + std::to_string(resolution) + "_" +
                        std::to_string(mesh_nodes));
  RunOptions o;
  o.threads = 2;
  o.snapshots = false;
  const auto s = runCase(makeSetup(config), out, o);
  SteadyNode node;
  node.taylor_deformation = nodeShapeOf(s).taylor_deformation;
  node.velocity_ratio = s["velocity_ratio"].get<double>();
  node.steady = s["steady"].get<bool>();
  std::printf("rbc_duct Ca 0.656 size 1.0, %d across H, %d mesh nodes: node Ta %.5f (x-y %.5f), U_cell/U %.5f, "
              "steady %d, %.1f transits, %lld steps, %.0f s\n",
              resolution, mesh_nodes, node.taylor_deformation, s["taylor_deformation"].get<double>(),
              node.velocity_ratio, node.steady ? 1 : 0, s["transits"].get<double>(),
              static_cast<long long>(s["steps"].get<std::int64_t>()), s["wall_seconds"].get<double>());
  fs::remove_all(out);
  return runs.emplace(key, node).first->second;
}

void expectWithinTwoPercent(const SteadyNode& coarse, const SteadyNode& fine) {
  EXPECT_TRUE(coarse.steady);
  EXPECT_TRUE(fine.steady);
  EXPECT_NEAR(coarse.taylor_deformation / fine.taylor_deformation, 1.0, 0.02);
}

TEST(RbcDuctConvergence, TaChangesByLessThanTwoPercentFrom28To40NodesAcross) {
  expectWithinTwoPercent(steadyNode(28, 2562), steadyNode(40, 2562));
}

TEST(RbcDuctConvergence, TaChangesByLessThanTwoPercentFrom2562To10242MeshNodes) {
  const CaseConfig shipped = loadCase(fs::path(PARACHUTE_CASES_DIR) / "rbc_duct.toml");
  expectWithinTwoPercent(steadyNode(shipped.resolution, 2562), steadyNode(shipped.resolution, 10242));
}

TEST(RbcDuctConvergence, TheShippedDiscretisationIsWithinTwoPercentOfTheFinest) {
  const CaseConfig shipped = loadCase(fs::path(PARACHUTE_CASES_DIR) / "rbc_duct.toml");
  expectWithinTwoPercent(steadyNode(shipped.resolution, shipped.mesh_nodes), steadyNode(40, 10242));
}

}  // namespace
}  // namespace parachute::simapp
