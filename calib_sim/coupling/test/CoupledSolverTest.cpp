// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/coupling/CoupledSolver.hpp>
#include <parachute/lbm/DuctFlow.hpp>
#include <parachute/membrane/MeshFactory.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

using namespace parachute;

namespace {
membrane::MembraneParameters softNeoHookean(double gs) {
  membrane::MembraneParameters p;
  p.law = membrane::ElasticLaw::neo_hookean;
  p.shear_modulus = gs;
  return p;
}
// A 20^3 periodic box of fluid at rest, tau 1, one thread.
lbm::LatticeConfig periodicBox20() {
  lbm::LatticeConfig lc;
  lc.nx = lc.ny = lc.nz = 20;
  lc.geometry = lbm::Geometry::periodic;
  lc.tau = 1.0;
  lc.threads = 1;
  return lc;
}
}  // namespace

TEST(CoupledSolver, CapsuleInUniformFlowTranslatesRigidlyWithTheFluid) {
  lbm::LatticeConfig lc;
  lc.nx = lc.ny = lc.nz = 20;
  lc.geometry = lbm::Geometry::periodic;
  lc.tau = 1.0;
  lc.body_force_x = 2e-6;
  lc.threads = 1;
  auto mesh = membrane::makeIcosphere(8, 5.0);
  membrane::MembraneModel model(mesh, softNeoHookean(1e-3));
  membrane::translateMesh(mesh, 9.3, 9.6, 9.8);
  coupling::CoupledSolver s(lc, std::move(model), std::move(mesh), {});
  const auto c0 = s.centroid();
  double travelled = 0.0;
  for (int k = 0; k < 300; ++k) {
    s.step();
    travelled += s.fluid().meanVelocityX();
  }
  const auto c = s.centroid();
  EXPECT_NEAR(c[0] - c0[0], travelled, 1e-9);
  EXPECT_NEAR(c[1], c0[1], 1e-10);
  EXPECT_NEAR(c[2], c0[2], 1e-10);
  EXPECT_NEAR(s.centroidVelocity()[0], s.fluid().meanVelocityX(), 1e-10);
  const auto h = s.health();
  EXPECT_TRUE(h.ok()) << h.describe();
  EXPECT_LT(std::abs(h.volume_drift), 1e-10);
}

TEST(CoupledSolver, CellInADuctMovesFasterThanTheMeanFlowAndSlowerThanTheCentreline) {
  lbm::LatticeConfig lc;
  lc.nx = 32;
  lc.ny = lc.nz = 14;
  lc.geometry = lbm::Geometry::duct;
  lc.tau = 3.0;
  const double u = 0.005;
  lc.body_force_x = lbm::ductForceForMeanVelocity(14, 14, u, lc.viscosity());
  lc.threads = 2;
  auto mesh = membrane::makeIcosphere(8, 3.5);
  membrane::MembraneModel model(mesh, softNeoHookean(0.01));
  membrane::translateMesh(mesh, 10.0, 6.5, 6.5);
  coupling::CouplingConfig cc;
  cc.viscosity_ratio = 5.0;
  cc.indicator_interval = 10;
  coupling::CoupledSolver s(lc, std::move(model), std::move(mesh), cc);
  EXPECT_NEAR(s.unperturbedMeanVelocityX(), u, 1e-12);
  EXPECT_NEAR(double(std::count(s.insideIndicator().begin(), s.insideIndicator().end(), 1.0)) /
                  s.initialVolume(), 1.0, 0.1);
  s.step(2000);
  const auto h = s.health();
  ASSERT_TRUE(h.ok()) << h.describe();
  const double ratio = s.centroidVelocity()[0] / s.unperturbedMeanVelocityX();
  std::printf("U_cell/U = %.4f after %ld steps, volume drift %.2e\n", ratio, long(s.steps()),
              h.volume_drift);
  EXPECT_GT(ratio, 1.0);
  EXPECT_LT(ratio, 2.0963);
  EXPECT_NEAR(s.centroid()[1], 6.5, 0.05);  // stays on the axis by symmetry
  EXPECT_NEAR(s.centroid()[2], 6.5, 0.05);
}

TEST(CoupledSolver, TwoThreadsGiveTheBitsOfOneThread) {
  // A 2562-node cell (above the membrane's parallel threshold) in a duct, viscosity ratio 5,
  // Skalak with bending, volume and area penalties: 150 coupled steps on one thread and on two
  // give identical node positions and fluid velocities, so a sweep node can be re-simulated on
  // any number of threads.
  const auto run = [](int threads) {
    lbm::LatticeConfig lc;
    lc.nx = 32;
    lc.ny = lc.nz = 18;
    lc.geometry = lbm::Geometry::duct;
    lc.tau = 1.2;
    lc.body_force_x = lbm::ductForceForMeanVelocity(18, 18, 0.01, lc.viscosity());
    lc.threads = threads;
    auto mesh = membrane::makeBiconcaveCell(16, 6.0);
    membrane::rotateMesh(mesh, membrane::Axis::y, 1.5707963267948966);
    membrane::MembraneParameters p;
    p.shear_modulus = 2e-3;
    p.bending_modulus = 2e-4;
    p.volume_modulus = 0.05;
    p.global_area_modulus = 0.5;
    membrane::MembraneModel model(mesh, p);
    model.setThreads(threads);
    membrane::translateMesh(mesh, 12.0, 8.5, 8.5);
    coupling::CouplingConfig cc;
    cc.viscosity_ratio = 5.0;
    cc.indicator_interval = 10;
    coupling::CoupledSolver s(lc, std::move(model), std::move(mesh), cc);
    s.step(150);
    EXPECT_TRUE(s.health().ok()) << s.health().describe();
    const auto x = s.nodeX(), y = s.nodeY(), z = s.nodeZ();
    std::vector<double> out(x.begin(), x.end());
    out.insert(out.end(), y.begin(), y.end());
    out.insert(out.end(), z.begin(), z.end());
    const double* u = s.fluid().velocityXField();
    out.insert(out.end(), u, u + s.fluid().fieldSize());
    return out;
  };
  const std::vector<double> one = run(1), two = run(2);
  ASSERT_EQ(one.size(), two.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < one.size(); ++i) differing += one[i] != two[i];
  EXPECT_EQ(differing, 0u) << "of " << one.size() << " values";
}

TEST(CoupledSolver, RejectsANodeOutsideTheDuct) {
  lbm::LatticeConfig lc;
  lc.nx = 20;
  lc.ny = lc.nz = 10;
  lc.tau = 1.0;
  auto mesh = membrane::makeIcosphere(4, 3.0);
  membrane::MembraneModel model(mesh, softNeoHookean(1e-2));
  membrane::translateMesh(mesh, 10.0, 2.0, 5.0);  // reaches y = -1
  EXPECT_THROW(coupling::CoupledSolver(lc, std::move(model), std::move(mesh), {}),
               std::invalid_argument);
}

TEST(CoupledSolver, RejectsAMeshThatDoesNotMatchTheModel) {
  lbm::LatticeConfig lc;
  lc.nx = 20;
  lc.ny = lc.nz = 12;
  lc.tau = 1.0;
  auto mesh = membrane::makeIcosphere(4, 3.0);
  membrane::MembraneModel model(membrane::makeIcosphere(3, 3.0), softNeoHookean(1e-2));
  membrane::translateMesh(mesh, 10.0, 6.0, 6.0);
  EXPECT_THROW(coupling::CoupledSolver(lc, std::move(model), std::move(mesh), {}),
               std::invalid_argument);
}

TEST(CouplingHealth, DescribesTheFirstProblemInOneLine) {
  coupling::CouplingHealth h;
  EXPECT_TRUE(h.ok());
  EXPECT_EQ(h.describe(), "");
  h.volume_drift = 0.062;
  EXPECT_FALSE(h.ok());
  EXPECT_EQ(h.describe(), "membrane volume drifted by +6.20 % (bound 5.00 %)");
  h.finite = false;
  EXPECT_NE(h.describe().find("NaN"), std::string::npos);
}

TEST(CoupledSolver, WallRepulsionPushesNodesWithinItsRangeAwayFromTheNearestWall) {
  lbm::LatticeConfig lc;
  lc.nx = 20;
  lc.ny = lc.nz = 12;
  lc.tau = 1.0;
  lc.threads = 1;
  auto mesh = membrane::makeIcosphere(4, 3.0);
  membrane::MembraneModel model(mesh, softNeoHookean(1e-3));
  membrane::translateMesh(mesh, 10.0, 2.9, 5.5);  // lowest node at y = -0.1: 0.4 from the wall
  coupling::CouplingConfig cc;
  cc.wall_repulsion_range = 1.0;
  cc.wall_repulsion_force = 1e-3;
  coupling::CoupledSolver s(lc, std::move(model), std::move(mesh), cc);
  s.step();  // the resting sphere has no membrane force: what is left is the repulsion
  int pushed = 0;
  for (std::size_t k = 0; k < s.mesh().nodeCount(); ++k) {
    const double d = s.mesh().y[k] + 0.5;  // before the step moved it, to within 1e-3
    if (d < 0.95) {
      EXPECT_GT(s.forceY()[k], 0.0) << "node " << k << " at distance " << d;
      ++pushed;
    } else if (d > 1.05 && 11.5 - s.mesh().y[k] > 1.05) {
      EXPECT_NEAR(s.forceY()[k], 0.0, 1e-12) << "node " << k << " at distance " << d;
    }
  }
  EXPECT_GT(pushed, 0);
  cc.wall_repulsion_range = -1.0;
  EXPECT_THROW(cc.validate(), std::invalid_argument);
}

TEST(CoupledSolver, RestoreVolumeMovesTheNodesAlongTheirNormalsToTheTargetVolume) {
  const lbm::LatticeConfig lc = periodicBox20();
  auto mesh = membrane::makeBiconcaveCell(8, 5.0);
  membrane::MembraneModel model(mesh, softNeoHookean(1e-3));
  membrane::translateMesh(mesh, 9.3, 9.6, 9.8);
  coupling::CoupledSolver s(lc, std::move(model), std::move(mesh), {});
  const double v0 = s.initialVolume();
  EXPECT_NEAR(s.volume(), v0, 1e-9 * v0);
  const auto c_before = s.centroid();
  // As if the cell had lost 2 %: the first call puts back all but a second-order remainder.
  const double d = s.restoreVolume(1.02 * v0);
  EXPECT_GT(d, 0.0);
  EXPECT_NEAR(s.volume() / v0, 1.02, 4e-4);
  const double d2 = s.restoreVolume(1.02 * v0);
  EXPECT_LT(std::abs(d2), 0.05 * d);
  EXPECT_NEAR(s.volume() / v0, 1.02, 1e-6);
  EXPECT_LT(s.restoreVolume(v0), 0.0);  // shrinking moves inward
  // A symmetric shape keeps its centroid, and centroid() follows the moved nodes.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(s.centroid()[k], c_before[k], 1e-9);
  EXPECT_TRUE(s.health().ok()) << s.health().describe();
}

TEST(CoupledSolver, NodeMobilityLetsAStretchedCapsuleRelaxFaster) {
  const auto run = [](double mobility) {
    const lbm::LatticeConfig lc = periodicBox20();
    auto reference = membrane::makeIcosphere(4, 4.0);
    membrane::MembraneModel model(reference, softNeoHookean(1e-3));
    auto mesh = reference;
    for (std::size_t k = 0; k < mesh.nodeCount(); ++k) {
      mesh.x[k] *= 1.1;
      mesh.y[k] /= std::sqrt(1.1);
      mesh.z[k] /= std::sqrt(1.1);
    }
    membrane::translateMesh(mesh, 9.3, 9.6, 9.8);
    coupling::CouplingConfig cc;
    cc.node_mobility = mobility;
    coupling::CoupledSolver s(lc, std::move(model), std::move(mesh), cc);
    s.step(50);
    const auto& m = s.mesh();
    return s.membrane().elasticEnergy(m.x.data(), m.y.data(), m.z.data());
  };
  const double e_fluid_only = run(0.0), e_mobile = run(5.0);
  EXPECT_GT(e_fluid_only, 0.0);
  EXPECT_LT(e_mobile, 0.9 * e_fluid_only);
  coupling::CouplingConfig bad;
  bad.node_mobility = -1.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}
