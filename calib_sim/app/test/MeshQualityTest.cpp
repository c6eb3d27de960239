// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/membrane/MeshFactory.hpp>
#include <parachute/simapp/MeshQuality.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <nlohmann/json.hpp>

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

// The closest approach of mesh-distant nodes by brute force, for comparison.
SelfGap bruteForceSelfGap(const membrane::TriangleMesh& m, int rings) {
  const std::size_t n = m.nodeCount();
  std::vector<std::vector<int>> adjacent(n);
  for (const auto& t : m.triangles) {
    for (int k = 0; k < 3; ++k) {
      adjacent[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])].push_back(t[static_cast<std::size_t>((k + 1) % 3)]);
    }
  }
  SelfGap best;
  best.distance = 1e300;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<int> ring(n, -1);
    ring[i] = 0;
    std::vector<int> front{static_cast<int>(i)};
    for (int r = 1; r <= rings; ++r) {
      std::vector<int> next;
      for (int v : front) {
        for (int w : adjacent[static_cast<std::size_t>(v)]) {
          if (ring[static_cast<std::size_t>(w)] < 0) {
            ring[static_cast<std::size_t>(w)] = r;
            next.push_back(w);
          }
        }
      }
      front = next;
    }
    for (std::size_t j = i + 1; j < n; ++j) {
      if (ring[j] >= 0) continue;
      const double d = std::hypot(m.x[j] - m.x[i], m.y[j] - m.y[i], m.z[j] - m.z[i]);
      if (d < best.distance) best = {true, d, static_cast<int>(i), static_cast<int>(j)};
    }
  }
  return best;
}

TEST(SelfApproach, SquashedSphereFindsTheTwoFacesAsCloseAsBruteForce) {
  // A sphere of radius 5 squashed to half-thickness 0.3 at the pole: its two faces come within
  // 0.6 of each other, while neighbours along the surface are more than three edges away.
  auto m = membrane::makeIcosphere(8, 5.0);
  for (double& z : m.z) z *= 0.06;
  const SelfGap expected = bruteForceSelfGap(m, 3);
  ASSERT_TRUE(expected.found);
  ASSERT_LT(expected.distance, 1.0);
  SelfApproach approach(m.triangles, m.nodeCount(), 2.0);
  const SelfGap gap = approach.measure(m.x.data(), m.y.data(), m.z.data());
  ASSERT_TRUE(gap.found);
  EXPECT_DOUBLE_EQ(gap.distance, expected.distance);
  // Moving it far off the origin, into negative and large coordinates, changes nothing.
  for (double& x : m.x) x -= 1234.5;
  for (double& y : m.y) y += 987.25;
  EXPECT_NEAR(approach.measure(m.x.data(), m.y.data(), m.z.data()).distance, expected.distance, 1e-9);
}

TEST(SelfApproach, ARoundSphereHasNoMeshDistantPairWithinTheRadiusAndNeighboursDoNotCount) {
  const auto m = membrane::makeIcosphere(8, 5.0);  // edges ~0.6: neighbours are closer than 1
  SelfApproach approach(m.triangles, m.nodeCount(), 1.0);
  EXPECT_FALSE(approach.measure(m.x.data(), m.y.data(), m.z.data()).found);
  // With a radius of the sphere's diameter every node has mesh-distant partners; the closest
  // such pair is that of brute force.
  SelfApproach wide(m.triangles, m.nodeCount(), 10.5);
  const SelfGap gap = wide.measure(m.x.data(), m.y.data(), m.z.data());
  ASSERT_TRUE(gap.found);
  EXPECT_DOUBLE_EQ(gap.distance, bruteForceSelfGap(m, 3).distance);
  EXPECT_GT(gap.distance, 1.0);
}

TEST(SelfApproach, TheRecordSaysWhenTheGapIsOnlyTheSearchRadius) {
  const nlohmann::json none = selfGapRecord(SelfGap{false, 0.0, -1, -1, 4.0}, 0.25);
  EXPECT_TRUE(none.at("capped").get<bool>());
  EXPECT_DOUBLE_EQ(none.at("lattice_units").get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(none.at("um").get<double>(), 1.0);
  EXPECT_TRUE(none.at("nodes").is_null());
  const nlohmann::json some = selfGapRecord(SelfGap{true, 0.5, 3, 7, 4.0}, 0.25);
  EXPECT_FALSE(some.at("capped").get<bool>());
  EXPECT_DOUBLE_EQ(some.at("um").get<double>(), 0.125);
  EXPECT_EQ(some.at("nodes"), nlohmann::json::array({3, 7}));
  EXPECT_DOUBLE_EQ(some.at("searched_to_lattice_units").get<double>(), 4.0);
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
