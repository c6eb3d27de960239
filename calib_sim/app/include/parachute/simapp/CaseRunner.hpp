// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Runs one case to its end and writes its output folder (RunOutput.hpp):
//   duct_poiseuille  empty duct to steady state; u_max/U and the profile against the series
//   capsule_shear    spherical capsule between moving walls; D = (L - B)/(L + B) of the
//                    projection on the shear plane (x-z), reported as taylor_deformation
//   rbc_stretch      optical tweezers (membrane::runOpticalTweezers); diameters vs Mills 2004
//   rbc_duct         the measurement case; Ta, eps, U_cell/U, Ca_cell of the x-y projection
// The returned JSON is what summary.json holds. A run that diverges (NaN, inverted triangles,
// volume drift beyond run.max_volume_drift) throws SimulationError naming the case and the step,
// after writing the time series so far and a final snapshot.
//
// Blocking; uses `threads` OpenMP threads. Not reentrant on the same output folder.

#include <parachute/simapp/CaseSetup.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace parachute::simapp {

/// A run that diverged; the message names the case and the step.
class SimulationError : public std::runtime_error {
 public:
  SimulationError(const std::string& what, std::int64_t step) : std::runtime_error(what), step_(step) {}
  std::int64_t step() const noexcept { return step_; }

 private:
  std::int64_t step_;
};

struct RunOptions {
  int threads = 1;                                   ///< OpenMP threads for fluid and membrane
  std::function<void(const std::string&)> log;       ///< progress lines (may be empty)
  bool snapshots = true;                             ///< write mesh-*.vtk
  /// rbc_duct: start the membrane from this shape (a final_shape.json of an earlier run with the
  /// same confinement and mesh; from another resolution its lattice coordinates are rescaled, for
  /// grid sequencing) instead of the resting disc; the fluid still starts at rest. Empty: resting
  /// disc. Recorded in summary.json as initial_state. CaseError for another mesh or confinement.
  std::filesystem::path initial_shape;
  std::string initial_shape_label;                   ///< e.g. "steady shape of case-0003"
  /// rbc_duct: every this many transits, write out_dir/progress_shape.json (final_shape.json's
  /// fields, plus the piece's transits, steps and wall seconds so far and the case's parameters),
  /// and the time series so far to timeseries.h5, so that a run killed part-way (a session's
  /// end) can go on from there and keeps its record. 0: never. The progress shape is removed once
  /// the run has written final_shape.json.
  double progress_every_transits = 0.0;
  /// rbc_duct: transits the case travelled in its earlier, finished pieces (an extension of an
  /// unsteady case): run.min_transits counts them, so the piece need not wait the full minimum
  /// again, but it still waits kResumeSettleTransits (or run.min_transits if smaller) after the
  /// fluid's restart. run.max_transits stays per piece. 0: a first piece.
  double earlier_transits = 0.0;
  /// rbc_duct: this piece itself must travel at least this many transits (from its start, across
  /// interruptions) before it may be called steady, whatever the case travelled before: a
  /// confirmation piece (SweepOptions::confirm_cases). 0: no such minimum.
  double piece_min_transits = 0.0;
  /// rbc_duct: this run continues a piece that was interrupted after `transits` transits,
  /// `steps` steps and `wall_seconds` (from its progress_shape.json, given as initial_shape): the
  /// limits run.min_transits, run.max_transits, run.max_steps and run.max_wall_seconds count
  /// from the piece's start, and summary.json's transits, steps and wall_seconds are the piece's
  /// totals (mlups is this part's own), with each interruption listed under "resumed". The
  /// resumed part still waits kResumeSettleTransits (or run.min_transits if smaller) before it
  /// may call the run steady: the fluid starts from rest around the shape.
  struct ResumePoint {
    bool active = false;
    double transits = 0.0;
    std::int64_t steps = 0;
    double wall_seconds = 0.0;
    nlohmann::json resumed = nlohmann::json::array();  ///< earlier interruptions of this piece
    nlohmann::json parameters;  ///< the case parameters the progress file was written with
  } resume;
};

/// Transits a resumed piece runs before the steady test may end it (see RunOptions::resume).
inline constexpr double kResumeSettleTransits = 3.0;

/// rbc_duct: the progress file that RunOptions::progress_every_transits writes.
inline constexpr const char* kProgressShapeFile = "progress_shape.json";

/// The finished pieces of a sweep case kept before its current one: case_dir/summary-1.json …
/// summary-K.json (an extension renames the previous piece's summary.json to the next of these).
int earlierPieces(const std::filesystem::path& case_dir);

/// Reads out_dir/progress_shape.json into a ResumePoint (and its "resumed" list). Throws
/// CaseError naming the file if it is unreadable or lacks the fields.
RunOptions::ResumePoint resumePointFrom(const std::filesystem::path& progress_file);

/// rbc_duct: the observables that must all hold, over one transit, for a run to be steady, in
/// summary.json's "steady_observables" order (x-y and x-z views' Ta and eps, then U_cell). Until
/// 2026-12-17 only the x-y Ta and U_cell were checked; such runs met the criterion while eps and
/// the x-z view still drifted by 0.3-1 % per transit (simulator-log.md, "Session of 2026-12-17, night", point 1).
inline constexpr std::array<const char*, 5> kDuctSteadyObservables = {
    "taylor_deformation", "taylor_deformation_xz", "confinement", "confinement_xz", "cell_velocity"};

/// True when an rbc_duct summary.json says steady under today's criterion: status steady and
/// its "steady_observables" are kDuctSteadyObservables. An older summary (steady on Ta and U_cell
/// alone) is not, and a sweep with extend_unsteady continues it.
bool steadyUnderTheDuctCriterion(const nlohmann::json& summary);

/// Runs the case and writes out_dir/{summary.json, timeseries.h5, mesh-*.vtk, case.toml} and,
/// for rbc_duct, final_shape.json (node positions: x relative to the centroid, y and z absolute,
/// lattice units) that a later run can start from.
/// summary.json is written last, atomically. Throws CaseError (bad set-up), SimulationError
/// (divergence), std::runtime_error (I/O).
nlohmann::json runCase(const CaseSetup& setup, const std::filesystem::path& out_dir, const RunOptions& options);

}  // namespace parachute::simapp
