// SPDX-License-Identifier: GPL-3.0-or-later
// The solver factory that parachute-sim and parachute_sim_bench share: it builds what the case
// file says, in lattice units.
#include <parachute/membrane/MeshFactory.hpp>
#include <parachute/simapp/CaseConfig.hpp>
#include <parachute/simapp/CaseSetup.hpp>
#include <parachute/simapp/CaseSolvers.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

namespace parachute::simapp {
namespace {

CaseSetup shippedDuct(std::vector<std::string> sets = {}) {
  sets.emplace_back("resolution=16");
  sets.emplace_back("mesh_nodes=642");
  return makeSetup(loadCase(std::filesystem::path(PARACHUTE_CASES_DIR) / "rbc_duct.toml", sets));
}

TEST(CaseSolvers, MembraneParametersAreTheSetupsModuli) {
  const CaseSetup s = shippedDuct();
  const auto p = membraneParameters(s);
  EXPECT_EQ(p.law, membrane::ElasticLaw::skalak);
  EXPECT_DOUBLE_EQ(p.shear_modulus, s.shear_modulus_lu);
  EXPECT_DOUBLE_EQ(p.area_dilation_ratio, s.config.membrane.C);
  EXPECT_DOUBLE_EQ(p.bending_modulus, s.bending_modulus_lu);
  EXPECT_EQ(p.bending_scheme, membrane::BendingScheme::dihedral_tan);
  EXPECT_DOUBLE_EQ(p.volume_modulus, s.volume_modulus_lu);
  EXPECT_DOUBLE_EQ(p.global_area_modulus, s.global_area_modulus_lu);
  const auto nh = membraneParameters(shippedDuct({"membrane.law=neo_hookean"}));
  EXPECT_EQ(nh.law, membrane::ElasticLaw::neo_hookean);
  EXPECT_EQ(nh.area_dilation_ratio, 0.0);
}

TEST(CaseSolvers, TheEnteringCellIsSqueezedOntoTheDuctAxisAndFits) {
  const CaseSetup s = shippedDuct({"confinement=1.2"});
  ASSERT_LT(s.initial_squeeze, 1.0);  // a cell this size must be squeezed to enter
  const auto resting = restingDuctCell(s);
  EXPECT_EQ(resting.nodeCount(), 642u);
  const auto in = enteringDuctCell(s, resting);
  const auto c = membrane::meshCentroid(in);
  EXPECT_NEAR(c[0], 0.5 * s.nx, 1e-9);
  EXPECT_NEAR(c[1], 0.5 * (s.ny - 1), 1e-9);
  EXPECT_NEAR(c[2], 0.5 * (s.nz - 1), 1e-9);
  const auto [ylo, yhi] = std::minmax_element(in.y.begin(), in.y.end());
  const auto [rlo, rhi] = std::minmax_element(resting.y.begin(), resting.y.end());
  EXPECT_NEAR(*yhi - *ylo, s.initial_squeeze * (*rhi - *rlo), 1e-9);
  // Inside the walls (half-way: at -0.5 and ny - 0.5) with the setup's clearance.
  EXPECT_GT(*ylo, -0.5);
  EXPECT_LT(*yhi, s.ny - 0.5);
  // The squeeze (x by 1/f, y by f) keeps the volume.
  EXPECT_NEAR(membrane::meshVolume(in) / membrane::meshVolume(resting), 1.0, 1e-12);
}

TEST(CaseSolvers, TheDuctSolverHasTheSetupsLatticeAndCell) {
  const CaseSetup s = shippedDuct();
  const auto resting = restingDuctCell(s);
  auto solver = makeDuctSolver(s, resting, enteringDuctCell(s, resting), s.body_force_lu, 1);
  EXPECT_EQ(solver.fluid().nx(), s.nx);
  EXPECT_EQ(solver.fluid().ny(), s.ny);
  EXPECT_EQ(solver.fluid().nz(), s.nz);
  EXPECT_EQ(solver.mesh().nodeCount(), resting.nodeCount());
  solver.step(5);
  EXPECT_TRUE(solver.health().ok()) << solver.health().describe();
}

// --threads reaches the membrane's force loop too (it had stayed serial whatever --threads said).
TEST(CaseSolvers, TheDuctSolversMembraneRunsOnTheGivenThreads) {
  const CaseSetup s = shippedDuct();
  const auto resting = restingDuctCell(s);
  EXPECT_EQ(makeDuctSolver(s, resting, enteringDuctCell(s, resting), s.body_force_lu, 1).membrane().threads(), 1);
  EXPECT_EQ(makeDuctSolver(s, resting, enteringDuctCell(s, resting), s.body_force_lu, 2).membrane().threads(), 2);
}

}  // namespace
}  // namespace parachute::simapp
