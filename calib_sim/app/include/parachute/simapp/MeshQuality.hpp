// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Tells a sharp crease from an inverted triangle. The parachute's rim is a physical fold line
// whose radius is about the bending length sqrt(kb / mu_s) ~ 0.06 R0 (~0.2 um at kappa_b =
// 0.0033), below the mesh spacing at 642 and 2562 nodes, so single edges there turn by more than
// 135 degrees while the surface is still sound: a sharp *line*. Inversion is a sharp *loop*
// around one node or one triangle: a triangle is inverted when all three of its edges turn by
// more than `fold_angle_rad` (a flipped triangle turns against all three neighbours; a crease
// that zigzags through the mesh gives two), and the fan
// of a node is inverted when all but at most one edge of its link (the ring of edges opposite
// the node) are sharp (a node pushed through the surface). Zero-area triangles are inverted.
// Single sharp edges and sharp lines are counted, not fatal.
//
// Thread safety: one object per mesh; check() reuses its scratch (no allocation).

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace parachute::simapp {

struct MeshQuality {
  int sharp_edges = 0;          ///< edges turning by more than the fold angle
  int inverted_triangles = 0;   ///< triangles with 3 such edges, or zero area, or in an inverted fan
  double max_dihedral_deg = 0;  ///< largest angle between neighbouring normals
};

class FoldDetector {
 public:
  FoldDetector(const std::vector<std::array<int, 3>>& triangles, double fold_angle_rad = 0.75 * 3.14159265358979323846);
  MeshQuality check(const double* x, const double* y, const double* z);

 private:
  struct Edge {
    int a, b, t1, t2;
    int c, d;  ///< the node opposite the edge in t1 and in t2
  };
  std::vector<std::array<int, 3>> tri_;
  std::vector<Edge> edges_;
  std::vector<int> sharp_count_;
  std::vector<int> valence_;
  std::vector<int> link_sharp_;
  double cos_fold_;
};

/// The duct's walls lie half-way between the last fluid node and the first solid one: at -0.5
/// and n - 0.5 in lattice units, in z always and in y when `walls_y`. Empty when every node is
/// strictly inside; else how many nodes are on or beyond a wall, and the one furthest beyond,
/// with its depth and position ("N membrane node(s) crossed a wall; node I furthest, D lattice
/// units beyond it at (x, y, z) = (X, Y, Z)"). The three spans have one entry per node.
std::string describeWallCrossing(std::span<const double> x, std::span<const double> y, std::span<const double> z,
                                 bool walls_y, double ny, double nz);

}  // namespace parachute::simapp
