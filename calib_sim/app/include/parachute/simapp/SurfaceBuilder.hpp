// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Builds the calibration surface from a finished sweep folder (Sweep.hpp): one SurfaceNode per
// grid point from its summary.json, laid out [size][ca], with provenance (software version,
// commit, the sweep and base-case parameters as JSON, resolution, each node's residual).
// Refuses (SurfaceBuildError listing the cases) when a grid case is missing, unsteady or
// diverged, unless `allow_incomplete`; then missing nodes are marked unsteady and the surface is
// named and described as an incomplete preview, never as a complete surface.
// With `exclude_unsteady_after_pieces` N > 0, a case that is still unsteady after N pieces (the
// sweep's --max-pieces: it has had its whole budget) no longer makes the sweep incomplete: it
// stays out of the table, like a node off its column's rising run, and is named in the
// description and in the provenance ("excluded_unsteady"). A missing or diverged case, or an
// unsteady one with pieces left, still refuses.
// With `exclude_diverged`, a case that diverged and that the sweep can do no more for -- it was
// retried from its progress shape and diverged again (diverged-1.json beside it), or it left no
// progress shape to retry from -- is left out the same way and named with its error; a diverged
// case that `sweep --retry-diverged` could still take on refuses.

#include <parachute/surface/CalibrationSurface.hpp>

#include <filesystem>
#include <stdexcept>

#include <nlohmann/json_fwd.hpp>

namespace parachute::simapp {

class SurfaceBuildError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SurfaceBuildReport {
  int total = 0;
  int missing = 0;
  int unsteady = 0;   ///< finished but not steady (or diverged), and not excluded
  int excluded = 0;   ///< left out: unsteady after the whole piece budget, or diverged past retrying
  bool complete() const noexcept { return missing == 0 && unsteady == 0; }
  int steady() const noexcept { return total - missing - unsteady - excluded; }
};

struct SurfaceBuildOptions {
  bool allow_incomplete = false;
  int exclude_unsteady_after_pieces = 0;  ///< 0: every case must be steady
  bool exclude_diverged = false;
};

/// A node's shape from a case's summary.json (or progress_shape.json): the x-y view's Ta and
/// eps, or the means of the x-y and x-z views where the record has both -- the camera sees the
/// cell from z, but it may have entered turned a quarter turn about its axis, and both are
/// equally likely. Then half the views' difference is the orientation spread (the standard
/// deviation of that two-state mixture; correlation +-1, 0 where a spread is 0); with one view
/// the spread is 0. NaN where the record has no Ta.
struct NodeShape {
  double taylor_deformation = 0.0;
  double confinement = 0.0;
  bool two_views = false;
  double taylor_orientation_sd = 0.0;
  double confinement_orientation_sd = 0.0;
  double orientation_correlation = 0.0;
};
NodeShape nodeShapeOf(const nlohmann::json& record);

surface::CalibrationSurface buildSurface(const std::filesystem::path& sweep_dir, const SurfaceBuildOptions& options,
                                         SurfaceBuildReport* report = nullptr);
inline surface::CalibrationSurface buildSurface(const std::filesystem::path& sweep_dir, bool allow_incomplete,
                                                SurfaceBuildReport* report = nullptr) {
  return buildSurface(sweep_dir, SurfaceBuildOptions{allow_incomplete, 0, false}, report);
}

}  // namespace parachute::simapp
