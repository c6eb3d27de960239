// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A case's membrane and solver, built from its CaseSetup in one place: the case runner and the
// performance bench (calib_sim/bench) construct the same cell, membrane and lattice from the
// same case file, so the bench times the configuration that the sweep runs.
//
// All values are lattice units (dx = dt = rho = 1), as CaseSetup holds them.
// Thread safety: plain functions of their arguments.
#include <parachute/coupling/CoupledSolver.hpp>
#include <parachute/lbm/LatticeConfig.hpp>
#include <parachute/membrane/MembraneModel.hpp>
#include <parachute/membrane/TriangleMesh.hpp>
#include <parachute/simapp/CaseSetup.hpp>

#include <string>

namespace parachute::simapp {

/// The case file's membrane law and bending scheme ("julicher", "dihedral", "dihedral_tan";
/// CaseConfig has checked the name) as the membrane module's enums.
membrane::ElasticLaw elasticLaw(MembraneLaw law);
membrane::BendingScheme bendingScheme(const std::string& name);

/// The membrane law, moduli and bending scheme of the case (any kind with a membrane).
membrane::MembraneParameters membraneParameters(const CaseSetup& setup);

/// The case's lattice: nx, ny, nz, tau of the setup, the given geometry and OpenMP threads (no
/// force, walls at rest; the caller adds what its case drives the flow with).
lbm::LatticeConfig latticeOf(const CaseSetup& setup, lbm::Geometry geometry, int threads);

/// rbc_duct: the resting Evans-Fung disc (axis z) of radius setup.cell_radius_lu about the
/// origin, with setup.mesh_subdivisions: the membrane's reference state.
membrane::TriangleMesh restingDuctCell(const CaseSetup& setup);

/// rbc_duct: the resting cell as it enters the channel: squeezed by setup.initial_squeeze
/// along y (and stretched by its inverse along x), centred at x = nx / 2 on the duct's axis.
membrane::TriangleMesh enteringDuctCell(const CaseSetup& setup, const membrane::TriangleMesh& resting);

/// rbc_duct: the coupled solver -- duct lattice (nx, ny, nz, tau, walls on y and z), the body
/// force `body_force_lu` along x, the case's membrane on `resting`, starting at `initial`
/// (same node count), the case's coupling settings (kernel, lambda, volume drift bound, wall
/// repulsion, node mobility), `threads` OpenMP threads.
coupling::CoupledSolver makeDuctSolver(const CaseSetup& setup, const membrane::TriangleMesh& resting,
                                       membrane::TriangleMesh initial, double body_force_lu, int threads);

}  // namespace parachute::simapp
