// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One deformable cell in a lattice Boltzmann fluid, coupled by the immersed-boundary method.
// Everything is in lattice units: positions in lattice spacings, time in steps, forces in
// lattice force units; the membrane model must have been built with lattice-unit moduli.
//
// One step():
//   1. membrane forces from the node positions X(t)            (MembraneModel::computeForces)
//      plus the short-range wall repulsion, when configured
//   2. spread them to the lattice force field                    (Peskin kernel)
//   3. one fluid step with that force (+ the uniform body force)
//   4. interpolate the fluid velocity u(t) to the nodes
//   5. move the nodes: X(t+1) = X(t) + u(X(t)) (explicit Euler, dt = 1)
// and, every indicator_interval steps when viscosity_ratio != 1, the inside indicator and the
// local viscosity are recomputed from the new positions.
//
// Node positions are unwrapped along x (a cell that has travelled 3 box lengths has x ~ 3 nx);
// the lattice wraps them. step() allocates nothing and never throws; health() tells whether
// the membrane is still sound, so the driver can stop with an error naming the step.
// Not thread-safe per object. The fluid step uses its LatticeConfig::threads; the membrane
// forces and the immersed-boundary transfers use the MembraneModel's setThreads() (the
// same bits with any number of threads).

#include <parachute/coupling/DeltaKernel.hpp>
#include <parachute/lbm/FluidSolver.hpp>
#include <parachute/lbm/LatticeConfig.hpp>
#include <parachute/membrane/MembraneModel.hpp>
#include <parachute/membrane/TriangleMesh.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace parachute::coupling {

struct CouplingConfig {
  int kernel_points = 4;          ///< Peskin kernel: 2, 3 or 4 support points
  double viscosity_ratio = 1.0;   ///< lambda = eta_inside / eta_outside (> 0)
  int indicator_interval = 20;    ///< steps between indicator updates (>= 1; unused if lambda = 1)
  /// health() reports a problem when |V/V0 - 1| exceeds this (V: enclosed mesh volume).
  double max_volume_drift = 0.05;
  /// Short-range wall repulsion (0 = off): a node closer than wall_repulsion_range lattice
  /// spacings to a wall is pushed away along the wall normal with the force
  /// wall_repulsion_force * (range / d - 1) (lattice force units; d = distance to the half-way
  /// wall, floored at range / 20). It stands in for the lubrication film that a lattice this
  /// coarse cannot resolve, and vanishes with the range as the lattice is refined.
  double wall_repulsion_range = 0.0;
  double wall_repulsion_force = 0.0;
  /// Local node mobility m >= 0 (lattice units: velocity per force; 0 = off, the classical
  /// method): each node moves with u(X) + m F. The interpolated velocity u(X) is smooth on the
  /// kernel's scale, so membrane forces that vary from node to node (mesh-scale modes) move no
  /// node and never relax; m F lets them relax locally. Experimental (simulator-log.md).
  double node_mobility = 0.0;
  /// Throws std::invalid_argument naming the field and value.
  void validate() const;
};

/// State of the coupled run after the last step, for the driver's divergence check.
struct CouplingHealth {
  bool finite = true;              ///< no NaN/inf in node positions, node forces or the fluid
  int inverted_triangles = 0;      ///< folded triangles (membrane::MembraneModel::check)
  int escaped_nodes = 0;           ///< nodes beyond a wall (outside the fluid box)
  double volume_drift = 0.0;       ///< V/V0 - 1
  double area_drift = 0.0;         ///< A/A0 - 1
  double max_volume_drift = 0.05;  ///< the bound from CouplingConfig
  double max_speed = 0.0;          ///< largest fluid speed (lattice units), Ma = max_speed sqrt(3)
  bool ok() const noexcept {
    return finite && inverted_triangles == 0 && escaped_nodes == 0 &&
           volume_drift <= max_volume_drift && volume_drift >= -max_volume_drift;
  }
  /// One line saying what is wrong ("" when ok()), e.g.
  /// "membrane volume drifted by +6.2 % (bound 5 %)"; the driver adds the case and the step.
  std::string describe() const;
};

class CoupledSolver {
 public:
  /// Takes ownership of the membrane model and the initial node positions (lattice units,
  /// inside the fluid box: 0 <= y < ny etc. in wall directions). Throws std::invalid_argument
  /// if a config is invalid, the mesh is empty, its node count differs from the model's, or a
  /// node lies outside the fluid along a wall direction.
  CoupledSolver(const lbm::LatticeConfig& lattice, membrane::MembraneModel model,
                membrane::TriangleMesh initial_positions, const CouplingConfig& coupling);
  ~CoupledSolver();
  CoupledSolver(CoupledSolver&&) noexcept;
  CoupledSolver& operator=(CoupledSolver&&) noexcept;

  /// Advances n coupled steps (see the file comment). No allocation, no exceptions.
  void step(int n = 1) noexcept;
  std::int64_t steps() const noexcept;

  /// Current node positions, unwrapped along x (lattice units).
  std::span<const double> nodeX() const noexcept;
  std::span<const double> nodeY() const noexcept;
  std::span<const double> nodeZ() const noexcept;
  /// Mesh with the current positions (triangles as given at construction).
  const membrane::TriangleMesh& mesh() const noexcept;
  /// Nodal forces of the last step, membrane plus wall repulsion (lattice units).
  std::span<const double> forceX() const noexcept;
  std::span<const double> forceY() const noexcept;
  std::span<const double> forceZ() const noexcept;
  /// Node velocities of the last step (lattice units).
  std::span<const double> nodeVelocityX() const noexcept;
  std::span<const double> nodeVelocityY() const noexcept;
  std::span<const double> nodeVelocityZ() const noexcept;

  /// Volume centroid of the closed mesh (unwrapped x), lattice units.
  std::array<double, 3> centroid() const noexcept;
  /// Rate of change of centroid() over the last step (lattice units per step); zero before
  /// the first step.
  std::array<double, 3> centroidVelocity() const noexcept;
  /// Enclosed volume of the mesh now, and at construction (lattice units^3).
  double volume() const noexcept;
  double initialVolume() const noexcept;

  /// Moves every node along its vertex normal (area-weighted, unit length) by one common
  /// distance d = (target - V) / A, which brings the enclosed volume to `target_volume` to first
  /// order in d (the driver passes initialVolume()), and updates centroid()
  /// (centroidVelocity() is left as it was). The
  /// immersed-boundary velocity is not exactly divergence-free at the membrane, so a cell
  /// slowly leaks (coupling.md); call this between steps, every few hundred steps. Returns d
  /// (lattice units, > 0 when the cell had lost volume). No allocation, no exceptions.
  double restoreVolume(double target_volume) noexcept;

  /// Mean velocity U of the unperturbed duct flow for the configured body force (analytic
  /// series with the half-way walls, viscosity of the outer fluid); 0 for other geometries.
  double unperturbedMeanVelocityX() const noexcept;

  /// Health after the last step: one pass over nodes, triangles and the fluid. Allocates a
  /// little (membrane::MembraneModel::check): call it every few hundred steps, not every step.
  CouplingHealth health() const;

  /// Indicator (1 inside the cell) per fluid field node, as of its last update; empty when
  /// lambda = 1 (no indicator is kept).
  std::span<const double> insideIndicator() const noexcept;

  const lbm::FluidSolver& fluid() const noexcept;
  lbm::FluidSolver& fluid() noexcept;
  const membrane::MembraneModel& membrane() const noexcept;
  const CouplingConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace parachute::coupling
