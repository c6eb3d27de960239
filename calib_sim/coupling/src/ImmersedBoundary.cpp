// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/coupling/ImmersedBoundary.hpp>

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
inline KernelPoint kernelPoint(int i, int n, bool wall) noexcept {
  if (!wall) {
    i %= n;
    return {i < 0 ? i + n : i, 1, 0};
  }
  if (i < 0) return {-1 - i, -1, -1};
  if (i >= n) return {2 * n - 1 - i, -1, 1};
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

// Weights, image signs and offsets of one node (NodeStencil's comment).
inline void makeStencil(DeltaKernel kernel, const LatticeShape& l, double x, double y, double z,
                        NodeStencil& s) noexcept {
  const int p = supportPoints(kernel);
  const int x0 = deltaStencil(kernel, x, s.wx);
  const int y0 = deltaStencil(kernel, y, s.wy);
  const int z0 = deltaStencil(kernel, z, s.wz);
  for (int a = 0; a < p; ++a) s.ox[a] = l.base + kernelPoint(x0 + a, l.nx, false).index * l.stride_x;
  for (int b = 0; b < p; ++b) {
    const KernelPoint py = kernelPoint(y0 + b, l.ny, l.wall_y);
    s.oy[b] = py.index * l.stride_y;
    if (py.sign < 0) s.wy[b] = -s.wy[b];  // exact: the products below keep their bits
  }
  for (int c = 0; c < p; ++c) {
    const KernelPoint pz = kernelPoint(z0 + c, l.nz, l.wall_z);
    s.oz[c] = pz.index * l.stride_z;
    s.side_z[c] = std::int8_t(pz.side);
    if (pz.sign < 0) s.wz[c] = -s.wz[c];
  }
}

// The adjoint of interpolateNode: an image point's share goes, with its sign, to the fluid node
// it mirrors (the rest of the force acts on the wall).
inline void spreadNode(const NodeStencil& s, int p, double fx, double fy, double fz, double* gx,
                       double* gy, double* gz) noexcept {
  for (int c = 0; c < p; ++c)
    for (int b = 0; b < p; ++b) {
      const double wyz = s.wy[b] * s.wz[c];  // with the image signs of both points
      const std::int32_t o = s.oy[b] + s.oz[c];
      for (int a = 0; a < p; ++a) {
        const std::int32_t m = o + s.ox[a];
        const double w = s.wx[a] * wyz;
        gx[m] += w * fx;
        gy[m] += w * fy;
        gz[m] += w * fz;
      }
    }
}

inline void interpolateNode(const NodeStencil& s, int p, const LatticeShape& l, const double* vx,
                            const double* vy, const double* vz, double& ux, double& uy,
                            double& uz) noexcept {
  double sx = 0.0, sy = 0.0, sz = 0.0;
  for (int c = 0; c < p; ++c)
    for (int b = 0; b < p; ++b) {
      const double wyz = s.wy[b] * s.wz[c];  // signed
      if (l.shear && s.side_z[c] != 0) {
        // Image of a moving wall: u_image = 2 u_wall - u_mirror (only x moves). Shear planes
        // have no y wall, so the unsigned weight of this image point is -wyz.
        double wsum = 0.0;
        for (int a = 0; a < p; ++a) wsum += s.wx[a];
        sx += 2.0 * wsum * (-wyz) * (s.side_z[c] < 0 ? -l.wall_velocity : l.wall_velocity);
      }
      const std::int32_t o = s.oy[b] + s.oz[c];
      for (int a = 0; a < p; ++a) {
        const std::int32_t m = o + s.ox[a];
        const double w = s.wx[a] * wyz;
        sx += w * vx[m];
        sy += w * vy[m];
        sz += w * vz[m];
      }
    }
  ux = sx;
  uy = sy;
  uz = sz;
}

}  // namespace

void ImmersedBoundary::spreadForces(lbm::FluidSolver& fluid, std::size_t n, const double* x,
                                    const double* y, const double* z, const double* fx,
                                    const double* fy, const double* fz) const noexcept {
  const LatticeShape l = shapeOf(fluid);
  const int p = supportPoints(kernel_);
  double* gx = fluid.forceX();
  double* gy = fluid.forceY();
  double* gz = fluid.forceZ();
  for (std::size_t k = 0; k < n; ++k) {
    NodeStencil s;
    makeStencil(kernel_, l, x[k], y[k], z[k], s);
    spreadNode(s, p, fx[k], fy[k], fz[k], gx, gy, gz);
  }
}

void ImmersedBoundary::interpolateVelocity(const lbm::FluidSolver& fluid, std::size_t n,
                                           const double* x, const double* y, const double* z,
                                           double* ux, double* uy, double* uz) const noexcept {
  const LatticeShape l = shapeOf(fluid);
  const int p = supportPoints(kernel_);
  const double* vx = fluid.velocityXField();
  const double* vy = fluid.velocityYField();
  const double* vz = fluid.velocityZField();
  for (std::size_t k = 0; k < n; ++k) {
    NodeStencil s;
    makeStencil(kernel_, l, x[k], y[k], z[k], s);
    interpolateNode(s, p, l, vx, vy, vz, ux[k], uy[k], uz[k]);
  }
}

void ImmersedBoundary::computeStencils(const lbm::FluidSolver& fluid, std::size_t n,
                                       const double* x, const double* y, const double* z,
                                       KernelStencils& out) const {
  const LatticeShape l = shapeOf(fluid);
  out.nodes.resize(n);
  NodeStencil* s = out.nodes.data();
  for (std::size_t k = 0; k < n; ++k) makeStencil(kernel_, l, x[k], y[k], z[k], s[k]);
}

void ImmersedBoundary::spreadForces(lbm::FluidSolver& fluid, const KernelStencils& stencils,
                                    const double* fx, const double* fy,
                                    const double* fz) const noexcept {
  const int p = supportPoints(kernel_);
  double* gx = fluid.forceX();
  double* gy = fluid.forceY();
  double* gz = fluid.forceZ();
  const std::size_t n = stencils.nodes.size();
  const NodeStencil* s = stencils.nodes.data();
  for (std::size_t k = 0; k < n; ++k) spreadNode(s[k], p, fx[k], fy[k], fz[k], gx, gy, gz);
}

void ImmersedBoundary::interpolateVelocity(const lbm::FluidSolver& fluid,
                                           const KernelStencils& stencils, double* ux, double* uy,
                                           double* uz) const noexcept {
  const LatticeShape l = shapeOf(fluid);
  const int p = supportPoints(kernel_);
  const double* vx = fluid.velocityXField();
  const double* vy = fluid.velocityYField();
  const double* vz = fluid.velocityZField();
  const std::size_t n = stencils.nodes.size();
  const NodeStencil* s = stencils.nodes.data();
  for (std::size_t k = 0; k < n; ++k) interpolateNode(s[k], p, l, vx, vy, vz, ux[k], uy[k], uz[k]);
}

}  // namespace parachute::coupling
