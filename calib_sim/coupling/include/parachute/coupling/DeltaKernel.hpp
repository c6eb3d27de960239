// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Peskin's regularised delta functions, 1-D factors phi(r) of the 3-D kernel
// delta(x) = phi(x) phi(y) phi(z) on a unit lattice. Each satisfies the zeroth and first
// discrete moment conditions: sum_j phi(j - X) = 1 and sum_j (j - X) phi(j - X) = 0 for any X,
// so spreading conserves total force and torque and interpolation reproduces linear fields.
// deltaWeight and deltaStencil are inline: the immersed-boundary loops evaluate them for every
// node and step.

#include <algorithm>
#include <cmath>

namespace parachute::coupling {

enum class DeltaKernel {
  two_point = 2,    ///< linear hat, support |r| < 1
  three_point = 3,  ///< Roma, Peskin & Berger (1999), support |r| < 3/2
  four_point = 4,   ///< Peskin (2002) cosine-free 4-point, support |r| < 2
};

/// Kernel from its number of support points (2, 3 or 4); throws std::invalid_argument otherwise.
DeltaKernel deltaKernelFromPoints(int points);

/// Number of lattice points per direction the kernel touches (2, 3 or 4).
constexpr int supportPoints(DeltaKernel k) noexcept { return static_cast<int>(k); }

/// phi(r) for the kernel; 0 outside the support. Pure, thread-safe.
inline double deltaWeight(DeltaKernel kernel, double r) noexcept {
  const double a = std::abs(r);
  switch (kernel) {
    case DeltaKernel::two_point:
      return a < 1.0 ? 1.0 - a : 0.0;
    case DeltaKernel::three_point:
      if (a <= 0.5) return (1.0 + std::sqrt(1.0 - 3.0 * a * a)) / 3.0;
      if (a < 1.5) {
        const double b = 1.0 - a;
        return (5.0 - 3.0 * a - std::sqrt(std::max(0.0, 1.0 - 3.0 * b * b))) / 6.0;
      }
      return 0.0;
    case DeltaKernel::four_point:
      if (a <= 1.0) return (3.0 - 2.0 * a + std::sqrt(1.0 + 4.0 * a - 4.0 * a * a)) / 8.0;
      if (a < 2.0) return (5.0 - 2.0 * a - std::sqrt(std::max(0.0, -7.0 + 12.0 * a - 4.0 * a * a))) / 8.0;
      return 0.0;
  }
  return 0.0;
}

/// The support of the kernel around position X: the first lattice index `first` and the
/// supportPoints(kernel) weights w[j] = phi(first + j - X), written to `weights`.
/// Returns `first`. `weights` must hold 4 doubles.
inline int deltaStencil(DeltaKernel kernel, double position, double* weights) noexcept {
  int first = 0;
  switch (kernel) {
    case DeltaKernel::two_point: first = int(std::floor(position)); break;
    case DeltaKernel::three_point: first = int(std::floor(position + 0.5)) - 1; break;
    case DeltaKernel::four_point: first = int(std::floor(position)) - 1; break;
  }
  const int n = supportPoints(kernel);
  for (int j = 0; j < n; ++j) weights[j] = deltaWeight(kernel, first + j - position);
  return first;
}

}  // namespace parachute::coupling
