// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/pipeline/ShapeCorrection.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace parachute::pipeline {
namespace {

constexpr double kRadiusRefPx = 10.0;

constexpr int kN = ShapeCorrectionModel::kTerms;
using Vec = std::array<double, kN>;

// Basis Ta^i u^j, index i * 2 + j.
Vec basis(double ta, double radius_px) noexcept {
  const double u = kRadiusRefPx / radius_px;
  return {1.0, u, ta, ta * u, ta * ta, ta * ta * u};
}

double dot(const Vec& a, const Vec& b) noexcept {
  double s = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) s += a[k] * b[k];
  return s;
}

// Solves the normal equations (A^T A) c = A^T y by Gaussian elimination with partial pivoting.
Vec leastSquares(const std::vector<Vec>& rows, const std::vector<double>& y) {
  double m[kN][kN + 1] = {};
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (int i = 0; i < kN; ++i) {
      for (int j = 0; j < kN; ++j) m[i][j] += rows[r][static_cast<std::size_t>(i)] * rows[r][static_cast<std::size_t>(j)];
      m[i][kN] += rows[r][static_cast<std::size_t>(i)] * y[r];
    }
  }
  double scale = 0.0;
  for (int i = 0; i < kN; ++i) scale = std::max(scale, std::abs(m[i][i]));
  for (int col = 0; col < kN; ++col) {
    int piv = col;
    for (int r = col + 1; r < kN; ++r)
      if (std::abs(m[r][col]) > std::abs(m[piv][col])) piv = r;
    if (!(std::abs(m[piv][col]) > 1e-12 * scale))
      throw std::invalid_argument("shape correction fit: singular design (samples do not span Ta and size)");
    for (int k = 0; k <= kN; ++k) std::swap(m[col][k], m[piv][k]);
    for (int r = 0; r < kN; ++r) {
      if (r == col) continue;
      const double f = m[r][col] / m[col][col];
      for (int k = col; k <= kN; ++k) m[r][k] -= f * m[col][k];
    }
  }
  Vec c{};
  for (int i = 0; i < kN; ++i) c[static_cast<std::size_t>(i)] = m[i][kN] / m[i][i];
  return c;
}

}  // namespace

ShapeCorrection::ShapeCorrection(const ShapeCorrectionModel& model) : model_(model), enabled_(true) {
  for (double v : model.ta)
    if (!std::isfinite(v)) throw std::invalid_argument("shape correction: non-finite Ta coefficient");
  for (double v : model.radius)
    if (!std::isfinite(v)) throw std::invalid_argument("shape correction: non-finite radius coefficient");
  if (!(model.pixel_size_um > 0.0))
    throw std::invalid_argument("shape correction: pixel_size_um = " + std::to_string(model.pixel_size_um) +
                                ": must be > 0");
  if (!(model.ta_max > model.ta_min) || !(model.radius_max_px > model.radius_min_px) || !(model.radius_min_px > 0.0)) {
    throw std::invalid_argument("shape correction: empty validity box Ta [" + std::to_string(model.ta_min) + ", " +
                                std::to_string(model.ta_max) + "], radius [" + std::to_string(model.radius_min_px) +
                                ", " + std::to_string(model.radius_max_px) + "] px");
  }
}

std::array<double, 2> ShapeCorrection::deltas(double ta, double radius_px) const noexcept {
  const auto b = basis(ta, radius_px);
  return {dot(model_.ta, b), dot(model_.radius, b)};
}

ShapeCorrected ShapeCorrection::apply(double ta, double eps, double area_um2) const noexcept {
  ShapeCorrected out{ta, eps, 1.0, true};
  if (!enabled_) return out;
  const double area_px2 = area_um2 / (model_.pixel_size_um * model_.pixel_size_um);
  const double r = std::sqrt(std::max(area_px2, 0.0) / std::numbers::pi);
  if (!(ta >= model_.ta_min && ta <= model_.ta_max && r >= model_.radius_min_px && r <= model_.radius_max_px)) {
    out.in_range = false;
    return out;
  }
  const auto [dta, drel] = deltas(ta, r);
  const double ratio = 1.0 - drel;
  out.taylor_deformation = ta - dta;
  out.confinement = eps * ratio;
  out.area_scale = ratio * ratio;
  return out;
}

ShapeCorrectionModel ShapeCorrection::fit(const std::vector<ShapeCalibrationSample>& samples, double pixel_size_um,
                                          std::string description) {
  if (samples.size() < 30)
    throw std::invalid_argument("shape correction fit: " + std::to_string(samples.size()) +
                                " samples, at least 30 needed");
  std::vector<Vec> rows;
  std::vector<double> y_ta, y_r;
  ShapeCorrectionModel m;
  m.ta_min = m.radius_min_px = std::numeric_limits<double>::infinity();
  m.ta_max = m.radius_max_px = -std::numeric_limits<double>::infinity();
  for (const ShapeCalibrationSample& s : samples) {
    rows.push_back(basis(s.ta_measured, s.radius_measured_px));
    y_ta.push_back(s.ta_measured - s.ta_true);
    y_r.push_back(1.0 - s.radius_true_px / s.radius_measured_px);
    m.ta_min = std::min(m.ta_min, s.ta_measured);
    m.ta_max = std::max(m.ta_max, s.ta_measured);
    m.radius_min_px = std::min(m.radius_min_px, s.radius_measured_px);
    m.radius_max_px = std::max(m.radius_max_px, s.radius_measured_px);
  }
  m.ta = leastSquares(rows, y_ta);
  m.radius = leastSquares(rows, y_r);
  double sta = 0.0, seps = 0.0, sx = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double dta = y_ta[k] - dot(m.ta, rows[k]);
    const double dr = y_r[k] - dot(m.radius, rows[k]);  // relative radius = relative eps
    sta += dta * dta;
    seps += dr * dr;
    sx += dta * dr;
  }
  const double dof = static_cast<double>(samples.size()) - kN;
  m.ta_residual_sd = std::sqrt(sta / dof);
  m.eps_residual_sd = std::sqrt(seps / dof);  // relative radius = relative eps
  // After the correction the error of Ta is the residual of dta = Ta_m - Ta_true, and the
  // relative error of eps (= of r) that of dr = 1 - r_true / r_m, both with a + sign.
  m.residual_correlation = sta > 0.0 && seps > 0.0 ? sx / std::sqrt(sta * seps) : 0.0;
  m.pixel_size_um = pixel_size_um;
  m.description = std::move(description);
  return m;
}

ShapeCorrection ShapeCorrection::defaultForSyntheticOptics() {
  // Output of `parachute-bench-accuracy --fit-correction model.json --cells 3000`
  // (docs/accuracy.md): 3000 cells, seed 1001, analytic surface, the pipeline's defaults.
  // Refit when the segmentation or the synthetic camera's image formation changes
  // (tests/accuracy notice: the Ta/eps bias bounds fail).
  ShapeCorrectionModel m;
  m.ta = {0.0318039028, -0.0377340523, -0.268709378, 0.29977915, 0.376693565, -0.38311427};
  m.radius = {-0.00345120786, -0.000674839426, 0.10346096, -0.102130711, -0.102848078, 0.0524348613};
  m.ta_min = 0.104130;
  m.ta_max = 0.512644;
  m.radius_min_px = 8.9805;
  m.radius_max_px = 13.3136;
  m.ta_residual_sd = 0.005320;
  m.eps_residual_sd = 0.003799;
  m.residual_correlation = -0.7186;
  m.pixel_size_um = 0.325;
  m.description = "default for the synthetic camera's optics (0.325 um/px, PSF 0.35 um, halo 0.9 um)";
  return ShapeCorrection(m);
}

ShapeCorrectionModel loadShapeCorrectionModel(const std::filesystem::path& file) {
  std::ifstream f(file);
  if (!f) throw std::invalid_argument("shape correction model " + file.string() + ": cannot open");
  try {
    const nlohmann::json j = nlohmann::json::parse(f);
    ShapeCorrectionModel m;
    m.ta = j.at("ta").get<decltype(m.ta)>();
    m.radius = j.at("radius").get<decltype(m.radius)>();
    m.ta_min = j.at("ta_min").get<double>();
    m.ta_max = j.at("ta_max").get<double>();
    m.radius_min_px = j.at("radius_min_px").get<double>();
    m.radius_max_px = j.at("radius_max_px").get<double>();
    m.ta_residual_sd = j.at("ta_residual_sd").get<double>();
    m.eps_residual_sd = j.at("eps_residual_sd").get<double>();
    m.residual_correlation = j.at("residual_correlation").get<double>();
    m.pixel_size_um = j.at("pixel_size_um").get<double>();
    m.description = j.value("description", file.string());
    (void)ShapeCorrection(m);  // the same checks as a pipeline's
    return m;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument("shape correction model " + file.string() + ": " + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("shape correction model " + file.string() + ": " + e.what());
  }
}

void saveShapeCorrectionModel(const ShapeCorrectionModel& m, const std::filesystem::path& file) {
  const nlohmann::json j = {{"ta", m.ta},
                            {"radius", m.radius},
                            {"ta_min", m.ta_min},
                            {"ta_max", m.ta_max},
                            {"radius_min_px", m.radius_min_px},
                            {"radius_max_px", m.radius_max_px},
                            {"ta_residual_sd", m.ta_residual_sd},
                            {"eps_residual_sd", m.eps_residual_sd},
                            {"residual_correlation", m.residual_correlation},
                            {"pixel_size_um", m.pixel_size_um},
                            {"description", m.description}};
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << j.dump(2) << "\n";
    if (!out) throw std::runtime_error("shape correction model " + file.string() + ": cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw std::runtime_error("shape correction model " + file.string() + ": " + ec.message());
}

ShapeCorrection shapeCorrectionFor(bool enabled, double pixel_size_um, const std::string& model_file,
                                   std::string* warning) {
  if (!enabled) return ShapeCorrection();
  if (!model_file.empty() && model_file != "builtin") {
    ShapeCorrectionModel m;
    try {
      m = loadShapeCorrectionModel(model_file);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("measurement.shape_correction_file = " + model_file + ": " + e.what());
    }
    if (std::abs(pixel_size_um - m.pixel_size_um) > 0.01 * m.pixel_size_um) {
      throw std::invalid_argument("measurement.shape_correction_file = " + model_file + ": fitted for " +
                                  std::to_string(m.pixel_size_um) + " um/px, but geometry.pixel_size_um = " +
                                  std::to_string(pixel_size_um));
    }
    return ShapeCorrection(m);
  }
  ShapeCorrection c = ShapeCorrection::defaultForSyntheticOptics();
  const double model_px = c.model().pixel_size_um;
  if (std::abs(pixel_size_um - model_px) > 0.01 * model_px) {
    if (warning != nullptr) {
      *warning = "measurement.shape_correction: the built-in correction is for " + std::to_string(model_px) +
                 " um/px, geometry.pixel_size_um = " + std::to_string(pixel_size_um) +
                 " um: Ta and eps are not corrected (fit one with parachute-bench-accuracy --fit-correction)";
    }
    return ShapeCorrection();
  }
  return c;
}

}  // namespace parachute::pipeline
