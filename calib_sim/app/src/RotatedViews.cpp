// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/simapp/RotatedViews.hpp"

#include <parachute/simapp/CaseConfig.hpp>
#include <parachute/simapp/CaseSetup.hpp>
#include <parachute/simapp/CaseSolvers.hpp>
#include <parachute/simapp/RunOutput.hpp>

#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace parachute::simapp {

RotatedViews rotatedViews(SilhouetteMeter& meter, const double* x, const double* y, const double* z,
                          std::size_t n_nodes, const int* triangles, std::size_t n_triangles, int n_angles) {
  if (n_angles < 1) throw std::invalid_argument("rotatedViews: n_angles " + std::to_string(n_angles) + " < 1");
  RotatedViews out;
  std::vector<double> v(n_nodes);
  for (int k = 0; k < n_angles; ++k) {
    const double theta = std::numbers::pi * static_cast<double>(k) / n_angles;
    const double c = std::cos(theta), s = std::sin(theta);
    for (std::size_t i = 0; i < n_nodes; ++i) v[i] = c * y[i] + s * z[i];
    const ProjectedShape view = meter.measure(x, v.data(), n_nodes, triangles, n_triangles);
    out.angles_deg.push_back(180.0 * static_cast<double>(k) / n_angles);
    out.taylor_deformation.push_back(view.taylor_deformation);
    out.confinement.push_back(view.confinement);
  }
  return out;
}

namespace {

// A finished rbc_duct case's set-up and final shape (lattice units, x relative to the centroid).
struct FinalShape {
  CaseSetup setup;
  membrane::TriangleMesh mesh;  ///< the resting cell, for its triangles
  std::vector<double> x_rel, y, z;
};

FinalShape loadFinalShape(const std::filesystem::path& case_dir) {
  const auto case_file = case_dir / "case.toml";
  const auto shape_file = case_dir / "final_shape.json";
  if (!std::filesystem::exists(case_file)) throw CaseError("'" + case_file.string() + "' does not exist");
  if (!std::filesystem::exists(shape_file)) throw CaseError("'" + shape_file.string() + "' does not exist");
  FinalShape f{makeSetup(loadCase(case_file)), {}, {}, {}, {}};
  const CaseConfig& c = f.setup.config;
  if (c.kind != CaseKind::rbc_duct) throw CaseError("'" + case_file.string() + "' is not an rbc_duct case");
  const nlohmann::json shape = readJson(shape_file);
  f.mesh = restingDuctCell(f.setup);
  f.x_rel = shape.at("x_rel").get<std::vector<double>>();
  f.y = shape.at("y").get<std::vector<double>>();
  f.z = shape.at("z").get<std::vector<double>>();
  if (shape.value("resolution", 0) != c.resolution || f.x_rel.size() != f.mesh.nodeCount() ||
      f.y.size() != f.x_rel.size() || f.z.size() != f.x_rel.size()) {
    throw CaseError("'" + shape_file.string() + "' has " + std::to_string(f.x_rel.size()) + " nodes at resolution " +
                    std::to_string(shape.value("resolution", 0)) + "; its case.toml has " +
                    std::to_string(f.mesh.nodeCount()) + " at " + std::to_string(c.resolution));
  }
  return f;
}

}  // namespace

RotatedViews rotatedViewsOfCase(const std::filesystem::path& case_dir, int n_angles) {
  FinalShape f = loadFinalShape(case_dir);
  const CaseSetup& setup = f.setup;
  const CaseConfig& c = setup.config;
  // Lattice units to um, about the duct's axis (where the two mirror planes of the cell meet).
  const double dx_um = setup.units.dx_m() * 1e6;
  const double axis_y = 0.5 * (setup.ny - 1), axis_z = 0.5 * (setup.nz - 1);
  std::vector<double> xu(f.x_rel.size());
  for (std::size_t i = 0; i < xu.size(); ++i) {
    xu[i] = f.x_rel[i] * dx_um;
    f.y[i] = (f.y[i] - axis_y) * dx_um;
    f.z[i] = (f.z[i] - axis_z) * dx_um;
  }
  SilhouetteMeter meter(c.observables.pixel_size_um, c.channel.size_um, c.observables.subpixel_offsets,
                        static_cast<unsigned>(c.observables.seed));
  static_assert(sizeof(std::array<int, 3>) == 3 * sizeof(int));
  return rotatedViews(meter, xu.data(), f.y.data(), f.z.data(), xu.size(), f.mesh.triangles.front().data(),
                      f.mesh.triangleCount(), n_angles);
}

SelfGap selfGapOfCase(const std::filesystem::path& case_dir) {
  const FinalShape f = loadFinalShape(case_dir);
  SelfApproach approach(f.mesh.triangles, f.mesh.nodeCount(), kSelfGapSearchLu);
  return approach.measure(f.x_rel.data(), f.y.data(), f.z.data());
}

std::optional<SelfGapReading> selfGapOfFinishedCase(const nlohmann::json& summary,
                                                    const std::filesystem::path& case_dir) {
  if (summary.contains("self_gap") && summary["self_gap"].is_object()) {
    const nlohmann::json& g = summary["self_gap"];
    if (!g.contains("lattice_units") || !g["lattice_units"].is_number()) return std::nullopt;
    return SelfGapReading{g["lattice_units"].get<double>(), g.value("capped", false)};
  }
  if (!std::filesystem::exists(case_dir / "final_shape.json") || !std::filesystem::exists(case_dir / "case.toml"))
    return std::nullopt;
  try {
    const SelfGap gap = selfGapOfCase(case_dir);
    return SelfGapReading{gap.cappedDistance(), !gap.found};
  } catch (const CaseError&) {
    return std::nullopt;  // a shape that does not match its case file
  }
}

}  // namespace parachute::simapp
