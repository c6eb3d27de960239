// SPDX-License-Identifier: GPL-3.0-or-later
// parachute-surface: inspect a calibration surface file, query it, tabulate it on a grid, or
// write the analytic demo one.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <string>

#include "parachute/surface/AnalyticSurface.hpp"
#include "parachute/surface/CalibrationSurface.hpp"

namespace ps = parachute::surface;

int main(int argc, char** argv) {
  CLI::App app{"parachute-surface: inspect, query or create calibration surfaces"};
  app.require_subcommand(1);
  std::string file;
  auto* info = app.add_subcommand("info", "print provenance, domain, grid and checksum");
  info->add_option("FILE", file, "surface file (HDF5)")->required();
  double ta = 0, eps = 0;
  auto* query = app.add_subcommand("query", "print Ca_cell(Ta, eps) and its gradient");
  query->add_option("FILE", file, "surface file (HDF5)")->required();
  query->add_option("--ta", ta, "Taylor deformation")->required();
  query->add_option("--eps", eps, "confinement")->required();
  int n_ta = 121, n_eps = 121;
  std::string grid_out;
  auto* grid = app.add_subcommand("grid", "tabulate Ca_cell and U_cell/U over the table's (Ta, eps) box as CSV (for plots)");
  grid->add_option("FILE", file, "surface file (HDF5)")->required();
  grid->add_option("--n-ta", n_ta, "points along Ta (>= 2)")->check(CLI::Range(2, 100000));
  grid->add_option("--n-eps", n_eps, "points along eps (>= 2)")->check(CLI::Range(2, 100000));
  grid->add_option("--out", grid_out, "CSV file (default: standard output)");
  auto* analytic = app.add_subcommand("analytic", "write the analytic demo/test surface");
  analytic->add_option("--out", file, "output file")->required();
  CLI11_PARSE(app, argc, argv);

  try {
    if (*analytic) {
      ps::makeAnalyticSurface().save(file);
      std::printf("wrote %s\n", file.c_str());
      return 0;
    }
    const auto s = ps::CalibrationSurface::load(file);
    if (*info) {
      const auto& p = s.provenance();
      std::printf("file              %s\nname              %s\ngenerator         %s\n", file.c_str(),
                  p.name.c_str(), p.generator.c_str());
      std::printf("software          %s (%s)\ncreated           %s\nchecksum          %s\n",
                  p.software_version.c_str(), p.git_commit.c_str(), p.created_utc.c_str(),
                  s.checksum().c_str());
      std::printf("grid              %zu Ca x %zu sizes, Ca in [%.4g, %.4g], size in [%.4g, %.4g]\n",
                  s.capillaryAxis().size(), s.sizeAxis().size(), s.capillaryAxis().front(),
                  s.capillaryAxis().back(), s.sizeAxis().front(), s.sizeAxis().back());
      std::size_t steady = 0;
      for (const auto& n : s.nodes()) steady += n.steady;
      std::printf("steady nodes      %zu of %zu\n", steady, s.nodes().size());
      std::printf("table box         Ta in [%.4f, %.4f], eps in [%.4f, %.4f]\n", s.taylorMin(),
                  s.taylorMax(), s.confinementMin(), s.confinementMax());
      double ta_sd_max = 0.0, eps_sd_max = 0.0;
      for (const auto& n : s.nodes()) {
        if (!n.steady) continue;
        ta_sd_max = std::max(ta_sd_max, n.taylor_orientation_sd);
        eps_sd_max = std::max(eps_sd_max, n.confinement_orientation_sd);
      }
      if (s.hasOrientationSpread())
        std::printf("orientation       spread of the steady nodes up to %.4f in Ta, %.4f in eps\n", ta_sd_max, eps_sd_max);
      else
        std::printf("orientation       no spread recorded\n");
      std::printf("description       %s\n", p.description.c_str());
      for (const auto& w : s.warnings()) std::printf("warning           %s\n", w.c_str());
      return 0;
    }
    if (*grid) {
      // One row per point, Ta varying fastest; outside the domain the values are empty (the
      // surface is never extrapolated).
      std::FILE* out = grid_out.empty() ? stdout : std::fopen(grid_out.c_str(), "w");
      if (out == nullptr) throw std::runtime_error("--out " + grid_out + ": cannot be written (" + std::strerror(errno) + ")");
      std::fprintf(out, "taylor_deformation,confinement,cell_capillary_number,velocity_ratio,"
                        "taylor_orientation_sd,confinement_orientation_sd,orientation_correlation,orientation_relative_sd\n");
      std::size_t inside = 0;
      for (int j = 0; j < n_eps; ++j) {
        const double e = s.confinementMin() + (s.confinementMax() - s.confinementMin()) * j / (n_eps - 1);
        for (int i = 0; i < n_ta; ++i) {
          const double t = s.taylorMin() + (s.taylorMax() - s.taylorMin()) * i / (n_ta - 1);
          const auto g = s.cellCapillaryNumber(t, e);
          if (g.status == ps::LookupStatus::ok) {
            ++inside;
            // The orientation spread's own share of the relative 1-sigma of Ca_cell (and of mu_s).
            const double rel = std::sqrt(std::max(g.orientationCaVariance(), 0.0)) / g.cell_capillary_number;
            std::fprintf(out, "%.6f,%.6f,%.6g,%.6f,%.6f,%.6f,%.4f,%.5f\n", t, e, g.cell_capillary_number, g.velocity_ratio,
                         g.taylor_orientation_sd, g.confinement_orientation_sd, g.orientation_correlation, rel);
          } else {
            std::fprintf(out, "%.6f,%.6f,,,,,,\n", t, e);
          }
        }
      }
      const bool write_failed = std::ferror(out) != 0;
      if (out != stdout && std::fclose(out) != 0) throw std::runtime_error("--out " + grid_out + ": write failed");
      if (write_failed) throw std::runtime_error("grid: write failed");
      std::fprintf(stderr, "%d x %d points, %zu inside the domain\n", n_ta, n_eps, inside);
      return 0;
    }
    const auto q = s.cellCapillaryNumber(ta, eps);
    if (q.status != ps::LookupStatus::ok) {
      std::printf("Ta %.4f eps %.4f: outside the surface's domain\n", ta, eps);
      return 1;
    }
    std::printf("Ta %.4f eps %.4f: Ca_cell %.6g  dCa/dTa %.6g  dCa/deps %.6g  U_cell/U %.4f  "
                "orientation sd Ta %.4f eps %.4f corr %+.2f\n",
                ta, eps, q.cell_capillary_number, q.dca_dta, q.dca_deps, q.velocity_ratio, q.taylor_orientation_sd,
                q.confinement_orientation_sd, q.orientation_correlation);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parachute-surface: error: %s\n", e.what());
    return 2;
  }
}
