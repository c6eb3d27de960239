// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/surface/CalibrationSurface.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_interp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <limits>
#include <memory>

namespace parachute::surface {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kTaSamples = 257;
constexpr std::size_t kEpsSamples = 129;

bool strictlyIncreasing(const std::vector<double>& v) {
  for (std::size_t i = 1; i < v.size(); ++i)
    if (!(v[i] > v[i - 1])) return false;
  return true;
}

/// Monotone 1-D interpolation: Steffen (GSL) with >= 3 points, linear with 2. Evaluates only
/// inside [x.front(), x.back()]; NaN outside.
class MonotoneCurve {
 public:
  MonotoneCurve(const std::vector<double>& x, const std::vector<double>& y) : x_(x), y_(y) {
    if (x_.size() >= 3) {
      interp_.reset(gsl_interp_alloc(gsl_interp_steffen, x_.size()));
      gsl_interp_init(interp_.get(), x_.data(), y_.data(), x_.size());
    }
  }
  double operator()(double xq) const {
    if (x_.size() < 2 || xq < x_.front() || xq > x_.back()) return kNaN;
    if (interp_) {
      double out = kNaN;
      if (gsl_interp_eval_e(interp_.get(), x_.data(), y_.data(), xq, nullptr, &out) != GSL_SUCCESS)
        return kNaN;
      return out;
    }
    const double t = (xq - x_[0]) / (x_[1] - x_[0]);
    return y_[0] + t * (y_[1] - y_[0]);
  }

 private:
  struct Free {
    void operator()(gsl_interp* p) const { gsl_interp_free(p); }
  };
  std::vector<double> x_, y_;
  std::unique_ptr<gsl_interp, Free> interp_;
};

// The node values the look-up table carries besides Ca_cell, all interpolated alike; the first
// always, the three of the orientation spread only where a surface has one.
constexpr double SurfaceNode::*kCarried[] = {&SurfaceNode::velocity_ratio, &SurfaceNode::taylor_orientation_sd,
                                             &SurfaceNode::confinement_orientation_sd,
                                             &SurfaceNode::orientation_correlation};
constexpr std::size_t kCarriedCount = std::size(kCarried);

bool anyOrientationSpread(const std::vector<SurfaceNode>& nodes) {
  for (const auto& n : nodes)
    if (n.taylor_orientation_sd != 0.0 || n.confinement_orientation_sd != 0.0 || n.orientation_correlation != 0.0)
      return true;
  return false;
}

std::string fnv1a64(const std::vector<double>& ca, const std::vector<double>& size,
                    const std::vector<SurfaceNode>& nodes) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 1099511628211ull;
    }
  };
  for (double v : ca) mix(&v, sizeof v);
  for (double v : size) mix(&v, sizeof v);
  for (const auto& n : nodes) {
    const double f[] = {n.capillary_number, n.size_confinement, n.confinement,
                        n.taylor_deformation, n.velocity_ratio, n.cell_capillary_number,
                        n.steady_residual};
    mix(f, sizeof f);
    const unsigned char s = n.steady ? 1 : 0;
    mix(&s, 1);
  }
  // The spread enters only where a surface has one, so surfaces without it keep their checksum.
  if (anyOrientationSpread(nodes)) {
    for (const auto& n : nodes) {
      const double f[] = {n.taylor_orientation_sd, n.confinement_orientation_sd, n.orientation_correlation};
      mix(f, sizeof f);
    }
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "fnv1a64:%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace

CalibrationSurface CalibrationSurface::fromNodes(std::vector<double> capillary_axis,
                                                 std::vector<double> size_axis,
                                                 std::vector<SurfaceNode> nodes,
                                                 SurfaceProvenance provenance) {
  const std::string who = "surface '" + provenance.name + "'";
  if (capillary_axis.size() < 2 || !strictlyIncreasing(capillary_axis))
    throw SurfaceError(who + ": capillary_number axis must have >= 2 strictly increasing values");
  if (size_axis.size() < 2 || !strictlyIncreasing(size_axis))
    throw SurfaceError(who + ": size_confinement axis must have >= 2 strictly increasing values");
  if (nodes.size() != capillary_axis.size() * size_axis.size())
    throw SurfaceError(who + ": " + std::to_string(nodes.size()) + " nodes for a " +
                       std::to_string(size_axis.size()) + " x " +
                       std::to_string(capillary_axis.size()) + " grid");
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const auto& n = nodes[i];
    if (!n.steady) continue;
    if (!std::isfinite(n.confinement) || !std::isfinite(n.taylor_deformation) ||
        !std::isfinite(n.velocity_ratio) || !std::isfinite(n.cell_capillary_number) ||
        n.confinement <= 0 || n.velocity_ratio <= 0 || n.cell_capillary_number <= 0)
      throw SurfaceError(who + ": node " + std::to_string(i) + " (size " +
                         std::to_string(i / capillary_axis.size()) + ", Ca index " +
                         std::to_string(i % capillary_axis.size()) +
                         ") is steady but holds a non-finite or non-positive value");
    if (!(n.taylor_orientation_sd >= 0.0) || !(n.confinement_orientation_sd >= 0.0) ||
        !(std::fabs(n.orientation_correlation) <= 1.0 + 1e-12) || !std::isfinite(n.taylor_orientation_sd) ||
        !std::isfinite(n.confinement_orientation_sd))
      throw SurfaceError(who + ": node " + std::to_string(i) + " (size " +
                         std::to_string(i / capillary_axis.size()) + ", Ca index " +
                         std::to_string(i % capillary_axis.size()) +
                         ") has an orientation spread that is negative, not finite, or a correlation outside [-1, 1]");
  }
  CalibrationSurface s;
  s.ca_axis_ = std::move(capillary_axis);
  s.size_axis_ = std::move(size_axis);
  s.nodes_ = std::move(nodes);
  s.provenance_ = std::move(provenance);
  s.checksum_ = fnv1a64(s.ca_axis_, s.size_axis_, s.nodes_);
  s.buildTable();
  return s;
}

void CalibrationSurface::buildTable() {
  gsl_set_error_handler_off();
  const std::size_t n_ca = ca_axis_.size();
  const std::size_t n_size = size_axis_.size();

  // Per size column: the longest run of steady nodes, in Ca order, along which Ta rises (the
  // first such run of that length where several tie), as curves of u = ln Ca (Steffen: no
  // overshoot, so Ta stays increasing in u). Nodes outside the run -- a branch of other shapes
  // at low Ca, or a fall of Ta at high Ca -- are left out with a warning: there (Ta, eps) does
  // not tell Ca apart.
  struct Column {
    std::vector<double> u, ta, eps;
    std::array<std::vector<double>, kCarriedCount> carried;
  };
  static_assert(kCarriedCount == std::tuple_size_v<decltype(carried_tables_)>);
  const std::size_t n_carried = anyOrientationSpread(nodes_) ? kCarriedCount : 1;
  std::vector<Column> columns(n_size);
  std::vector<std::size_t> steady_ca;
  for (std::size_t j = 0; j < n_size; ++j) {
    steady_ca.clear();
    for (std::size_t i = 0; i < n_ca; ++i)
      if (nodes_[j * n_ca + i].steady) steady_ca.push_back(i);
    std::size_t best_first = 0, best_length = steady_ca.empty() ? 0 : 1;
    for (std::size_t first = 0, k = 1; k <= steady_ca.size(); ++k) {
      const bool rises = k < steady_ca.size() && nodes_[j * n_ca + steady_ca[k]].taylor_deformation >
                                                     nodes_[j * n_ca + steady_ca[k - 1]].taylor_deformation;
      if (rises) continue;
      if (k - first > best_length) {
        best_first = first;
        best_length = k - first;
      }
      first = k;
    }
    if (best_length < steady_ca.size()) {
      std::string left_out;
      for (std::size_t k = 0; k < steady_ca.size(); ++k) {
        if (k >= best_first && k < best_first + best_length) continue;
        left_out += (left_out.empty() ? "" : ", ") + std::to_string(ca_axis_[steady_ca[k]]);
      }
      warnings_.push_back("size " + std::to_string(size_axis_[j]) + ": Ta does not rise with Ca over the column; kept Ca " +
                          std::to_string(ca_axis_[steady_ca[best_first]]) + " to " +
                          std::to_string(ca_axis_[steady_ca[best_first + best_length - 1]]) +
                          ", left out Ca = " + left_out);
    }
    Column& c = columns[j];
    for (std::size_t k = best_first; k < best_first + best_length; ++k) {
      const std::size_t i = steady_ca[k];
      const SurfaceNode& n = nodes_[j * n_ca + i];
      c.u.push_back(std::log(ca_axis_[i]));
      c.ta.push_back(n.taylor_deformation);
      c.eps.push_back(n.confinement);
      for (std::size_t f = 0; f < n_carried; ++f) c.carried[f].push_back(n.*kCarried[f]);
    }
  }

  double ta_lo = std::numeric_limits<double>::max(), ta_hi = -ta_lo;
  double eps_lo = ta_lo, eps_hi = -ta_lo;
  for (const Column& c : columns) {
    if (c.ta.size() < 2) continue;
    ta_lo = std::min(ta_lo, c.ta.front());
    ta_hi = std::max(ta_hi, c.ta.back());
    for (double e : c.eps) {
      eps_lo = std::min(eps_lo, e);
      eps_hi = std::max(eps_hi, e);
    }
  }
  if (!(ta_hi > ta_lo) || !(eps_hi > eps_lo))
    throw SurfaceError("surface '" + provenance_.name +
                       "': fewer than two size columns with two or more steady nodes");

  ta_axis_.resize(kTaSamples);
  eps_axis_.resize(kEpsSamples);
  for (std::size_t k = 0; k < kTaSamples; ++k)
    ta_axis_[k] = ta_lo + (ta_hi - ta_lo) * static_cast<double>(k) / (kTaSamples - 1);
  for (std::size_t l = 0; l < kEpsSamples; ++l)
    eps_axis_[l] = eps_lo + (eps_hi - eps_lo) * static_cast<double>(l) / (kEpsSamples - 1);
  ca_cell_table_.assign(kTaSamples * kEpsSamples, kNaN);
  for (std::size_t f = 0; f < kCarriedCount; ++f) {
    if (f < n_carried) carried_tables_[f].assign(kTaSamples * kEpsSamples, kNaN);
    else carried_tables_[f].clear();
  }
  // Table points covered by a triangle whose value disagrees with the first cover's: a fold of
  // the map (Ca, size) -> (Ta, eps), where one (Ta, eps) has two answers.
  std::vector<unsigned char> ambiguous(kTaSamples * kEpsSamples, 0);

  // The map from parameters to observables between two adjacent columns j, j+1: at u = ln Ca
  // and a size between theirs, Ta, eps and U_cell/U are interpolated across the sizes from the
  // columns' curves at that Ca; Ca_cell = Ca * U_cell/U. The table is filled by rasterising
  // this map on a fine mesh of
  // parameter quads (two triangles each, linear inside) into the regular (Ta, eps) table, so
  // the domain is the whole image of the simulated parameter range between the columns, not
  // only the Ta range that both columns reach.
  constexpr int kUSteps = 256, kSSteps = 48;
  const double dta = (ta_hi - ta_lo) / (kTaSamples - 1), deps = (eps_hi - eps_lo) / (kEpsSamples - 1);
  struct Vertex {
    double ta, eps, cac;
    std::array<double, kCarriedCount> carried;
  };
  auto fill = [&](const Vertex& a, const Vertex& b, const Vertex& c) {
    const double det = (b.ta - a.ta) * (c.eps - a.eps) - (c.ta - a.ta) * (b.eps - a.eps);
    if (!(std::fabs(det) > 0.0)) return;
    // The table samples inside the triangle's bounding box.
    auto first = [](double v) { return std::max(0, static_cast<int>(std::ceil(v))); };
    auto last = [](double v, std::size_t n) { return std::min(static_cast<int>(n) - 1, static_cast<int>(std::floor(v))); };
    const int k_lo = first((std::min({a.ta, b.ta, c.ta}) - ta_lo) / dta);
    const int k_hi = last((std::max({a.ta, b.ta, c.ta}) - ta_lo) / dta, kTaSamples);
    const int l_lo = first((std::min({a.eps, b.eps, c.eps}) - eps_lo) / deps);
    const int l_hi = last((std::max({a.eps, b.eps, c.eps}) - eps_lo) / deps, kEpsSamples);
    const double tol = 1e-12;
    for (int l = l_lo; l <= l_hi; ++l) {
      for (int k = k_lo; k <= k_hi; ++k) {
        const double t = ta_axis_[static_cast<std::size_t>(k)], e = eps_axis_[static_cast<std::size_t>(l)];
        const double wb = ((t - a.ta) * (c.eps - a.eps) - (c.ta - a.ta) * (e - a.eps)) / det;
        const double wc = ((b.ta - a.ta) * (e - a.eps) - (t - a.ta) * (b.eps - a.eps)) / det;
        const double wa = 1.0 - wb - wc;
        if (wa < -tol || wb < -tol || wc < -tol) continue;
        const std::size_t idx = static_cast<std::size_t>(l) * kTaSamples + static_cast<std::size_t>(k);
        const double cac = wa * a.cac + wb * b.cac + wc * c.cac;
        double& slot = ca_cell_table_[idx];
        if (std::isnan(slot)) {
          if (!ambiguous[idx]) {
            slot = cac;
            for (std::size_t f = 0; f < n_carried; ++f)
              carried_tables_[f][idx] = wa * a.carried[f] + wb * b.carried[f] + wc * c.carried[f];
          }
        } else if (std::fabs(slot - cac) > 1e-6 * std::fabs(cac)) {
          // Covered twice with different answers: a fold. (Adjacent triangles agree on their
          // shared edges; two pairs of columns meet along a column's curve, sampled in each.)
          ambiguous[idx] = 1;
        }
      }
    }
  };

  std::vector<MonotoneCurve> ta_of_u, eps_of_u;
  std::array<std::vector<MonotoneCurve>, kCarriedCount> carried_of_u;
  for (const Column& c : columns) {
    ta_of_u.emplace_back(c.u, c.ta);
    eps_of_u.emplace_back(c.u, c.eps);
    for (std::size_t f = 0; f < n_carried; ++f) carried_of_u[f].emplace_back(c.u, c.carried[f]);
  }
  // Whether a column reaches every Ca of [u0, u1].
  auto covers = [&](std::size_t j, double u0, double u1) {
    const Column& c = columns[j];
    return c.u.size() >= 2 && u0 >= c.u.front() && u1 <= c.u.back();
  };
  std::vector<Vertex> row0(kSSteps + 1), row1(kSSteps + 1);
  std::vector<double> run_size, run_ta, run_eps;
  std::array<std::vector<double>, kCarriedCount> run_carried;
  for (std::size_t j = 0; j + 1 < n_size; ++j) {
    const Column &c0 = columns[j], &c1 = columns[j + 1];
    if (c0.u.size() < 2 || c1.u.size() < 2) continue;
    const double u_lo = std::max(c0.u.front(), c1.u.front()), u_hi = std::min(c0.u.back(), c1.u.back());
    if (!(u_hi > u_lo)) continue;
    // At one Ca, across the sizes: Steffen through the run of adjacent columns around j, j+1
    // that reach every Ca of this pair's range (linear with only the two), evaluated between
    // sizes j and j+1. The run is fixed for the pair, so the map is continuous in Ca.
    std::size_t first = j, last = j + 1;
    while (first > 0 && covers(first - 1, u_lo, u_hi)) --first;
    while (last + 1 < n_size && covers(last + 1, u_lo, u_hi)) ++last;
    auto rowAt = [&](double u, std::vector<Vertex>& row) {
      run_size.clear();
      run_ta.clear();
      run_eps.clear();
      for (auto& v : run_carried) v.clear();
      for (std::size_t r = first; r <= last; ++r) {
        run_size.push_back(size_axis_[r]);
        run_ta.push_back(ta_of_u[r](u));
        run_eps.push_back(eps_of_u[r](u));
        for (std::size_t f = 0; f < n_carried; ++f) run_carried[f].push_back(carried_of_u[f][r](u));
      }
      const MonotoneCurve ta(run_size, run_ta), eps(run_size, run_eps);
      std::vector<MonotoneCurve> carried;
      for (std::size_t f = 0; f < n_carried; ++f) carried.emplace_back(run_size, run_carried[f]);
      for (int m = 0; m <= kSSteps; ++m) {
        const double frac = static_cast<double>(m) / kSSteps;
        // The end points exactly at the columns (no rounding past the curves' ends).
        const double sz = m == kSSteps ? size_axis_[j + 1] : size_axis_[j] + frac * (size_axis_[j + 1] - size_axis_[j]);
        Vertex& vertex = row[static_cast<std::size_t>(m)];
        vertex.ta = ta(sz);
        vertex.eps = eps(sz);
        for (std::size_t f = 0; f < n_carried; ++f) vertex.carried[f] = carried[f](sz);
        vertex.cac = std::exp(u) * vertex.carried[0];  // Ca_cell = Ca * U_cell/U
      }
    };
    rowAt(u_lo, row0);
    for (int q = 1; q <= kUSteps; ++q) {
      // The last row exactly at u_hi (the curves are NaN beyond their last node).
      const double u = q == kUSteps ? u_hi : u_lo + (u_hi - u_lo) * static_cast<double>(q) / kUSteps;
      rowAt(u, row1);
      for (int m = 0; m < kSSteps; ++m) {
        const auto mm = static_cast<std::size_t>(m);
        fill(row0[mm], row0[mm + 1], row1[mm + 1]);
        fill(row0[mm], row1[mm + 1], row1[mm]);
      }
      std::swap(row0, row1);
    }
  }
  std::size_t folded = 0;
  for (std::size_t i = 0; i < ambiguous.size(); ++i) {
    if (!ambiguous[i]) continue;
    ca_cell_table_[i] = kNaN;
    for (std::size_t f = 0; f < n_carried; ++f) carried_tables_[f][i] = kNaN;
    ++folded;
  }
  if (folded > 0) {
    warnings_.push_back(std::to_string(folded) +
                        " table points where two parameter points give the same (Ta, eps) (a fold); left out of "
                        "the domain");
  }
}

SurfaceLookup CalibrationSurface::cellCapillaryNumber(double ta, double eps) const noexcept {
  SurfaceLookup out;
  out.cell_capillary_number = kNaN;
  if (!std::isfinite(ta) || !std::isfinite(eps)) return out;
  out.status = LookupStatus::outside_domain;
  const std::size_t nt = ta_axis_.size(), ne = eps_axis_.size();
  const double dta = ta_axis_[1] - ta_axis_[0];
  const double deps = eps_axis_[1] - eps_axis_[0];
  const double ft = (ta - ta_axis_[0]) / dta;
  const double fe = (eps - eps_axis_[0]) / deps;
  if (ft < 0.0 || fe < 0.0 || ft > static_cast<double>(nt - 1) || fe > static_cast<double>(ne - 1))
    return out;
  const std::size_t k = std::min(static_cast<std::size_t>(ft), nt - 2);
  const std::size_t l = std::min(static_cast<std::size_t>(fe), ne - 2);
  const double t = ft - static_cast<double>(k), u = fe - static_cast<double>(l);
  const std::size_t at = l * nt + k;
  auto bilinear = [&](const std::vector<double>& table) {
    const double* r0 = &table[at];
    const double* r1 = r0 + nt;
    return (1 - u) * ((1 - t) * r0[0] + t * r0[1]) + u * ((1 - t) * r1[0] + t * r1[1]);
  };
  const double* row0 = &ca_cell_table_[at];
  const double* row1 = row0 + nt;
  const double c00 = row0[0], c10 = row0[1], c01 = row1[0], c11 = row1[1];
  if (std::isnan(c00) || std::isnan(c10) || std::isnan(c01) || std::isnan(c11)) return out;
  out.status = LookupStatus::ok;
  out.cell_capillary_number = bilinear(ca_cell_table_);
  out.dca_dta = ((1 - u) * (c10 - c00) + u * (c11 - c01)) / dta;
  out.dca_deps = ((1 - t) * (c01 - c00) + t * (c11 - c10)) / deps;
  // The carried values (kCarried): U_cell/U, and the orientation spread where there is one.
  double* carried_out[kCarriedCount] = {&out.velocity_ratio, &out.taylor_orientation_sd,
                                        &out.confinement_orientation_sd, &out.orientation_correlation};
  for (std::size_t f = 0; f < kCarriedCount; ++f)
    if (!carried_tables_[f].empty()) *carried_out[f] = bilinear(carried_tables_[f]);
  return out;
}

SurfaceForward CalibrationSurface::forward(double ca_cell, double eps) const noexcept {
  SurfaceForward out;
  if (!std::isfinite(ca_cell) || !std::isfinite(eps)) return out;
  // Ca_cell rises with Ta along a row of constant eps: find the bracketing table samples, then
  // bisect on the bilinear interpolant.
  auto g = [&](double ta) { return cellCapillaryNumber(ta, eps); };
  double lo = kNaN, hi = kNaN;
  double prev_ta = kNaN, prev_c = kNaN;
  for (double ta : ta_axis_) {
    const SurfaceLookup q = g(ta);
    if (q.status != LookupStatus::ok) {
      prev_ta = kNaN;
      continue;
    }
    if (!std::isnan(prev_ta) && prev_c <= ca_cell && q.cell_capillary_number >= ca_cell) {
      lo = prev_ta;
      hi = ta;
      break;
    }
    prev_ta = ta;
    prev_c = q.cell_capillary_number;
  }
  if (std::isnan(lo)) return out;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    const SurfaceLookup q = g(mid);
    if (q.status != LookupStatus::ok) return out;
    (q.cell_capillary_number < ca_cell ? lo : hi) = mid;
  }
  const SurfaceLookup q = g(0.5 * (lo + hi));
  if (q.status != LookupStatus::ok) return out;
  out.ok = true;
  out.taylor_deformation = 0.5 * (lo + hi);
  out.velocity_ratio = q.velocity_ratio;
  return out;
}

}  // namespace parachute::surface
