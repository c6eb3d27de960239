// SPDX-License-Identifier: GPL-3.0-or-later
// parachute-bench-accuracy: the full daemon pipeline on synthetic runs, against their truth.
//
//   parachute-bench-accuracy [--cells 2000] [--seed 1] [--json accuracy.json]
//   parachute-bench-accuracy --sweep noise|pixel|crowding [--cells 400]
//   parachute-bench-accuracy --fit-correction model.json [--cells 3000]
//
// See docs/accuracy.md for what each number means.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "parachute/accuracy/AccuracyBench.hpp"
#include "parachute/camera/Camera.hpp"
#include "parachute/camera/CameraUri.hpp"
#include "parachute/camera/SyntheticCamera.hpp"
#include "parachute/daemon/DaemonConfig.hpp"
#include "parachute/surface/AnalyticSurface.hpp"
#include "parachute/synthetic/SceneConfig.hpp"

namespace fs = std::filesystem;
using namespace parachute;

namespace {

std::vector<fs::path> dataDirs() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("PARACHUTE_DATA_DIR")) dirs.emplace_back(env);
#ifdef PARACHUTE_SOURCE_DATA_DIR
  dirs.emplace_back(PARACHUTE_SOURCE_DATA_DIR);
#endif
  return dirs;
}

// Scene from the defaults plus "key=value" pairs in the synthetic camera's URI vocabulary.
// The scene's URI as the daemon would open it with this surface: a surface file's cells get
// population=fit unless --scene sets a population key (daemon::effectiveCameraUri).
std::string sceneUri(int cells, std::uint64_t seed, const std::vector<std::string>& keys,
                     const daemon::SurfaceChoice& choice) {
  std::string uri = "synthetic:?cells=" + std::to_string(cells) + "&seed=" + std::to_string(seed);
  for (const std::string& k : keys) uri += "&" + k;
  return daemon::effectiveCameraUri(uri, choice);
}

bool fitsPopulation(const std::string& uri) { return camera::CameraUri::parse(uri).get("population") == "fit"; }

synthetic::SceneConfig sceneFrom(int cells, std::uint64_t seed, const std::vector<std::string>& keys,
                                 const surface::CalibrationSurface& surface, const daemon::SurfaceChoice& choice) {
  return camera::sceneConfigFromUri(camera::CameraUri::parse(sceneUri(cells, seed, keys, choice)), surface);
}

// True when `c` was fitted for the scene's pixel size.
bool fits(const pipeline::ShapeCorrection& c, const synthetic::SceneConfig& s) {
  return c.enabled() && std::abs(c.model().pixel_size_um - s.pixel_size_um) <= 0.01 * s.pixel_size_um;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"parachute-bench-accuracy: runs the full measurement pipeline on synthetic recordings with known "
               "truth and prints recall, false reports, mu_s errors, biases and the coverage of the 1-sigma "
               "intervals (docs/accuracy.md)"};
  int cells = 2000;
  std::uint64_t seed = 1;
  std::string surface_path = "default";
  std::string config_file;
  std::vector<std::string> sets, scene_keys;
  std::string json_file, sweep, fit_file;
  bool with_cells = false;
  std::string correction_mode = "on";
  std::string csv_file, points_file;
  app.add_option("--cells", cells, "cells per run (default 2000; 400 per sweep point, 3000 for --fit-correction)")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--seed", seed, "scene seed (sweep point i uses seed + i)");
  app.add_option("--surface", surface_path, "calibration surface: default (the shipped one), analytic:, or a file");
  app.add_option("--config", config_file, "parachuted TOML file (only its [geometry]..[measurement] tables matter)");
  app.add_option("--set", sets, "parachuted key override, e.g. --set segmentation.threshold_sigma=4");
  app.add_option("--scene", scene_keys, "synthetic camera key, e.g. --scene noise=2 --scene cells_per_s=80");
  app.add_option("--json", json_file, "also write the results as JSON to this file");
  app.add_option("--reports-csv", csv_file, "write every report with its truth match as CSV (diagnosis)");
  app.add_option("--points-csv", points_file, "write every steady trajectory point as CSV (diagnosis)");
  app.add_flag("--with-cells", with_cells, "include every recalled cell in the JSON");
  app.add_option("--sweep", sweep, "noise | pixel | crowding: one run per point, a table of how the errors grow");
  app.add_option("--shape-correction", correction_mode,
                 "on (default): the pixelation/blur correction the daemon would use (the model beside the surface file, else the built-in one for the default optics); off; or a model JSON file")
      ->check(CLI::IsMember({"on", "off"}) | CLI::ExistingFile);
  app.add_option("--fit-correction", fit_file,
                 "fit the pixelation/blur correction on a calibration population and write it as JSON");
  CLI11_PARSE(app, argc, argv);

  try {
    daemon::DaemonConfig cfg;
    if (!config_file.empty()) daemon::applyFile(cfg, config_file);
    for (const std::string& s : sets) daemon::applyOverride(cfg, s, "--set");
    daemon::SurfaceConfig sc;
    sc.path = surface_path;
    const daemon::SurfaceChoice choice = daemon::chooseSurface(sc, dataDirs());
    const surface::CalibrationSurface surf =
        choice.file.empty() ? surface::makeAnalyticSurface() : surface::CalibrationSurface::load(choice.file);
    std::fprintf(stderr, "parachute-bench-accuracy: surface: %s, checksum %s\n", choice.description.c_str(),
                 surf.checksum().c_str());
    const bool cells_given = app.count("--cells") > 0;
    // "on": the pipeline's own correction, chosen as the daemon chooses it (the model beside the
    // surface file, else the built-in one); a file: that model instead, applied to the pipeline's
    // uncorrected results (remeasure()).
    pipeline::ShapeCorrection correction;
    if (correction_mode == "on") {
      cfg.pipeline.measurement.shape_correction = true;
      const daemon::ShapeCorrectionChoice chosen = daemon::chooseShapeCorrection(cfg.pipeline.measurement, choice);
      cfg.pipeline.measurement.shape_correction_file = chosen.file;
      correction = chosen.file.empty() ? pipeline::ShapeCorrection::defaultForSyntheticOptics()
                                       : pipeline::ShapeCorrection(pipeline::loadShapeCorrectionModel(chosen.file));
      std::fprintf(stderr, "parachute-bench-accuracy: shape correction: %s\n", chosen.description.c_str());
    } else {
      cfg.pipeline.measurement.shape_correction = false;
      if (correction_mode != "off") correction = pipeline::ShapeCorrection(pipeline::loadShapeCorrectionModel(correction_mode));
    }
    const bool builtin = correction_mode == "on";
    nlohmann::json out;
    out["surface"] = {{"description", choice.description}, {"checksum", surf.checksum()}};
    out["seed"] = seed;
    out["shape_correction"] = correction.enabled() ? correction.model().description : "off";

    if (!fit_file.empty()) {
      const int n = cells_given ? cells : 3000;
      const synthetic::SceneConfig base = sceneFrom(n, seed, scene_keys, surf, choice);
      synthetic::SceneConfig scene = accuracy::calibrationScene(n, seed + 1000, base);
      // The calibration population is a little wider than the scene's; fitted again, it stays
      // inside a surface that the scene's population had to be fitted to.
      if (fitsPopulation(sceneUri(n, seed, scene_keys, choice))) {
        scene = synthetic::fitPopulationToSurface(scene, surf);
      }
      pipeline::PipelineConfig p = cfg.pipeline;
      std::fprintf(stderr, "parachute-bench-accuracy: calibration run of %d cells (seed %llu)...\n", n,
                   static_cast<unsigned long long>(scene.seed));
      const auto samples = accuracy::calibrationSamples(scene, p, surf);
      const auto model = pipeline::ShapeCorrection::fit(
          samples, scene.pixel_size_um,
          "fitted by parachute-bench-accuracy --fit-correction on " + std::to_string(samples.size()) +
              " synthetic cells of surface '" + surf.provenance().name + "' (" + surf.checksum() + ", seed " +
              std::to_string(scene.seed) + ")");
      pipeline::saveShapeCorrectionModel(model, fit_file);
      std::printf("%s", std::string(std::istreambuf_iterator<char>(std::ifstream(fit_file).rdbuf()), {}).c_str());
      return 0;
    }

    if (!sweep.empty()) {
      const int n = cells_given ? cells : 400;
      const synthetic::SceneConfig base = sceneFrom(n, seed, scene_keys, surf, choice);
      auto points = accuracy::sweepPoints(sweep, base);
      std::printf("sweep %s, %d cells per point\n", sweep.c_str(), n);
      std::printf("%-16s %8s %8s %8s %8s %9s %9s %9s %9s %9s %9s %8s\n", "point", "in_view", "recall", "false",
                  "med|e|", "p90|e|", "gmean_e", "gsd_e", "Ta_bias", "eps_bias", "U_bias%", "cover");
      nlohmann::json rows = nlohmann::json::array();
      int i = 0;
      for (auto& p : points) {
        p.scene.seed = seed + static_cast<std::uint64_t>(i++);
        // The pipeline corrects at the built-in model's pixel size; at another one (pixel sweep)
        // a correction is fitted for it first (its own calibration population) and applied to
        // the pipeline's uncorrected results.
        pipeline::ShapeCorrection posthoc;
        if (!builtin && fits(correction, p.scene)) posthoc = correction;
        if (correction.enabled() && !fits(correction, p.scene)) {
          const auto samples = accuracy::calibrationSamples(
              accuracy::calibrationScene(std::max(600, n), seed + 1000 + static_cast<std::uint64_t>(i), p.scene),
              cfg.pipeline, surf);
          posthoc = pipeline::ShapeCorrection(pipeline::ShapeCorrection::fit(samples, p.scene.pixel_size_um, "sweep"));
        }
        const accuracy::AccuracyReport r = accuracy::runBenchmark(p.scene, cfg.pipeline, surf, nullptr, &posthoc);
        std::printf("%-16s %8.2f %7.1f%% %7.2f%% %7.2f%% %8.2f%% %+8.2f%% %+8.2f%% %+9.4f %+9.4f %+8.2f%% %7.1f%%\n",
                    p.label.c_str(), r.mean_cells_in_view, 100 * r.recall, 100 * r.false_fraction,
                    100 * r.mu_err_median_abs, 100 * r.mu_err_p90_abs, 100 * r.gmean_err, 100 * r.gsd_err, r.ta_bias,
                    r.eps_bias, 100 * r.u_bias_rel, 100 * r.coverage);
        std::fflush(stdout);
        nlohmann::json j = accuracy::toJson(r, with_cells);
        j["label"] = p.label;
        j["value"] = p.value;
        rows.push_back(std::move(j));
      }
      out["sweep"] = sweep;
      out["points"] = std::move(rows);
    } else {
      const synthetic::SceneConfig scene = sceneFrom(cells, seed, scene_keys, surf, choice);
      accuracy::RunOutput raw;
      pipeline::ShapeCorrection posthoc;
      if (!builtin && fits(correction, scene)) posthoc = correction;
      const accuracy::AccuracyReport r = accuracy::runBenchmark(scene, cfg.pipeline, surf, &raw, &posthoc);
      if (correction.enabled() && !fits(correction, scene))
        std::fprintf(stderr, "parachute-bench-accuracy: warning: the shape correction is for %.3f um/px, the scene "
                             "has %.3f um/px: not applied\n", correction.model().pixel_size_um, scene.pixel_size_um);
      std::printf("parachute-bench-accuracy: %d cells, seed %llu\n%s", cells, static_cast<unsigned long long>(seed),
                  accuracy::formatTable(r).c_str());
      out["report"] = accuracy::toJson(r, with_cells);
      if (!csv_file.empty()) std::ofstream(csv_file) << accuracy::recordsCsv(r);
      if (!points_file.empty()) {
        std::ofstream f(points_file);
        f << "cell_id,frame_id,x_um,y_um,area_um2,ta\n";
        for (const auto& p : raw.points)
          if (p.steady) f << p.cell_id << ',' << p.frame_id << ',' << p.x_um << ',' << p.y_um << ',' << p.area_um2 << ',' << p.ta << '\n';
      }
    }
    if (!json_file.empty()) {
      std::ofstream f(json_file);
      if (!f) throw std::runtime_error("--json " + json_file + ": cannot open for writing");
      f << out.dump(2) << "\n";
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parachute-bench-accuracy: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
