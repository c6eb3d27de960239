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

#include <nlohmann/json_fwd.hpp>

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

/// How close the membrane comes to itself: the smallest distance between two nodes more than
/// `exclusion_rings` edges apart on the mesh (neighbours along the surface do not count), and
/// the pair. The simulator has no membrane-membrane contact force; where the parachute's rear rim
/// folds back onto itself at high Ca the two sheets can come closer than the IB kernel's reach,
/// move with nearly the same interpolated velocity, and the fold is then not resolved
/// (simulator-log.md, session 14). Only pairs closer than `search_radius` are looked for (a
/// spatial hash of cells of that size, so the cost is linear in the node count); `found` is
/// false when there is none. Units are the caller's (lattice units in the runner).
///
/// Thread safety: one object per mesh; measure() reuses its scratch (no allocation).
struct SelfGap {
  bool found = false;  ///< a mesh-distant pair closer than the search radius exists
  double distance = 0.0;  ///< the closest such pair's distance (meaningful when found)
  int node_a = -1, node_b = -1;
  double search_radius = 0.0;  ///< how far measure() looked
  /// The distance, or the search radius when no pair was closer: what the records hold.
  double cappedDistance() const noexcept { return found ? distance : search_radius; }
};

class SelfApproach {
 public:
  SelfApproach(const std::vector<std::array<int, 3>>& triangles, std::size_t node_count, double search_radius,
               int exclusion_rings = 3);
  SelfGap measure(const double* x, const double* y, const double* z);
  double searchRadius() const noexcept { return radius_; }

 private:
  bool excluded(int a, int b) const noexcept;
  double radius_;
  std::vector<int> near_start_, near_;  ///< CSR: the nodes within the exclusion rings, sorted
  std::vector<int> bucket_start_, bucket_nodes_, bucket_of_;
};

/// The search radius of the runner's SelfApproach, in lattice units: the 4-point kernel's reach
/// (two lattice spacings either side), so any pair it reports shares fluid nodes.
inline constexpr double kSelfGapSearchLu = 4.0;

/// summary.json's "self_gap" of a gap measured in lattice units: {"lattice_units":
/// gap.cappedDistance() ("capped": true where no pair is closer than the search radius), "um",
/// "nodes": [a, b] or null, "searched_to_lattice_units"}.
nlohmann::json selfGapRecord(const SelfGap& gap, double dx_um);

/// The duct's walls lie half-way between the last fluid node and the first solid one: at -0.5
/// and n - 0.5 in lattice units, in z always and in y when `walls_y`. Empty when every node is
/// strictly inside; else how many nodes are on or beyond a wall, and the one furthest beyond,
/// with its depth and position ("N membrane node(s) crossed a wall; node I furthest, D lattice
/// units beyond it at (x, y, z) = (X, Y, Z)"). The three spans have one entry per node.
std::string describeWallCrossing(std::span<const double> x, std::span<const double> y, std::span<const double> z,
                                 bool walls_y, double ny, double nz);

}  // namespace parachute::simapp
