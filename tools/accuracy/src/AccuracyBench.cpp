// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/accuracy/AccuracyBench.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "parachute/accuracy/SyntheticRun.hpp"
#include "parachute/pipeline/CellAggregator.hpp"
#include "parachute/synthetic/Scene.hpp"

namespace parachute::accuracy {

synthetic::SceneConfig benchmarkScene(int cells, std::uint64_t seed) {
  synthetic::SceneConfig c;
  c.cell_count = cells;
  c.seed = seed;
  return c;
}

AccuracyReport runBenchmark(const synthetic::SceneConfig& scene_config, const pipeline::PipelineConfig& pipeline,
                            const surface::CalibrationSurface& surface, RunOutput* keep,
                            const pipeline::ShapeCorrection* posthoc) {
  const auto scene = synthetic::Scene::generate(scene_config, surface);
  const pipeline::PipelineConfig config = configForScene(pipeline, scene_config);
  if (posthoc != nullptr && posthoc->enabled() &&
      pipeline::shapeCorrectionFor(config.measurement.shape_correction, config.geometry.pixel_size_um,
                                   config.measurement.shape_correction_file, nullptr)
          .enabled()) {
    throw std::invalid_argument("a post-hoc shape correction on top of the pipeline's own (measurement.shape_correction)");
  }
  RunOutput run = runSynthetic(scene, config, surface);
  if (posthoc != nullptr && posthoc->enabled()) {
    for (results::CellResult& c : run.cells) c = remeasure(c, *posthoc, surface, config.measurement.viscosity_mPa_s);
  }
  EvaluationSettings eval;
  eval.steady_x_um = config.measurement.steady_x_um;
  eval.min_frames = config.measurement.min_frames;
  AccuracyReport rep = evaluate(run, *scene, eval);
  if (keep != nullptr) *keep = run;
  return rep;
}

results::CellResult remeasure(const results::CellResult& cell, const pipeline::ShapeCorrection& correction,
                              const surface::CalibrationSurface& surface, double viscosity_mPa_s) {
  results::CellResult r = cell;
  if (r.frames_used <= 0 || !std::isfinite(r.ta_mean) || !std::isfinite(r.eps_mean)) return r;
  const pipeline::ShapeCorrected c = correction.apply(r.ta_mean, r.eps_mean, r.area_um2);
  r.ta_mean = c.taylor_deformation;
  r.eps_mean = c.confinement;
  r.area_um2 *= c.area_scale;
  r.flags &= ~results::kFlagOutsideSurface;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.ca_cell = r.mu_s_uN_m = r.mu_s_lo_uN_m = r.mu_s_hi_uN_m = nan;
  pipeline::measureShearModulus(r, surface, viscosity_mPa_s, &correction.model());
  return r;
}

std::vector<SweepPoint> sweepPoints(const std::string& sweep, const synthetic::SceneConfig& base) {
  std::vector<SweepPoint> out;
  char label[64];
  if (sweep == "noise") {
    for (double n : {0.5, 1.0, 2.0, 4.0, 8.0}) {
      SweepPoint p{"", n, base};
      p.scene.noise_scale = n;
      std::snprintf(label, sizeof label, "noise x%g", n);
      p.label = label;
      out.push_back(p);
    }
  } else if (sweep == "pixel") {
    // Same field of view (499 x 20.8 um) and entrance position (15.6 um) at every pixel size.
    const double ref = 0.325;
    for (double px : {0.2, 0.325, 0.4, 0.5, 0.65}) {
      SweepPoint p{"", px, base};
      p.scene.pixel_size_um = px;
      p.scene.roi_width_px = static_cast<int>(std::lround(base.roi_width_px * ref / px));
      p.scene.roi_height_px = static_cast<int>(std::lround(base.roi_height_px * ref / px));
      p.scene.entrance_x_px = base.entrance_x_px * ref / px;
      std::snprintf(label, sizeof label, "%.3f um/px", px);
      p.label = label;
      out.push_back(p);
    }
  } else if (sweep == "crowding") {
    for (double rate : {10.0, 25.0, 50.0, 65.0, 80.0}) {
      SweepPoint p{"", rate, base};
      p.scene.cells_per_s = rate;
      std::snprintf(label, sizeof label, "%g cells/s", rate);
      p.label = label;
      out.push_back(p);
    }
  } else {
    throw std::invalid_argument("--sweep " + sweep + ": must be noise, pixel or crowding");
  }
  return out;
}

synthetic::SceneConfig calibrationScene(int cells, std::uint64_t seed, const synthetic::SceneConfig& base) {
  synthetic::SceneConfig c = base;
  c.cell_count = cells;
  c.seed = seed;
  // eps as a donor: wider ones do not fit the 7 um channel at low Ta (the scene refuses them)
  c.shear_modulus_gsd = std::max(c.shear_modulus_gsd, 1.32);  // a little wider in Ta than a donor (1.3)
  c.debris_per_s = c.platelets_per_s = c.doublets_per_s = c.tumblers_per_s = c.close_pairs_per_s = 0.0;
  c.wall_debris_count = 0;
  return c;
}

std::vector<pipeline::ShapeCalibrationSample> calibrationSamples(const synthetic::SceneConfig& scene_config,
                                                                 const pipeline::PipelineConfig& pipeline,
                                                                 const surface::CalibrationSurface& surface) {
  pipeline::PipelineConfig uncorrected = pipeline;
  uncorrected.measurement.shape_correction = false;
  const AccuracyReport rep = runBenchmark(scene_config, uncorrected, surface);
  const double px = scene_config.pixel_size_um;
  const double h = scene_config.channel_size_um;
  std::vector<pipeline::ShapeCalibrationSample> out;
  for (const CellComparison& c : rep.cells) {
    if (!(std::isfinite(c.ta_meas) && c.area_meas_um2 > 0.0)) continue;
    pipeline::ShapeCalibrationSample s;
    s.ta_measured = c.ta_meas;
    s.radius_measured_px = std::sqrt(c.area_meas_um2 / std::numbers::pi) / px;
    s.ta_true = c.ta_true;
    s.radius_true_px = 0.5 * c.eps_true * h / px;
    out.push_back(s);
  }
  return out;
}

}  // namespace parachute::accuracy
