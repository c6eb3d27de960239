// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <numeric>

#include "parachute/surface/AnalyticSurface.hpp"
#include "parachute/synthetic/Scene.hpp"

using namespace parachute::synthetic;

namespace {

const parachute::surface::CalibrationSurface& demoSurface() {
  static const auto s = parachute::surface::makeAnalyticSurface();
  return s;
}

SceneConfig cleanConfig() {
  SceneConfig c;
  c.duration_s = 2.0;
  c.debris_per_s = c.platelets_per_s = c.doublets_per_s = c.tumblers_per_s = c.close_pairs_per_s = 0.0;
  c.wall_debris_count = 0;
  return c;
}

std::vector<const SceneObject*> cellsOf(const Scene& s) {
  std::vector<const SceneObject*> out;
  for (const SceneObject& o : s.objects()) {
    if (o.truth.kind == ObjectKind::cell) out.push_back(&o);
  }
  return out;
}

TEST(Scene, SteadyTaOfEveryCellIsTheSurfaceForwardAtItsCellCapillaryNumber) {
  const auto scene = Scene::generate(cleanConfig(), demoSurface());
  const auto cells = cellsOf(*scene);
  ASSERT_GT(cells.size(), 50u);
  for (const SceneObject* o : cells) {
    const ObjectTruth& t = o->truth;
    const double ca = 1e-3 * t.cell_velocity_mm_s * 1e-3 / (t.shear_modulus_uN_m * 1e-6);
    EXPECT_NEAR(t.cell_capillary_number, ca, 1e-12 * ca);
    const auto f = demoSurface().forward(t.cell_capillary_number, t.confinement);
    ASSERT_TRUE(f.ok);
    EXPECT_NEAR(t.taylor_deformation, f.taylor_deformation, 1e-12);
    EXPECT_NEAR(t.fluid_velocity_mm_s, t.cell_velocity_mm_s / f.velocity_ratio, 1e-9);
    EXPECT_GE(t.cell_velocity_mm_s, 2.0);
    EXPECT_LE(t.cell_velocity_mm_s, 10.0);
  }
}

TEST(Scene, SteadyOutlineInViewHasTheTruthTaAreaAndPosition) {
  const auto scene = Scene::generate(cleanConfig(), demoSurface());
  const SceneConfig& c = scene->config();
  std::array<Point, kOutlineVertices> p;
  int checked = 0;
  for (const SceneObject* o : cellsOf(*scene)) {
    const double t = o->trajectory.timeAtUm(400.0);  // far past the transient
    scene->bodyOutlinePx(*o, 0, t, p);
    const PolygonMoments m = polygonMoments(p);
    const ObjectState s = scene->stateAt(*o, t);
    EXPECT_NEAR(m.taylor_deformation, o->truth.taylor_deformation, 1e-4);
    EXPECT_NEAR(m.area * c.pixel_size_um * c.pixel_size_um, o->truth.area_um2, 1e-6 * o->truth.area_um2);
    EXPECT_NEAR(2.0 * std::sqrt(o->truth.area_um2 / std::numbers::pi) / c.channel_size_um, o->truth.confinement,
                1e-9);
    EXPECT_NEAR(m.centroid_x, s.centroid_x_px, 1e-6);
    EXPECT_NEAR(m.centroid_y, s.centroid_y_px, 1e-6);
    EXPECT_NEAR(s.x_um, 400.0, 1e-6);
    EXPECT_NEAR(s.centroid_x_px, c.entrance_x_px + 400.0 / c.pixel_size_um, 1e-6);
    // The whole outline lies inside the channel.
    for (const Point& q : p) {
      EXPECT_LT(std::abs(q.y - c.channelAxisPx()), 0.5 * c.channelSizePx());
    }
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

TEST(Scene, EntranceTransientRelaxesSpeedAndShapeBy300um) {
  const auto scene = Scene::generate(cleanConfig(), demoSurface());
  for (const SceneObject* o : cellsOf(*scene)) {
    const Trajectory& tr = o->trajectory;
    const ObjectState at_entry = scene->stateAt(*o, tr.timeAtUm(0.0));
    const ObjectState at_150 = scene->stateAt(*o, tr.timeAtUm(150.0));
    const ObjectState at_300 = scene->stateAt(*o, tr.timeAtUm(300.0));
    EXPECT_NEAR(at_entry.velocity_mm_s, 1.0, 1e-9);
    EXPECT_NEAR(at_entry.taylor_deformation, o->bodies[0].taylor_entry, 1e-9);
    EXPECT_LT(at_entry.taylor_deformation, o->truth.taylor_deformation);
    // 150 um: within 3 % of steady; 300 um: within 0.1 %.
    const double u = o->truth.cell_velocity_mm_s, ta = o->truth.taylor_deformation;
    EXPECT_NEAR(at_150.velocity_mm_s, u, 0.03 * u);
    EXPECT_NEAR(at_300.velocity_mm_s, u, 1e-3 * u);
    EXPECT_NEAR(at_300.taylor_deformation, ta, 1e-3 * ta);
    // Position and speed agree: a numerical derivative of the position is the speed.
    const double t = tr.timeAtUm(60.0), dt = 1e-6;
    const double v = (tr.positionUm(t + dt) - tr.positionUm(t - dt)) / (2 * dt);
    EXPECT_NEAR(v, tr.velocityUmS(t), 1e-4 * v);
  }
}

TEST(Scene, ArrivalsComeAtTheConfiguredRateWithExponentialGapsBeyondTheDeadTime) {
  SceneConfig c = cleanConfig();
  c.duration_s = 60.0;
  c.cells_per_s = 50.0;
  const auto scene = Scene::generate(c, demoSurface());
  std::vector<double> t;
  for (const SceneObject* o : cellsOf(*scene)) t.push_back(o->truth.arrival_time_s);
  std::sort(t.begin(), t.end());
  const double expected = c.cells_per_s * (t.back() - t.front());
  // Poisson counting error (a dead time only lowers the variance).
  EXPECT_NEAR(static_cast<double>(t.size() - 1), expected, 4.0 * std::sqrt(expected));
  std::vector<double> gaps;
  for (std::size_t i = 1; i < t.size(); ++i) gaps.push_back(t[i] - t[i - 1]);
  const double dead = *std::min_element(gaps.begin(), gaps.end());
  EXPECT_GT(dead, 0.005);  // cells do not overlap at the entrance (about 10 ms at 1 mm/s)
  double mean = 0, var = 0;
  for (double g : gaps) mean += g - dead;
  mean /= gaps.size();
  for (double g : gaps) var += (g - dead - mean) * (g - dead - mean);
  var /= gaps.size() - 1;
  // Beyond the dead time the gaps are exponential: coefficient of variation 1.
  EXPECT_NEAR(std::sqrt(var) / mean, 1.0, 0.06);
}

TEST(Scene, PopulationFollowsTheConfiguredDistributions) {
  SceneConfig c = cleanConfig();
  c.duration_s = 40.0;
  const auto scene = Scene::generate(c, demoSurface());
  const auto cells = cellsOf(*scene);
  ASSERT_GT(cells.size(), 1500u);
  double sl = 0, sl2 = 0, se = 0, se2 = 0, su = 0;
  for (const SceneObject* o : cells) {
    const double l = std::log(o->truth.shear_modulus_uN_m);
    sl += l;
    sl2 += l * l;
    se += o->truth.confinement;
    se2 += o->truth.confinement * o->truth.confinement;
    su += o->truth.cell_velocity_mm_s;
  }
  const double n = static_cast<double>(cells.size());
  const double gmean = std::exp(sl / n);
  const double lsd = std::sqrt(sl2 / n - (sl / n) * (sl / n));
  // Truncation at +-3 SD shrinks the SD by a factor sqrt(0.97334).
  const double trunc = std::sqrt(0.97334);
  EXPECT_NEAR(gmean, 13.0, 13.0 * 4.0 * std::log(1.3) / std::sqrt(n));
  EXPECT_NEAR(lsd, std::log(1.3) * trunc, 0.05 * std::log(1.3));
  EXPECT_NEAR(se / n, 1.04, 4.0 * 0.065 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(se2 / n - (se / n) * (se / n)), 0.065 * trunc, 0.05 * 0.065);
  EXPECT_NEAR(su / n, 6.0, 0.3);  // one full sweep of the drive over the run: uniform 2..10
}

TEST(Scene, SameSeedGivesTheSameSceneAndAnotherSeedDoesNot) {
  SceneConfig c;
  c.duration_s = 1.0;
  const auto a = Scene::generate(c, demoSurface());
  const auto b = Scene::generate(c, demoSurface());
  c.seed = 2;
  const auto d = Scene::generate(c, demoSurface());
  ASSERT_EQ(a->objects().size(), b->objects().size());
  for (std::size_t i = 0; i < a->objects().size(); ++i) {
    EXPECT_EQ(a->objects()[i].truth.id, b->objects()[i].truth.id);
    EXPECT_EQ(a->objects()[i].truth.kind, b->objects()[i].truth.kind);
    EXPECT_EQ(a->objects()[i].truth.confinement, b->objects()[i].truth.confinement);
    EXPECT_EQ(a->objects()[i].truth.arrival_time_s, b->objects()[i].truth.arrival_time_s);
    if (a->objects()[i].truth.kind == ObjectKind::cell) {
      EXPECT_EQ(a->objects()[i].truth.shear_modulus_uN_m, b->objects()[i].truth.shear_modulus_uN_m);
    }
  }
  const auto ca = cellsOf(*a), cd = cellsOf(*d);
  ASSERT_FALSE(ca.empty());
  ASSERT_FALSE(cd.empty());
  EXPECT_NE(ca.front()->truth.shear_modulus_uN_m, cd.front()->truth.shear_modulus_uN_m);
}

TEST(Scene, ExactCellCountEndsTheSceneWhenTheLastCellHasLeft) {
  SceneConfig c = cleanConfig();
  c.cell_count = 30;
  const auto scene = Scene::generate(c, demoSurface());
  EXPECT_EQ(cellsOf(*scene).size(), 30u);
  for (const ObjectTruth& t : scene->truth()) {
    EXPECT_GE(t.first_frame, 0);
    EXPECT_LT(t.last_frame, scene->frameCount());
    EXPECT_LE(t.first_frame, t.last_frame);
  }
  double last_exit = 0.0;
  for (const SceneObject& o : scene->objects()) last_exit = std::max(last_exit, o.visible_until_s);
  EXPECT_GE(scene->durationS(), last_exit);
}

TEST(Scene, ClutterIsGeneratedAndMarkedInTheTruth) {
  SceneConfig c;
  c.duration_s = 4.0;
  c.debris_per_s = c.platelets_per_s = c.doublets_per_s = c.tumblers_per_s = c.close_pairs_per_s = 3.0;
  c.wall_debris_count = 3;
  const auto scene = Scene::generate(c, demoSurface());
  std::array<int, 7> counts{};
  for (const ObjectTruth& t : scene->truth()) {
    ++counts[static_cast<std::size_t>(t.kind)];
    if (t.kind == ObjectKind::close_pair) {
      ASSERT_GE(t.partner_id, 0);
      const auto all = scene->truth();
      const auto partner = std::find_if(all.begin(), all.end(), [&](const ObjectTruth& x) { return x.id == t.partner_id; });
      ASSERT_NE(partner, all.end());
      EXPECT_EQ(partner->partner_id, t.id);
      EXPECT_FALSE(t.isValidSingleCell());
    }
    if (t.kind == ObjectKind::wall_debris) {
      EXPECT_EQ(t.cell_velocity_mm_s, 0.0);
      EXPECT_GT(std::abs(t.lateral_offset_um), 0.3 * c.channel_size_um);
    }
    if (t.kind != ObjectKind::cell) {
      EXPECT_FALSE(t.isValidSingleCell());
    }
  }
  for (ObjectKind k : {ObjectKind::cell, ObjectKind::debris, ObjectKind::wall_debris, ObjectKind::platelet,
                       ObjectKind::doublet, ObjectKind::tumbler, ObjectKind::close_pair}) {
    EXPECT_GT(counts[static_cast<std::size_t>(k)], 0) << toString(k);
  }
  EXPECT_EQ(counts[static_cast<std::size_t>(ObjectKind::wall_debris)], 3);
  EXPECT_EQ(counts[static_cast<std::size_t>(ObjectKind::close_pair)] % 2, 0);
}

TEST(Scene, NodeSilhouettesOfTheSurfaceShapeTheCellsWithExactTaAndArea) {
  // The analytic surface with an egg-shaped projected outline per node (the simulator's kind).
  const auto base = parachute::surface::makeAnalyticSurface();
  std::vector<parachute::surface::SurfaceNode> nodes = base.nodes();
  for (auto& n : nodes) {
    for (int i = 0; i < 90; ++i) {
      const double t = 2.0 * std::numbers::pi * i / 90;
      const double r = 0.5 * n.confinement;
      n.silhouette_xy_over_h.push_back(r * (1.0 + n.taylor_deformation) * std::cos(t) + 0.05 * std::cos(2 * t));
      n.silhouette_xy_over_h.push_back(r * (1.0 - n.taylor_deformation) * std::sin(t));
    }
  }
  const auto surface = parachute::surface::CalibrationSurface::fromNodes(base.capillaryAxis(), base.sizeAxis(),
                                                                        nodes, base.provenance());
  const auto scene = Scene::generate(cleanConfig(), surface);
  EXPECT_FALSE(scene->outlines().empty());
  std::array<Point, kOutlineVertices> p;
  int checked = 0;
  for (const SceneObject* o : cellsOf(*scene)) {
    EXPECT_EQ(o->bodies[0].family, ShapeFamily::outline);
    const double t = o->trajectory.timeAtUm(400.0);
    scene->bodyOutlinePx(*o, 0, t, p);
    const PolygonMoments m = polygonMoments(p);
    const double px = scene->config().pixel_size_um;
    EXPECT_NEAR(m.taylor_deformation, o->truth.taylor_deformation, 1e-4);
    EXPECT_NEAR(m.area * px * px, o->truth.area_um2, 1e-6 * o->truth.area_um2);
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

// The analytic surface with only a block of its nodes steady (sizes 0.95-1.15, Ca 0.3-1.0):
// a domain much narrower than the default population, as a simulated surface's can be.
parachute::surface::CalibrationSurface narrowSurface() {
  const auto base = parachute::surface::makeAnalyticSurface();
  std::vector<parachute::surface::SurfaceNode> nodes = base.nodes();
  for (auto& n : nodes) {
    n.steady = n.size_confinement >= 0.95 && n.size_confinement <= 1.15 && n.capillary_number >= 0.3 &&
               n.capillary_number <= 1.0;
  }
  auto p = base.provenance();
  p.name = "narrow";
  return parachute::surface::CalibrationSurface::fromNodes(base.capillaryAxis(), base.sizeAxis(), nodes, p);
}

TEST(Scene, AFittedPopulationLiesInsideANarrowSurfaceAndKeepsItsMeanShearModulus) {
  const auto surface = narrowSurface();
  try {
    Scene::generate(cleanConfig(), surface);
    FAIL() << "the default population fits the narrow surface; the test needs one it does not";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("calibration surface 'narrow'"), std::string::npos) << e.what();
  }
  const SceneConfig fitted = fitPopulationToSurface(cleanConfig(), surface);
  EXPECT_EQ(fitted.shear_modulus_gmean_uN_m, cleanConfig().shear_modulus_gmean_uN_m);
  EXPECT_LE(fitted.shear_modulus_gsd, cleanConfig().shear_modulus_gsd);
  EXPECT_GT(fitted.shear_modulus_gsd, 1.0);
  EXPECT_GT(fitted.confinement_sd, 0.0);
  EXPECT_GE(fitted.confinement_mean - 3.0 * fitted.confinement_sd, surface.confinementMin());
  EXPECT_LE(fitted.confinement_mean + 3.0 * fitted.confinement_sd, surface.confinementMax());
  double ca_lo = 1e9, ca_hi = 0.0;
  for (const auto& n : surface.nodes()) {
    if (!n.steady) continue;
    ca_lo = std::min(ca_lo, n.cell_capillary_number);
    ca_hi = std::max(ca_hi, n.cell_capillary_number);
  }
  const auto scene = Scene::generate(fitted, surface);  // refused unless every cell has a shape
  const auto cells = cellsOf(*scene);
  ASSERT_GT(cells.size(), 50u);
  double seen_lo = 1e9, seen_hi = 0.0;
  for (const SceneObject* o : cells) {
    EXPECT_GE(o->truth.cell_capillary_number, ca_lo * (1 - 1e-12));
    EXPECT_LE(o->truth.cell_capillary_number, ca_hi * (1 + 1e-12));
    EXPECT_TRUE(surface.forward(o->truth.cell_capillary_number, o->truth.confinement).ok);
    seen_lo = std::min(seen_lo, o->truth.cell_capillary_number);
    seen_hi = std::max(seen_hi, o->truth.cell_capillary_number);
  }
  // Not a token population: the cells span a good part of the nodes' Ca_cell range.
  EXPECT_GT(std::log(seen_hi / seen_lo), 0.3 * std::log(ca_hi / ca_lo)) << seen_lo << ".." << seen_hi;
  // On a surface that covers the default population the fit only moves it inside the domain's
  // largest rectangle; the mean mu_s stays.
  const SceneConfig on_full = fitPopulationToSurface(cleanConfig(), demoSurface());
  EXPECT_EQ(on_full.shear_modulus_gmean_uN_m, 13.0);
  EXPECT_NO_THROW(Scene::generate(on_full, demoSurface()));
}

void expectSceneError(SceneConfig c, const std::string& needle) {
  try {
    Scene::generate(c, demoSurface());
    ADD_FAILURE() << "no error; expected one naming " << needle;
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Scene, OutOfRangeParametersThrowNamingTheParameter) {
  SceneConfig c;
  c.shear_modulus_gsd = 0.8;
  expectSceneError(c, "shear_modulus_gsd");
  c = {};
  c.noise_scale = -1.0;
  expectSceneError(c, "noise_scale");
  c = {};
  c.bit_depth = 10;
  expectSceneError(c, "bit_depth");
  c = {};
  c.confinement_sd = 0.9;
  expectSceneError(c, "confinement_sd");
  c = {};
  c.read_noise_e = std::nan("");
  expectSceneError(c, "read_noise_e");
  c = {};
  c.cell_velocity_max_mm_s = 1.0;
  expectSceneError(c, "cell_velocity_max_mm_s");
  c = {};
  c.exposure_us = 800.0;  // longer than a 500 us frame
  expectSceneError(c, "exposure_us");
}

TEST(Scene, CellsThatCannotFitTheChannelAreRefused) {
  SceneConfig c;
  c.confinement_mean = 1.3;  // inside the surface, but too big for the channel at low Ta
  c.confinement_sd = 0.02;
  expectSceneError(c, "cannot fit");
  c = {};
  c.roi_height_px = 20;  // a 21.5 px channel in a 20 px view
  expectSceneError(c, "channel_size_um");
}

TEST(Scene, CellsTheSurfaceCannotShapeAreRefused) {
  SceneConfig c;
  c.cell_velocity_min_mm_s = 50.0;
  c.cell_velocity_max_mm_s = 200.0;
  c.entry_velocity_mm_s = 1.0;
  expectSceneError(c, "calibration surface");
}

TEST(Scene, TooManyCellsPerSecondToPassTheEntranceAreRefused) {
  SceneConfig c;
  c.cells_per_s = 500.0;
  expectSceneError(c, "cells_per_s");
}

}  // namespace
