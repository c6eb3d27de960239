// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/synthetic/Scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>

#include "detail/Random.hpp"

namespace parachute::synthetic {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Room a cell leaves to each wall at least (the lubrication film), um.
constexpr double kWallClearanceUm = 0.025;
// Squareness steps tried, roundest first, until a cell's steady outline fits the channel.
constexpr std::array<double, 10> kSquareness = {1.0, 0.85, 0.7, 0.55, 0.45, 0.35, 0.27, 0.2, 0.14, 0.1};
// Truncation of the population's distributions, in SDs (log-SDs for mu_s).
constexpr double kShearTruncation = 3.0;
constexpr double kConfinementTruncation = 3.0;
// Tumblers: small cells whose projected Ta swings between these values while they rotate.
constexpr double kTumblerTaMin = 0.05;
constexpr double kTumblerTaMax = 0.25;
// Funnel: length over which a cell upstream of the entrance goes from its rest Ta to entry Ta.
constexpr double kFunnelLengthUm = 5.0;
// Two objects closer than this gap (um) between their extents are marked crowded.
constexpr double kCrowdingGapUm = 1.0;
// Smallest gap between outlines at the entrance (sets the arrival dead time), um.
constexpr double kMinEntryGapUm = 1.5;

std::string num(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

double reflect(double x, double lo, double hi) noexcept {
  if (hi <= lo) return lo;
  for (int i = 0; i < 64 && (x < lo || x > hi); ++i) x = x < lo ? 2.0 * lo - x : 2.0 * hi - x;
  return std::clamp(x, lo, hi);
}

double maxRadius(std::span<const Point> p) noexcept {
  double r2 = 0.0;
  for (const Point& q : p) r2 = std::max(r2, q.x * q.x + q.y * q.y);
  return std::sqrt(r2);
}

double minX(std::span<const Point> p) noexcept {
  double v = 0.0;
  for (const Point& q : p) v = std::min(v, q.x);
  return v;
}
double maxX(std::span<const Point> p) noexcept {
  double v = 0.0;
  for (const Point& q : p) v = std::max(v, q.x);
  return v;
}

// Closed polyline resampled to n points evenly spaced in arc length.
std::vector<Point> resampleClosed(const std::vector<Point>& in, int n) {
  const std::size_t m = in.size();
  std::vector<double> cum(m + 1, 0.0);
  for (std::size_t i = 0; i < m; ++i) {
    const Point& a = in[i];
    const Point& b = in[(i + 1) % m];
    cum[i + 1] = cum[i] + std::hypot(b.x - a.x, b.y - a.y);
  }
  std::vector<Point> out(static_cast<std::size_t>(n));
  std::size_t seg = 0;
  for (int k = 0; k < n; ++k) {
    const double s = cum[m] * k / n;
    while (seg + 1 < m && cum[seg + 1] < s) ++seg;
    const double len = cum[seg + 1] - cum[seg];
    const double f = len > 0.0 ? (s - cum[seg]) / len : 0.0;
    const Point& a = in[seg];
    const Point& b = in[(seg + 1) % m];
    out[static_cast<std::size_t>(k)] = {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y)};
  }
  return out;
}

class Generator {
 public:
  // True when a cell of eps at Ca_cell has a steady shape on the surface that fits the channel
  // (with the roundest squareness, as checkPopulationAgainstSurface tests the widest cell).
  bool shapes(double ca, double eps) const {
    const surface::SurfaceForward f = surface_.forward(ca, eps);
    if (!f.ok) return false;
    Body b;
    b.area_um2 = areaOf(eps);
    b.squareness = kSquareness.back();
    return widthAt(b, f.taylor_deformation) <= w_max_um_;
  }

  Generator(const SceneConfig& c, const surface::CalibrationSurface& s,
            std::vector<SceneObject>& objects, std::vector<std::vector<Point>>& outlines)
      : c_(c), surface_(s), objects_(objects), outlines_(outlines), rng_(c.seed, 1),
        drive_rng_(c.seed, 2) {
    h_um_ = c.channel_size_um;
    w_max_um_ = h_um_ - 2.0 * kWallClearanceUm;
    mu_lo_ = c.shear_modulus_gmean_uN_m * std::pow(c.shear_modulus_gsd, -kShearTruncation);
    mu_hi_ = c.shear_modulus_gmean_uN_m * std::pow(c.shear_modulus_gsd, kShearTruncation);
    eps_lo_ = c.confinement_mean - kConfinementTruncation * c.confinement_sd;
    eps_hi_ = c.confinement_mean + kConfinementTruncation * c.confinement_sd;
    x_view_lo_um_ = -c.entrance_x_px * c.pixel_size_um;
    x_view_hi_um_ = (c.roi_width_px - c.entrance_x_px) * c.pixel_size_um;
    sweep_period_s_ = c.velocity_sweep_period_s > 0.0 ? c.velocity_sweep_period_s
                      : c.cell_count > 0 && c.cells_per_s > 0.0 ? c.cell_count / c.cells_per_s
                                                                : c.duration_s;
    sweep_phase_ = drive_rng_.uniform();
    loadOutlines();
  }

  double run() {
    if (c_.cells_per_s > 0.0) checkPopulationAgainstSurface();
    // One arrival sequence for cells and flowing clutter: a Poisson process with a dead time
    // (objects cannot overlap at the entrance, where they all move at entry speed). Gaps are
    // dead + Exp, with the exponential's mean chosen so that the mean rate is exactly the sum
    // of the configured rates.
    const double total = c_.cells_per_s + c_.doublets_per_s + c_.tumblers_per_s + c_.close_pairs_per_s +
                         c_.platelets_per_s + c_.debris_per_s;
    const double v_entry_um_s = c_.entry_velocity_mm_s * 1e3;
    const double dead_s = (eps_hi_ * h_um_ * 1.1 + kMinEntryGapUm) / v_entry_um_s;
    if (total > 0.0 && 1.0 / total <= 1.05 * dead_s) {
      throw SceneError("scene parameters cells_per_s = " + num(c_.cells_per_s) + " (plus clutter, " + num(total) +
                       " objects/s in all) cannot pass the entrance at entry_velocity_mm_s = " +
                       num(c_.entry_velocity_mm_s) + ": cells would overlap; at most " +
                       num(1.0 / (1.05 * dead_s)) + " objects/s fit");
    }
    const double exp_rate = total > 0.0 ? 1.0 / (1.0 / total - dead_s) : 0.0;
    // The first object enters the view after t = 0: the view starts empty.
    const double t_lead = std::max(0.0, (-x_view_lo_um_ + 12.0) / v_entry_um_s);
    detail::Rng arrivals(c_.seed, 3);
    double duration = c_.duration_s;
    std::int64_t cells = 0;
    if (total > 0.0) {
      double t = t_lead - dead_s;
      for (;;) {
        t += dead_s + arrivals.exponential(exp_rate);
        if (c_.cell_count > 0 ? cells >= c_.cell_count : t >= duration) break;
        double pick = arrivals.uniform() * total;
        if ((pick -= c_.cells_per_s) < 0.0) {
          addCell(ObjectKind::cell, t);
          ++cells;
        } else if ((pick -= c_.doublets_per_s) < 0.0) {
          addDoublet(t);
        } else if ((pick -= c_.tumblers_per_s) < 0.0) {
          addTumbler(t);
        } else if ((pick -= c_.close_pairs_per_s) < 0.0) {
          addClosePair(t);
        } else if ((pick -= c_.platelets_per_s) < 0.0) {
          addParticle(ObjectKind::platelet, t);
        } else {
          addParticle(ObjectKind::debris, t);
        }
      }
    }
    if (c_.cell_count > 0) {
      duration = 0.0;
      for (const SceneObject& o : objects_) duration = std::max(duration, o.visible_until_s);
      duration += 2.0 / c_.frame_rate_hz;
    }
    for (int i = 0; i < c_.wall_debris_count; ++i) addWallDebris(duration);
    markCrowded();
    return duration;
  }

 private:
  // ---- the shared drive: a triangle sweep of U_cell over [min, max] (uniform over a period)
  double driveAt(double t) {
    const double lo = c_.cell_velocity_min_mm_s, hi = c_.cell_velocity_max_mm_s;
    if (c_.velocity_independent) return drive_rng_.uniform(lo, hi);
    const double f = t / sweep_period_s_ + sweep_phase_;
    const double tri = 1.0 - std::abs(2.0 * (f - std::floor(f)) - 1.0);
    return lo + (hi - lo) * tri;
  }

  double cellCapillary(double u_mm_s, double mu_uN_m) const {
    return c_.viscosity_mPa_s * 1e-3 * u_mm_s * 1e-3 / (mu_uN_m * 1e-6);
  }

  double areaOf(double eps) const {
    const double r = 0.5 * eps * h_um_;
    return std::numbers::pi * r * r;
  }

  // ---- outlines from the surface's node silhouettes, when it carries them
  void loadOutlines() {
    for (std::size_t i = 0; i < surface_.nodes().size(); ++i) {
      const surface::SurfaceNode& n = surface_.nodes()[i];
      if (!n.steady || n.silhouette_xy_over_h.size() < 16) continue;
      std::vector<Point> pts;
      for (std::size_t k = 0; k + 1 < n.silhouette_xy_over_h.size(); k += 2) {
        pts.push_back({n.silhouette_xy_over_h[k] * h_um_, n.silhouette_xy_over_h[k + 1] * h_um_});
      }
      if (polygonMoments(pts).area <= 0.0) continue;
      double signed_area = 0.0;
      for (std::size_t k = 0; k < pts.size(); ++k) {
        const Point& a = pts[k];
        const Point& b = pts[(k + 1) % pts.size()];
        signed_area += a.x * b.y - b.x * a.y;
      }
      if (signed_area < 0.0) std::reverse(pts.begin(), pts.end());
      outlines_.push_back(resampleClosed(pts, kOutlineVertices));
      outline_ta_.push_back(n.taylor_deformation);
      outline_eps_.push_back(n.confinement);
    }
  }

  int nearestOutline(double ta, double eps) const {
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < outlines_.size(); ++i) {
      const double d = std::pow((outline_ta_[i] - ta) / 0.05, 2) + std::pow((outline_eps_[i] - eps) / 0.05, 2);
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(i);
      }
    }
    return best;
  }

  // Full width (um) of a body's outline at Ta.
  double widthAt(const Body& b, double ta) const {
    std::array<Point, kOutlineVertices> buf;
    if (b.family == ShapeFamily::outline) {
      std::copy(outlines_[static_cast<std::size_t>(b.outline_index)].begin(),
                outlines_[static_cast<std::size_t>(b.outline_index)].end(), buf.begin());
      return fitOutline(buf, ta, b.area_um2);
    }
    return makeParachute({ta, b.area_um2, b.squareness}, buf);
  }

  double radiusAt(const Body& b, double ta) const {
    std::array<Point, kOutlineVertices> buf;
    if (b.family == ShapeFamily::outline) {
      std::copy(outlines_[static_cast<std::size_t>(b.outline_index)].begin(),
                outlines_[static_cast<std::size_t>(b.outline_index)].end(), buf.begin());
      fitOutline(buf, ta, b.area_um2);
    } else {
      makeParachute({ta, b.area_um2, b.squareness}, buf);
    }
    return maxRadius(buf);
  }

  // Refuses a scene whose cells the surface cannot shape or the channel cannot hold, before
  // drawing anything, so the answer does not depend on the seed.
  void checkPopulationAgainstSurface() const {
    const double ca_lo = cellCapillary(c_.cell_velocity_min_mm_s, mu_hi_);
    const double ca_hi = cellCapillary(c_.cell_velocity_max_mm_s, mu_lo_);
    constexpr int n = 7;
    for (int i = 0; i < n; ++i) {
      const double ca = ca_lo * std::pow(ca_hi / ca_lo, i / double(n - 1));
      for (int j = 0; j < n; ++j) {
        const double eps = eps_lo_ + (eps_hi_ - eps_lo_) * j / double(n - 1);
        if (!surface_.forward(ca, eps).ok) {
          throw SceneError(
              "calibration surface '" + surface_.provenance().name + "' has no steady shape for Ca_cell " +
              num(ca) + " and eps " + num(eps) + ", which the scene's cells reach (Ca_cell " + num(ca_lo) +
              ".." + num(ca_hi) + " from cell_velocity_min_mm_s/max " + num(c_.cell_velocity_min_mm_s) +
              "/" + num(c_.cell_velocity_max_mm_s) + " and shear_modulus_gmean_uN_m/gsd " +
              num(c_.shear_modulus_gmean_uN_m) + "/" + num(c_.shear_modulus_gsd) + "; eps " + num(eps_lo_) +
              ".." + num(eps_hi_) + " from confinement_mean/sd " + num(c_.confinement_mean) + "/" +
              num(c_.confinement_sd) + "); narrow these parameters or use a surface that covers them");
        }
      }
    }
    // Widest steady cell: the largest eps at the smallest Ca_cell (least elongated).
    const double ta = surface_.forward(ca_lo, eps_hi_).taylor_deformation;
    Body b;
    b.area_um2 = areaOf(eps_hi_);
    b.squareness = kSquareness.back();
    const double w = widthAt(b, ta);
    if (w > w_max_um_) {
      throw SceneError("scene parameters confinement_mean/confinement_sd = " + num(c_.confinement_mean) + "/" +
                       num(c_.confinement_sd) + " give cells up to eps " + num(eps_hi_) + " (" +
                       num(b.area_um2) + " um^2) which at Ta " + num(ta) + " (Ca_cell " + num(ca_lo) +
                       ") are at least " + num(w) + " um wide and cannot fit the " + num(h_um_) +
                       " um channel (channel_size_um)");
    }
  }

  // Shapes a cell body of confinement eps and steady Ta; chooses the squareness that fits the
  // channel, limits the lateral offset to the room left, and the entry Ta to one that fits.
  Body shapeCell(double eps, double ta_steady, double& offset_um, int id) const {
    Body b;
    b.area_um2 = areaOf(eps);
    b.taylor_steady = ta_steady;
    b.taylor_rest = c_.entry_taylor;
    const int outline = nearestOutline(ta_steady, eps);
    double w = 0.0;
    if (outline >= 0) {
      b.family = ShapeFamily::outline;
      b.outline_index = outline;
      w = widthAt(b, ta_steady);
    } else {
      for (double p : kSquareness) {
        b.squareness = p;
        w = widthAt(b, ta_steady);
        if (w <= w_max_um_) break;
      }
    }
    if (w > w_max_um_) {
      throw SceneError("cell " + std::to_string(id) + " (eps " + num(eps) + ", Ta " + num(ta_steady) +
                       ") is " + num(w) + " um wide and cannot fit the " + num(h_um_) +
                       " um channel (channel_size_um); narrow confinement_sd");
    }
    const double room = 0.5 * (w_max_um_ - w);
    offset_um = std::clamp(offset_um, -room, room);
    const double w_allowed = w_max_um_ - 2.0 * std::abs(offset_um);
    double lo = c_.entry_taylor, hi = std::max(ta_steady, c_.entry_taylor);
    if (widthAt(b, lo) > w_allowed) {
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi);
        (widthAt(b, mid) > w_allowed ? lo : hi) = mid;
      }
      b.taylor_entry = hi;
    } else {
      b.taylor_entry = lo;
    }
    b.extent_um = std::max({radiusAt(b, b.taylor_steady), radiusAt(b, b.taylor_entry),
                            radiusAt(b, b.taylor_rest)});
    return b;
  }

  struct CellDraw {
    double mu, eps, ca, ta, ratio;
  };

  CellDraw drawCell(double u_mm_s, int id) {
    CellDraw d{};
    d.mu = c_.shear_modulus_gmean_uN_m *
           std::exp(std::log(c_.shear_modulus_gsd) * rng_.truncatedNormal(kShearTruncation));
    d.eps = c_.confinement_mean + c_.confinement_sd * rng_.truncatedNormal(kConfinementTruncation);
    d.ca = cellCapillary(u_mm_s, d.mu);
    const surface::SurfaceForward f = surface_.forward(d.ca, d.eps);
    if (!f.ok) {
      throw SceneError("cell " + std::to_string(id) + ": Ca_cell " + num(d.ca) + " and eps " + num(d.eps) +
                       " are outside the calibration surface '" + surface_.provenance().name + "'");
    }
    d.ta = f.taylor_deformation;
    d.ratio = f.velocity_ratio;
    return d;
  }

  Trajectory cellTrajectory(double t_arrival, double u_mm_s) const {
    Trajectory tr;
    tr.arrival_time_s = t_arrival;
    tr.v_entry_um_s = c_.entry_velocity_mm_s * 1e3;
    tr.v_steady_um_s = u_mm_s * 1e3;
    tr.relax_um = c_.relaxation_length_um;
    return tr;
  }

  void finish(SceneObject& o) {
    o.extent_um = 0.0;
    for (int b = 0; b < o.body_count; ++b) {
      const Body& body = o.bodies[static_cast<std::size_t>(b)];
      o.extent_um = std::max(o.extent_um, std::hypot(body.dx_um, body.dy_um) + body.extent_um);
    }
    const Trajectory& tr = o.trajectory;
    if (tr.v_steady_um_s == 0.0 && tr.v_entry_um_s == 0.0) {
      o.visible_from_s = 0.0;
      o.visible_until_s = std::numeric_limits<double>::infinity();
    } else {
      o.visible_from_s = tr.timeAtUm(x_view_lo_um_ - o.extent_um);
      o.visible_until_s = tr.timeAtUm(x_view_hi_um_ + o.extent_um);
    }
    o.truth.arrival_time_s = tr.timeAtUm(0.0);
    objects_.push_back(o);
  }

  void addCell(ObjectKind kind, double t_arrival) {
    const int id = static_cast<int>(objects_.size());
    const double u = reflect(driveAt(t_arrival) * (1.0 + c_.velocity_jitter_rel * rng_.normal()),
                             c_.cell_velocity_min_mm_s, c_.cell_velocity_max_mm_s);
    const CellDraw d = drawCell(u, id);
    double offset = c_.lateral_offset_sd_um * rng_.truncatedNormal(3.0);
    SceneObject o;
    o.truth.id = id;
    o.truth.kind = kind;
    o.bodies[0] = shapeCell(d.eps, d.ta, offset, id);
    o.bodies[0].dy_um = 0.0;
    o.trajectory = cellTrajectory(t_arrival, u);
    fillCellTruth(o.truth, d, u, offset);
    finish(o);
  }

  void fillCellTruth(ObjectTruth& t, const CellDraw& d, double u, double offset) const {
    t.shear_modulus_uN_m = d.mu;
    t.confinement = d.eps;
    t.taylor_deformation = d.ta;
    t.cell_velocity_mm_s = u;
    t.fluid_velocity_mm_s = u / d.ratio;
    t.cell_capillary_number = d.ca;
    t.lateral_offset_um = offset;
    t.area_um2 = areaOf(d.eps);
  }

  void addDoublet(double t) {
    const int id = static_cast<int>(objects_.size());
    const double u = driveAt(t);
    const CellDraw lead = drawCell(u, id);
    const CellDraw tail = drawCell(u, id);
    double offset = 0.0, offset_tail = 0.0;
    SceneObject o;
    o.truth.id = id;
    o.truth.kind = ObjectKind::doublet;
    o.bodies[0] = shapeCell(lead.eps, lead.ta, offset, id);
    o.bodies[1] = shapeCell(tail.eps, tail.ta, offset_tail, id);
    o.body_count = 2;
    // Touching: the tail's front overlaps the lead's rear by a quarter micrometre.
    std::array<Point, kOutlineVertices> a, b;
    makeBody(o.bodies[0], lead.ta, a);
    makeBody(o.bodies[1], tail.ta, b);
    o.bodies[1].dx_um = minX(a) - maxX(b) + 0.25;
    o.trajectory = cellTrajectory(t, u);
    fillCellTruth(o.truth, lead, u, offset);
    o.truth.area_um2 = areaOf(lead.eps) + areaOf(tail.eps);
    finish(o);
  }

  void addClosePair(double t) {
    const double u = driveAt(t);
    const int id = static_cast<int>(objects_.size());
    const CellDraw lead = drawCell(u, id);
    const CellDraw tail = drawCell(u, id + 1);
    double off_lead = c_.lateral_offset_sd_um * rng_.truncatedNormal(3.0);
    double off_tail = c_.lateral_offset_sd_um * rng_.truncatedNormal(3.0);
    SceneObject first, second;
    first.truth.id = id;
    second.truth.id = id + 1;
    first.truth.kind = second.truth.kind = ObjectKind::close_pair;
    first.truth.partner_id = id + 1;
    second.truth.partner_id = id;
    first.bodies[0] = shapeCell(lead.eps, lead.ta, off_lead, id);
    second.bodies[0] = shapeCell(tail.eps, tail.ta, off_tail, id + 1);
    std::array<Point, kOutlineVertices> a, b;
    makeBody(first.bodies[0], lead.ta, a);
    makeBody(second.bodies[0], tail.ta, b);
    const double gap = rng_.uniform(0.2, 1.2);  // um between the outlines in the steady state
    first.trajectory = cellTrajectory(t, u);
    second.trajectory = cellTrajectory(t, u);
    second.trajectory.x_shift_um = minX(a) - maxX(b) - gap;
    fillCellTruth(first.truth, lead, u, off_lead);
    fillCellTruth(second.truth, tail, u, off_tail);
    finish(first);
    finish(second);
  }

  void addTumbler(double t) {
    const int id = static_cast<int>(objects_.size());
    const double u = driveAt(t);
    const double mu = c_.shear_modulus_gmean_uN_m *
                      std::exp(std::log(c_.shear_modulus_gsd) * rng_.truncatedNormal(kShearTruncation));
    SceneObject o;
    o.truth.id = id;
    o.truth.kind = ObjectKind::tumbler;
    Body& b = o.bodies[0];
    const double eps = rng_.uniform(0.6, 0.72);  // small enough to turn in the channel
    b.area_um2 = areaOf(eps);
    b.taylor_steady = b.taylor_entry = b.taylor_rest = kTumblerTaMin;
    b.squareness = 1.0;
    b.angle_rad = rng_.uniform(0.0, std::numbers::pi);
    b.spin_rad_s = 2.0 * std::numbers::pi * rng_.uniform(10.0, 40.0) * (rng_.uniform() < 0.5 ? -1 : 1);
    b.extent_um = radiusAt(b, kTumblerTaMax);
    o.trajectory = cellTrajectory(t, u);
    o.truth.shear_modulus_uN_m = mu;
    o.truth.confinement = eps;
    o.truth.taylor_deformation = kNaN;  // never steady
    o.truth.cell_velocity_mm_s = u;
    o.truth.fluid_velocity_mm_s = kNaN;
    o.truth.cell_capillary_number = cellCapillary(u, mu);
    o.truth.area_um2 = b.area_um2;
    finish(o);
  }

  void addParticle(ObjectKind kind, double t) {
    SceneObject o;
    o.truth.id = static_cast<int>(objects_.size());
    o.truth.kind = kind;
    Body& b = o.bodies[0];
    b.family = ShapeFamily::blob;
    const bool platelet = kind == ObjectKind::platelet;
    b.blob_radius_um = platelet ? rng_.uniform(0.9, 1.5) : rng_.uniform(0.4, 2.0);
    for (int k = 0; k < 3; ++k) {
      b.blob_amplitude[k] = platelet ? rng_.uniform(0.0, 0.06) / (k + 1) : rng_.uniform(0.0, 0.25) / (k + 1);
      b.blob_phase[k] = rng_.uniform(0.0, 2.0 * std::numbers::pi);
    }
    b.angle_rad = rng_.uniform(0.0, 2.0 * std::numbers::pi);
    b.spin_rad_s = rng_.normal() * (platelet ? 10.0 : 40.0);
    std::array<Point, kOutlineVertices> buf;
    makeBody(b, 0.0, buf);
    b.extent_um = maxRadius(buf);
    const PolygonMoments m = polygonMoments(buf);
    b.area_um2 = m.area;
    const double u = driveAt(t) * (1.0 + 2.5 * c_.velocity_jitter_rel * rng_.normal());
    o.trajectory = cellTrajectory(t, u);
    o.trajectory.relax_um = 15.0;
    const double room = std::max(0.0, 0.5 * h_um_ - b.extent_um - kWallClearanceUm);
    o.truth.lateral_offset_um = rng_.uniform(-room, room);
    o.truth.shear_modulus_uN_m = kNaN;
    o.truth.confinement = 2.0 * std::sqrt(m.area / std::numbers::pi) / h_um_;
    o.truth.taylor_deformation = m.taylor_deformation;
    o.truth.cell_velocity_mm_s = u;
    o.truth.fluid_velocity_mm_s = kNaN;
    o.truth.cell_capillary_number = kNaN;
    o.truth.area_um2 = m.area;
    finish(o);
  }

  void addWallDebris(double duration) {
    SceneObject o;
    o.truth.id = static_cast<int>(objects_.size());
    o.truth.kind = ObjectKind::wall_debris;
    Body& b = o.bodies[0];
    b.family = ShapeFamily::blob;
    b.blob_radius_um = rng_.uniform(0.4, 1.2);
    for (int k = 0; k < 3; ++k) {
      b.blob_amplitude[k] = rng_.uniform(0.0, 0.2) / (k + 1);
      b.blob_phase[k] = rng_.uniform(0.0, 2.0 * std::numbers::pi);
    }
    std::array<Point, kOutlineVertices> buf;
    makeBody(b, 0.0, buf);
    b.extent_um = maxRadius(buf);
    const PolygonMoments m = polygonMoments(buf);
    b.area_um2 = m.area;
    const double x_lo = std::max(0.0, x_view_lo_um_) + 2.0;
    o.trajectory.x_fixed_um = rng_.uniform(x_lo, std::max(x_lo, x_view_hi_um_ - 2.0));
    // Stuck to a wall, about half of it inside the channel.
    const double side = rng_.uniform() < 0.5 ? -1.0 : 1.0;
    o.truth.lateral_offset_um = side * (0.5 * h_um_ - 0.4 * b.blob_radius_um);
    o.truth.shear_modulus_uN_m = kNaN;
    o.truth.confinement = 2.0 * std::sqrt(m.area / std::numbers::pi) / h_um_;
    o.truth.taylor_deformation = m.taylor_deformation;
    o.truth.cell_velocity_mm_s = 0.0;
    o.truth.fluid_velocity_mm_s = kNaN;
    o.truth.cell_capillary_number = kNaN;
    o.truth.area_um2 = m.area;
    finish(o);
    objects_.back().visible_until_s = duration;
    objects_.back().truth.arrival_time_s = 0.0;
  }

  void makeBody(const Body& b, double ta, std::span<Point> out) const {
    if (b.family == ShapeFamily::blob) {
      makeBlob(b.blob_radius_um, b.blob_amplitude, b.blob_phase, out);
    } else if (b.family == ShapeFamily::outline) {
      std::copy(outlines_[static_cast<std::size_t>(b.outline_index)].begin(),
                outlines_[static_cast<std::size_t>(b.outline_index)].end(), out.begin());
      fitOutline(out, ta, b.area_um2);
    } else {
      makeParachute({ta, b.area_um2, b.squareness}, out);
    }
  }

  // Objects coming within a cell's length of each other inside the channel and the view.
  void markCrowded() {
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < objects_.size(); ++i) {
      if (objects_[i].truth.kind != ObjectKind::wall_debris) order.push_back(i);
    }
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return objects_[a].visible_from_s < objects_[b].visible_from_s;
    });
    const double dt = 0.25e-3;
    for (std::size_t a = 0; a < order.size(); ++a) {
      SceneObject& oa = objects_[order[a]];
      for (std::size_t b = a + 1; b < order.size(); ++b) {
        SceneObject& ob = objects_[order[b]];
        if (ob.visible_from_s > oa.visible_until_s) break;
        if (oa.truth.partner_id == ob.truth.id) continue;  // a close pair is already marked
        const double t0 = std::max(oa.visible_from_s, ob.visible_from_s);
        const double t1 = std::min(oa.visible_until_s, ob.visible_until_s);
        const double reach = oa.extent_um + ob.extent_um + kCrowdingGapUm;
        for (double t = t0; t <= t1; t += dt) {
          const double xa = oa.trajectory.positionUm(t), xb = ob.trajectory.positionUm(t);
          const bool in_channel = std::min(xa, xb) >= 0.0 && std::max(xa, xb) <= x_view_hi_um_;
          if (in_channel && std::abs(xa - xb) < reach) {
            oa.truth.crowded = ob.truth.crowded = true;
            break;
          }
        }
      }
    }
  }

  const SceneConfig& c_;
  const surface::CalibrationSurface& surface_;
  std::vector<SceneObject>& objects_;
  std::vector<std::vector<Point>>& outlines_;
  std::vector<double> outline_ta_, outline_eps_;
  detail::Rng rng_;
  detail::Rng drive_rng_;
  double sweep_period_s_ = 1.0;
  double sweep_phase_ = 0.0;
  double h_um_ = 7.0, w_max_um_ = 7.0;
  double mu_lo_ = 0, mu_hi_ = 0, eps_lo_ = 0, eps_hi_ = 0;
  double x_view_lo_um_ = 0, x_view_hi_um_ = 0;
};

}  // namespace

std::string_view toString(ObjectKind kind) noexcept {
  switch (kind) {
    case ObjectKind::cell: return "cell";
    case ObjectKind::debris: return "debris";
    case ObjectKind::wall_debris: return "wall_debris";
    case ObjectKind::platelet: return "platelet";
    case ObjectKind::doublet: return "doublet";
    case ObjectKind::tumbler: return "tumbler";
    case ObjectKind::close_pair: return "close_pair";
  }
  return "?";
}

ObjectKind objectKindFromString(std::string_view name) {
  for (ObjectKind k : {ObjectKind::cell, ObjectKind::debris, ObjectKind::wall_debris, ObjectKind::platelet,
                       ObjectKind::doublet, ObjectKind::tumbler, ObjectKind::close_pair}) {
    if (toString(k) == name) return k;
  }
  throw SceneError("unknown object kind '" + std::string(name) + "'");
}

double Trajectory::positionUm(double t) const noexcept {
  const double tau = t - arrival_time_s;
  if (v_steady_um_s == 0.0 && v_entry_um_s == 0.0) return x_fixed_um;
  if (tau < 0.0) return x_shift_um + v_entry_um_s * tau;
  const double u = v_steady_um_s, v0 = v_entry_um_s, l = relax_um;
  // Speed relaxing exponentially in distance: v(s) = U - (U - v0) exp(-s / L), integrated.
  return x_shift_um + u * tau + l * std::log(v0 / u + (1.0 - v0 / u) * std::exp(-u * tau / l));
}

double Trajectory::velocityUmS(double t) const noexcept {
  if (v_steady_um_s == 0.0 && v_entry_um_s == 0.0) return 0.0;
  if (t < arrival_time_s) return v_entry_um_s;
  const double s = positionUm(t) - x_shift_um;
  return v_steady_um_s - (v_steady_um_s - v_entry_um_s) * std::exp(-s / relax_um);
}

double Trajectory::timeAtUm(double x_um) const noexcept {
  if (v_steady_um_s == 0.0 && v_entry_um_s == 0.0) return 0.0;
  const double s = x_um - x_shift_um;
  if (s <= 0.0) return arrival_time_s + s / v_entry_um_s;
  const double u = v_steady_um_s, v0 = v_entry_um_s, l = relax_um;
  return arrival_time_s + (l / u) * (s / l + std::log((u - (u - v0) * std::exp(-s / l)) / v0));
}

SceneConfig fitPopulationToSurface(SceneConfig c, const surface::CalibrationSurface& surface) {
  double ca_min = std::numeric_limits<double>::infinity(), ca_max = 0.0;
  for (const surface::SurfaceNode& n : surface.nodes()) {
    if (!n.steady || !(n.cell_capillary_number > 0.0)) continue;
    ca_min = std::min(ca_min, n.cell_capillary_number);
    ca_max = std::max(ca_max, n.cell_capillary_number);
  }
  const std::string who = "calibration surface '" + surface.provenance().name + "'";
  if (!(ca_max > ca_min)) throw SceneError(who + " has no range of Ca_cell to fit a population into");
  constexpr int n = 48;
  const double eps_min = surface.confinementMin(), eps_max = surface.confinementMax();
  std::vector<SceneObject> no_objects;
  std::vector<std::vector<Point>> outlines;
  const Generator shaper(c, surface, no_objects, outlines);
  const auto caAt = [&](double i) { return ca_min * std::pow(ca_max / ca_min, i / (n - 1)); };
  const auto epsAt = [&](double j) { return eps_min + (eps_max - eps_min) * j / (n - 1); };
  // bad: grid points where the surface gives no shape, or one too wide for the channel; sum: its
  // 2-D prefix sum.
  std::vector<char> bad(static_cast<std::size_t>(n * n), 0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) bad[static_cast<std::size_t>(i * n + j)] = shaper.shapes(caAt(i), epsAt(j)) ? 0 : 1;
  }
  std::vector<int> sum(static_cast<std::size_t>((n + 1) * (n + 1)), 0);
  const auto at = [&](int i, int j) -> int& { return sum[static_cast<std::size_t>(i * (n + 1) + j)]; };
  struct Box {
    int i0 = 0, i1 = -1, j0 = 0, j1 = -1;  // inclusive grid indices
    int area() const { return (i1 - i0) * (j1 - j0); }
  };
  std::optional<Box> best;
  for (;;) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) at(i + 1, j + 1) = bad[static_cast<std::size_t>(i * n + j)] + at(i, j + 1) + at(i + 1, j) - at(i, j);
    }
    const auto clean = [&](const Box& b) {
      return at(b.i1 + 1, b.j1 + 1) - at(b.i0, b.j1 + 1) - at(b.i1 + 1, b.j0) + at(b.i0, b.j0) == 0;
    };
    Box top;
    for (int i0 = 0; i0 < n; ++i0) {
      for (int i1 = i0 + 2; i1 < n; ++i1) {
        for (int j0 = 0; j0 < n; ++j0) {
          for (int j1 = j0 + 2; j1 < n; ++j1) {
            const Box b{i0, i1, j0, j1};
            if (!clean(b)) break;  // a larger j1 holds the same bad point
            if (b.area() > top.area()) top = b;
          }
        }
      }
    }
    if (top.area() <= 0) break;
    // It must also hold between its grid points: checked on a grid four times finer; a point
    // that fails marks its nearest grid point bad, and the search runs again.
    constexpr int k = 4;
    bool holds = true;
    for (int a = 0; a <= k * (top.i1 - top.i0) && holds; ++a) {
      for (int b = 0; b <= k * (top.j1 - top.j0) && holds; ++b) {
        if (shaper.shapes(caAt(top.i0 + a / double(k)), epsAt(top.j0 + b / double(k)))) continue;
        holds = false;
        const int i = top.i0 + (a + k / 2) / k, j = top.j0 + (b + k / 2) / k;
        bad[static_cast<std::size_t>(i * n + j)] = 1;
      }
    }
    if (holds) {
      best = top;
      break;
    }
  }
  if (!best) {
    throw SceneError(who + " covers no rectangle of Ca_cell x eps to fit a population into (" + num(ca_min) + ".." +
                     num(ca_max) + " x " + num(eps_min) + ".." + num(eps_max) + " searched)");
  }
  const double ca_lo = caAt(best->i0), ca_hi = caAt(best->i1);
  const double eps_lo = epsAt(best->j0), eps_hi = epsAt(best->j1);
  c.confinement_mean = 0.5 * (eps_lo + eps_hi);
  c.confinement_sd = (eps_hi - eps_lo) / (2.0 * kConfinementTruncation);
  // Ca_cell = eta U_cell / mu_s spans [ca_lo, ca_hi] when U_cell spans a ratio v and mu_s the
  // ratio gsd^(2 k) with v * gsd^(2 k) = ca_hi / ca_lo, about the geometric centre.
  const double ratio = ca_hi / ca_lo;
  const double gsd_half = std::pow(ratio, 1.0 / (4.0 * kShearTruncation));
  c.shear_modulus_gsd = std::min(c.shear_modulus_gsd, gsd_half);
  const double velocity_ratio = ratio / std::pow(c.shear_modulus_gsd, 2.0 * kShearTruncation);
  const double ca_centre = std::sqrt(ca_lo * ca_hi);
  // U_cell [mm/s] = Ca_cell mu_s [uN/m] / eta [mPa s]
  const double u_centre_mm_s = ca_centre * c.shear_modulus_gmean_uN_m / c.viscosity_mPa_s;
  c.cell_velocity_min_mm_s = u_centre_mm_s / std::sqrt(velocity_ratio);
  c.cell_velocity_max_mm_s = u_centre_mm_s * std::sqrt(velocity_ratio);
  validate(c);
  return c;
}

std::string describePopulation(const SceneConfig& c) {
  return "eps " + num(c.confinement_mean) + " +- " + num(c.confinement_sd) + " (" +
         num(c.confinement_mean - kConfinementTruncation * c.confinement_sd) + ".." +
         num(c.confinement_mean + kConfinementTruncation * c.confinement_sd) + "), U_cell " +
         num(c.cell_velocity_min_mm_s) + ".." + num(c.cell_velocity_max_mm_s) + " mm/s, mu_s gmean " +
         num(c.shear_modulus_gmean_uN_m) + " uN/m gsd " + num(c.shear_modulus_gsd);
}

std::shared_ptr<const Scene> Scene::generate(const SceneConfig& config,
                                             const surface::CalibrationSurface& surface) {
  validate(config);
  std::shared_ptr<Scene> scene(new Scene());
  scene->config_ = config;
  scene->surface_checksum_ = surface.checksum();
  scene->surface_name_ = surface.provenance().name;
  Generator gen(scene->config_, surface, scene->objects_, scene->outlines_);
  scene->duration_s_ = gen.run();
  for (SceneObject& o : scene->objects_) {
    o.visible_until_s = std::min(o.visible_until_s, scene->duration_s_);
  }
  std::stable_sort(scene->objects_.begin(), scene->objects_.end(),
                   [](const SceneObject& a, const SceneObject& b) { return a.visible_from_s < b.visible_from_s; });
  for (const SceneObject& o : scene->objects_) {
    if (o.truth.kind == ObjectKind::wall_debris) continue;
    scene->max_span_s_ = std::max(scene->max_span_s_, o.visible_until_s - o.visible_from_s);
  }
  return scene;
}

std::int64_t Scene::frameCount(double frame_rate_hz) const noexcept {
  const double fps = frame_rate_hz > 0.0 ? frame_rate_hz : config_.frame_rate_hz;
  return static_cast<std::int64_t>(std::floor(duration_s_ * fps + 1e-9));
}

namespace {
double bodyTaylorAt(const Body& b, double x_um, double tau_s, double relax_um, bool tumbler) noexcept {
  if (tumbler) {
    return kTumblerTaMin + (kTumblerTaMax - kTumblerTaMin) * std::abs(std::sin(b.spin_rad_s * tau_s));
  }
  if (b.family == ShapeFamily::blob) return 0.0;
  if (x_um < 0.0) {
    return b.taylor_rest + (b.taylor_entry - b.taylor_rest) * std::exp(x_um / kFunnelLengthUm);
  }
  return b.taylor_steady - (b.taylor_steady - b.taylor_entry) * std::exp(-x_um / relax_um);
}
}  // namespace

ObjectState Scene::stateAt(const SceneObject& o, double t) const noexcept {
  ObjectState s;
  s.x_um = o.trajectory.positionUm(t);
  s.centroid_x_px = config_.entrance_x_px + s.x_um / config_.pixel_size_um;
  s.centroid_y_px = config_.channelAxisPx() + o.truth.lateral_offset_um / config_.pixel_size_um;
  s.velocity_mm_s = o.trajectory.velocityUmS(t) * 1e-3;
  const Body& b = o.bodies[0];
  const double tau = t - o.trajectory.arrival_time_s;
  s.taylor_deformation = bodyTaylorAt(b, s.x_um, tau, o.trajectory.relax_um, o.truth.kind == ObjectKind::tumbler);
  s.angle_rad = b.angle_rad + b.spin_rad_s * tau;
  return s;
}

void Scene::bodyOutlinePx(const SceneObject& o, int body, double t, std::span<Point> out) const noexcept {
  const Body& b = o.bodies[static_cast<std::size_t>(body)];
  const double x_um = o.trajectory.positionUm(t);
  const double tau = t - o.trajectory.arrival_time_s;
  const double ta = bodyTaylorAt(b, x_um, tau, o.trajectory.relax_um, o.truth.kind == ObjectKind::tumbler);
  if (b.family == ShapeFamily::blob) {
    makeBlob(b.blob_radius_um, b.blob_amplitude, b.blob_phase, out);
  } else if (b.family == ShapeFamily::outline) {
    const auto& src = outlines_[static_cast<std::size_t>(b.outline_index)];
    std::copy(src.begin(), src.end(), out.begin());
    fitOutline(out.first(src.size()), ta, b.area_um2);
  } else {
    makeParachute({ta, b.area_um2, b.squareness}, out);
  }
  const double px = config_.pixel_size_um;
  const double cx = config_.entrance_x_px + (x_um + b.dx_um) / px;
  const double cy = config_.channelAxisPx() + (o.truth.lateral_offset_um + b.dy_um) / px;
  const double angle = b.angle_rad + b.spin_rad_s * tau;
  const double c = std::cos(angle), s = std::sin(angle);
  for (Point& q : out.first(kOutlineVertices)) {
    const double x = (q.x * c - q.y * s) / px;
    const double y = (q.x * s + q.y * c) / px;
    q.x = x + cx;
    q.y = y + cy;
  }
}

std::size_t Scene::firstCandidate(double t) const noexcept {
  const double from = t - max_span_s_;
  const auto it = std::lower_bound(objects_.begin(), objects_.end(), from,
                                   [](const SceneObject& o, double v) { return o.visible_from_s < v; });
  return static_cast<std::size_t>(it - objects_.begin());
}

std::vector<ObjectTruth> Scene::truth(double frame_rate_hz) const {
  const double fps = frame_rate_hz > 0.0 ? frame_rate_hz : config_.frame_rate_hz;
  const std::int64_t n = frameCount(fps);
  std::vector<ObjectTruth> out;
  out.reserve(objects_.size());
  for (const SceneObject& o : objects_) {
    ObjectTruth t = o.truth;
    const auto first = static_cast<std::int64_t>(std::ceil(o.visible_from_s * fps - 1e-9));
    const auto last = static_cast<std::int64_t>(std::floor(std::min(o.visible_until_s, duration_s_) * fps + 1e-9));
    t.first_frame = std::max<std::int64_t>(first, 0);
    t.last_frame = std::min<std::int64_t>(last, n - 1);
    if (t.first_frame > t.last_frame) t.first_frame = t.last_frame = -1;
    out.push_back(t);
  }
  std::sort(out.begin(), out.end(), [](const ObjectTruth& a, const ObjectTruth& b) { return a.id < b.id; });
  return out;
}

}  // namespace parachute::synthetic
