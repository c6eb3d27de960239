// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/surface/UtcTimestamp.hpp"
#include "parachute/simapp/SurfaceBuilder.hpp"

#include <parachute/Version.hpp>
#include <parachute/simapp/CaseRunner.hpp>
#include <parachute/simapp/MeshQuality.hpp>
#include <parachute/simapp/RotatedViews.hpp>
#include <parachute/simapp/RunOutput.hpp>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>

#include <nlohmann/json.hpp>

namespace parachute::simapp {
namespace {

namespace fs = std::filesystem;

std::string listOf(const std::vector<std::string>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size() && i < 12; ++i) out += (i ? ", " : "") + v[i];
  if (v.size() > 12) out += ", ... (" + std::to_string(v.size()) + " in all)";
  return out;
}

}  // namespace

NodeShape nodeShapeOf(const nlohmann::json& r) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  NodeShape out;
  out.taylor_deformation = r.contains("taylor_deformation") ? r.at("taylor_deformation").get<double>() : nan;
  out.confinement = r.contains("confinement") ? r.at("confinement").get<double>() : nan;
  if (r.contains("taylor_deformation_xz") && r.contains("confinement_xz")) {
    out.two_views = true;
    const double ta_xy = out.taylor_deformation, ta_xz = r.at("taylor_deformation_xz").get<double>();
    const double eps_xy = out.confinement, eps_xz = r.at("confinement_xz").get<double>();
    out.taylor_deformation = 0.5 * (ta_xy + ta_xz);
    out.confinement = 0.5 * (eps_xy + eps_xz);
    out.taylor_orientation_sd = 0.5 * std::fabs(ta_xy - ta_xz);
    out.confinement_orientation_sd = 0.5 * std::fabs(eps_xy - eps_xz);
    if (out.taylor_orientation_sd > 0.0 && out.confinement_orientation_sd > 0.0)
      out.orientation_correlation = (ta_xy - ta_xz) * (eps_xy - eps_xz) > 0.0 ? 1.0 : -1.0;
  }
  return out;
}

surface::CalibrationSurface buildSurface(const fs::path& dir, const SurfaceBuildOptions& options,
                                         SurfaceBuildReport* report) {
  if (options.exclude_unsteady_after_pieces < 0) {
    throw SurfaceBuildError("exclude_unsteady_after_pieces " + std::to_string(options.exclude_unsteady_after_pieces) +
                            ": must be 0 (off) or a number of pieces");
  }
  const fs::path sweep_file = dir / "sweep.json";
  if (!fs::exists(sweep_file)) {
    throw SurfaceBuildError("'" + dir.string() + "' is not a sweep folder (no sweep.json)");
  }
  nlohmann::json sweep;
  try {
    sweep = readJson(sweep_file);
  } catch (const std::exception& e) {
    throw SurfaceBuildError(e.what());
  }
  const auto ca_axis = sweep.at("capillary_axis").get<std::vector<double>>();
  const auto size_axis = sweep.at("size_axis").get<std::vector<double>>();
  const auto& cases = sweep.at("cases");
  if (cases.size() != ca_axis.size() * size_axis.size()) {
    throw SurfaceBuildError("'" + sweep_file.string() + "': " + std::to_string(cases.size()) +
                            " cases for a grid of " + std::to_string(size_axis.size()) + " x " +
                            std::to_string(ca_axis.size()));
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<surface::SurfaceNode> nodes(cases.size());
  std::vector<std::string> missing, unsteady, excluded, excluded_diverged;
  nlohmann::json node_records = nlohmann::json::array();
  nlohmann::json case_parameters;
  for (const auto& c : cases) {
    const int size_index = c.at("size_index").get<int>();
    const int ca_index = c.at("ca_index").get<int>();
    const std::string folder = c.at("folder").get<std::string>();
    surface::SurfaceNode& node = nodes.at(static_cast<std::size_t>(size_index) * ca_axis.size() +
                                          static_cast<std::size_t>(ca_index));
    node.capillary_number = c.at("capillary_number").get<double>();
    node.size_confinement = c.at("size_confinement").get<double>();
    node.confinement = node.taylor_deformation = node.velocity_ratio = node.cell_capillary_number = nan;
    node.steady_residual = nan;
    node.steady = false;
    const fs::path summary_file = dir / folder / "summary.json";
    nlohmann::json record = {{"folder", folder}, {"capillary_number", node.capillary_number},
                             {"size_confinement", node.size_confinement}};
    if (!fs::exists(summary_file)) {
      missing.push_back(folder);
      record["status"] = "missing";
      node_records.push_back(record);
      continue;
    }
    nlohmann::json s;
    try {
      s = readJson(summary_file);
    } catch (const std::exception& e) {
      throw SurfaceBuildError(e.what());
    }
    const std::string status = s.value("status", std::string("?"));
    record["status"] = status;
    if (status == "diverged") {
      const std::string error = s.value("error", std::string());
      record["error"] = error;
      const bool retried = fs::exists(dir / folder / "diverged-1.json");
      const bool past_retrying = retried || !fs::exists(dir / folder / kProgressShapeFile);
      if (options.exclude_diverged && past_retrying) {
        excluded_diverged.push_back(folder + " (" + (retried ? "diverged again after its retry: " : "diverged: ") +
                                    error + ")");
        record["excluded"] = retried ? "diverged twice" : "diverged, no progress shape to retry from";
      } else {
        unsteady.push_back(folder + (past_retrying ? " (diverged)" : " (diverged; sweep --retry-diverged can take it on again)"));
      }
      node_records.push_back(record);
      continue;
    }
    // A cell enters either way up: face to the camera (the run's x-y view) or turned a quarter
    // turn about the channel axis (its x-z view), the two states that the square duct's
    // symmetry maps onto each other, equally likely. The node is their mean, and half their
    // difference is how far one cell's Ta and eps lie from it: the orientation's share of that
    // cell's uncertainty (surface.md, "Orientation").
    const NodeShape shape = nodeShapeOf(s);
    node.taylor_deformation = shape.taylor_deformation;
    node.confinement = shape.confinement;
    node.taylor_orientation_sd = shape.taylor_orientation_sd;
    node.confinement_orientation_sd = shape.confinement_orientation_sd;
    node.orientation_correlation = shape.orientation_correlation;
    if (shape.two_views) {
      record["taylor_deformation_xy"] = s.at("taylor_deformation").get<double>();
      record["taylor_deformation_xz"] = s["taylor_deformation_xz"].get<double>();
      record["confinement_xy"] = s.at("confinement").get<double>();
      record["confinement_xz"] = s["confinement_xz"].get<double>();
      record["taylor_orientation_sd"] = node.taylor_orientation_sd;
      record["confinement_orientation_sd"] = node.confinement_orientation_sd;
      record["orientation_correlation"] = node.orientation_correlation;
    }
    node.velocity_ratio = s.at("velocity_ratio").get<double>();
    node.cell_capillary_number = s.at("cell_capillary_number").get<double>();
    node.steady_residual = s.value("residual", nan);
    node.steady = steadyUnderTheDuctCriterion(s);
    if (s.contains("silhouette_xy_over_h")) {
      node.silhouette_xy_over_h = s["silhouette_xy_over_h"].get<std::vector<double>>();
    }
    // Pieces: the first run and each --extend-unsteady continuation; restarts: a piece killed
    // and resumed from its progress shape (the fluid starts again from rest each time).
    const auto pieces = static_cast<int>(s.value("earlier_runs", nlohmann::json::array()).size()) + 1;
    if (!node.steady) {
      char residual[32];
      std::snprintf(residual, sizeof residual, "%.1e", node.steady_residual);
      const bool exhausted = status == "unsteady" && options.exclude_unsteady_after_pieces > 0 &&
                             pieces >= options.exclude_unsteady_after_pieces;
      if (exhausted) {
        excluded.push_back(folder + " (residual " + residual + " after " + std::to_string(pieces) + " pieces)");
        record["excluded"] = "unsteady after " + std::to_string(pieces) + " pieces";
      } else {
        unsteady.push_back(folder + (s.value("steady", false) ? " (steady on x-y Ta and U_cell only, the older criterion)"
                                                                : std::string(" (residual ") + residual + ")"));
      }
    }
    if (case_parameters.is_null()) case_parameters = s.value("parameters", nlohmann::json());
    record["steady"] = node.steady;
    record["steady_residual"] = node.steady_residual;
    record["steps"] = s.value("steps", 0);
    record["wall_seconds"] = s.value("wall_seconds", 0.0);
    record["mlups"] = s.value("mlups", 0.0);
    record["git_commit"] = s.value("git_commit", std::string());
    record["pieces"] = pieces;
    if (s.contains("confirmation")) record["confirmation"] = s["confirmation"];
    if (s.contains("retried_after_divergence")) record["retried_after_divergence"] = s["retried_after_divergence"];
    record["restarts"] = s.value("resumed", nlohmann::json::array()).size();
    // How close the final shape comes to itself (lattice units, capped at the search radius):
    // below ~1 the rear rim has folded onto itself closer than the kernel resolves.
    if (const auto gap = selfGapOfFinishedCase(s, dir / folder)) record["self_gap_lu"] = gap->lattice_units;
    node_records.push_back(record);
  }
  if (report) {
    report->total = static_cast<int>(cases.size());
    report->missing = static_cast<int>(missing.size());
    report->unsteady = static_cast<int>(unsteady.size());
    report->excluded = static_cast<int>(excluded.size() + excluded_diverged.size());
  }
  const bool complete = missing.empty() && unsteady.empty();
  if (!complete && !options.allow_incomplete) {
    std::string what = "sweep '" + dir.string() + "' is incomplete: ";
    if (!missing.empty()) what += std::to_string(missing.size()) + " of " + std::to_string(cases.size()) +
                                  " cases missing (" + listOf(missing) + ")";
    if (!unsteady.empty()) what += std::string(missing.empty() ? "" : "; ") + std::to_string(unsteady.size()) +
                                   " not steady (" + listOf(unsteady) + ")";
    what += "; finish the sweep, or pass --allow-incomplete for a labelled preview";
    throw SurfaceBuildError(what);
  }
  surface::SurfaceProvenance p;
  const std::string sweep_name = sweep.value("name", std::string("sweep"));
  p.name = complete ? sweep_name : sweep_name + "-INCOMPLETE-PREVIEW";
  p.description = sweep.value("description", std::string());
  if (!complete) {
    p.description = "INCOMPLETE PREVIEW, not a calibration: " + std::to_string(missing.size()) + " of " +
                    std::to_string(cases.size()) + " grid cases missing, " + std::to_string(unsteady.size()) +
                    " not steady. " + p.description;
  }
  if (!excluded.empty()) {
    p.description += " " + std::to_string(excluded.size()) + " of " + std::to_string(cases.size()) +
                     " nodes left out, unsteady after the sweep's whole piece budget: " + listOf(excluded) + ".";
  }
  if (!excluded_diverged.empty()) {
    p.description += " " + std::to_string(excluded_diverged.size()) + " of " + std::to_string(cases.size()) +
                     " nodes left out, diverged: " + listOf(excluded_diverged) + ".";
  }
  p.generator = std::string("parachute-sim ") + kVersion;
  p.software_version = kVersion;
  p.git_commit = kGitCommit;
  p.created_utc = surface::utcTimestampNow();
  nlohmann::json params = {{"sweep", sweep},
                           {"case_parameters", case_parameters},
                           {"resolution", case_parameters.value("resolution", 0)},
                           {"mesh_nodes", case_parameters.value("mesh_nodes", 0)},
                           {"complete", complete},
                           {"excluded_unsteady", excluded},
                           {"exclude_unsteady_after_pieces", options.exclude_unsteady_after_pieces},
                           {"excluded_diverged", excluded_diverged},
                           {"nodes", node_records}};
  p.parameters_json = params.dump();
  try {
    return surface::CalibrationSurface::fromNodes(ca_axis, size_axis, std::move(nodes), std::move(p));
  } catch (const surface::SurfaceError& e) {
    throw SurfaceBuildError("sweep '" + dir.string() + "': " + e.what());
  }
}

}  // namespace parachute::simapp
