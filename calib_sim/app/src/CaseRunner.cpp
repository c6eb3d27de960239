// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/surface/UtcTimestamp.hpp"
#include "parachute/simapp/CaseRunner.hpp"
#include "parachute/simapp/CaseSolvers.hpp"

#include <parachute/Version.hpp>
#include <parachute/coupling/CoupledSolver.hpp>
#include <parachute/lbm/DuctFlow.hpp>
#include <parachute/lbm/FluidSolver.hpp>
#include <parachute/membrane/MembraneModel.hpp>
#include <parachute/membrane/MeshFactory.hpp>
#include <parachute/membrane/OpticalTweezers.hpp>
#include <parachute/simapp/MeshQuality.hpp>
#include <parachute/simapp/RunOutput.hpp>
#include <parachute/simapp/Silhouette.hpp>
#include <parachute/simapp/SteadyState.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <numbers>
#include <tuple>

namespace parachute::simapp {
namespace {

namespace fs = std::filesystem;

/// Why a time loop ends now, or nullptr to go on: steady, or one of the run's limits. `transits`,
/// `step` and `wall_s` count from the piece's start (a resumed piece adds its earlier part).
const char* stopReason(const SteadyStateDetector& detector, const CaseConfig& c, double transits, std::int64_t step,
                       double wall_s) {
  if (detector.steady()) return "steady";
  if (transits >= c.run.max_transits) return "max_transits";
  if (c.run.max_steps > 0 && step >= c.run.max_steps) return "max_steps";
  if (wall_s >= c.run.max_wall_seconds) return "max_wall_seconds";
  return nullptr;
}
using Clock = std::chrono::steady_clock;

double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}


std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0, double e = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d, e);
  return buf;
}

nlohmann::json baseSummary(const CaseSetup& s) {
  nlohmann::json j;
  j["case"] = s.config.name;
  j["kind"] = toString(s.config.kind);
  j["source"] = s.config.source;
  j["parameters"] = toJson(s.config);
  j["setup"] = s.toJson();
  j["software_version"] = kVersion;
  j["git_commit"] = kGitCommit;
  j["started_utc"] = surface::utcTimestampNow();
  return j;
}

void say(const RunOptions& o, const std::string& line) {
  if (o.log) o.log(line);
}

const int* flatTriangles(const membrane::TriangleMesh& m) {
  static_assert(sizeof(std::array<int, 3>) == 3 * sizeof(int));
  return m.triangles.empty() ? nullptr : m.triangles.front().data();
}

void snapshot(const fs::path& out, const coupling::CoupledSolver& solver, double dx_um, const RunOptions& o,
              const char* tag = nullptr) {
  if (!o.snapshots) return;
  char name[64];
  if (tag) {
    std::snprintf(name, sizeof name, "mesh-%s.vtk", tag);
  } else {
    std::snprintf(name, sizeof name, "mesh-%09lld.vtk", static_cast<long long>(solver.steps()));
  }
  const auto& m = solver.mesh();
  const std::vector<PointVectors> vectors = {
      {"force_lu", solver.forceX().data(), solver.forceY().data(), solver.forceZ().data()},
      {"velocity_lu", solver.nodeVelocityX().data(), solver.nodeVelocityY().data(), solver.nodeVelocityZ().data()}};
  writeVtkPolyData(out / name, solver.nodeX().data(), solver.nodeY().data(), solver.nodeZ().data(), m.nodeCount(),
                   flatTriangles(m), m.triangleCount(), dx_um, vectors);
}

// The solver's health, except that its folded-triangle count (which includes single sharp
// edges along the parachute's rim, see MeshQuality.hpp) is replaced by our inversion count.
std::string divergence(const coupling::CouplingHealth& h, const MeshQuality& q) {
  coupling::CouplingHealth relaxed = h;
  relaxed.inverted_triangles = 0;
  if (!relaxed.ok()) return relaxed.describe();
  if (q.inverted_triangles > 0) {
    return std::to_string(q.inverted_triangles) + " membrane triangle(s) inverted (a triangle or a node's fan folded by > 135 deg all round)";
  }
  return {};
}

// Advances n steps one at a time, checking after each that every node is finite and inside the
// walls: the solver does not check between steps, and a non-finite node would reach its inside
// indicator. Returns an empty string, or what went wrong.
// Holds the mean velocity through a periodic duct at U by adjusting the body force (the
// pressure gradient) every few steps: F <- F (1 + gain (U / u_mean - 1)). The duct's slowest
// viscous mode decays in H^2 / (2 pi^2 nu), 20-70 steps at the shipped resolution; a gain of
// 0.1 every 5 steps integrates over ~50 steps, fast against a transit (thousands of steps).
struct FlowRateControl {
  double target = 0.0;      // U, lattice units
  double force = 0.0;       // current body force
  std::int64_t start_step = 0;  // the fluid starts at rest: no control while it spins up
  static constexpr int kEvery = 5;
  static constexpr double kGain = 0.1;
  void afterStep(coupling::CoupledSolver& solver) {
    if (solver.steps() % kEvery != 0 || solver.steps() < start_step) return;
    const double u = solver.fluid().meanVelocityX();
    if (!(u > 0.0) || !std::isfinite(u)) return;
    const double factor = std::clamp(1.0 + kGain * (target / u - 1.0), 0.9, 1.1);
    force *= factor;
    solver.fluid().setBodyForceX(force);
  }
};

std::string advanceGuarded(coupling::CoupledSolver& solver, long n, bool walls_y, double ny, double nz,
                           FlowRateControl* control = nullptr) {
  for (long k = 0; k < n; ++k) {
    solver.step(1);
    if (control) control->afterStep(solver);
    const auto X = solver.nodeX();
    const auto Y = solver.nodeY();
    const auto Z = solver.nodeZ();
    bool finite = true, inside = true;
    for (std::size_t i = 0; i < X.size(); ++i) {
      finite = finite && std::isfinite(X[i]) && std::isfinite(Y[i]) && std::isfinite(Z[i]);
      inside = inside && Z[i] > -0.5 && Z[i] < nz - 0.5 && (!walls_y || (Y[i] > -0.5 && Y[i] < ny - 0.5));
    }
    if (!finite) return "non-finite membrane node positions";
    if (!inside) return describeWallCrossing(X, Y, Z, walls_y, ny, nz);
  }
  return {};
}

// Mean velocity of the empty lattice duct for a body force (x-invariant: one slice suffices).
double emptyDuctMeanVelocity(const CaseSetup& s, double body_force, long* steps_out) {
  lbm::LatticeConfig cfg = latticeOf(s, lbm::Geometry::duct, 1);
  cfg.nx = 1;
  cfg.body_force_x = body_force;
  lbm::FluidSolver f(cfg);
  const double nu = cfg.viscosity();
  const long chunk = std::max<long>(10, std::lround(0.02 * s.ny * s.ny / nu));
  double last = 0.0;
  for (int i = 0; i < 100000; ++i) {
    f.run(chunk);
    const double m = f.meanVelocityX();
    if (i > 3 && std::abs(m - last) <= 1e-12 * std::abs(m)) break;
    last = m;
  }
  if (steps_out) *steps_out = static_cast<long>(f.steps());
  return f.meanVelocityX();
}

// The membrane's node positions as final_shape.json and progress_shape.json hold them: x
// relative to the centroid, y and z absolute, lattice units; what a later run starts from.
nlohmann::json shapeRecord(const CaseConfig& c, const coupling::CoupledSolver& solver, bool steady) {
  const auto cen = solver.centroid();
  const auto X = solver.nodeX();
  std::vector<double> xr(X.begin(), X.end());
  for (double& v : xr) v -= cen[0];
  const auto Y = solver.nodeY();
  const auto Z = solver.nodeZ();
  return {{"case", c.name}, {"resolution", c.resolution}, {"mesh_nodes", c.mesh_nodes},
          {"size_confinement", c.confinement}, {"capillary_number", c.capillary_number},
          {"steady", steady}, {"x_rel", xr},
          {"y", std::vector<double>(Y.begin(), Y.end())},
          {"z", std::vector<double>(Z.begin(), Z.end())}};
}

// ---------------------------------------------------------------------------------------------
nlohmann::json runRbcDuct(const CaseSetup& s, const fs::path& out, const RunOptions& o) {
  const CaseConfig& c = s.config;
  const auto t0 = Clock::now();
  nlohmann::json summary = baseSummary(s);

  // U: the unperturbed lattice duct's mean velocity. The series force is refined once so that
  // the empty lattice duct carries exactly U (the flow is linear in the force).
  long calib_steps = 0;
  const double u_series_force = emptyDuctMeanVelocity(s, s.body_force_lu, &calib_steps);
  const double correction = s.velocity_lu / u_series_force;
  const double body_force = s.body_force_lu * correction;
  const double U = s.velocity_lu;
  say(o, fmt("empty duct: series force gives U_lattice/U = %.6f after %.0f steps; force corrected by %.6f",
             u_series_force / U, static_cast<double>(calib_steps), correction));

  // The cell: resting Evans-Fung disc (axis z), squeezed along y to enter if needed.
  const membrane::TriangleMesh reference = restingDuctCell(s);
  membrane::TriangleMesh initial = enteringDuctCell(s, reference);
  std::string initial_state =
      "resting biconcave disc (axis z), squeezed to " + fmt("%.3f", s.initial_squeeze) + " along y";
  if (!o.initial_shape.empty()) {
    const double x0 = 0.5 * s.nx, yc = 0.5 * (s.ny - 1), zc = 0.5 * (s.nz - 1);
    const nlohmann::json shape = readJson(o.initial_shape);
    const int shape_resolution = shape.value("resolution", 0);
    if (shape_resolution <= 0 || shape.value("mesh_nodes", 0) != c.mesh_nodes ||
        shape.value("size_confinement", 0.0) != c.confinement) {
      throw CaseError("case '" + c.source + "': initial shape '" + o.initial_shape.string() +
                      "' is for another mesh or confinement (or records no resolution)");
    }
    // A shape from another lattice (grid sequencing for convergence runs): the same physical
    // shape, its lattice coordinates scaled by the ratio of the resolutions about the axis.
    const double to_lattice = static_cast<double>(c.resolution) / shape_resolution;
    const double shape_yc = 0.5 * (shape_resolution - 1);  // the duct's axis on that lattice (ny = nz = resolution)
    const auto xr = shape.at("x_rel").get<std::vector<double>>();
    const auto ya = shape.at("y").get<std::vector<double>>();
    const auto za = shape.at("z").get<std::vector<double>>();
    if (xr.size() != initial.nodeCount() || ya.size() != xr.size() || za.size() != xr.size()) {
      throw CaseError("case '" + c.source + "': initial shape '" + o.initial_shape.string() + "' has " +
                      std::to_string(xr.size()) + " nodes, the mesh " + std::to_string(initial.nodeCount()));
    }
    for (std::size_t i = 0; i < initial.nodeCount(); ++i) {
      initial.x[i] = x0 + xr[i] * to_lattice;
      initial.y[i] = yc + (ya[i] - shape_yc) * to_lattice;
      initial.z[i] = zc + (za[i] - shape_yc) * to_lattice;
    }
    // Undo the earlier run's volume drift (leakage), so it does not accumulate along a sweep
    // column: scale about the centroid to the reference volume.
    const double scale = std::cbrt(membrane::meshVolume(reference) / membrane::meshVolume(initial));
    const auto mc = membrane::meshCentroid(initial);
    for (std::size_t i = 0; i < initial.nodeCount(); ++i) {
      initial.x[i] = mc[0] + scale * (initial.x[i] - mc[0]);
      initial.y[i] = mc[1] + scale * (initial.y[i] - mc[1]);
      initial.z[i] = mc[2] + scale * (initial.z[i] - mc[2]);
    }
    initial_state = (o.initial_shape_label.empty() ? o.initial_shape.string() : o.initial_shape_label) +
                    (shape_resolution != c.resolution
                         ? ", from " + std::to_string(shape_resolution) + " nodes across H" : std::string()) +
                    ", scaled by " + fmt("%.5f", scale) + " to the reference volume";
  }
  say(o, "initial state: " + initial_state);
  coupling::CoupledSolver solver = makeDuctSolver(s, reference, std::move(initial), body_force, o.threads);

  const double dx_um = s.units.dx_m() * 1e6;
  const std::size_t n = solver.mesh().nodeCount();
  const int* tri = flatTriangles(solver.mesh());
  const std::size_t ntri = solver.mesh().triangleCount();
  SilhouetteMeter meter(c.observables.pixel_size_um, c.channel.size_um, c.observables.subpixel_offsets,
                        static_cast<unsigned>(c.observables.seed));
  // Steady when both views' Ta and eps and U_cell hold (kDuctSteadyObservables): the surface node
  // is the two views' mean, so each must be steady, not only the x-y Ta. Ta's change is absolute
  // (it passes near 0 for a parachute as wide as it is long), eps's and U_cell's relative.
  // A resumed piece counts its limits from the piece's start, but waits a few transits after
  // the fluid's restart before it may be called steady (CaseRunner.hpp, RunOptions::resume).
  const RunOptions::ResumePoint& before = o.resume;
  const double travelled = o.earlier_transits + (before.active ? before.transits : 0.0);
  const double min_transits = std::max(
      travelled > 0.0 ? std::max(c.run.min_transits - travelled, std::min(c.run.min_transits, kResumeSettleTransits))
                      : c.run.min_transits,
      o.piece_min_transits - (before.active ? before.transits : 0.0));
  SteadyStateDetector detector(kDuctSteadyObservables.size(), c.run.steady_tolerance, min_transits,
                               {true, true, false, false, false});
  const auto piece = [&](double transits, std::int64_t steps, double wall_s) {
    return std::tuple<double, std::int64_t, double>{before.transits + transits, before.steps + steps,
                                                    before.wall_seconds + wall_s};
  };
  double next_progress = o.progress_every_transits;
  nlohmann::json resumed = before.resumed;  // this piece's interruptions, this one included
  if (before.active) {
    resumed.push_back({{"transits", before.transits}, {"steps", before.steps}, {"wall_seconds", before.wall_seconds}});
  }
  // The camera looks along z; a cell rotated a quarter turn about the channel axis would show it
  // the (x, z) projection. Both are recorded: a shape with only two mirror planes looks different
  // from the two sides, and the daemon cannot tell which side it sees.
  SilhouetteMeter side_meter(c.observables.pixel_size_um, c.channel.size_um, c.observables.subpixel_offsets,
                             static_cast<unsigned>(c.observables.seed));
  std::vector<double> xu(n), yu(n), zu(n);
  FoldDetector folds(solver.mesh().triangles);
  int max_sharp = 0;
  // Where the rear rim folds onto itself the sheets may come closer than the kernel's reach
  // (4 lattice units for the 4-point kernel); nearer than that is what the record says.
  SelfApproach self_approach(solver.mesh().triangles, n, kSelfGapSearchLu);
  double min_self_gap_lu = kSelfGapSearchLu;

  TimeSeries ts;
  ts.addColumn("step", "1");
  ts.addColumn("time", "s");
  ts.addColumn("centroid", "um", 3);
  ts.addColumn("velocity", "m/s", 3);
  ts.addColumn("taylor_deformation", "1");
  ts.addColumn("confinement", "1");
  ts.addColumn("volume_drift", "1");
  ts.addColumn("steady_residual", "1");
  ts.addColumn("length", "um");
  ts.addColumn("sharp_edges", "1");
  ts.addColumn("pressure_gradient_ratio", "1");  // body force / the empty duct's, for U
  ts.addColumn("area_drift", "1");               // membrane area / the resting cell's - 1
  ts.addColumn("travel", "um");                   // distance the centroid has moved along x since rest
  ts.addColumn("taylor_deformation_xz", "1");     // Ta of the (x, z) projection, the quarter-turned view
  ts.addColumn("confinement_xz", "1");
  ts.addColumn("self_gap", "um");                 // closest approach of mesh-distant nodes, capped (summary.json)
  const auto saveSeries = [&] {
    ts.save(out / "timeseries.h5", {{"case", c.name}, {"kind", toString(c.kind)}, {"parameters", toJson(c).dump()}});
  };

  const long interval = std::max<long>(1, std::lround(s.estimated_transit_steps / c.run.samples_per_transit));
  const bool flow_control = c.channel.drive == "flow_rate";
  FlowRateControl control{U, body_force};
  double volume_restored = 0.0;  // sum of the relative volume put back by restoreVolume()
  // Spin-up from rest: the slowest duct mode decays as exp(-2 pi^2 nu t / H^2); wait 5 of them.
  control.start_step = std::lround(5.0 * s.channel_size_lu * s.channel_size_lu /
                                   (2.0 * 9.8696 * s.units.kinematicViscosity_lu()));
  snapshot(out, solver, dx_um, o);
  auto prev = solver.centroid();
  ProjectedShape shape;
  ProjectedShape side;
  double travel_lu = 0.0;
  double u_cell = 0.0;
  std::string stop_reason;
  double last_report = 0.0;
  const double vel_m_s = s.units.dx_m() / s.units.dt_s();
  for (;;) {
    const std::string broken = advanceGuarded(solver, interval, true, s.ny, s.nz, flow_control ? &control : nullptr);
    const std::int64_t step = solver.steps();
    if (!broken.empty()) {
      saveSeries();
      throw SimulationError("case '" + c.name + "' diverged at step " + std::to_string(step) + ": " + broken, step);
    }
    const coupling::CouplingHealth h = solver.health();
    const auto cen = solver.centroid();
    std::array<double, 3> vel{};
    for (int k = 0; k < 3; ++k) vel[k] = (cen[k] - prev[k]) / static_cast<double>(interval);
    travel_lu += cen[0] - prev[0];
    prev = cen;
    const MeshQuality mq = folds.check(solver.nodeX().data(), solver.nodeY().data(), solver.nodeZ().data());
    max_sharp = std::max(max_sharp, mq.sharp_edges);
    if (const std::string why = divergence(h, mq); !why.empty()) {
      saveSeries();
      snapshot(out, solver, dx_um, o, "diverged");
      throw SimulationError("case '" + c.name + "' diverged at step " + std::to_string(step) + ": " + why, step);
    }
    const auto X = solver.nodeX();
    const auto Y = solver.nodeY();
    const auto Z = solver.nodeZ();
    const SelfGap gap = self_approach.measure(X.data(), Y.data(), Z.data());
    const double self_gap_lu = gap.cappedDistance();
    min_self_gap_lu = std::min(min_self_gap_lu, self_gap_lu);
    for (std::size_t i = 0; i < n; ++i) {
      xu[i] = X[i] * dx_um;
      yu[i] = Y[i] * dx_um;
      zu[i] = Z[i] * dx_um;
    }
    shape = meter.measure(xu.data(), yu.data(), n, tri, ntri);
    side = side_meter.measure(xu.data(), zu.data(), n, tri, ntri);
    u_cell = vel[0];
    if (!std::isfinite(shape.taylor_deformation) || !std::isfinite(u_cell)) {
      saveSeries();
      throw SimulationError("case '" + c.name + "' diverged at step " + std::to_string(step) +
                                ": non-finite observables", step);
    }
    const double transit = u_cell > 0.0 ? (shape.length / dx_um) / u_cell : std::numeric_limits<double>::infinity();
    const double q[kDuctSteadyObservables.size()] = {shape.taylor_deformation, side.taylor_deformation,
                                                     shape.confinement, side.confinement, u_cell};
    detector.add(static_cast<double>(step), q, transit);
    ts.append({static_cast<double>(step), s.units.timeToPhysical(static_cast<double>(step)), cen[0] * dx_um,
               cen[1] * dx_um, cen[2] * dx_um, vel[0] * vel_m_s, vel[1] * vel_m_s, vel[2] * vel_m_s,
               shape.taylor_deformation, shape.confinement, h.volume_drift,
               std::isfinite(detector.residual()) ? detector.residual() : -1.0, shape.length,
               static_cast<double>(mq.sharp_edges), control.force / body_force, h.area_drift, travel_lu * dx_um,
               side.taylor_deformation, side.confinement, self_gap_lu * dx_um});
    if (c.run.snapshot_every_steps > 0 && step % c.run.snapshot_every_steps < interval) snapshot(out, solver, dx_um, o);
    if (c.run.restore_volume != 0) {
      const double v_before = solver.volume();
      solver.restoreVolume(solver.initialVolume());
      volume_restored += (solver.volume() - v_before) / solver.initialVolume();
      prev = solver.centroid();  // the correction is not cell motion
    }
    const double wall = secondsSince(t0);
    if (wall - last_report >= 20.0) {
      last_report = wall;
      say(o, fmt("step %.0f  transits %.2f  Ta %.4f  eps %.4f  U_cell/U %.4f", static_cast<double>(step),
                 detector.periods(), shape.taylor_deformation, shape.confinement, u_cell / U) +
                 fmt("  dp/dp0 %.4f", control.force / body_force) +
                 fmt("  residual %.2e  drift %+.2e  %.1f s", detector.residual(), h.volume_drift, wall));
    }
    const auto [piece_transits, piece_steps, piece_wall] = piece(detector.periods(), step, wall);
    if (o.progress_every_transits > 0.0 && detector.periods() >= next_progress) {
      next_progress = detector.periods() + o.progress_every_transits;
      nlohmann::json progress = shapeRecord(c, solver, detector.steady());
      progress["transits"] = piece_transits;
      progress["steps"] = piece_steps;
      progress["wall_seconds"] = piece_wall;
      progress["resumed"] = resumed;
      progress["parameters"] = toJson(c);
      progress["written_utc"] = surface::utcTimestampNow();
      // The state so far, as summary.json names it (for `parachute-sim status`).
      progress["taylor_deformation"] = shape.taylor_deformation;
      progress["confinement"] = shape.confinement;
      progress["taylor_deformation_xz"] = side.taylor_deformation;
      progress["confinement_xz"] = side.confinement;
      progress["velocity_ratio"] = u_cell / U;
      progress["residual"] = std::isfinite(detector.residual()) ? detector.residual() : 1.0;
      saveSeries();  // first: a killed run keeps its time series up to its progress shape
      writeJsonAtomically(out / kProgressShapeFile, progress);
    }
    if (const char* why = stopReason(detector, c, piece_transits, piece_steps, piece_wall)) {
      stop_reason = why;
      break;
    }
  }
  const double wall = secondsSince(t0);
  const std::int64_t steps = solver.steps();
  const auto [total_transits, total_steps, total_wall] = piece(detector.periods(), steps, wall);
  snapshot(out, solver, dx_um, o, "final");
  saveSeries();

  const double ratio = u_cell / U;
  summary["status"] = detector.steady() ? "steady" : "unsteady";
  summary["stop_reason"] = stop_reason;
  summary["steady"] = detector.steady();
  summary["capillary_number"] = c.capillary_number;
  summary["size_confinement"] = c.confinement;
  summary["confinement"] = shape.confinement;
  summary["taylor_deformation"] = shape.taylor_deformation;
  summary["taylor_pixel_spread"] = shape.taylor_spread;
  summary["taylor_deformation_xz"] = side.taylor_deformation;
  summary["confinement_xz"] = side.confinement;
  summary["travel_um"] = travel_lu * dx_um;
  summary["area_drift"] = solver.health().area_drift;
  summary["velocity_ratio"] = ratio;
  summary["cell_capillary_number"] = c.capillary_number * ratio;
  summary["cell_velocity_m_s"] = u_cell * vel_m_s;
  summary["mean_velocity_m_s"] = U * vel_m_s;
  summary["residual"] = std::isfinite(detector.residual()) ? detector.residual() : 1.0;
  {
    nlohmann::json names = nlohmann::json::array(), per = nlohmann::json::object();
    for (std::size_t k = 0; k < kDuctSteadyObservables.size(); ++k) {
      names.push_back(kDuctSteadyObservables[k]);
      const double r = detector.residuals()[k];
      per[kDuctSteadyObservables[k]] = std::isfinite(r) ? r : 1.0;
    }
    summary["steady_observables"] = names;
    summary["residuals"] = per;
  }
  summary["transits"] = total_transits;
  summary["min_transits_this_part"] = min_transits;  // run.min_transits less the transits travelled before
  summary["steps"] = total_steps;
  summary["sample_interval_steps"] = interval;
  summary["wall_seconds"] = total_wall;
  summary["mlups"] = lbm::FluidSolver::mlups(solver.fluid().fluidNodes(), steps, wall);  // this part's own
  if (before.active) summary["resumed"] = resumed;
  summary["threads"] = o.threads;
  summary["volume_drift"] = solver.health().volume_drift;
  {
    const MeshQuality mq = folds.check(solver.nodeX().data(), solver.nodeY().data(), solver.nodeZ().data());
    summary["sharp_edges"] = mq.sharp_edges;
    summary["max_sharp_edges"] = max_sharp;
    summary["max_dihedral_deg"] = mq.max_dihedral_deg;
    const SelfGap gap = self_approach.measure(solver.nodeX().data(), solver.nodeY().data(), solver.nodeZ().data());
    summary["self_gap"] = selfGapRecord(gap, dx_um);
    summary["min_self_gap_lu"] = min_self_gap_lu;
  }
  const auto cen = solver.centroid();
  summary["centroid_offset_over_h"] = {(cen[1] - 0.5 * (s.ny - 1)) / s.channel_size_lu,
                                       (cen[2] - 0.5 * (s.nz - 1)) / s.channel_size_lu};
  summary["length_over_h"] = shape.length / c.channel.size_um;
  summary["width_over_h"] = shape.width / c.channel.size_um;
  summary["drive"] = c.channel.drive;
  summary["volume_restored"] = volume_restored;
  summary["mean_flow_over_u"] = solver.fluid().meanVelocityX() / U;
  summary["pressure_gradient_ratio"] = control.force / body_force;
  summary["empty_duct"] = {{"series_force_lu", s.body_force_lu}, {"force_lu", body_force},
                           {"correction", correction}, {"steps", calib_steps}};
  summary["silhouette_xy_over_h"] = meter.outline(xu.data(), yu.data(), n, tri, ntri);
  summary["initial_state"] = initial_state;
  writeJsonAtomically(out / "final_shape.json", shapeRecord(c, solver, detector.steady()));
  std::error_code no_progress;
  fs::remove(out / kProgressShapeFile, no_progress);  // the final shape supersedes it
  summary["finished_utc"] = surface::utcTimestampNow();
  return summary;
}

// ---------------------------------------------------------------------------------------------
nlohmann::json runCapsuleShear(const CaseSetup& s, const fs::path& out, const RunOptions& o) {
  const CaseConfig& c = s.config;
  const auto t0 = Clock::now();
  nlohmann::json summary = baseSummary(s);
  const double a = s.cell_radius_lu;
  membrane::TriangleMesh reference = membrane::makeIcosphere(s.mesh_subdivisions, a);
  membrane::TriangleMesh initial = reference;
  membrane::translateMesh(initial, 0.5 * (s.nx - 1), 0.5 * (s.ny - 1), 0.5 * (s.nz - 1));
  membrane::MembraneModel model(reference, membraneParameters(s));
  lbm::LatticeConfig lattice = latticeOf(s, lbm::Geometry::shear_planes, o.threads);
  lattice.wall_velocity = s.velocity_lu;
  coupling::CouplingConfig cc;
  cc.kernel_points = c.lattice.kernel_points;
  cc.viscosity_ratio = c.viscosity_ratio;
  cc.max_volume_drift = c.run.max_volume_drift;
  coupling::CoupledSolver solver(lattice, std::move(model), std::move(initial), cc);

  const std::size_t n = solver.mesh().nodeCount();
  const int* tri = flatTriangles(solver.mesh());
  const std::size_t ntri = solver.mesh().triangleCount();
  // D from the projection on the shear plane (x, z), at a/20 pixels.
  SilhouetteMeter meter(a / 20.0, 2.0 * a, 4, static_cast<unsigned>(1));
  SteadyStateDetector detector(1, c.run.steady_tolerance, c.run.min_transits);
  FoldDetector folds(solver.mesh().triangles);
  const double strain_steps = s.estimated_transit_steps;  // 1 / gamma_dot
  const long interval = std::max<long>(1, std::lround(strain_steps / c.run.samples_per_transit));
  TimeSeries ts;
  ts.addColumn("step", "1");
  ts.addColumn("strain", "1");
  ts.addColumn("taylor_deformation", "1");
  ts.addColumn("inclination", "rad");
  ts.addColumn("volume_drift", "1");
  const auto saveSeries = [&] {
    ts.save(out / "timeseries.h5", {{"case", c.name}, {"kind", toString(c.kind)}, {"parameters", toJson(c).dump()}});
  };
  snapshot(out, solver, 1.0, o);
  ProjectedShape shape;
  std::string stop_reason;
  double last_report = 0.0;
  for (;;) {
    const std::string broken = advanceGuarded(solver, interval, false, s.ny, s.nz);
    const std::int64_t step = solver.steps();
    if (!broken.empty()) {
      saveSeries();
      throw SimulationError("case '" + c.name + "' diverged at step " + std::to_string(step) + ": " + broken, step);
    }
    const coupling::CouplingHealth h = solver.health();
    const MeshQuality mq = folds.check(solver.nodeX().data(), solver.nodeY().data(), solver.nodeZ().data());
    if (const std::string why = divergence(h, mq); !why.empty()) {
      saveSeries();
      snapshot(out, solver, 1.0, o, "diverged");
      throw SimulationError("case '" + c.name + "' diverged at step " + std::to_string(step) + ": " + why, step);
    }
    shape = meter.measure(solver.nodeX().data(), solver.nodeZ().data(), n, tri, ntri);
    const double q[1] = {shape.taylor_deformation};
    detector.add(static_cast<double>(step), q, strain_steps);
    ts.append({static_cast<double>(step), step / strain_steps, shape.taylor_deformation, shape.orientation_rad,
               h.volume_drift});
    if (c.run.snapshot_every_steps > 0 && step % c.run.snapshot_every_steps < interval) snapshot(out, solver, 1.0, o);
    const double wall = secondsSince(t0);
    if (wall - last_report >= 20.0) {
      last_report = wall;
      say(o, fmt("step %.0f  strain %.2f  D %.4f  residual %.2e  %.1f s", static_cast<double>(step),
                 step / strain_steps, shape.taylor_deformation, detector.residual(), wall));
    }
    if (const char* why = stopReason(detector, c, detector.periods(), step, wall)) {
      stop_reason = why;
      break;
    }
  }
  const double wall = secondsSince(t0);
  snapshot(out, solver, 1.0, o, "final");
  saveSeries();
  const double nu_s = c.membrane.law == MembraneLaw::skalak ? c.membrane.C / (1.0 + c.membrane.C) : 0.5;
  summary["status"] = detector.steady() ? "steady" : "unsteady";
  summary["stop_reason"] = stop_reason;
  summary["steady"] = detector.steady();
  summary["capillary_number"] = c.capillary_number;
  summary["capillary_number_young"] = c.capillary_number / (2.0 * (1.0 + nu_s));
  summary["taylor_deformation"] = shape.taylor_deformation;
  summary["small_deformation_law"] = 1.25 * (2.0 + nu_s) / (1.0 + nu_s) * c.capillary_number;
  summary["inclination_deg"] = shape.orientation_rad * 180.0 / std::numbers::pi;
  summary["residual"] = std::isfinite(detector.residual()) ? detector.residual() : 1.0;
  summary["strain"] = static_cast<double>(solver.steps()) / strain_steps;
  summary["steps"] = solver.steps();
  summary["wall_seconds"] = wall;
  summary["mlups"] = lbm::FluidSolver::mlups(solver.fluid().fluidNodes(), solver.steps(), wall);
  summary["threads"] = o.threads;
  summary["volume_drift"] = solver.health().volume_drift;
  summary["finished_utc"] = surface::utcTimestampNow();
  return summary;
}

// ---------------------------------------------------------------------------------------------
nlohmann::json runRbcStretch(const CaseSetup& s, const fs::path& out, const RunOptions& o) {
  const CaseConfig& c = s.config;
  const auto t0 = Clock::now();
  nlohmann::json summary = baseSummary(s);
  membrane::TweezersConfig t;
  t.subdivisions = s.mesh_subdivisions;
  t.radius_r0_um = c.cell.radius_um;
  t.shear_modulus_uN_m = c.membrane.shear_modulus_uN_m;
  t.law = elasticLaw(c.membrane.law);
  t.area_dilation_ratio = c.membrane.C;
  t.bending_modulus_J = s.bending_modulus_J;
  t.bending_scheme = bendingScheme(c.membrane.bending_scheme);
  // Reduced penalties: k_V R0 / mu_s, k_A / mu_s (pN/um^2 and uN/m).
  t.volume_modulus_pN_um2 = c.membrane.volume_modulus * c.membrane.shear_modulus_uN_m / c.cell.radius_um;
  t.global_area_modulus_uN_m = c.membrane.global_area_modulus * c.membrane.shear_modulus_uN_m;
  t.contact_diameter_um = c.tweezers.contact_diameter_um;
  t.contact_fraction = c.tweezers.contact_fraction;
  t.forces_pN = c.tweezers.forces_pN;
  say(o, fmt("optical tweezers: %.0f forces, mu_s %.3g uN/m, kV %.4g pN/um^2", static_cast<double>(t.forces_pN.size()),
             t.shear_modulus_uN_m, t.volume_modulus_pN_um2));
  const auto points = membrane::runOpticalTweezers(t);
  const auto& mills = membrane::millsReferenceData();
  nlohmann::json rows = nlohmann::json::array();
  bool all_converged = true;
  double worst = 0.0;
  for (const auto& p : points) {
    nlohmann::json r = {{"force_pN", p.force_pN},           {"axial_um", p.axial_diameter_um},
                        {"transverse_um", p.transverse_diameter_um}, {"thickness_um", p.thickness_z_um},
                        {"volume_drift", p.volume_drift},    {"converged", p.converged},
                        {"iterations", p.iterations}};
    for (const auto& m : mills) {
      if (std::abs(m.force_pN - p.force_pN) < 0.5) {
        r["mills_axial_um"] = m.axial_um;
        r["mills_transverse_um"] = m.transverse_um;
        r["axial_deviation"] = p.axial_diameter_um / m.axial_um - 1.0;
        r["transverse_deviation"] = p.transverse_diameter_um / m.transverse_um - 1.0;
        worst = std::max({worst, std::abs(p.axial_diameter_um / m.axial_um - 1.0),
                          std::abs(p.transverse_diameter_um / m.transverse_um - 1.0)});
      }
    }
    all_converged = all_converged && p.converged;
    say(o, fmt("F %6.1f pN: axial %.3f um, transverse %.3f um", p.force_pN, p.axial_diameter_um,
               p.transverse_diameter_um) + (p.converged ? "" : " (not converged)"));
    rows.push_back(std::move(r));
  }
  summary["status"] = all_converged ? "steady" : "unsteady";
  summary["steady"] = all_converged;
  summary["points"] = rows;
  summary["contact_diameter_um"] = t.contact_diameter_um;
  summary["contact_nodes"] = points.empty() ? 0 : points.front().contact_nodes;
  summary["contact_area_um2"] = points.empty() ? 0.0 : points.front().contact_area_um2;
  summary["worst_deviation_from_mills"] = worst;
  summary["wall_seconds"] = secondsSince(t0);
  summary["finished_utc"] = surface::utcTimestampNow();
  (void)out;
  return summary;
}

// ---------------------------------------------------------------------------------------------
nlohmann::json runDuctPoiseuille(const CaseSetup& s, const fs::path& out, const RunOptions& o) {
  const CaseConfig& c = s.config;
  const auto t0 = Clock::now();
  nlohmann::json summary = baseSummary(s);
  lbm::LatticeConfig cfg = latticeOf(s, lbm::Geometry::duct, o.threads);
  cfg.body_force_x = s.body_force_lu;
  lbm::FluidSolver f(cfg);
  const double nu = cfg.viscosity();
  const double viscous_steps = s.ny * s.ny / nu;
  const long interval = std::max<long>(1, std::lround(viscous_steps / c.run.samples_per_transit));
  TimeSeries ts;
  ts.addColumn("step", "1");
  ts.addColumn("mean_velocity", "m/s");
  double last = 0.0;
  double residual = std::numeric_limits<double>::infinity();
  bool steady = false;
  const double vel_m_s = s.units.dx_m() / s.units.dt_s();
  for (;;) {
    f.run(interval);
    if (!f.isFinite()) {
      throw SimulationError("case '" + c.name + "' diverged at step " + std::to_string(f.steps()) +
                                ": non-finite fluid velocity", f.steps());
    }
    const double m = f.meanVelocityX();
    ts.append({static_cast<double>(f.steps()), m * vel_m_s});
    residual = std::abs(m - last) / std::abs(m);
    last = m;
    if (residual < c.run.steady_tolerance) {
      steady = true;
      break;
    }
    if (f.steps() / viscous_steps >= c.run.max_transits) break;
    if (c.run.max_steps > 0 && f.steps() >= c.run.max_steps) break;
    if (secondsSince(t0) >= c.run.max_wall_seconds) break;
  }
  const int n = s.ny;
  const double cc = 0.5 * (n - 1);
  double num = 0.0, den = 0.0;
  for (int z = 0; z < n; ++z) {
    for (int y = 0; y < n; ++y) {
      const double u = f.velocityX(0, y, z);
      const double us = lbm::ductVelocity(y - cc, z - cc, n, n, s.body_force_lu, nu);
      num += (u - us) * (u - us);
      den += us * us;
    }
  }
  double centre;
  const int h = n / 2;
  if (n % 2 == 1) {
    centre = f.velocityX(0, h, h);
  } else {  // even about the axis: quartic extrapolation from the four nodes around it
    const double a = f.velocityX(0, h, h), b = f.velocityX(0, h + 1, h), d = f.velocityX(0, h + 1, h + 1);
    centre = (81.0 * a - 18.0 * b + d) / 64.0;
  }
  const double mean = f.meanVelocityX();
  const double wall = secondsSince(t0);
  ts.save(out / "timeseries.h5", {{"case", c.name}, {"kind", toString(c.kind)}, {"parameters", toJson(c).dump()}});
  summary["status"] = steady ? "steady" : "unsteady";
  summary["steady"] = steady;
  summary["residual"] = residual;
  summary["u_max_over_mean"] = centre / mean;
  summary["u_max_over_mean_series"] = 2.0963;
  summary["profile_l2_error"] = std::sqrt(num / den);
  summary["mean_over_series"] = mean / s.velocity_lu;
  summary["mean_velocity_m_s"] = mean * vel_m_s;
  summary["steps"] = f.steps();
  summary["wall_seconds"] = wall;
  summary["mlups"] = lbm::FluidSolver::mlups(f.fluidNodes(), f.steps(), wall);
  summary["threads"] = o.threads;
  summary["finished_utc"] = surface::utcTimestampNow();
  say(o, fmt("u_max/U %.5f (series 2.0963), profile L2 error %.3e, U/U_series %.6f, %.1f MLUPS",
             centre / mean, std::sqrt(num / den), mean / s.velocity_lu, summary["mlups"].get<double>()));
  return summary;
}

}  // namespace

bool steadyUnderTheDuctCriterion(const nlohmann::json& summary) {
  if (!summary.value("steady", false) || summary.value("status", std::string()) != "steady") return false;
  if (!summary.contains("steady_observables") || !summary["steady_observables"].is_array()) return false;
  const auto& names = summary["steady_observables"];
  if (names.size() != kDuctSteadyObservables.size()) return false;
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (!names[k].is_string() || names[k].get<std::string>() != kDuctSteadyObservables[k]) return false;
  }
  return true;
}

int earlierPieces(const fs::path& case_dir) {
  int k = 0;
  while (fs::exists(case_dir / ("summary-" + std::to_string(k + 1) + ".json"))) ++k;
  return k;
}

RunOptions::ResumePoint resumePointFrom(const fs::path& progress_file) {
  RunOptions::ResumePoint r;
  try {
    const nlohmann::json p = readJson(progress_file);
    r.transits = p.at("transits").get<double>();
    r.steps = p.at("steps").get<std::int64_t>();
    r.wall_seconds = p.at("wall_seconds").get<double>();
    r.resumed = p.value("resumed", nlohmann::json::array());
    r.parameters = p.value("parameters", nlohmann::json());
  } catch (const std::exception& e) {
    throw CaseError("progress file '" + progress_file.string() + "' is unreadable or incomplete: " + e.what());
  }
  r.active = true;
  return r;
}

nlohmann::json runCase(const CaseSetup& setup, const fs::path& out_dir, const RunOptions& options) {
  const auto wall0 = Clock::now();
  const double cpu0 = processCpuSeconds();
  fs::create_directories(out_dir);
  writeTextAtomically(out_dir / "case.toml", toToml(setup.config));
  for (const auto& line : setup.describe()) say(options, line);
  nlohmann::json summary;
  switch (setup.config.kind) {
    case CaseKind::rbc_duct: summary = runRbcDuct(setup, out_dir, options); break;
    case CaseKind::capsule_shear: summary = runCapsuleShear(setup, out_dir, options); break;
    case CaseKind::rbc_stretch: summary = runRbcStretch(setup, out_dir, options); break;
    case CaseKind::duct_poiseuille: summary = runDuctPoiseuille(setup, out_dir, options); break;
  }
  // What this call cost, whatever the piece's totals above: the CPU time of all the process's
  // threads, and the wall time it took (their ratio is how much of the machine the run had; a
  // rank stopped with SIGSTOP counts in the wall time only).
  summary["cpu_seconds_this_part"] = processCpuSeconds() - cpu0;
  summary["wall_seconds_this_part"] = secondsSince(wall0);
  writeJsonAtomically(out_dir / "summary.json", summary);
  return summary;
}

}  // namespace parachute::simapp
