// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Immersed-boundary transfer between Lagrangian membrane nodes and a lattice Boltzmann fluid:
// interpolation of the fluid velocity to the nodes and spreading of nodal forces to the
// lattice, with a Peskin kernel. Lattice units: positions in lattice spacings, node forces in
// lattice force units (the spread force density is force per node volume, dx^3 = 1).
//
// Boundaries: positions are unwrapped along every periodic direction; lattice indices wrap
// (mod n). Along a wall direction, kernel points beyond the half-way wall are mirror images of
// the fluid nodes inside (the method of images): interpolation gives them the velocity
// 2 u_wall - u_mirror, so the interpolated velocity relative to the wall is exactly zero for a
// node on the wall and a node cannot be carried through it; spreading is the exact adjoint
// (an image point's share of the force goes, negated, to its mirror node; the wall takes the
// rest). Away from walls (>= 2 spacings with the 4-point kernel) nothing changes and total
// force and torque are conserved exactly.
//
// Both transfers at one set of positions (a coupled step spreads at X(t) and interpolates at the
// same X(t)) can share one evaluation of the kernel: computeStencils() stores every node's
// weights and flat lattice offsets in a KernelStencils, and the overloads taking it reuse them.
// The results are bit-identical to the overloads taking positions.
//
// Not thread-safe per object; no allocation after construction (computeStencils() allocates
// only when a KernelStencils grows). The overloads taking positions loop over the nodes on the
// calling thread; the three taking KernelStencils (the coupled step's) use setThreads() OpenMP
// threads and give the same bits with any number: stencils and interpolation are per node, and
// spreading splits the lattice into slabs of z planes, one per thread, each thread adding its
// slab's terms in the serial order (node by node, then c, b, a).

#include <parachute/coupling/DeltaKernel.hpp>
#include <parachute/lbm/FluidSolver.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace parachute::coupling {

/// The kernel support of one node: per direction up to 4 weights and the flat offsets of the
/// lattice indices they belong to (index(x, y, z) = ox[a] + oy[b] + oz[c]). The image sign of a
/// point beyond a wall (-1) is folded into wy / wz; side_z is -1 / +1 for a point beyond the
/// lower / upper z wall (0 inside), for the moving-wall term of interpolation. x_contiguous:
/// ox[a] = ox[0] + a (the support does not wrap around the periodic x boundary).
struct NodeStencil {
  double wx[4], wy[4], wz[4];
  std::int32_t ox[4], oy[4], oz[4];
  std::int8_t side_z[4];
  bool x_contiguous;
};

/// Stencils of n nodes at one set of positions, for one fluid lattice (see
/// ImmersedBoundary::computeStencils). Owned by the caller; valid until the positions move.
struct KernelStencils {
  std::vector<NodeStencil> nodes;  ///< size() = node count of the last computeStencils()
};

class ImmersedBoundary {
 public:
  explicit ImmersedBoundary(DeltaKernel kernel) noexcept : kernel_(kernel) {}

  DeltaKernel kernel() const noexcept { return kernel_; }

  /// OpenMP threads for the KernelStencils overloads (1 = the calling thread only; more than one
  /// needs an OpenMP build, else it runs serially). Throws std::invalid_argument if threads < 1.
  void setThreads(int threads);
  int threads() const noexcept { return threads_; }

  /// Adds the spread force density of n nodes at (x, y, z) with forces (fx, fy, fz) to the
  /// fluid's per-node force field (it does not clear it first). Memory-safe for any position:
  /// a node more than a spacing beyond a wall, or non-finite, is clamped onto the lattice (a
  /// diverged run; the caller's health check must catch it, the result is then meaningless).
  /// The same holds for interpolateVelocity() and computeStencils().
  void spreadForces(lbm::FluidSolver& fluid, std::size_t n, const double* x, const double* y,
                    const double* z, const double* fx, const double* fy,
                    const double* fz) const noexcept;

  /// Writes the fluid velocity interpolated at n nodes to (ux, uy, uz).
  void interpolateVelocity(const lbm::FluidSolver& fluid, std::size_t n, const double* x,
                           const double* y, const double* z, double* ux, double* uy,
                           double* uz) const noexcept;

  /// Kernel weights and lattice offsets of n nodes at (x, y, z) on `fluid`'s lattice, written to
  /// `out` (resized to n: allocates only when n exceeds its capacity). Never throws otherwise.
  void computeStencils(const lbm::FluidSolver& fluid, std::size_t n, const double* x,
                       const double* y, const double* z, KernelStencils& out) const;
  /// spreadForces() at the positions `stencils` was computed for (same fluid lattice).
  void spreadForces(lbm::FluidSolver& fluid, const KernelStencils& stencils, const double* fx,
                    const double* fy, const double* fz) const noexcept;
  /// interpolateVelocity() at the positions `stencils` was computed for (same fluid lattice).
  void interpolateVelocity(const lbm::FluidSolver& fluid, const KernelStencils& stencils,
                           double* ux, double* uy, double* uz) const noexcept;

 private:
  DeltaKernel kernel_;
  int threads_ = 1;
};

}  // namespace parachute::coupling
