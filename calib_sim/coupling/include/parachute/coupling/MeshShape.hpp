// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Shape measures of a closed, outward-oriented triangle mesh from the second moments of the
// enclosed volume (divergence theorem, exact for the polyhedron). Units are the mesh's.
// Pure functions, thread-safe, no allocation.

#include <parachute/membrane/TriangleMesh.hpp>

#include <array>

namespace parachute::coupling {

struct VolumeMoments {
  double volume = 0.0;
  std::array<double, 3> centroid{};
  /// Covariance S_ij = (1/V) int (x_i - c_i)(x_j - c_j) dV, row-major 3x3.
  std::array<double, 9> covariance{};
};

VolumeMoments volumeMoments(const membrane::TriangleMesh& mesh) noexcept;
/// Volume and centroid of volumeMoments() without the covariance (covariance left zero); the
/// same sums in the same order, so both fields are bit-identical to volumeMoments()'s.
VolumeMoments volumeAndCentroid(const membrane::TriangleMesh& mesh) noexcept;

/// Semi-axes of the ellipsoid with the same volume second moments (a_k = sqrt(5 lambda_k)),
/// in descending order.
std::array<double, 3> equivalentEllipsoidAxes(const VolumeMoments& m) noexcept;

/// Taylor deformation D = (L - B) / (L + B) in the x-z plane (the shear plane of
/// lbm::Geometry::shear_planes), L >= B the semi-axes of the equivalent ellipse of the x-z block
/// of the covariance; `inclination_rad` (optional) receives the angle of L from +x, in
/// (-pi/2, pi/2].
double shearPlaneDeformation(const VolumeMoments& m, double* inclination_rad = nullptr) noexcept;

}  // namespace parachute::coupling
