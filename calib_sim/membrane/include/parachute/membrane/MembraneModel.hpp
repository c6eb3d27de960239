// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Mechanics of a red blood cell membrane: nodal forces and energies of a triangulated surface.
//
// Energy E = E_elastic + E_bending + E_volume + E_area (docs/design/membrane.md):
// - elastic: constant-strain linear triangles (Krüger, Varnik & Raabe 2011; Charrier et al.
//   1989). Per triangle, the in-plane Cauchy–Green tensor G = Fᵀ F of the deformation from its
//   reference shape gives I1 = λ1² + λ2² - 2 and I2 = λ1² λ2² - 1, and
//     Skalak:       W = Gs/4 (I1² + 2 I1 - 2 I2 + C I2²),   C = area_dilation_ratio
//     neo-Hookean:  W = Gs/2 (I1 - 1 + 1/(I2 + 1))
//   per unit reference area (Gs = shear_modulus). The reference mesh is stress-free.
// - bending: Helfrich E_b = kb/2 ∫ (2H - c0)² dA, kb = bending_modulus (energy units),
//   c0 = spontaneous_curvature (1/length, sign: positive for a sphere's curvature with outward
//   normals), discretised after Jülicher (1996), one of the schemes compared by Guckenberger & Gekle
//   (2017):
//   vertex mean curvature H_i = M_i / A_i, M_i = ¼ Σ_edges(i) l_e θ_e (θ_e signed dihedral
//   angle, > 0 where convex), A_i = ⅓ of the adjacent triangle areas; forces are the exact
//   gradient of that discrete energy. A sphere gives E_b ≈ 8π kb for c0 = 0.
//   Selectable instead (BendingScheme::dihedral): the dihedral-angle energy of Kantor & Nelson
//   (1987), E_b = kd Σ_edges (1 - cos θ_e), kd = 2√3 kb (an even triangulation of a sphere
//   turns the normal by l/(√3 R) per edge, so this gives the sphere energy 8π kb; c0 = 0 only). Jülicher's energy depends on the edge
//   angles only through their sums around a vertex, so a zig-zag of alternating edge angles
//   costs it little; the dihedral energy penalises every edge angle (Guckenberger & Gekle 2017
//   discuss both). BendingScheme::dihedral_tan: E_b = 2 kd Σ_edges tan²(θ_e / 2), the same
//   small-angle limit (kd θ²/2 per edge) but growing without bound as an edge folds flat, as
//   a crease costs a continuum membrane kb·length/radius without bound; beyond |θ| = 120° it
//   continues as its second-order Taylor polynomial so that its stiffness stays within what
//   the explicit coupling can step.
//   Dimensionless bending modulus used in this project: κb = kb / (R0² Gs) with R0 the cell's
//   Evans–Fung radius (3.91 µm); κb = 0.0033 ⇔ kb ≈ 2.8e-19 J at Gs = 5.5 µN/m.
// - volume:  E_V = kV/2 (V - V0)² / V0,  kV = volume_modulus  (energy / length³)
// - area:    E_A = kA/2 (A - A0)² / A0,  kA = global_area_modulus (energy / length²)
// V0, A0: volume and area of the reference mesh.
//
// Units: any consistent set (the coupling passes lattice units; the tweezers driver µm, pN).
// Thread safety: const member functions may run concurrently; computeForces uses scratch
// arrays owned by the object, so one call at a time per object. computeForces is parallelised
// with OpenMP if built with it and enabled by setThreads(); it never allocates or
// throws.

#include <parachute/membrane/TriangleMesh.hpp>

#include <array>
#include <cstddef>
#include <vector>

namespace parachute::membrane {

enum class ElasticLaw { skalak, neo_hookean };
/// Discretisation of the Helfrich bending energy (file comment).
enum class BendingScheme { julicher, dihedral, dihedral_tan };

/// The project's dimensionless bending modulus κb = kb / (R0² Gs) (R0: Evans–Fung radius of the
/// cell), and its default. PHYSICS.md's "kb/(H·µs)" is not dimensionless; with H² in place of
/// R0² the same κb would mean a (H/R0)² ≈ 3.2 times stiffer membrane in the 7 µm channel.
inline constexpr double kDefaultReducedBendingModulus = 0.0033;
/// kb (energy) from κb, R0 (length) and Gs (energy/length²), in any consistent units.
constexpr double bendingModulusFromReduced(double kappa_b, double radius_r0, double shear_modulus) noexcept {
  return kappa_b * radius_r0 * radius_r0 * shear_modulus;
}
/// κb from kb, R0 and Gs.
constexpr double reducedBendingModulus(double bending_modulus, double radius_r0, double shear_modulus) noexcept {
  return bending_modulus / (radius_r0 * radius_r0 * shear_modulus);
}

/// Material parameters. All moduli >= 0; shear_modulus > 0.
struct MembraneParameters {
  ElasticLaw law = ElasticLaw::skalak;
  double shear_modulus = 1.0;          ///< Gs (energy / length²)
  double area_dilation_ratio = 100.0;  ///< C = µd/µs (Skalak only; >= 0)
  double bending_modulus = 0.0;        ///< kb (energy)
  BendingScheme bending_scheme = BendingScheme::julicher;
  double spontaneous_curvature = 0.0;  ///< c0 (1 / length)
  double volume_modulus = 0.0;         ///< kV (energy / length³); needs a closed mesh
  double global_area_modulus = 0.0;    ///< kA (energy / length²)
};

/// Outcome of a health check of a current configuration (data, not an exception).
struct MembraneHealth {
  bool finite = true;           ///< all coordinates finite
  int inverted_triangles = 0;   ///< folded triangles: normal turned by more than 135° against
                                ///< a neighbour's, or zero area
  double volume_drift = 0.0;    ///< (V - V0) / V0  (0 for an open mesh)
  double area_drift = 0.0;      ///< (A - A0) / A0
  bool ok(double max_relative_drift) const noexcept;
};

/// Energies of a configuration, by contribution.
struct MembraneEnergies {
  double elastic = 0.0;
  double bending = 0.0;
  double volume = 0.0;
  double area = 0.0;
  double total() const noexcept { return elastic + bending + volume + area; }
};

class MembraneModel {
public:
  /// Precomputes per-triangle reference shape functions and areas, the edge list with the two
  /// opposite nodes of every interior edge, node->element gather tables and scratch arrays.
  /// Throws std::invalid_argument on an empty mesh, out-of-range or repeated indices, a node in no
  /// triangle, a degenerate reference triangle, a non-manifold edge (more than two triangles), an
  /// edge used twice in the same direction (inconsistent orientation), negative moduli, Gs <= 0,
  /// volume_modulus > 0 on an open mesh, or the dihedral scheme with c0 != 0.
  MembraneModel(const TriangleMesh& reference, MembraneParameters p);

  /// Overwrites fx, fy, fz (nodeCount() entries each) with the nodal forces (not densities)
  /// -dE/dx at the positions x, y, z (nodeCount() entries each; arrays must not alias the
  /// outputs). Includes every contribution whose modulus is non-zero. Never allocates.
  void computeForces(const double* x, const double* y, const double* z, double* fx, double* fy,
                     double* fz);

  /// Enclosed volume (signed; positive for outward triangles) and total area.
  double volume(const double* x, const double* y, const double* z) const noexcept;
  double area(const double* x, const double* y, const double* z) const noexcept;

  /// In-plane strain energy only.
  double elasticEnergy(const double* x, const double* y, const double* z) const noexcept;
  /// Helfrich bending energy only (0 when bending_modulus is 0).
  double bendingEnergy(const double* x, const double* y, const double* z) const noexcept;
  /// All contributions.
  MembraneEnergies energies(const double* x, const double* y, const double* z) const noexcept;

  /// NaN/inf, folded triangles, volume and area drift relative to the reference.
  /// Allocates (one byte per triangle): call it every few hundred steps, not every step.
  MembraneHealth check(const double* x, const double* y, const double* z) const;

  /// Per-node discrete mean curvature H_i = M_i / A_i (Jülicher), for diagnostics and tests;
  /// writes nodeCount() values. Boundary edges of an open mesh contribute nothing.
  void meanCurvature(const double* x, const double* y, const double* z, double* h) const;

  /// Threads computeForces may use (OpenMP builds; default 1 = the calling thread only).
  /// Worth it above ~10^4 nodes on an otherwise idle machine; with fewer nodes, or when the
  /// caller already keeps every core busy (the fluid solver), the serial path is faster.
  /// Throws std::invalid_argument if threads < 1.
  void setThreads(int threads);
  int threads() const noexcept { return threads_; }

  std::size_t nodeCount() const noexcept { return node_count_; }
  std::size_t triangleCount() const noexcept { return tri_.size(); }
  std::size_t edgeCount() const noexcept { return edge_.size(); }
  bool closed() const noexcept { return closed_; }
  const MembraneParameters& parameters() const noexcept { return params_; }
  const TriangleMesh& reference() const noexcept { return reference_; }
  double referenceVolume() const noexcept { return volume0_; }
  double referenceArea() const noexcept { return area0_; }

private:
  struct Edge {
    int a, b;  ///< edge nodes, a -> b in the orientation of the first triangle
    int c, d;  ///< opposite node in the triangle (a, b, c) and in (b, a, d); d < 0 at a boundary
    int t1, t2;  ///< the triangles (a, b, c) and (b, a, d); t2 < 0 at a boundary
  };
  // Inverse of the reference triangle's edge matrix in its local frame (upper triangular).
  struct RefShape {
    double i11, i12, i22;  ///< Dref⁻¹ = [[i11, i12], [0, i22]]
    double area0;
  };
  // CSR gather table: for node n, entries [offset[n], offset[n+1]) of `slot` index the scratch
  // slot (element * stride + local node) whose force belongs to n.
  struct Gather {
    std::vector<int> offset;
    std::vector<int> slot;
  };

  // Single-thread path: scatters straight into the outputs (cache-friendlier than the gather).
  void computeForcesSerial(const double* x, const double* y, const double* z, double* fx, double* fy,
                           double* fz) noexcept;
  double elasticTriangle(int t, const double* x, const double* y, const double* z,
                         double* g /*9 or nullptr*/) const noexcept;

  MembraneParameters params_;
  TriangleMesh reference_;
  int threads_ = 1;
  std::size_t node_count_ = 0;
  bool closed_ = false;
  double volume0_ = 0.0;
  double area0_ = 0.0;

  std::vector<std::array<int, 3>> tri_;
  std::vector<RefShape> ref_;
  std::vector<Edge> edge_;
  std::vector<std::array<int, 3>> tri_edges_;  ///< the three edges of each triangle

  Gather tri_gather_;   ///< slots into tri_force_ (stride 3)
  Gather edge_gather_;  ///< slots into edge_force_ (stride 4: a, b, c, d)

  // Scratch, sized in the constructor.
  std::vector<double> tri_force_;   ///< 3 nodes x 3 components per triangle (parallel: elastic only)
  std::vector<double> tri_area_force_;    ///< parallel path: step 5's area term, as tri_force_
  std::vector<double> tri_volume_force_;  ///< parallel path: step 5's volume term, as tri_force_
  std::vector<double> tri_volume6_;       ///< parallel path: a . (b x c) per triangle
  std::vector<double> edge_force_;  ///< 4 nodes x 3 components per edge
  std::vector<double> vertex_m_;    ///< M_i
  std::vector<double> vertex_a_;    ///< A_i
  std::vector<double> vertex_alpha_;  ///< dE_b/dM_i
  std::vector<double> vertex_beta_;   ///< dE_b/dA_i
  std::vector<double> edge_theta_;  ///< parallel path, Jülicher: ¼ l θ per edge
  std::vector<double> tri_area_;
  std::vector<double> tri_normal_;  ///< cross(b - a, c - a) and its length per triangle
};

}  // namespace parachute::membrane
