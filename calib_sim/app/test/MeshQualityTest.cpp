// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/membrane/MeshFactory.hpp>
#include <parachute/simapp/MeshQuality.hpp>

#include <gtest/gtest.h>

namespace parachute::simapp {
namespace {

TEST(MeshQuality, SmoothSphereHasNoSharpEdges) {
  const auto m = membrane::makeIcosphere(8, 5.0);
  FoldDetector d(m.triangles);
  const MeshQuality q = d.check(m.x.data(), m.y.data(), m.z.data());
  EXPECT_EQ(q.sharp_edges, 0);
  EXPECT_EQ(q.inverted_triangles, 0);
  EXPECT_LT(q.max_dihedral_deg, 20.0);
}

TEST(MeshQuality, FlattenedSphereHasACreaseButNoInvertedTriangle) {
  // Squash to a near-flat double disc: the rim becomes a sharp fold line.
  auto m = membrane::makeIcosphere(8, 5.0);
  for (double& z : m.z) z *= 0.002;
  FoldDetector d(m.triangles);
  const MeshQuality q = d.check(m.x.data(), m.y.data(), m.z.data());
  EXPECT_GT(q.sharp_edges, 0);
  EXPECT_GT(q.max_dihedral_deg, 135.0);
  EXPECT_EQ(q.inverted_triangles, 0);
}

TEST(MeshQuality, NodeMovedAcrossItsRingInvertsTriangles) {
  auto m = membrane::makeIcosphere(8, 5.0);
  // Reflect node 0 across the edge opposite it in its first triangle: that triangle (and its
  // fan) turns over.
  const auto& t = m.triangles.front();
  int at = 0;
  while (t[static_cast<std::size_t>(at)] != 0) ++at;
  const int a = t[static_cast<std::size_t>((at + 1) % 3)], b = t[static_cast<std::size_t>((at + 2) % 3)];
  ASSERT_EQ(t[static_cast<std::size_t>(at)], 0);
  m.x[0] = m.x[a] + m.x[b] - m.x[0];
  m.y[0] = m.y[a] + m.y[b] - m.y[0];
  m.z[0] = m.z[a] + m.z[b] - m.z[0];
  FoldDetector d(m.triangles);
  const MeshQuality q = d.check(m.x.data(), m.y.data(), m.z.data());
  EXPECT_GT(q.inverted_triangles, 0) << "sharp edges " << q.sharp_edges << ", max angle " << q.max_dihedral_deg;
}

TEST(WallCrossing, NamesTheNodeFurthestBeyondAWallAndCountsThemAll) {
  // A 16 x 16 cross-section: walls at -0.5 and 15.5 in y and z.
  std::vector<double> x = {1.0, 2.0, 3.0, 4.0}, y = {8.0, 8.0, 15.6, 8.0}, z = {8.0, -0.75, 8.0, 15.0};
  EXPECT_EQ(describeWallCrossing(x, y, z, true, 16, 16),
            "2 membrane node(s) crossed a wall; node 1 furthest, 0.25 lattice units beyond it at (x, y, z) = "
            "(2.00, 8.00, -0.75)");
  // Without walls in y (the capsule's shear channel) only the z crossing counts.
  EXPECT_EQ(describeWallCrossing(x, y, z, false, 16, 16),
            "1 membrane node(s) crossed a wall; node 1 furthest, 0.25 lattice units beyond it at (x, y, z) = "
            "(2.00, 8.00, -0.75)");
  z[1] = 0.0;
  EXPECT_EQ(describeWallCrossing(x, y, z, false, 16, 16), "");  // inside, 0.5 from the wall
}

}  // namespace
}  // namespace parachute::simapp
