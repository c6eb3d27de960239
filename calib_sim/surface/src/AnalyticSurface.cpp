// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/surface/AnalyticSurface.hpp"

#include <cmath>

namespace parachute::surface {

CalibrationSurface makeAnalyticSurface(const AnalyticSurfaceModel& model) {
  std::vector<double> ca = model.capillary_axis;
  if (ca.empty()) {
    constexpr int n = 14;
    for (int i = 0; i < n; ++i) ca.push_back(0.04 * std::pow(3.0 / 0.04, i / double(n - 1)));
  }
  std::vector<double> size = model.size_axis;
  if (size.empty()) {
    constexpr int n = 9;
    for (int j = 0; j < n; ++j) size.push_back(0.7 + 0.7 * j / double(n - 1));
  }
  SurfaceProvenance p;
  p.name = "analytic-demo";
  p.description =
      "Analytic test surface (smooth known functions, see AnalyticSurface.hpp); NOT a simulated "
      "calibration. Used by tests and by the demo until parachute-sim ships its surface.";
  p.generator = "parachute::surface::makeAnalyticSurface";
  p.parameters_json = "{\"amplitude\":" + std::to_string(model.amplitude) +
                      ",\"ca_half\":" + std::to_string(model.ca_half) +
                      ",\"vr0\":" + std::to_string(model.vr0) +
                      ",\"vr_slope\":" + std::to_string(model.vr_slope) +
                      ",\"vr_ca\":" + std::to_string(model.vr_ca) +
                      ",\"eps_growth\":" + std::to_string(model.eps_growth) + "}";
  SteadyStateFunctions f;
  f.taylor = [&model](double c, double sz) { return model.taylor(c, sz); };
  f.confinement = [&model](double c, double sz) { return model.confinement(c, sz); };
  f.velocity_ratio = [&model](double c, double sz) { return model.velocityRatio(c, sz); };
  return surfaceFromFunctions(std::move(ca), std::move(size), f, std::move(p));
}

CalibrationSurface surfaceFromFunctions(std::vector<double> ca, std::vector<double> size, const SteadyStateFunctions& f,
                                        SurfaceProvenance provenance) {
  std::vector<SurfaceNode> nodes;
  nodes.reserve(ca.size() * size.size());
  for (double s : size) {
    for (double c : ca) {
      SurfaceNode n;
      n.capillary_number = c;
      n.size_confinement = s;
      n.taylor_deformation = f.taylor(c, s);
      n.velocity_ratio = f.velocity_ratio(c, s);
      n.confinement = f.confinement(c, s);
      n.cell_capillary_number = c * n.velocity_ratio;
      n.steady_residual = 0.0;
      n.steady = true;
      nodes.push_back(n);
    }
  }
  return CalibrationSurface::fromNodes(std::move(ca), std::move(size), std::move(nodes), std::move(provenance));
}

}  // namespace parachute::surface
