// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The calibration surface Ca_cell(Ta, eps): simulated steady states of one cell in the channel
// for a grid of (Ca, cell size), inverted into a look-up for measured (Ta, eps).
//
// Schema (HDF5, format "parachute-calibration-surface", version 1) -- see docs/design/surface.md:
//   /                  attrs: format, format_version, name, description, generator,
//                      software_version, git_commit, created_utc, parameters_json
//   /axes/capillary_number   [n_ca]    Ca = eta U / mu_s of the simulations, increasing
//   /axes/size_confinement   [n_size]  nominal eps of the resting cell, 2 R0 / H, increasing
//   /nodes/<field>           [n_size][n_ca] doubles: confinement, taylor_deformation,
//                            velocity_ratio, cell_capillary_number, steady_residual
//   /nodes/steady            [n_size][n_ca] int8 (1 = reached steady state)
//   /nodes/<field> (optional, together) taylor_orientation_sd, confinement_orientation_sd,
//                            orientation_correlation: spread of Ta and eps over the angles at
//                            which a cell can enter (absent: 0, a surface without the spread)
//   /silhouettes (optional)  offsets [n_size*n_ca + 1] int64, xy_over_h [m][2] double:
//                            projected steady outline per node, centroid-relative, in units of H
//
// Look-up (documented in docs/design/surface.md): along each size column the steady nodes are
// interpolated in Ta with Steffen's monotone cubic (GSL), which needs Ta rising with Ca; the
// columns are then interpolated in eps on a regular (Ta, eps) table built at load time. A query
// is bilinear on that table; any query whose cell touches a point outside the simulated hull is
// answered `outside_domain` -- never extrapolated.
//
// Thread safety: a loaded surface is immutable; all const members may be called concurrently.
// Queries never allocate and never throw.

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace parachute::surface {

/// A surface file that is missing, malformed, or holds values that cannot be a surface.
/// The message names the file and the dataset or attribute.
class SurfaceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One simulated steady state.
struct SurfaceNode {
  double capillary_number = 0.0;      ///< Ca = eta U / mu_s (U: mean unperturbed duct velocity)
  double size_confinement = 0.0;      ///< 2 R0 / H of the resting cell
  double confinement = 0.0;           ///< eps measured from the steady projected area
  double taylor_deformation = 0.0;    ///< Ta of the steady projection
  double velocity_ratio = 0.0;        ///< U_cell / U
  double cell_capillary_number = 0.0; ///< Ca * U_cell / U
  double steady_residual = 0.0;       ///< max relative change of Ta, U_cell over the last transit
  bool steady = false;
  /// How Ta and eps of this steady shape vary with the angle at which the cell entered (turned
  /// about the channel axis; the camera cannot tell): standard deviations over the angles and
  /// their correlation. Ta and eps above are the means over the angles. 0 where unknown.
  double taylor_orientation_sd = 0.0;
  double confinement_orientation_sd = 0.0;
  double orientation_correlation = 0.0;  ///< in [-1, 1]
  std::vector<double> silhouette_xy_over_h;  ///< x0,y0,x1,y1,... (optional, may be empty)
};

struct SurfaceProvenance {
  std::string name;
  std::string description;
  std::string generator;          ///< e.g. "parachute-sim 0.1.0" or "analytic test function"
  std::string software_version;
  std::string git_commit;
  std::string created_utc;
  std::string parameters_json;    ///< every simulation parameter, resolution, ... as JSON
};

enum class LookupStatus : std::uint8_t { ok, outside_domain, invalid_input };

struct SurfaceLookup {
  LookupStatus status = LookupStatus::invalid_input;
  double cell_capillary_number = 0.0;  ///< NaN unless ok
  double dca_dta = 0.0;                ///< local gradient, for uncertainty propagation
  double dca_deps = 0.0;
  double velocity_ratio = 0.0;         ///< U_cell / U at that point
  /// The nodes' orientation spread (SurfaceNode) interpolated to that point: how far one cell's
  /// Ta and eps may lie from the surface's orientation means. Add to the measurement's own
  /// variances when propagating to Ca_cell.
  double taylor_orientation_sd = 0.0;
  double confinement_orientation_sd = 0.0;
  double orientation_correlation = 0.0;

  /// Variance of Ca_cell from variances of Ta and eps and their covariance, through the local
  /// gradient (first order).
  double caVariance(double var_ta, double var_eps, double cov_ta_eps) const noexcept {
    return dca_dta * dca_dta * var_ta + dca_deps * dca_deps * var_eps + 2.0 * dca_dta * dca_deps * cov_ta_eps;
  }
  /// The orientation spread's own share of that variance.
  double orientationCaVariance() const noexcept {
    return caVariance(taylor_orientation_sd * taylor_orientation_sd,
                      confinement_orientation_sd * confinement_orientation_sd,
                      orientation_correlation * taylor_orientation_sd * confinement_orientation_sd);
  }
};

struct SurfaceForward {
  bool ok = false;                     ///< false outside the domain
  double taylor_deformation = 0.0;
  double velocity_ratio = 0.0;
};

class CalibrationSurface {
 public:
  /// Builds a surface from nodes laid out [size][ca] (size-major). Throws SurfaceError when the
  /// axes are not increasing, sizes do not match, or values are not finite where steady.
  static CalibrationSurface fromNodes(std::vector<double> capillary_axis,
                                      std::vector<double> size_axis,
                                      std::vector<SurfaceNode> nodes, SurfaceProvenance provenance);

  /// Reads a surface file. Throws SurfaceError naming the file and what is wrong.
  static CalibrationSurface load(const std::filesystem::path& file);

  /// Writes the schema above. Throws SurfaceError on I/O failure.
  void save(const std::filesystem::path& file) const;

  /// Ca_cell for a measured (Ta, eps). Never throws, never allocates.
  SurfaceLookup cellCapillaryNumber(double taylor_deformation, double confinement) const noexcept;

  /// Forward model for synthetic data: the steady Ta and U_cell/U of a cell of measured
  /// confinement eps at cell capillary number Ca_cell (inverts the table along Ta).
  SurfaceForward forward(double cell_capillary_number, double confinement) const noexcept;

  /// Extent of the look-up table. A point inside the box may still be outside the domain.
  double taylorMin() const noexcept { return ta_axis_.front(); }
  double taylorMax() const noexcept { return ta_axis_.back(); }
  double confinementMin() const noexcept { return eps_axis_.front(); }
  double confinementMax() const noexcept { return eps_axis_.back(); }

  const std::vector<double>& capillaryAxis() const noexcept { return ca_axis_; }
  const std::vector<double>& sizeAxis() const noexcept { return size_axis_; }
  const std::vector<SurfaceNode>& nodes() const noexcept { return nodes_; }
  const SurfaceNode& node(std::size_t size_index, std::size_t ca_index) const {
    return nodes_.at(size_index * ca_axis_.size() + ca_index);
  }
  const SurfaceProvenance& provenance() const noexcept { return provenance_; }
  /// Content checksum over axes and node values ("fnv1a64:<16 hex digits>"), independent of the
  /// file's byte layout; recorded in every results file.
  const std::string& checksum() const noexcept { return checksum_; }
  /// Size columns in which Ta did not rise monotonically with Ca (and the Ca at which the
  /// column was cut); empty for a well-behaved surface.
  const std::vector<std::string>& warnings() const noexcept { return warnings_; }
  /// Whether any node carries an orientation spread (else every look-up's spread is 0).
  bool hasOrientationSpread() const noexcept { return !carried_tables_[1].empty(); }

 private:
  CalibrationSurface() = default;
  void buildTable();

  std::vector<double> ca_axis_;
  std::vector<double> size_axis_;
  std::vector<SurfaceNode> nodes_;
  SurfaceProvenance provenance_;
  std::string checksum_;
  std::vector<std::string> warnings_;

  // Regular look-up table, derived from the nodes at construction. Row-major [eps][ta];
  // NaN outside the simulated hull.
  std::vector<double> ta_axis_;
  std::vector<double> eps_axis_;
  std::vector<double> ca_cell_table_;
  // On the same table: U_cell/U, then the orientation spread's Ta sd, eps sd and correlation
  // (those three empty when no node has a spread).
  std::array<std::vector<double>, 4> carried_tables_;
};

}  // namespace parachute::surface
