// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/coupling/CoupledSolver.hpp>

#include <parachute/coupling/ImmersedBoundary.hpp>
#include <parachute/coupling/InsideIndicator.hpp>
#include <parachute/coupling/MeshShape.hpp>
#include <parachute/lbm/DuctFlow.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace parachute::coupling {

namespace {
std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}
}  // namespace

void CouplingConfig::validate() const {
  deltaKernelFromPoints(kernel_points);
  if (!std::isfinite(viscosity_ratio) || viscosity_ratio <= 0.0)
    throw std::invalid_argument("coupling: viscosity_ratio = " + num(viscosity_ratio) + " must be > 0");
  if (indicator_interval < 1)
    throw std::invalid_argument("coupling: indicator_interval = " + std::to_string(indicator_interval) +
                                " must be >= 1");
  if (!(max_volume_drift > 0.0))
    throw std::invalid_argument("coupling: max_volume_drift = " + num(max_volume_drift) + " must be > 0");
  if (!std::isfinite(wall_repulsion_range) || wall_repulsion_range < 0.0)
    throw std::invalid_argument("coupling: wall_repulsion_range = " + num(wall_repulsion_range) + " must be >= 0");
  if (!std::isfinite(node_mobility) || node_mobility < 0.0)
    throw std::invalid_argument("coupling: node_mobility = " + num(node_mobility) + " must be >= 0");
  if (!std::isfinite(wall_repulsion_force) || wall_repulsion_force < 0.0)
    throw std::invalid_argument("coupling: wall_repulsion_force = " + num(wall_repulsion_force) + " must be >= 0");
}

std::string CouplingHealth::describe() const {
  if (ok()) return "";
  if (!finite) return "non-finite value (NaN or inf) in node positions, node forces or the fluid";
  if (inverted_triangles > 0)
    return std::to_string(inverted_triangles) + " membrane triangle(s) folded or degenerate";
  if (escaped_nodes > 0) return std::to_string(escaped_nodes) + " membrane node(s) crossed a wall";
  char buf[128];
  std::snprintf(buf, sizeof buf, "membrane volume drifted by %+.2f %% (bound %.2f %%)",
                100.0 * volume_drift, 100.0 * max_volume_drift);
  return buf;
}

struct CoupledSolver::Impl {
  CouplingConfig cfg;
  lbm::FluidSolver fluid;
  membrane::MembraneModel model;
  membrane::TriangleMesh mesh;  // current positions
  ImmersedBoundary ib;
  KernelStencils stencils;  // kernel weights at X(t), shared by spreading and interpolation
  std::optional<InsideIndicator> indicator;
  std::vector<double> fx, fy, fz, ux, uy, uz;
  std::vector<double> ratio;
  std::vector<double> nx, ny, nz;  // vertex normals for restoreVolume()
  double volume0 = 0.0;
  std::array<double, 3> centroid{}, velocity{};
  std::int64_t steps = 0;

  Impl(const lbm::LatticeConfig& lattice, membrane::MembraneModel m, membrane::TriangleMesh x0,
       const CouplingConfig& c)
      : cfg(c), fluid(lattice), model(std::move(m)), mesh(std::move(x0)),
        ib(deltaKernelFromPoints(c.kernel_points)), nx(mesh.nodeCount()), ny(mesh.nodeCount()),
        nz(mesh.nodeCount()) {
    cfg.validate();
    // The transfers run on the membrane's threads (bit-identical with any number).
    ib.setThreads(model.threads());
    const std::size_t n = mesh.nodeCount();
    if (n == 0) throw std::invalid_argument("coupling: the membrane mesh is empty");
    if (n != model.nodeCount() || mesh.y.size() != n || mesh.z.size() != n)
      throw std::invalid_argument("coupling: mesh has " + std::to_string(n) +
                                  " nodes but the membrane model " + std::to_string(model.nodeCount()));
    const auto g = lattice.geometry;
    for (std::size_t k = 0; k < n; ++k) {
      const bool bad_y = g == lbm::Geometry::duct && !(mesh.y[k] > -0.5 && mesh.y[k] < lattice.ny - 0.5);
      const bool bad_z = g != lbm::Geometry::periodic && !(mesh.z[k] > -0.5 && mesh.z[k] < lattice.nz - 0.5);
      if (bad_y || bad_z || !std::isfinite(mesh.x[k] + mesh.y[k] + mesh.z[k]))
        throw std::invalid_argument("coupling: membrane node " + std::to_string(k) + " at (" +
                                    num(mesh.x[k]) + ", " + num(mesh.y[k]) + ", " + num(mesh.z[k]) +
                                    ") lies outside the fluid box " + std::to_string(lattice.nx) + " x " +
                                    std::to_string(lattice.ny) + " x " + std::to_string(lattice.nz));
    }
    for (auto* v : {&fx, &fy, &fz, &ux, &uy, &uz}) v->assign(n, 0.0);
    stencils.nodes.resize(n);
    const auto vm = volumeMoments(mesh);
    volume0 = vm.volume;
    centroid = vm.centroid;
    if (!(volume0 > 0.0))
      throw std::invalid_argument("coupling: membrane mesh encloses volume " + num(volume0) +
                                  " (must be closed and outward-oriented)");
    if (cfg.viscosity_ratio != 1.0) {
      indicator.emplace(fluid);
      ratio.assign(fluid.fieldSize(), 1.0);
      updateIndicator();
    }
  }

  void updateIndicator() {
    indicator->update(mesh.triangles, mesh.x.data(), mesh.y.data(), mesh.z.data());
    indicator->viscosityRatio(cfg.viscosity_ratio, ratio);
    fluid.setViscosityRatio(ratio);
  }

  // Along each wall direction, walls sit half-way: at -1/2 and n - 1/2.
  static double repulsion(double d, double range, double force) noexcept {
    if (d >= range) return 0.0;
    return force * (range / std::max(d, 0.05 * range) - 1.0);
  }
  void addWallRepulsion() noexcept {
    const auto& c = fluid.config();
    const bool wall_y = c.geometry == lbm::Geometry::duct;
    const bool wall_z = c.geometry != lbm::Geometry::periodic;
    const double r = cfg.wall_repulsion_range, f = cfg.wall_repulsion_force;
    for (std::size_t k = 0; k < mesh.nodeCount(); ++k) {
      if (wall_y) fy[k] += repulsion(mesh.y[k] + 0.5, r, f) - repulsion(c.ny - 0.5 - mesh.y[k], r, f);
      if (wall_z) fz[k] += repulsion(mesh.z[k] + 0.5, r, f) - repulsion(c.nz - 0.5 - mesh.z[k], r, f);
    }
  }

  void stepOnce() noexcept {
    const std::size_t n = mesh.nodeCount();
    double* x = mesh.x.data();
    double* y = mesh.y.data();
    double* z = mesh.z.data();
    model.computeForces(x, y, z, fx.data(), fy.data(), fz.data());
    if (cfg.wall_repulsion_range > 0.0 && cfg.wall_repulsion_force > 0.0) addWallRepulsion();
    fluid.clearForce();
    ib.computeStencils(fluid, n, x, y, z, stencils);  // sized in the constructor: no allocation
    ib.spreadForces(fluid, stencils, fx.data(), fy.data(), fz.data());
    fluid.step();
    ib.interpolateVelocity(fluid, stencils, ux.data(), uy.data(), uz.data());
    if (cfg.node_mobility > 0.0) {
      const double m = cfg.node_mobility;
      for (std::size_t k = 0; k < n; ++k) {
        ux[k] += m * fx[k];
        uy[k] += m * fy[k];
        uz[k] += m * fz[k];
      }
    }
    for (std::size_t k = 0; k < n; ++k) {
      x[k] += ux[k];
      y[k] += uy[k];
      z[k] += uz[k];
    }
    ++steps;
    const auto c = volumeAndCentroid(mesh).centroid;
    for (int i = 0; i < 3; ++i) {
      velocity[i] = c[i] - centroid[i];
      centroid[i] = c[i];
    }
    if (indicator && steps % cfg.indicator_interval == 0) updateIndicator();
  }
};

CoupledSolver::CoupledSolver(const lbm::LatticeConfig& lattice, membrane::MembraneModel model,
                             membrane::TriangleMesh initial_positions, const CouplingConfig& coupling)
    : impl_(std::make_unique<Impl>(lattice, std::move(model), std::move(initial_positions), coupling)) {}
CoupledSolver::~CoupledSolver() = default;
CoupledSolver::CoupledSolver(CoupledSolver&&) noexcept = default;
CoupledSolver& CoupledSolver::operator=(CoupledSolver&&) noexcept = default;

void CoupledSolver::step(int n) noexcept {
  for (int s = 0; s < n; ++s) impl_->stepOnce();
}
std::int64_t CoupledSolver::steps() const noexcept { return impl_->steps; }

std::span<const double> CoupledSolver::nodeX() const noexcept { return impl_->mesh.x; }
std::span<const double> CoupledSolver::nodeY() const noexcept { return impl_->mesh.y; }
std::span<const double> CoupledSolver::nodeZ() const noexcept { return impl_->mesh.z; }
const membrane::TriangleMesh& CoupledSolver::mesh() const noexcept { return impl_->mesh; }
std::span<const double> CoupledSolver::forceX() const noexcept { return impl_->fx; }
std::span<const double> CoupledSolver::forceY() const noexcept { return impl_->fy; }
std::span<const double> CoupledSolver::forceZ() const noexcept { return impl_->fz; }
std::span<const double> CoupledSolver::nodeVelocityX() const noexcept { return impl_->ux; }
std::span<const double> CoupledSolver::nodeVelocityY() const noexcept { return impl_->uy; }
std::span<const double> CoupledSolver::nodeVelocityZ() const noexcept { return impl_->uz; }

std::array<double, 3> CoupledSolver::centroid() const noexcept { return impl_->centroid; }
std::array<double, 3> CoupledSolver::centroidVelocity() const noexcept { return impl_->velocity; }
double CoupledSolver::volume() const noexcept { return volumeAndCentroid(impl_->mesh).volume; }

double CoupledSolver::restoreVolume(double target_volume) noexcept {
  Impl& m = *impl_;
  auto& x = m.mesh.x;
  auto& y = m.mesh.y;
  auto& z = m.mesh.z;
  const std::size_t n = m.mesh.nodeCount();
  std::fill(m.nx.begin(), m.nx.end(), 0.0);
  std::fill(m.ny.begin(), m.ny.end(), 0.0);
  std::fill(m.nz.begin(), m.nz.end(), 0.0);
  double area = 0.0;
  for (const auto& t : m.mesh.triangles) {
    const double ax = x[t[1]] - x[t[0]], ay = y[t[1]] - y[t[0]], az = z[t[1]] - z[t[0]];
    const double bx = x[t[2]] - x[t[0]], by = y[t[2]] - y[t[0]], bz = z[t[2]] - z[t[0]];
    const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;  // 2 A n
    area += 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
    for (int k = 0; k < 3; ++k) {
      m.nx[t[k]] += cx;
      m.ny[t[k]] += cy;
      m.nz[t[k]] += cz;
    }
  }
  const double v = volumeAndCentroid(m.mesh).volume;
  if (!(area > 0.0) || !std::isfinite(v) || !std::isfinite(target_volume)) return 0.0;
  const double d = (target_volume - v) / area;
  for (std::size_t k = 0; k < n; ++k) {
    const double len = std::sqrt(m.nx[k] * m.nx[k] + m.ny[k] * m.ny[k] + m.nz[k] * m.nz[k]);
    if (!(len > 0.0)) continue;
    x[k] += d * m.nx[k] / len;
    y[k] += d * m.ny[k] / len;
    z[k] += d * m.nz[k] / len;
  }
  m.centroid = volumeAndCentroid(m.mesh).centroid;
  return d;
}
double CoupledSolver::initialVolume() const noexcept { return impl_->volume0; }

double CoupledSolver::unperturbedMeanVelocityX() const noexcept {
  const auto& c = impl_->fluid.config();
  if (c.geometry != lbm::Geometry::duct) return 0.0;
  return lbm::ductMeanVelocity(c.ny, c.nz, c.body_force_x, c.viscosity());
}

CouplingHealth CoupledSolver::health() const {
  const Impl& m = *impl_;
  CouplingHealth h;
  h.max_volume_drift = m.cfg.max_volume_drift;
  const auto mh = m.model.check(m.mesh.x.data(), m.mesh.y.data(), m.mesh.z.data());
  h.finite = mh.finite && m.fluid.isFinite();
  for (std::size_t k = 0; k < m.mesh.nodeCount() && h.finite; ++k)
    h.finite = std::isfinite(m.fx[k] + m.fy[k] + m.fz[k]);
  h.inverted_triangles = mh.inverted_triangles;
  h.volume_drift = mh.volume_drift;
  h.area_drift = mh.area_drift;
  const auto& c = m.fluid.config();
  for (std::size_t k = 0; k < m.mesh.nodeCount(); ++k) {
    const bool out_y = c.geometry == lbm::Geometry::duct && !(m.mesh.y[k] > -0.5 && m.mesh.y[k] < c.ny - 0.5);
    const bool out_z = c.geometry != lbm::Geometry::periodic && !(m.mesh.z[k] > -0.5 && m.mesh.z[k] < c.nz - 0.5);
    if (out_y || out_z) ++h.escaped_nodes;
  }
  h.max_speed = m.fluid.maxSpeed();
  return h;
}

std::span<const double> CoupledSolver::insideIndicator() const noexcept {
  if (!impl_->indicator) return {};
  return impl_->indicator->values();
}

const lbm::FluidSolver& CoupledSolver::fluid() const noexcept { return impl_->fluid; }
lbm::FluidSolver& CoupledSolver::fluid() noexcept { return impl_->fluid; }
const membrane::MembraneModel& CoupledSolver::membrane() const noexcept { return impl_->model; }
const CouplingConfig& CoupledSolver::config() const noexcept { return impl_->cfg; }

}  // namespace parachute::coupling
