// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/coupling/ImmersedBoundary.hpp>

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace parachute::coupling {

namespace {

// A kernel point's lattice index along one direction. Periodic directions wrap (mod n). Along a
// wall direction (half-way walls at -1/2 and n - 1/2) a point beyond the wall is the mirror
// image of a fluid node: index -1 - i below, 2n - 1 - i above, and `sign` is -1 (the velocity
// relative to the wall is odd about a no-slip wall). `side` is -1 / +1 for the lower / upper
// wall, 0 inside the fluid.
struct KernelPoint {
  int index;
  int sign;
  int side;
};
// A node more than a lattice spacing beyond a wall (a diverged membrane, or a non-finite
// position) is clamped onto the lattice: the run is wrong then and its health check says so,
// but no index leaves the fields. For nodes inside the walls the result is unchanged.
inline KernelPoint kernelPoint(int i, int n, bool wall) noexcept {
  if (!wall) {
    i %= n;
    return {i < 0 ? i + n : i, 1, 0};
  }
  if (i < 0) return {std::min(-1 - i, n - 1), -1, -1};
  if (i >= n) return {std::max(2 * n - 1 - i, 0), -1, 1};
  return {i, 1, 0};
}

// What a stencil needs to know about the lattice. The field layout is affine in (x, y, z)
// (FluidSolver::index), so index(x, y, z) = index(0, 0, 0) + x stride_x + y stride_y + z stride_z.
struct LatticeShape {
  int nx, ny, nz;
  bool wall_y, wall_z;
  bool shear;
  double wall_velocity;
  std::int32_t base;  // index(0, 0, 0)
  std::int32_t stride_x, stride_y, stride_z;
};
LatticeShape shapeOf(const lbm::FluidSolver& f) noexcept {
  const auto& c = f.config();
  LatticeShape s{};
  s.nx = f.nx();
  s.ny = f.ny();
  s.nz = f.nz();
  s.wall_y = c.geometry == lbm::Geometry::duct;
  s.wall_z = c.geometry != lbm::Geometry::periodic;
  s.shear = c.geometry == lbm::Geometry::shear_planes;
  s.wall_velocity = c.wall_velocity;
  s.base = std::int32_t(f.index(0, 0, 0));
  // With one node along a direction every kernel point maps to index 0 there.
  s.stride_x = s.nx > 1 ? std::int32_t(f.index(1, 0, 0)) - s.base : 0;
  s.stride_y = s.ny > 1 ? std::int32_t(f.index(0, 1, 0)) - s.base : 0;
  s.stride_z = s.nz > 1 ? std::int32_t(f.index(0, 0, 1)) - s.base : 0;
  return s;
}

// Two doubles, unaligned, for the contiguous x rows of the 4-point kernel: element-wise SSE2
// arithmetic, the same operations as the scalar loop, so the same bits.
#if defined(__GNUC__)
#define PARACHUTE_IB_VECTOR 1
typedef double Pair __attribute__((vector_size(16), aligned(8), may_alias));
inline Pair loadPair(const double* p) noexcept { return *reinterpret_cast<const Pair*>(p); }
inline void storePair(double* p, Pair v) noexcept { *reinterpret_cast<Pair*>(p) = v; }
#endif

// i mod n in [0, n).
inline int wrap(int i, int n) noexcept {
  i %= n;
  return i < 0 ? i + n : i;
}

// Weights, image signs and offsets of one node (NodeStencil's comment), for the P-point kernel.
template <int P>
inline void makeStencil(const LatticeShape& l, double x, double y, double z, NodeStencil& s) noexcept {
  constexpr DeltaKernel kernel = static_cast<DeltaKernel>(P);
  // A non-finite or absurd position (a diverged run) would make the integer conversion below
  // undefined: put it at the origin (kernelPoint then keeps every index on the lattice).
  const auto tame = [](double v) { return v > -1e6 && v < 1e6 ? v : 0.0; };
  x = tame(x);
  y = tame(y);
  z = tame(z);
  const int x0 = deltaStencil(kernel, x, s.wx);
  const int y0 = deltaStencil(kernel, y, s.wy);
  const int z0 = deltaStencil(kernel, z, s.wz);
  // x is periodic: one division for the first point, the others follow it.
  const int xw = wrap(x0, l.nx);
  for (int a = 0; a < P; ++a) {
    int i = xw + a;
    while (i >= l.nx) i -= l.nx;
    s.ox[a] = l.base + i * l.stride_x;
  }
  s.x_contiguous = xw + P - 1 < l.nx && l.stride_x == 1;
  for (int b = 0; b < P; ++b) {
    const KernelPoint py = kernelPoint(y0 + b, l.ny, l.wall_y);
    s.oy[b] = py.index * l.stride_y;
    if (py.sign < 0) s.wy[b] = -s.wy[b];  // exact: the products below keep their bits
  }
  for (int c = 0; c < P; ++c) {
    const KernelPoint pz = kernelPoint(z0 + c, l.nz, l.wall_z);
    s.oz[c] = pz.index * l.stride_z;
    s.side_z[c] = std::int8_t(pz.side);
    if (pz.sign < 0) s.wz[c] = -s.wz[c];
  }
}

// The adjoint of interpolateNode: an image point's share goes, with its sign, to the fluid node
// it mirrors (the rest of the force acts on the wall). Every lattice entry gets its terms in the
// order (c, b, a) of the straightforward triple loop, so the sums are the same bit for bit.
// Only the z planes whose offset lies in [oz_lo, oz_hi) are written (one thread's slab).
template <int P>
inline void spreadNode(const NodeStencil& s, double fx, double fy, double fz, double* __restrict gx,
                       double* __restrict gy, double* __restrict gz,
                       std::int32_t oz_lo = std::numeric_limits<std::int32_t>::min(),
                       std::int32_t oz_hi = std::numeric_limits<std::int32_t>::max()) noexcept {
  double wx[P];
  std::int32_t ox[P];
  for (int a = 0; a < P; ++a) {
    wx[a] = s.wx[a];
    ox[a] = s.ox[a];
  }
  for (int c = 0; c < P; ++c) {
    if (s.oz[c] < oz_lo || s.oz[c] >= oz_hi) continue;
    for (int b = 0; b < P; ++b) {
      const double wyz = s.wy[b] * s.wz[c];  // with the image signs of both points
      const std::int32_t o = s.oy[b] + s.oz[c];
#if defined(PARACHUTE_IB_VECTOR)
      if constexpr (P == 4) {
        if (s.x_contiguous) {
          double* rx = gx + o + ox[0];
          double* ry = gy + o + ox[0];
          double* rz = gz + o + ox[0];
          const Pair w01 = Pair{wx[0], wx[1]} * wyz, w23 = Pair{wx[2], wx[3]} * wyz;
          storePair(rx, loadPair(rx) + w01 * fx);
          storePair(rx + 2, loadPair(rx + 2) + w23 * fx);
          storePair(ry, loadPair(ry) + w01 * fy);
          storePair(ry + 2, loadPair(ry + 2) + w23 * fy);
          storePair(rz, loadPair(rz) + w01 * fz);
          storePair(rz + 2, loadPair(rz + 2) + w23 * fz);
          continue;
        }
      }
#endif
      if (s.x_contiguous) {
        double* __restrict rx = gx + o + ox[0];
        double* __restrict ry = gy + o + ox[0];
        double* __restrict rz = gz + o + ox[0];
        for (int a = 0; a < P; ++a) {
          const double w = wx[a] * wyz;
          rx[a] += w * fx;
          ry[a] += w * fy;
          rz[a] += w * fz;
        }
      } else {
        for (int a = 0; a < P; ++a) {
          const std::int32_t m = o + ox[a];
          const double w = wx[a] * wyz;
          gx[m] += w * fx;
          gy[m] += w * fy;
          gz[m] += w * fz;
        }
      }
    }
  }
}

template <int P>
inline void interpolateNode(const NodeStencil& s, const LatticeShape& l, const double* __restrict vx,
                            const double* __restrict vy, const double* __restrict vz, double& ux,
                            double& uy, double& uz) noexcept {
  double wx[P];
  std::int32_t ox[P];
  for (int a = 0; a < P; ++a) {
    wx[a] = s.wx[a];
    ox[a] = s.ox[a];
  }
  double sx = 0.0, sy = 0.0, sz = 0.0;
  for (int c = 0; c < P; ++c)
    for (int b = 0; b < P; ++b) {
      const double wyz = s.wy[b] * s.wz[c];  // signed
      if (l.shear && s.side_z[c] != 0) {
        // Image of a moving wall: u_image = 2 u_wall - u_mirror (only x moves). Shear planes
        // have no y wall, so the unsigned weight of this image point is -wyz.
        double wsum = 0.0;
        for (int a = 0; a < P; ++a) wsum += wx[a];
        sx += 2.0 * wsum * (-wyz) * (s.side_z[c] < 0 ? -l.wall_velocity : l.wall_velocity);
      }
      const std::int32_t o = s.oy[b] + s.oz[c];
#if defined(PARACHUTE_IB_VECTOR)
      if constexpr (P == 4) {
        if (s.x_contiguous) {
          // Products in pairs, sums in the scalar order a = 0, 1, 2, 3.
          const std::int32_t m = o + ox[0];
          const Pair w01 = Pair{wx[0], wx[1]} * wyz, w23 = Pair{wx[2], wx[3]} * wyz;
          const Pair x01 = w01 * loadPair(vx + m), x23 = w23 * loadPair(vx + m + 2);
          const Pair y01 = w01 * loadPair(vy + m), y23 = w23 * loadPair(vy + m + 2);
          const Pair z01 = w01 * loadPair(vz + m), z23 = w23 * loadPair(vz + m + 2);
          sx += x01[0];
          sy += y01[0];
          sz += z01[0];
          sx += x01[1];
          sy += y01[1];
          sz += z01[1];
          sx += x23[0];
          sy += y23[0];
          sz += z23[0];
          sx += x23[1];
          sy += y23[1];
          sz += z23[1];
          continue;
        }
      }
#endif
      for (int a = 0; a < P; ++a) {
        const std::int32_t m = o + ox[a];
        const double w = wx[a] * wyz;
        sx += w * vx[m];
        sy += w * vy[m];
        sz += w * vz[m];
      }
    }
  ux = sx;
  uy = sy;
  uz = sz;
}

// Calls f(std::integral_constant<int, P>) for the kernel's number of points.
template <class F>
inline void withPoints(DeltaKernel kernel, F&& f) {
  switch (kernel) {
    case DeltaKernel::two_point: f(std::integral_constant<int, 2>{}); break;
    case DeltaKernel::three_point: f(std::integral_constant<int, 3>{}); break;
    case DeltaKernel::four_point: f(std::integral_constant<int, 4>{}); break;
  }
}

}  // namespace

void ImmersedBoundary::spreadForces(lbm::FluidSolver& fluid, std::size_t n, const double* x,
                                    const double* y, const double* z, const double* fx,
                                    const double* fy, const double* fz) const noexcept {
  const LatticeShape l = shapeOf(fluid);
  double* gx = fluid.forceX();
  double* gy = fluid.forceY();
  double* gz = fluid.forceZ();
  withPoints(kernel_, [&](auto points) {
    constexpr int P = decltype(points)::value;
    for (std::size_t k = 0; k < n; ++k) {
      NodeStencil s;
      makeStencil<P>(l, x[k], y[k], z[k], s);
      spreadNode<P>(s, fx[k], fy[k], fz[k], gx, gy, gz);
    }
  });
}

void ImmersedBoundary::interpolateVelocity(const lbm::FluidSolver& fluid, std::size_t n,
                                           const double* x, const double* y, const double* z,
                                           double* ux, double* uy, double* uz) const noexcept {
  const LatticeShape l = shapeOf(fluid);
  const double* vx = fluid.velocityXField();
  const double* vy = fluid.velocityYField();
  const double* vz = fluid.velocityZField();
  withPoints(kernel_, [&](auto points) {
    constexpr int P = decltype(points)::value;
    for (std::size_t k = 0; k < n; ++k) {
      NodeStencil s;
      makeStencil<P>(l, x[k], y[k], z[k], s);
      interpolateNode<P>(s, l, vx, vy, vz, ux[k], uy[k], uz[k]);
    }
  });
}

void ImmersedBoundary::setThreads(int threads) {
  if (threads < 1) throw std::invalid_argument("ImmersedBoundary: threads = " + std::to_string(threads) + " must be >= 1");
  threads_ = threads;
}

void ImmersedBoundary::computeStencils(const lbm::FluidSolver& fluid, std::size_t n,
                                       const double* x, const double* y, const double* z,
                                       KernelStencils& out) const {
  const LatticeShape l = shapeOf(fluid);
  out.nodes.resize(n);
  NodeStencil* s = out.nodes.data();
  const auto count = static_cast<std::ptrdiff_t>(n);
  withPoints(kernel_, [&](auto points) {
    constexpr int P = decltype(points)::value;
#pragma omp parallel for num_threads(threads_) schedule(static) if (threads_ > 1)
    for (std::ptrdiff_t k = 0; k < count; ++k) makeStencil<P>(l, x[k], y[k], z[k], s[k]);
  });
}

void ImmersedBoundary::spreadForces(lbm::FluidSolver& fluid, const KernelStencils& stencils,
                                    const double* fx, const double* fy,
                                    const double* fz) const noexcept {
  double* gx = fluid.forceX();
  double* gy = fluid.forceY();
  double* gz = fluid.forceZ();
  const std::size_t n = stencils.nodes.size();
  const NodeStencil* s = stencils.nodes.data();
  const LatticeShape l = shapeOf(fluid);
  withPoints(kernel_, [&](auto points) {
    constexpr int P = decltype(points)::value;
    // Slabs of z planes, one per thread: no two threads write one lattice entry, and each
    // entry's terms arrive in the serial order. One thread (or a lattice too thin to split)
    // spreads everything.
#pragma omp parallel num_threads(threads_) if (threads_ > 1 && l.nz >= 2 * threads_)
    {
#if defined(_OPENMP)
      const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#else
      const int t = 0, nt = 1;
#endif
      const std::int32_t lo = t == 0 ? std::numeric_limits<std::int32_t>::min()
                                     : static_cast<std::int32_t>(l.nz * t / nt) * l.stride_z;
      const std::int32_t hi = t + 1 == nt ? std::numeric_limits<std::int32_t>::max()
                                          : static_cast<std::int32_t>(l.nz * (t + 1) / nt) * l.stride_z;
      for (std::size_t k = 0; k < n; ++k) spreadNode<P>(s[k], fx[k], fy[k], fz[k], gx, gy, gz, lo, hi);
    }
  });
}

void ImmersedBoundary::interpolateVelocity(const lbm::FluidSolver& fluid,
                                           const KernelStencils& stencils, double* ux, double* uy,
                                           double* uz) const noexcept {
  const LatticeShape l = shapeOf(fluid);
  const double* vx = fluid.velocityXField();
  const double* vy = fluid.velocityYField();
  const double* vz = fluid.velocityZField();
  const auto count = static_cast<std::ptrdiff_t>(stencils.nodes.size());
  const NodeStencil* s = stencils.nodes.data();
  withPoints(kernel_, [&](auto points) {
    constexpr int P = decltype(points)::value;
#pragma omp parallel for num_threads(threads_) schedule(static) if (threads_ > 1)
    for (std::ptrdiff_t k = 0; k < count; ++k) interpolateNode<P>(s[k], l, vx, vy, vz, ux[k], uy[k], uz[k]);
  });
}

}  // namespace parachute::coupling
