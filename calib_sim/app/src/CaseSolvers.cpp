// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/simapp/CaseSolvers.hpp"

#include <parachute/lbm/FluidSolver.hpp>
#include <parachute/membrane/MeshFactory.hpp>

#include <algorithm>
#include <numbers>
#include <utility>

namespace parachute::simapp {

membrane::ElasticLaw elasticLaw(MembraneLaw l) {
  return l == MembraneLaw::skalak ? membrane::ElasticLaw::skalak : membrane::ElasticLaw::neo_hookean;
}

membrane::BendingScheme bendingScheme(const std::string& name) {
  if (name == "dihedral") return membrane::BendingScheme::dihedral;
  if (name == "dihedral_tan") return membrane::BendingScheme::dihedral_tan;
  return membrane::BendingScheme::julicher;
}

membrane::MembraneParameters membraneParameters(const CaseSetup& s) {
  membrane::MembraneParameters p;
  p.law = elasticLaw(s.config.membrane.law);
  p.shear_modulus = s.shear_modulus_lu;
  p.area_dilation_ratio = s.config.membrane.law == MembraneLaw::skalak ? s.config.membrane.C : 0.0;
  p.bending_modulus = s.bending_modulus_lu;
  p.bending_scheme = bendingScheme(s.config.membrane.bending_scheme);
  p.volume_modulus = s.volume_modulus_lu;
  p.global_area_modulus = s.global_area_modulus_lu;
  return p;
}

lbm::LatticeConfig latticeOf(const CaseSetup& s, lbm::Geometry geometry, int threads) {
  lbm::LatticeConfig lattice;
  lattice.nx = s.nx;
  lattice.ny = s.ny;
  lattice.nz = s.nz;
  lattice.geometry = geometry;
  lattice.tau = s.tau;
  lattice.threads = threads;
  return lattice;
}

membrane::TriangleMesh restingDuctCell(const CaseSetup& s) {
  return membrane::makeBiconcaveCell(s.mesh_subdivisions, s.cell_radius_lu);
}

membrane::TriangleMesh enteringDuctCell(const CaseSetup& s, const membrane::TriangleMesh& resting) {
  membrane::TriangleMesh m = resting;
  const double f = s.initial_squeeze;
  const double x0 = 0.5 * s.nx, yc = 0.5 * (s.ny - 1), zc = 0.5 * (s.nz - 1);
  for (std::size_t i = 0; i < m.nodeCount(); ++i) {
    m.x[i] = x0 + m.x[i] / f;
    m.y[i] = yc + m.y[i] * f;
    m.z[i] = zc + m.z[i];
  }
  return m;
}

coupling::CoupledSolver makeDuctSolver(const CaseSetup& s, const membrane::TriangleMesh& resting,
                                       membrane::TriangleMesh initial, double body_force_lu, int threads) {
  const CaseConfig& c = s.config;
  lbm::LatticeConfig lattice = latticeOf(s, lbm::Geometry::duct, threads);
  lattice.body_force_x = body_force_lu;
  coupling::CouplingConfig cc;
  cc.kernel_points = c.lattice.kernel_points;
  cc.viscosity_ratio = c.viscosity_ratio;
  cc.max_volume_drift = c.run.max_volume_drift;
  cc.wall_repulsion_range = c.lattice.wall_repulsion_range;
  cc.wall_repulsion_force = c.lattice.wall_repulsion * s.shear_modulus_lu;  // mu_s dx, dx = 1
  // 1 / (6 pi eta dx) with eta = rho nu (rho = 1, dx = 1).
  cc.node_mobility = c.lattice.node_mobility / (6.0 * std::numbers::pi * s.units.kinematicViscosity_lu());
  membrane::MembraneModel model(resting, membraneParameters(s));
  // The membrane forces on the same threads as the fluid (it parallelises from 2000 triangles
  // on; 2562 nodes have 5120). One thread keeps the serial loop, bit for bit as before.
  model.setThreads(std::max(1, threads));
  return coupling::CoupledSolver(lattice, std::move(model), std::move(initial), cc);
}

}  // namespace parachute::simapp
