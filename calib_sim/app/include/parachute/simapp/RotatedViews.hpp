// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A diagnostic of one simulated shape: what the camera (looking along z) would see of it turned
// by theta about the channel axis (x), i.e. the (x, v) projection with v = y cos(theta) +
// z sin(theta) -- theta = 0 is the run's x-y view, 90 deg its x-z view. Ta and eps of each view
// are measured by SilhouetteMeter, the surface library's moment code, as during the run.
//
// This is NOT how the surface averages over orientation. In the square duct only the turns by
// 0 and 90 deg (the duct's own symmetries) map a steady state onto a steady state; a shape
// turned by 45 deg is not one -- its cross-section follows the square walls, so its diagonal
// view is wider than either wall-aligned view (surface.md, "Orientation"). The surface builder
// therefore takes the two views the run records. `parachute-sim views CASE_DIR` prints this.
//
// Views are sampled at theta_k = k * 180 deg / n_angles, k = 0 .. n_angles - 1 (a projection and
// its mirror image have the same Ta and eps, so 180 deg is a period).
//
// Units: positions and pixel size in one length unit (the meter's). Thread safety: plain
// functions; the meter is the caller's (one per thread).

#include <parachute/simapp/MeshQuality.hpp>
#include <parachute/simapp/Silhouette.hpp>

#include <cstddef>
#include <filesystem>
#include <optional>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace parachute::simapp {

struct RotatedViews {
  std::vector<double> angles_deg;           ///< theta_k
  std::vector<double> taylor_deformation;   ///< Ta of each view
  std::vector<double> confinement;          ///< eps of each view
};

/// Views of the triangulated shape (x, y, z about the channel axis) at `n_angles` >= 1 angles.
/// Throws std::invalid_argument when n_angles < 1.
RotatedViews rotatedViews(SilhouetteMeter& meter, const double* x, const double* y, const double* z,
                          std::size_t n_nodes, const int* triangles, std::size_t n_triangles, int n_angles);

/// The same for a finished rbc_duct case folder: its case.toml (mesh, channel, camera pixel,
/// sub-pixel offsets and seed, as the run used them) and final_shape.json, in um about the
/// duct's axis. Throws CaseError naming the file when either is missing or they do not match.
RotatedViews rotatedViewsOfCase(const std::filesystem::path& case_dir, int n_angles);

/// How close the final shape of a finished rbc_duct case folder comes to itself (SelfApproach,
/// lattice units, search radius kSelfGapSearchLu), from the same two files: what summary.json's
/// "self_gap" records for runs since session 14, for the cases that finished before. Throws as
/// rotatedViewsOfCase.
SelfGap selfGapOfCase(const std::filesystem::path& case_dir);

/// The self gap of a finished case as status and the surface report it, in lattice units
/// (capped at kSelfGapSearchLu): the summary's "self_gap" record where the run wrote one, else
/// measured from the folder's final shape (selfGapOfCase). Empty when neither is there or the
/// shape does not match its case file. `summary` is the case's summary.json.
struct SelfGapReading {
  double lattice_units;
  bool capped;  ///< no mesh-distant pair within the search radius
};
std::optional<SelfGapReading> selfGapOfFinishedCase(const nlohmann::json& summary,
                                                    const std::filesystem::path& case_dir);

}  // namespace parachute::simapp
