// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/coupling/ImmersedBoundary.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using namespace parachute;
using coupling::DeltaKernel;
using coupling::ImmersedBoundary;

namespace {
lbm::LatticeConfig box(lbm::Geometry g, int n = 16) {
  lbm::LatticeConfig c;
  c.nx = n;
  c.ny = n;
  c.nz = n;
  c.geometry = g;
  c.tau = 1.0;
  c.threads = 1;
  return c;
}
// A 10^3 lattice of geometry g with a flow in it (20 steps of a body force; the walls of
// shear_planes moving), so that interpolation has something to see.
lbm::FluidSolver flowingBox(lbm::Geometry g) {
  auto c = box(g, 10);
  c.body_force_x = 1e-4;
  if (g == lbm::Geometry::shear_planes) c.wall_velocity = 0.01;
  lbm::FluidSolver f(c);
  for (int s = 0; s < 20; ++s) f.step();
  return f;
}
// n nodes in flowingBox()'s lattice: x unwrapped over several periods, forces in [-1, 1), y and
// z from place(k, draw) where draw() is uniform over the box (walls at -1/2 and 9.5).
struct RandomNodes {
  std::vector<double> x, y, z, fx, fy, fz;
  template <class Place>
  RandomNodes(std::size_t n, unsigned seed, Place place) : x(n), y(n), z(n), fx(n), fy(n), fz(n) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> pos(-0.49, 9.49), unwrapped(-25.0, 35.0), force(-1.0, 1.0);
    const auto draw = [&] { return pos(rng); };
    for (std::size_t k = 0; k < n; ++k) {
      x[k] = unwrapped(rng);
      place(k, draw, y[k], z[k]);
      fx[k] = force(rng);
      fy[k] = force(rng);
      fz[k] = force(rng);
    }
  }
};
}  // namespace

class SpreadingConservation : public ::testing::TestWithParam<int> {};

TEST_P(SpreadingConservation, SpreadingConservesTotalForceAndTorque) {
  lbm::FluidSolver f(box(lbm::Geometry::duct));
  const ImmersedBoundary ib(coupling::deltaKernelFromPoints(GetParam()));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> pos(3.0, 12.0), force(-1.0, 1.0);
  const std::size_t n = 50;
  std::vector<double> x(n), y(n), z(n), fx(n), fy(n), fz(n);
  double F[3] = {0, 0, 0}, T[3] = {0, 0, 0};
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = pos(rng); y[k] = pos(rng); z[k] = pos(rng);
    fx[k] = force(rng); fy[k] = force(rng); fz[k] = force(rng);
    F[0] += fx[k]; F[1] += fy[k]; F[2] += fz[k];
    T[0] += y[k] * fz[k] - z[k] * fy[k];
    T[1] += z[k] * fx[k] - x[k] * fz[k];
    T[2] += x[k] * fy[k] - y[k] * fx[k];
  }
  ib.spreadForces(f, n, x.data(), y.data(), z.data(), fx.data(), fy.data(), fz.data());
  double G[3] = {0, 0, 0}, U[3] = {0, 0, 0};
  for (int k = 0; k < f.nz(); ++k)
    for (int j = 0; j < f.ny(); ++j)
      for (int i = 0; i < f.nx(); ++i) {
        const auto m = f.index(i, j, k);
        const double gx = f.forceX()[m], gy = f.forceY()[m], gz = f.forceZ()[m];
        G[0] += gx; G[1] += gy; G[2] += gz;
        U[0] += j * gz - k * gy;
        U[1] += k * gx - i * gz;
        U[2] += i * gy - j * gx;
      }
  for (int d = 0; d < 3; ++d) {
    EXPECT_NEAR(G[d], F[d], 1e-12);
    EXPECT_NEAR(U[d], T[d], 1e-11);
  }
}

INSTANTIATE_TEST_SUITE_P(TwoThreeFourPoint, SpreadingConservation, ::testing::Values(2, 3, 4));

TEST(ImmersedBoundary, SpreadingWrapsAcrossThePeriodicBoundary) {
  lbm::FluidSolver f(box(lbm::Geometry::duct));
  const ImmersedBoundary ib(DeltaKernel::four_point);
  // A node at unwrapped x = -0.3 (= 15.7 wrapped) and one 3 box lengths further: same spread.
  const double x[2] = {-0.3, -0.3 + 3 * 16}, y[2] = {7.2, 7.2}, z[2] = {8.1, 8.1};
  const double fx[2] = {1.0, 0.0}, fy[2] = {0.0, 0.0}, fz[2] = {0.0, 0.0};
  ib.spreadForces(f, 1, x, y, z, fx, fy, fz);
  double total = 0.0, at_end = 0.0;
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 16; ++i) {
        total += f.forceX()[f.index(i, j, k)];
        if (i >= 14) at_end += f.forceX()[f.index(i, j, k)];
      }
  EXPECT_NEAR(total, 1.0, 1e-14);
  // x = 14, 15 are at distances 1.7 and 0.7 from the node; x = 0, 1 (wrapped) take the rest.
  EXPECT_NEAR(at_end, coupling::deltaWeight(DeltaKernel::four_point, 1.7) +
                          coupling::deltaWeight(DeltaKernel::four_point, 0.7), 1e-14);
  std::vector<double> first(f.forceX(), f.forceX() + f.fieldSize());
  f.clearForce();
  ib.spreadForces(f, 1, x + 1, y + 1, z + 1, fx, fy, fz);
  for (std::size_t m = 0; m < f.fieldSize(); ++m) ASSERT_NEAR(f.forceX()[m], first[m], 1e-12);
}

TEST(ImmersedBoundary, TracerNodesInUniformFlowMoveWithTheFlow) {
  // A uniform force in a periodic box accelerates the fluid uniformly; interpolation is a
  // partition of unity, so a sphere of passive nodes translates rigidly with the fluid.
  auto c = box(lbm::Geometry::periodic);
  c.body_force_x = 1e-5;
  lbm::FluidSolver f(c);
  const ImmersedBoundary ib(DeltaKernel::four_point);
  const std::size_t n = 200;
  std::vector<double> x(n), y(n), z(n), ux(n), uy(n), uz(n), x0(n), y0(n), z0(n);
  for (std::size_t k = 0; k < n; ++k) {  // Fibonacci sphere, radius 4, centre (8.3, 7.9, 8.6)
    const double t = std::acos(1.0 - 2.0 * (k + 0.5) / n), p = 2.399963 * k;
    x[k] = x0[k] = 8.3 + 4 * std::sin(t) * std::cos(p);
    y[k] = y0[k] = 7.9 + 4 * std::sin(t) * std::sin(p);
    z[k] = z0[k] = 8.6 + 4 * std::cos(t);
  }
  double travelled = 0.0;
  for (int s = 0; s < 400; ++s) {
    f.step();
    ib.interpolateVelocity(f, n, x.data(), y.data(), z.data(), ux.data(), uy.data(), uz.data());
    for (std::size_t k = 0; k < n; ++k) {
      x[k] += ux[k]; y[k] += uy[k]; z[k] += uz[k];
    }
    travelled += f.meanVelocityX();
  }
  EXPECT_GT(travelled, 0.5);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_NEAR(x[k] - x0[k], travelled, 1e-12 * travelled);
    EXPECT_NEAR(y[k], y0[k], 1e-13);
    EXPECT_NEAR(z[k], z0[k], 1e-13);
  }
}

TEST(ImmersedBoundary, InterpolationNextToAMovingWallSeesTheWallVelocity) {
  auto c = box(lbm::Geometry::shear_planes);
  c.wall_velocity = 0.01;
  lbm::FluidSolver f(c);  // fluid at rest, walls moving
  f.step();
  const ImmersedBoundary ib(DeltaKernel::four_point);
  const double x = 5.0, y = 5.0, ztop = 15.2, zbot = -0.2;
  double ux, uy, uz;
  ib.interpolateVelocity(f, 1, &x, &y, &ztop, &ux, &uy, &uz);
  EXPECT_GT(ux, 0.3 * c.wall_velocity);
  EXPECT_LT(ux, c.wall_velocity);
  ib.interpolateVelocity(f, 1, &x, &y, &zbot, &ux, &uy, &uz);
  EXPECT_LT(ux, -0.3 * c.wall_velocity);
}

TEST(ImmersedBoundary, InterpolationOnAStationaryWallIsZeroAndGrowsIntoTheFluid) {
  auto c = box(lbm::Geometry::duct);
  c.body_force_x = 1e-5;
  lbm::FluidSolver f(c);
  for (int s = 0; s < 200; ++s) f.step();  // a developing duct flow: non-zero velocity next to the walls
  const ImmersedBoundary ib(DeltaKernel::four_point);
  const double x = 5.3, ymid = 7.5;
  double ux, uy, uz;
  for (const double y_wall : {-0.5, 15.5}) {
    for (const double z : {3.2, 7.5, -0.5}) {
      ib.interpolateVelocity(f, 1, &x, &y_wall, &z, &ux, &uy, &uz);
      EXPECT_NEAR(ux, 0.0, 1e-15) << "y " << y_wall << " z " << z;
      EXPECT_NEAR(uy, 0.0, 1e-15);
    }
  }
  double near_x, far_x;
  const double ynear = 0.0, z = ymid;
  ib.interpolateVelocity(f, 1, &x, &ynear, &z, &near_x, &uy, &uz);
  ib.interpolateVelocity(f, 1, &x, &ymid, &z, &far_x, &uy, &uz);
  EXPECT_GT(near_x, 0.0);
  EXPECT_LT(near_x, 0.5 * far_x);
}

TEST(ImmersedBoundary, NodesFarBeyondTheWallsOrNotFiniteStayOnTheLatticeAndLeaveTheOthersUnchanged) {
  // A diverged membrane: without the clamp these indexed far outside the fields (a crash of
  // parachute_sim_bench at 32 across, 2026-12-17).
  auto c = box(lbm::Geometry::duct);
  c.body_force_x = 1e-5;
  lbm::FluidSolver f(c);
  for (int s = 0; s < 50; ++s) f.step();
  const ImmersedBoundary ib(DeltaKernel::four_point);
  const double nan = std::nan("");
  const std::vector<double> x = {5.3, 5.3, 5.3, nan, 1e300, 7.0};
  const std::vector<double> y = {7.5, -40.0, 60.0, 7.5, 7.5, 1e12};
  const std::vector<double> z = {7.5, 7.5, -100.0, nan, 7.5, 7.5};
  const std::vector<double> fx(x.size(), 1e-4), fy(x.size(), 0.0), fz(x.size(), 0.0);
  std::vector<double> ux(x.size()), uy(x.size()), uz(x.size());
  ib.interpolateVelocity(f, x.size(), x.data(), y.data(), z.data(), ux.data(), uy.data(), uz.data());
  for (std::size_t k = 0; k < x.size(); ++k) EXPECT_TRUE(std::isfinite(ux[k])) << k;
  // Every point of every stencil indexes the fields.
  coupling::KernelStencils st;
  ib.computeStencils(f, x.size(), x.data(), y.data(), z.data(), st);
  for (std::size_t k = 0; k < x.size(); ++k)
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        for (int cc = 0; cc < 4; ++cc) {
          const std::int64_t i = std::int64_t(st.nodes[k].ox[a]) + st.nodes[k].oy[b] + st.nodes[k].oz[cc];
          ASSERT_GE(i, 0) << "node " << k;
          ASSERT_LT(i, std::int64_t(f.fieldSize())) << "node " << k;
        }
  double alone_x, alone_y, alone_z;
  ib.interpolateVelocity(f, 1, x.data(), y.data(), z.data(), &alone_x, &alone_y, &alone_z);
  EXPECT_EQ(ux[0], alone_x);
  ib.spreadForces(f, x.size(), x.data(), y.data(), z.data(), fx.data(), fy.data(), fz.data());
  double total = 0.0;
  for (std::size_t i = 0; i < f.fieldSize(); ++i) total += f.forceX()[i];
  EXPECT_TRUE(std::isfinite(total));
}

TEST(ImmersedBoundary, SpreadingNextToAWallIsTheAdjointOfInterpolation) {
  // sum_k F_k . u(X_k) must equal sum_m f_m . u_m for any velocity field: the power the nodes
  // put into the fluid is what the fluid sees, also when kernels overlap the walls.
  auto c = box(lbm::Geometry::duct, 8);
  c.body_force_x = 1e-4;
  c.tau = 0.8;
  lbm::FluidSolver f(c);
  for (int s = 0; s < 50; ++s) f.step();
  const ImmersedBoundary ib(DeltaKernel::four_point);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pos(-0.49, 7.49), force(-1.0, 1.0);
  const int n = 40;
  std::vector<double> x(n), y(n), z(n), fx(n), fy(n), fz(n), ux(n), uy(n), uz(n);
  for (int k = 0; k < n; ++k) {
    x[k] = pos(rng);
    y[k] = k % 2 ? pos(rng) : (k % 4 ? 0.1 : 6.8);  // half of them within a spacing of a wall
    z[k] = pos(rng);
    fx[k] = force(rng);
    fy[k] = force(rng);
    fz[k] = force(rng);
  }
  ib.interpolateVelocity(f, n, x.data(), y.data(), z.data(), ux.data(), uy.data(), uz.data());
  double node_power = 0.0;
  for (int k = 0; k < n; ++k) node_power += fx[k] * ux[k] + fy[k] * uy[k] + fz[k] * uz[k];
  f.clearForce();
  ib.spreadForces(f, n, x.data(), y.data(), z.data(), fx.data(), fy.data(), fz.data());
  double field_power = 0.0;
  for (std::size_t m = 0; m < f.fieldSize(); ++m)
    field_power += f.forceX()[m] * f.velocityXField()[m] + f.forceY()[m] * f.velocityYField()[m] +
                   f.forceZ()[m] * f.velocityZField()[m];
  EXPECT_NEAR(node_power, field_power, 1e-12 * std::abs(node_power) + 1e-18);
}

TEST(ImmersedBoundary, PrecomputedStencilsGiveBitIdenticalSpreadingAndInterpolation) {
  // CoupledSolver computes the kernel once per step and reuses it for both transfers; that must
  // be the same arithmetic as the overloads that take positions, for every kernel and geometry,
  // next to walls and across the periodic boundary.
  for (const auto g : {lbm::Geometry::duct, lbm::Geometry::shear_planes, lbm::Geometry::periodic}) {
    for (const int points : {2, 3, 4}) {
      lbm::FluidSolver a = flowingBox(g), b = flowingBox(g);
      const ImmersedBoundary ib(coupling::deltaKernelFromPoints(points));
      const std::size_t n = 60;
      auto [x, y, z, fx, fy, fz] = RandomNodes(n, 11, [](std::size_t k, auto draw, double& yk, double& zk) {
        yk = k % 3 == 0 ? (k % 2 ? 0.05 : 8.9) : draw();  // next to the walls, and beyond them
        zk = k % 3 == 1 ? (k % 2 ? -0.4 : 9.3) : draw();
      });
      coupling::KernelStencils stencils;
      ib.computeStencils(a, n, x.data(), y.data(), z.data(), stencils);
      ASSERT_EQ(stencils.nodes.size(), n);
      std::vector<double> u1(3 * n), u2(3 * n);
      ib.interpolateVelocity(a, n, x.data(), y.data(), z.data(), u1.data(), u1.data() + n, u1.data() + 2 * n);
      ib.interpolateVelocity(b, stencils, u2.data(), u2.data() + n, u2.data() + 2 * n);
      for (std::size_t k = 0; k < 3 * n; ++k) ASSERT_EQ(u1[k], u2[k]) << "points " << points << " entry " << k;
      a.clearForce();
      b.clearForce();
      ib.spreadForces(a, n, x.data(), y.data(), z.data(), fx.data(), fy.data(), fz.data());
      ib.spreadForces(b, stencils, fx.data(), fy.data(), fz.data());
      for (std::size_t m = 0; m < a.fieldSize(); ++m) {
        ASSERT_EQ(a.forceX()[m], b.forceX()[m]) << "points " << points << " field index " << m;
        ASSERT_EQ(a.forceY()[m], b.forceY()[m]);
        ASSERT_EQ(a.forceZ()[m], b.forceZ()[m]);
      }
    }
  }
}

TEST(ImmersedBoundary, TransfersOnSeveralThreadsGiveTheBitsOfOneThread) {
  // The coupled step's transfers run on the membrane's threads: spreading splits the lattice
  // into slabs of z planes, one per thread. Many nodes share lattice entries here, straddle the
  // slab boundaries and reach beyond the walls, so a term added out of order, twice or not at
  // all changes some bits.
  for (const auto g : {lbm::Geometry::duct, lbm::Geometry::shear_planes, lbm::Geometry::periodic}) {
    lbm::FluidSolver fluid = flowingBox(g), serial_fluid = flowingBox(g);
    const std::size_t n = 400;
    auto [x, y, z, fx, fy, fz] = RandomNodes(n, 5, [](std::size_t k, auto draw, double& yk, double& zk) {
      yk = draw();
      zk = k % 5 == 0 ? 4.5 + 0.01 * static_cast<double>(k % 7) : draw();  // on the 2-slab boundary
    });
    const ImmersedBoundary serial(DeltaKernel::four_point);
    coupling::KernelStencils s1;
    serial.computeStencils(serial_fluid, n, x.data(), y.data(), z.data(), s1);
    std::vector<double> u1(3 * n);
    serial.interpolateVelocity(serial_fluid, s1, u1.data(), u1.data() + n, u1.data() + 2 * n);
    serial_fluid.clearForce();
    serial.spreadForces(serial_fluid, s1, fx.data(), fy.data(), fz.data());
    for (const int threads : {2, 3, 5}) {
      ImmersedBoundary ib(DeltaKernel::four_point);
      ib.setThreads(threads);
      coupling::KernelStencils s2;
      ib.computeStencils(fluid, n, x.data(), y.data(), z.data(), s2);
      std::vector<double> u2(3 * n);
      ib.interpolateVelocity(fluid, s2, u2.data(), u2.data() + n, u2.data() + 2 * n);
      for (std::size_t k = 0; k < 3 * n; ++k) ASSERT_EQ(u1[k], u2[k]) << threads << " threads, entry " << k;
      fluid.clearForce();
      ib.spreadForces(fluid, s2, fx.data(), fy.data(), fz.data());
      for (std::size_t m = 0; m < fluid.fieldSize(); ++m) {
        ASSERT_EQ(serial_fluid.forceX()[m], fluid.forceX()[m]) << threads << " threads, field index " << m;
        ASSERT_EQ(serial_fluid.forceY()[m], fluid.forceY()[m]) << threads << " threads, field index " << m;
        ASSERT_EQ(serial_fluid.forceZ()[m], fluid.forceZ()[m]) << threads << " threads, field index " << m;
      }
    }
  }
  ImmersedBoundary ib(DeltaKernel::four_point);
  EXPECT_THROW(ib.setThreads(0), std::invalid_argument);
}
