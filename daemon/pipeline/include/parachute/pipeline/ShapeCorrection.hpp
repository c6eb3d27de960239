// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Pixelation and blur correction of a cell's measured Taylor deformation and confinement (the
// way RT-DC corrects its deformation).
//
// The mask the Segmenter finds is not the cell's outline: the optics blur the edge (PSF, defocus
// halo), the threshold picks one contour of the blurred image and the pixel grid quantises it.
// For one imaging set-up (pixel size, PSF, halo, contrast, segmentation threshold) the result is
// a smooth bias that depends on the measured Ta and the mask's size in pixels. With
//   r_m = sqrt(A_m / pi)            the mask's equivalent radius, px (A_m in px^2: the model
//                                   is for one pixel size, pixel_size_um)
//   u   = r_ref / r_m               r_ref = 10 px (keeps the coefficients of order one)
// the correction is
//   Ta_true  = Ta_m - sum_ij ta[i][j]     Ta_m^i u^j        (i = 0..2, j = 0..1)
//   r_true   = r_m  (1 - sum_ij radius[i][j] Ta_m^i u^j)
//   eps_true = eps_m r_true / r_m,  A_true = A_m (r_true / r_m)^2
// fitted by least squares to cells of known Ta and area rendered by the synthetic camera's image
// formation and measured by the full pipeline (parachute-bench-accuracy --fit-correction; see
// docs/accuracy.md). The fit's residual scatter per cell (systematic for that cell: it does not
// average out over its frames) is kept as ta_residual_sd, eps_residual_sd (relative) and their
// correlation, for the per-cell uncertainty (CellAggregator adds them to the standard errors).
//
// Validity: the box [ta_min, ta_max] x [radius_min_px, radius_max_px] of measured values the fit
// saw. Outside it, apply() returns the measured values unchanged with in_range = false (a
// polynomial must not be extrapolated); the caller decides whether to flag.
//
// A default-constructed ShapeCorrection is the identity (disabled). Immutable after
// construction; apply() is thread-safe, never allocates, never throws.

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace parachute::pipeline {

struct ShapeCorrectionModel {
  static constexpr int kTerms = 6;
  std::array<double, kTerms> ta{};      ///< [i * 2 + j]: coefficient of Ta_m^i u^j in Ta_m - Ta_true
  std::array<double, kTerms> radius{};  ///< [i * 2 + j]: coefficient in 1 - r_true / r_m
  double ta_min = 0, ta_max = 0;                ///< validity (measured Ta)
  double radius_min_px = 0, radius_max_px = 0;  ///< validity (measured equivalent radius)
  double ta_residual_sd = 0;   ///< per-cell scatter of the corrected Ta about the truth
  double eps_residual_sd = 0;  ///< per-cell relative scatter of the corrected eps about the truth
  double residual_correlation = 0;  ///< correlation of the two residuals
  double pixel_size_um = 0;    ///< the pixel size it was fitted for (> 0): areas are converted with it
  std::string description;     ///< where it came from
};

/// One calibration cell: its per-cell mean measurement and its truth.
struct ShapeCalibrationSample {
  double ta_measured = 0;
  double radius_measured_px = 0;
  double ta_true = 0;
  double radius_true_px = 0;
};

struct ShapeCorrected {
  double taylor_deformation = 0;
  double confinement = 0;
  double area_scale = 1;  ///< A_true / A_m
  bool in_range = true;   ///< false: outside the validity box, values returned unchanged
};

class ShapeCorrection {
 public:
  ShapeCorrection() = default;  ///< identity
  /// Throws std::invalid_argument on a non-finite coefficient, an empty validity box or a
  /// pixel size <= 0.
  explicit ShapeCorrection(const ShapeCorrectionModel& model);

  /// The correction for the default imaging set-up (the synthetic camera's defaults: 0.325 um/px,
  /// PSF sigma 0.35 um, halo 0.9 um, and the pipeline's default segmentation), as fitted by
  /// `parachute-bench-accuracy --fit-correction` (docs/accuracy.md).
  static ShapeCorrection defaultForSyntheticOptics();

  /// Least-squares fit of a model to calibration samples (set-up; allocates). Throws
  /// std::invalid_argument with fewer than 30 samples or a singular design.
  /// (A third power of u was tried: it lowered the residual scatter by < 1 %, at the price of
  /// large, cancelling coefficients; see docs/accuracy.md.)
  static ShapeCorrectionModel fit(const std::vector<ShapeCalibrationSample>& samples, double pixel_size_um,
                                  std::string description);

  bool enabled() const noexcept { return enabled_; }
  const ShapeCorrectionModel& model() const noexcept { return model_; }

  /// Corrects one measurement: Ta_m, eps_m and the mask area in um^2.
  ShapeCorrected apply(double ta_measured, double eps_measured, double area_um2) const noexcept;

  /// The model's two deltas at (Ta_m, r_m), without the range check: Ta_m - Ta_true and
  /// 1 - r_true / r_m.
  std::array<double, 2> deltas(double ta_measured, double radius_px) const noexcept;

 private:
  ShapeCorrectionModel model_{};
  bool enabled_ = false;
};

/// Reads a model written by saveShapeCorrectionModel (JSON: ta, radius, ta_min, ta_max,
/// radius_min_px, radius_max_px, ta_residual_sd, eps_residual_sd, residual_correlation,
/// pixel_size_um, description). Throws std::invalid_argument naming the file and what is wrong.
ShapeCorrectionModel loadShapeCorrectionModel(const std::filesystem::path& file);
/// Writes `model` as JSON (atomically: a temporary file renamed). Throws std::runtime_error.
void saveShapeCorrectionModel(const ShapeCorrectionModel& model, const std::filesystem::path& file);

/// The correction a pipeline asks for: with `enabled`, the model in `model_file` when one is
/// named ("" and "builtin" name none), else the built-in one (defaultForSyntheticOptics()); the identity when not enabled.
/// The model must be for `pixel_size_um` (within 1 %): a named file for another pixel size
/// throws std::invalid_argument ("measurement.shape_correction_file = ..."), the built-in model
/// is dropped with `warning` (if not null) saying why. Set-up only; allocates.
ShapeCorrection shapeCorrectionFor(bool enabled, double pixel_size_um, const std::string& model_file,
                                   std::string* warning);

}  // namespace parachute::pipeline
