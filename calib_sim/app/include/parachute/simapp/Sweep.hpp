// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A sweep: one base case run over a grid of capillary_number x confinement (the surface's
// axes). The grid is size-major: case index = size_index * n_ca + ca_index, folder
// DIR/case-<index, 4 digits>. DIR/sweep.json records the grid and the base case so that
// `parachute-sim surface DIR` can build the surface and a restart can check it continues the
// same sweep.
//
// Sweep file (TOML):
//   base_case = "rbc_duct.toml"          # relative to the sweep file
//   name = "rbc-default"                 # optional, default: file stem
//   description = "..."                  # optional
//   set = ["resolution=20"]              # optional overrides applied to every case
//   [capillary_number]                   # each axis: values = [...]  or  from/to/count/spacing
//   from = 0.2
//   to = 1.6
//   count = 8
//   spacing = "log"                      # or "linear"
//   [confinement]
//   values = [0.8, 0.9, 1.0, 1.1, 1.2, 1.3]
//
// Resumability: a case whose summary.json exists (written atomically as its last act) is
// finished and skipped, provided its recorded parameters equal the sweep's; otherwise the
// sweep stops with an error rather than mix two sweeps. Unfinished cases start again.
// A case that diverges gets a summary with status "diverged" (and is not retried).
//
// Distribution: the pending work is a list of units, each the cases of one size column (with
// continuation, which needs a column's cases in decreasing Ca on one rank) or one case (without
// continuation, and for extensions of unsteady cases), ordered by estimated cost, largest first.
// Every rank walks the same list and runs a unit only after claiming it: it creates
// DIR/.claims/<run token>/<unit> with O_CREAT|O_EXCL (atomic on a local file system and on
// NFS v3 or later, the cluster case), so a rank that finishes early takes the next unclaimed
// unit instead of idling while another rank still has a column of expensive cases. The run
// token is made by rank 0 and broadcast (parachute-sim does it over MPI); claims under any
// other token are a killed run's and mean nothing (rank 0 removes them). Rank 0 holds
// DIR/.claims/lock (SweepFolderLock) while the run lasts, so a second run into the folder stops. Units: "column-<i>",
// "case-XXXX.piece-<k>", "refine-<N>-case-XXXX". Two sweeps must not run into one folder at once.
// Each rank runs its units one after another with `threads` OpenMP threads.

#include <parachute/simapp/CaseConfig.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace parachute::simapp {

struct SweepCase {
  int index = 0;
  int size_index = 0;
  int ca_index = 0;
  double capillary_number = 0.0;
  double confinement = 0.0;
  std::string folder;  ///< "case-0007"
};

struct SweepPlan {
  std::string source;                    ///< sweep file
  std::string name;
  std::string description;
  std::filesystem::path base_case;       ///< resolved path
  std::vector<std::string> overrides;    ///< file's `set` then the CLI's --set
  std::vector<double> capillary_axis;    ///< increasing
  std::vector<double> size_axis;         ///< increasing
  std::vector<SweepCase> cases;          ///< size-major

  /// The case configuration of one grid point (base case + overrides + the point's values).
  CaseConfig caseConfig(const SweepCase& c) const;
  nlohmann::json toJson() const;
};

/// Reads a sweep file; `cli_overrides` are appended to its `set`. Every case is parsed and
/// validated up front (with its lattice set-up), so a bad grid point fails before anything runs.
/// Throws CaseError naming the sweep file and the key.
SweepPlan loadSweep(const std::filesystem::path& file, const std::vector<std::string>& cli_overrides = {});

struct SweepOptions {
  int rank = 0;
  int ranks = 1;
  /// Rank 0 takes the folder's SweepFolderLock for the run (false: the caller holds it already).
  bool lock_folder = true;
  /// The same on every rank of one run, different for every run (newSweepRunToken() on rank 0,
  /// broadcast). Empty: runSweep makes one, which only a single rank may do (CaseError otherwise).
  std::string run_token;
  int threads = 1;
  std::function<void(const std::string&)> log;  ///< progress lines, prefixed with the rank
  bool snapshots = true;
  /// Start each case (but the first of its size column) from the final shape of the case with
  /// the next larger Ca in its column, when that one has finished (rescaled to the reference
  /// volume, so leakage does not accumulate along the column). The steady state must not
  /// depend on it; the re-simulation test checks that from the resting disc.
  bool continuation = true;
  /// Also run again the finished cases that stopped unsteady at a transit, step or wall-time
  /// limit, each from its own final shape, for up to another run.max_transits (run.min_transits
  /// counts the transits already travelled; RunOptions::earlier_transits): a long
  /// relaxation is done in pieces that each finish (and can be committed) on their own. The
  /// earlier runs are kept as summary-<k>.json / run-<k>.log / final_shape-<k>.json /
  /// timeseries-<k>.h5 (and timeseries-<k>-part-<j>.h5 for the parts of an interrupted piece) and listed in the new summary's
  /// `earlier_runs` (with the transits travelled so far in `transits_total`).
  bool extend_unsteady = false;
  /// With extend_unsteady: a case is extended while it has fewer pieces than this (0: no bound),
  /// and a case that ends unsteady during the run is extended in the same run (the next round),
  /// so one command takes a sweep as far as the bound lets it. A case still unsteady after
  /// max_pieces pieces is left for a person to look at (`parachute-sim status`).
  int max_pieces = 4;
  /// Confirmation: each case named here (its folder, "case-0032") that is steady, and whose
  /// steady piece no later piece has run on from yet, runs one more piece from its own final
  /// shape, which must travel confirm_transits transits of its own before it may be called steady
  /// again (RunOptions::piece_min_transits): a plateau that passes the one-transit test can be a
  /// passing state. The new summary.json says how far the observables moved ("confirmation");
  /// the steady piece is kept as summary-<k>.json like any earlier piece. A confirmation that
  /// ends unsteady is an unsteady case like any other (extend_unsteady goes on with it). A name
  /// that is not a case of the sweep is a CaseError.
  ///
  /// A case is confirmed when a confirmation ends steady with the node's Ta and eps (means of the
  /// two views) and U_cell/U each within confirm_tolerance (relative) of the steady piece it ran
  /// on from (confirmationAgrees). One that ends
  /// steady but moved further -- it left a passing state for another one -- is confirmed again,
  /// as is a named case that becomes steady again after such a history (an earlier piece was
  /// steady), while it has fewer than max_pieces pieces; the first confirmation of a case is not
  /// bounded by max_pieces.
  std::vector<std::string> confirm_cases;
  double confirm_transits = 20.0;
  double confirm_tolerance = 0.01;
  /// A case that diverged after writing a progress shape (with this sweep's parameters) goes on
  /// once more from that shape, with the fluid started again from rest around it: a different
  /// path to the same steady state, which tells a numerical accident from a state the
  /// discretisation cannot hold. The diverged summary is kept as diverged-1.json and listed in
  /// the new summary's "retried_after_divergence". Once per case: a case that diverges again
  /// stays diverged. A case that diverged without a progress shape would only repeat itself
  /// (the run is deterministic) and is not retried.
  bool retry_diverged = false;
  /// Grid sequencing for the discretisation error: after the cases, every steady case is run
  /// again (each one by the rank that claims it) at each of these resolutions (lattice nodes across H, each
  /// larger than the case's), from its own final shape, into case-XXXX/refine-<N>/ (the same
  /// files as a case; finished ones are skipped, so it resumes). Empty: none. The surface does
  /// not use them yet; simulator.md reports how Ta converges.
  std::vector<int> refine_resolutions;
  /// Every case writes its progress_shape.json this often (transits; RunOptions), and a case
  /// that was killed part-way goes on from its last one instead of starting again from rest:
  /// same parameters required (CaseError otherwise), its limits count from the piece's start,
  /// run.log is continued and the earlier time series kept as timeseries-part-<k>.h5. This
  /// holds for an interrupted extension too. 0: no progress files (an interrupted case restarts).
  double progress_every_transits = 2.0;
};

struct SweepOutcome {
  int total = 0;
  int skipped = 0;     ///< finished before this run (all ranks see the same number)
  int ran = 0;         ///< run by this rank
  int diverged = 0;    ///< of those, by this rank
  int extended = 0;    ///< of those, unsteady cases run again from their own final shape
  int confirmed = 0;   ///< of those, steady cases run on from their own final shape (confirm_cases)
  int retried = 0;     ///< of those, diverged cases run on from their last progress shape (retry_diverged)
  int resumed = 0;     ///< of those, interrupted cases continued from their progress_shape.json
  int refined = 0;     ///< refinement runs (refine_resolutions) made by this rank
};

/// One sweep run at a time per folder: holds an exclusive flock on DIR/.claims/lock (with the
/// holder's pid and host in it) until destroyed; the kernel drops it when the process ends, so a
/// killed run leaves no stale lock. Throws CaseError naming the folder and the holder when
/// another run has it. Rank 0 only; under MPI take it before the other ranks start claiming.
class SweepFolderLock {
 public:
  explicit SweepFolderLock(const std::filesystem::path& sweep_dir);
  ~SweepFolderLock();
  SweepFolderLock(const SweepFolderLock&) = delete;
  SweepFolderLock& operator=(const SweepFolderLock&) = delete;

 private:
  int fd_ = -1;
};

/// A fresh run token: the clock in nanoseconds and the process id, as letters and digits only.
std::string newSweepRunToken();

/// How far a confirmation record (summary.json's "confirmation") says the node moved, from the
/// steady piece to the confirming one, as relative changes of what the surface takes from a
/// case: its Ta and eps (the means of the x-y and x-z views, nodeShapeOf; the x-y view alone in
/// records from before the x-z view was recorded) and U_cell/U. NaN for a quantity it lacks.
struct ConfirmationChange {
  double taylor_deformation, confinement, velocity_ratio;
};
ConfirmationChange confirmationChange(const nlohmann::json& confirmation);

/// Whether the node's Ta, eps and U_cell/U each moved by no more than `tolerance` (relative) in
/// the confirmation (confirmationChange; a quantity the record lacks does not count against
/// it): the case is then confirmed (SweepOptions::confirm_tolerance). The two views may move
/// apart while their mean holds (a shape that turns slowly about the axis): that changes the
/// node's orientation spread, not its place on the surface.
bool confirmationAgrees(const nlohmann::json& confirmation, double tolerance);

/// Writes DIR/sweep.json (rank 0), then claims and runs units of the pending work until none is
/// left unclaimed.
/// Throws CaseError when DIR holds a different sweep. Blocking.
SweepOutcome runSweep(const SweepPlan& plan, const std::filesystem::path& dir, const SweepOptions& options);

/// True when DIR/<folder>/summary.json exists and parses.
bool caseFinished(const std::filesystem::path& dir, const SweepCase& c);

}  // namespace parachute::simapp
