// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/coupling/MeshShape.hpp>

#include <algorithm>
#include <cmath>

namespace parachute::coupling {

namespace {

template <bool Covariance>
VolumeMoments moments(const membrane::TriangleMesh& mesh) noexcept {
  VolumeMoments m;
  if (mesh.nodeCount() == 0) return m;
  // Tetrahedra from a reference point o on the mesh (keeps unwrapped coordinates accurate).
  const double ox = mesh.x[0], oy = mesh.y[0], oz = mesh.z[0];
  double v = 0.0, s[3] = {0, 0, 0}, ss[9] = {0};
  for (const auto& t : mesh.triangles) {
    const double p[3][3] = {{mesh.x[t[0]] - ox, mesh.y[t[0]] - oy, mesh.z[t[0]] - oz},
                            {mesh.x[t[1]] - ox, mesh.y[t[1]] - oy, mesh.z[t[1]] - oz},
                            {mesh.x[t[2]] - ox, mesh.y[t[2]] - oy, mesh.z[t[2]] - oz}};
    const double vt = (p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) -
                       p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
                       p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0])) / 6.0;
    v += vt;
    double sum[3];
    for (int i = 0; i < 3; ++i) {
      sum[i] = p[0][i] + p[1][i] + p[2][i];  // the fourth vertex is the origin
      s[i] += vt * sum[i] / 4.0;
    }
    if constexpr (Covariance) {
      // int_T x_i x_j dV = V/20 (sum_k p_ki p_kj + sum_k p_ki sum_k p_kj).
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          double pp = 0.0;
          for (int k = 0; k < 3; ++k) pp += p[k][i] * p[k][j];
          ss[3 * i + j] += vt / 20.0 * (pp + sum[i] * sum[j]);
        }
    }
  }
  m.volume = v;
  if (v == 0.0) return m;
  const double c[3] = {s[0] / v, s[1] / v, s[2] / v};
  m.centroid = {c[0] + ox, c[1] + oy, c[2] + oz};
  if constexpr (Covariance)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m.covariance[3 * i + j] = ss[3 * i + j] / v - c[i] * c[j];
  return m;
}

}  // namespace

VolumeMoments volumeMoments(const membrane::TriangleMesh& mesh) noexcept { return moments<true>(mesh); }
VolumeMoments volumeAndCentroid(const membrane::TriangleMesh& mesh) noexcept { return moments<false>(mesh); }

std::array<double, 3> equivalentEllipsoidAxes(const VolumeMoments& m) noexcept {
  // Eigenvalues of the symmetric 3x3 covariance (trigonometric method).
  const auto& a = m.covariance;
  const double p1 = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
  double e[3];
  if (p1 == 0.0) {
    e[0] = a[0];
    e[1] = a[4];
    e[2] = a[8];
  } else {
    const double q = (a[0] + a[4] + a[8]) / 3.0;
    const double p2 = (a[0] - q) * (a[0] - q) + (a[4] - q) * (a[4] - q) + (a[8] - q) * (a[8] - q) + 2.0 * p1;
    const double p = std::sqrt(p2 / 6.0);
    double b[9];
    for (int i = 0; i < 9; ++i) b[i] = (a[i] - (i % 4 == 0 ? q : 0.0)) / p;
    const double r = 0.5 * (b[0] * (b[4] * b[8] - b[5] * b[7]) - b[1] * (b[3] * b[8] - b[5] * b[6]) +
                            b[2] * (b[3] * b[7] - b[4] * b[6]));
    const double phi = r <= -1.0 ? M_PI / 3.0 : (r >= 1.0 ? 0.0 : std::acos(r) / 3.0);
    e[0] = q + 2.0 * p * std::cos(phi);
    e[2] = q + 2.0 * p * std::cos(phi + 2.0 * M_PI / 3.0);
    e[1] = 3.0 * q - e[0] - e[2];
  }
  std::array<double, 3> axes;
  for (int i = 0; i < 3; ++i) axes[i] = std::sqrt(5.0 * std::max(0.0, e[i]));
  std::sort(axes.begin(), axes.end(), [](double u, double w) { return u > w; });
  return axes;
}

double shearPlaneDeformation(const VolumeMoments& m, double* inclination_rad) noexcept {
  const double sxx = m.covariance[0], sxz = m.covariance[2], szz = m.covariance[8];
  const double mean = 0.5 * (sxx + szz);
  const double dev = std::sqrt(0.25 * (sxx - szz) * (sxx - szz) + sxz * sxz);
  const double l = std::sqrt(std::max(0.0, mean + dev)), b = std::sqrt(std::max(0.0, mean - dev));
  if (inclination_rad) *inclination_rad = 0.5 * std::atan2(2.0 * sxz, sxx - szz);
  return (l + b) > 0.0 ? (l - b) / (l + b) : 0.0;
}

}  // namespace parachute::coupling
