// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Where a sweep folder stands, read from its files alone -- DIR/sweep.json, and each case's
// summary.json, summary-<k>.json (earlier pieces) and progress_shape.json -- so it works while
// the sweep runs, after it was killed, or on a copy of the folder: `parachute-sim status DIR`.
//
// A case is
//   steady       summary.json meets the duct steady criterion (the surface takes it),
//   unsteady     summary.json from a piece that hit a limit (`--extend-unsteady` continues it),
//   diverged     summary.json says so (not retried),
//   in progress  no summary.json, a progress_shape.json: running now, or interrupted (a sweep
//                run again resumes it); the files cannot tell which, the time it was written can;
//                or no summary.json but earlier pieces: an extension that has not yet written
//                its first progress shape (or was stopped before: the next run puts it back),
//   not started  neither.
// Ta and eps are the surface's node values (nodeShapeOf: the mean of the two views). A steady
// case that was run on by `sweep --confirm` shows how far its Ta moved ("confirm" column). The
// "self gap" column is how close the final shape's membrane comes to itself, in lattice units:
// below ~1 the rear rim has folded onto itself closer than the IB kernel resolves
// (simulator-log.md, session 14).
#include <filesystem>
#include <string>
#include <vector>

namespace parachute::simapp {

enum class CaseState { not_started, in_progress, steady, unsteady, diverged };

/// "steady", "in progress", ...
const char* toString(CaseState state) noexcept;

struct CaseProgress {
  std::string folder;
  double capillary_number = 0.0;
  double size_confinement = 0.0;
  CaseState state = CaseState::not_started;
  int pieces = 0;                 ///< finished pieces (first piece and extensions)
  double transits = 0.0;          ///< travelled over all pieces, the running one included
  double taylor_deformation = 0;  ///< NaN where not known (not started, or an older progress file)
  double confinement = 0;
  double velocity_ratio = 0;
  double residual = 0;            ///< of the latest piece; NaN where not known
  std::string written_utc;        ///< in progress: when the progress shape was written
  /// Unsteady: what ended the latest piece, as summary.json's stop_reason names it
  /// ("max_transits", "max_wall_seconds", "max_steps"); empty otherwise.
  std::string stop_reason;
  /// A confirmation piece (SweepOptions::confirm_cases): running (in progress, its earlier piece
  /// steady), or finished, with the relative change of the node's Ta (mean of the two views)
  /// from the steady piece to it; NaN otherwise.
  bool confirming = false;
  double confirmation_ta_change = 0;
  /// A finished confirmation within SweepOptions{}.confirm_tolerance (confirmationAgrees): the
  /// case is confirmed; false where it moved further (a named case is then confirmed again).
  bool confirmation_agrees = false;
  /// Steady or unsteady: how close the final shape comes to itself, in lattice units
  /// (summary.json's "self_gap", or measured from final_shape.json and case.toml for cases that
  /// finished before it was recorded; MeshQuality.hpp, SelfApproach); capped at the search
  /// radius (`self_gap_capped`); NaN where neither file says.
  double self_gap_lu = 0;
  bool self_gap_capped = false;
};

struct SweepProgress {
  std::string name;
  std::vector<CaseProgress> cases;  ///< size-major, as the grid
  int count(CaseState state) const noexcept;
};

/// Reads the folder. Throws CaseError naming the file when DIR has no readable sweep.json or
/// a case file does not parse.
SweepProgress readSweepProgress(const std::filesystem::path& dir);

/// A table, one line per case, and a last line of totals with what is left to do.
std::vector<std::string> describeSweepProgress(const SweepProgress& progress);

}  // namespace parachute::simapp
