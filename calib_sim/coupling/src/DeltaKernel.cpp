// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/coupling/DeltaKernel.hpp>

#include <stdexcept>
#include <string>

namespace parachute::coupling {

DeltaKernel deltaKernelFromPoints(int points) {
  switch (points) {
    case 2: return DeltaKernel::two_point;
    case 3: return DeltaKernel::three_point;
    case 4: return DeltaKernel::four_point;
    default:
      throw std::invalid_argument("coupling: kernel_points = " + std::to_string(points) +
                                  " must be 2, 3 or 4");
  }
}

}  // namespace parachute::coupling
