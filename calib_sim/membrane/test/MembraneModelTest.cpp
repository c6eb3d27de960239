// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/membrane/MembraneModel.hpp>
#include <parachute/membrane/MeshFactory.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>
#include <vector>

namespace parachute::membrane {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Forces {
  std::vector<double> x, y, z;
  explicit Forces(std::size_t n) : x(n), y(n), z(n) {}
};

Forces forcesOf(MembraneModel& model, const TriangleMesh& m) {
  Forces f(model.nodeCount());
  model.computeForces(m.x.data(), m.y.data(), m.z.data(), f.x.data(), f.y.data(), f.z.data());
  return f;
}

TriangleMesh perturbed(TriangleMesh m, double amplitude, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  for (std::size_t i = 0; i < m.nodeCount(); ++i) {
    m.x[i] += u(rng);
    m.y[i] += u(rng);
    m.z[i] += u(rng);
  }
  return m;
}

// ---- (a) flat patch under stretch against the analytic laws (Barthès-Biesel) -------------

// A flat N x N sheet of the unit square, triangulated, rotated into a general plane in 3D.
struct Sheet {
  TriangleMesh mesh;
  std::vector<int> right, top;  // nodes on x = 1 and on y = 1 (in the sheet's own frame)
  std::vector<double> u, v;     // in-plane reference coordinates of each node
};

Sheet makeSheet(int cells) {
  Sheet s;
  for (int j = 0; j <= cells; ++j)
    for (int i = 0; i <= cells; ++i) {
      const int id = static_cast<int>(s.u.size());
      s.u.push_back(double(i) / cells);
      s.v.push_back(double(j) / cells);
      if (i == cells) s.right.push_back(id);
      if (j == cells) s.top.push_back(id);
    }
  auto id = [&](int i, int j) { return j * (cells + 1) + i; };
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      s.mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      s.mesh.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return s;
}

// Places the sheet stretched by (l1, l2) along its own axes into a tilted plane of 3D space.
void placeSheet(Sheet& s, double l1, double l2) {
  // Orthonormal in-plane axes of a tilted plane.
  const double e1[3] = {0.6, 0.8, 0.0};
  const double e2[3] = {-0.8 * 0.6, 0.6 * 0.6, 0.8};
  s.mesh.x.resize(s.u.size());
  s.mesh.y.resize(s.u.size());
  s.mesh.z.resize(s.u.size());
  for (std::size_t i = 0; i < s.u.size(); ++i) {
    const double a = l1 * s.u[i], b = l2 * s.v[i];
    s.mesh.x[i] = 0.3 + a * e1[0] + b * e2[0];
    s.mesh.y[i] = -0.2 + a * e1[1] + b * e2[1];
    s.mesh.z[i] = 1.1 + a * e1[2] + b * e2[2];
  }
}

// Tensions (force per current length) the sheet exerts on its right and top edges.
std::pair<double, double> sheetTensions(MembraneModel& model, Sheet& s, double l1, double l2) {
  placeSheet(s, l1, l2);
  Forces f = forcesOf(model, s.mesh);
  const double e1[3] = {0.6, 0.8, 0.0};
  const double e2[3] = {-0.48, 0.36, 0.8};
  double t1 = 0.0, t2 = 0.0;
  // The load that holds the edge is +dE/dx = -f.
  for (int i : s.right) t1 -= f.x[i] * e1[0] + f.y[i] * e1[1] + f.z[i] * e1[2];
  for (int i : s.top) t2 -= f.x[i] * e2[0] + f.y[i] * e2[1] + f.z[i] * e2[2];
  return {t1 / l2, t2 / l1};  // current edge lengths: l2 (right edge) and l1 (top edge)
}

double skalakT1(double gs, double c, double l1, double l2) {
  return gs * l1 / l2 * (l1 * l1 - 1.0 + c * l2 * l2 * (l1 * l1 * l2 * l2 - 1.0));
}
double neoHookeanT1(double gs, double l1, double l2) {
  return gs / (l1 * l2) * (l1 * l1 - 1.0 / ((l1 * l2) * (l1 * l2)));
}

// Root of a monotone function on [lo, hi] by bisection.
double bisect(const std::function<double(double)>& f, double lo, double hi) {
  double flo = f(lo);
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    const double fm = f(mid);
    if ((fm > 0) == (flo > 0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

struct LawCase {
  ElasticLaw law;
  double c;
};

class FlatPatchUnderUniaxialStretch : public ::testing::TestWithParam<LawCase> {};

TEST_P(FlatPatchUnderUniaxialStretch, TensionFollowsTheAnalyticLawWithTheTransverseEdgeFree) {
  const LawCase lc = GetParam();
  const double gs = 2.5;
  Sheet s = makeSheet(3);
  placeSheet(s, 1.0, 1.0);
  MembraneParameters p;
  p.law = lc.law;
  p.shear_modulus = gs;
  p.area_dilation_ratio = lc.c;
  MembraneModel model(s.mesh, p);
  for (double l1 : {1.05, 1.2, 1.5, 2.0, 3.0}) {
    // λ2 where the model's transverse tension vanishes (uniaxial load), found numerically...
    const double l2_model = bisect([&](double l2) { return sheetTensions(model, s, l1, l2).second; }, 0.05, 1.0);
    // ...and where the analytic T2 vanishes (T2 is T1 with the roles of λ1 and λ2 swapped).
    const double l2_law = bisect(
        [&](double l2) {
          return lc.law == ElasticLaw::skalak ? skalakT1(gs, lc.c, l2, l1) : neoHookeanT1(gs, l2, l1);
        },
        0.05, 1.0);
    EXPECT_NEAR(l2_model, l2_law, 1e-6 * l2_law) << "lambda1 = " << l1;
    const double t1_model = sheetTensions(model, s, l1, l2_model).first;
    const double t1_law = lc.law == ElasticLaw::skalak ? skalakT1(gs, lc.c, l1, l2_law) : neoHookeanT1(gs, l1, l2_law);
    EXPECT_NEAR(t1_model, t1_law, 0.005 * std::abs(t1_law)) << "lambda1 = " << l1;
  }
}

TEST_P(FlatPatchUnderUniaxialStretch, TensionsUnderBiaxialStretchMatchTheLaw) {
  const LawCase lc = GetParam();
  const double gs = 1.0;
  Sheet s = makeSheet(2);
  placeSheet(s, 1.0, 1.0);
  MembraneParameters p;
  p.law = lc.law;
  p.shear_modulus = gs;
  p.area_dilation_ratio = lc.c;
  MembraneModel model(s.mesh, p);
  for (auto [l1, l2] : {std::pair{1.1, 0.95}, std::pair{1.3, 1.2}, std::pair{0.9, 0.8}}) {
    const auto [t1, t2] = sheetTensions(model, s, l1, l2);
    const double e1 = lc.law == ElasticLaw::skalak ? skalakT1(gs, lc.c, l1, l2) : neoHookeanT1(gs, l1, l2);
    const double e2 = lc.law == ElasticLaw::skalak ? skalakT1(gs, lc.c, l2, l1) : neoHookeanT1(gs, l2, l1);
    EXPECT_NEAR(t1, e1, 0.005 * std::abs(e1));
    EXPECT_NEAR(t2, e2, 0.005 * std::abs(e2));
  }
}

INSTANTIATE_TEST_SUITE_P(Laws, FlatPatchUnderUniaxialStretch,
                         ::testing::Values(LawCase{ElasticLaw::skalak, 1.0}, LawCase{ElasticLaw::skalak, 100.0},
                                           LawCase{ElasticLaw::neo_hookean, 0.0}),
                         [](const auto& param_info) {
                           return param_info.param.law == ElasticLaw::neo_hookean
                                      ? std::string("NeoHookean")
                                      : "SkalakC" + std::to_string(static_cast<int>(param_info.param.c));
                         });

// kd = 2 sqrt(3) kb (MembraneModel.hpp).
double dihedralModulusForTest(double kb) { return 2.0 * std::sqrt(3.0) * kb; }

// ---- (b) forces are minus the gradient of the energy -------------------------------------

double totalEnergy(const MembraneModel& model, const TriangleMesh& m) {
  return model.energies(m.x.data(), m.y.data(), m.z.data()).total();
}

void expectForcesAreMinusGradient(MembraneParameters p, double rel_tol) {
  const TriangleMesh ref = makeBiconcaveCell(4, 3.91);
  MembraneModel model(ref, p);
  TriangleMesh cur = perturbed(ref, 0.08, 7);
  scaleMesh(cur, 1.03);
  const Forces f = forcesOf(model, cur);
  double fscale = 0.0;
  for (std::size_t i = 0; i < cur.nodeCount(); ++i)
    fscale = std::max(fscale, std::sqrt(f.x[i] * f.x[i] + f.y[i] * f.y[i] + f.z[i] * f.z[i]));
  ASSERT_GT(fscale, 0.0);
  const double h = 1e-6;
  for (std::size_t i = 0; i < cur.nodeCount(); i += 7) {
    std::vector<double>* coords[3] = {&cur.x, &cur.y, &cur.z};
    const std::vector<double>* fs[3] = {&f.x, &f.y, &f.z};
    for (int c = 0; c < 3; ++c) {
      const double keep = (*coords[c])[i];
      (*coords[c])[i] = keep + h;
      const double ep = totalEnergy(model, cur);
      (*coords[c])[i] = keep - h;
      const double em = totalEnergy(model, cur);
      (*coords[c])[i] = keep;
      const double fd = -(ep - em) / (2.0 * h);
      EXPECT_NEAR((*fs[c])[i], fd, rel_tol * fscale) << "node " << i << " component " << c;
    }
  }
}

TEST(MembraneModelGradient, SkalakForcesAreMinusTheEnergyGradient) {
  MembraneParameters p;
  p.area_dilation_ratio = 100.0;
  expectForcesAreMinusGradient(p, 1e-6);
}

TEST(MembraneModelGradient, NeoHookeanForcesAreMinusTheEnergyGradient) {
  MembraneParameters p;
  p.law = ElasticLaw::neo_hookean;
  expectForcesAreMinusGradient(p, 1e-6);
}

TEST(MembraneModelGradient, BendingForcesAreMinusTheEnergyGradient) {
  MembraneParameters p;
  p.shear_modulus = 1e-12;  // elastic part negligible: tests bending alone
  p.area_dilation_ratio = 0.0;
  p.bending_modulus = 0.7;
  expectForcesAreMinusGradient(p, 1e-6);
  p.spontaneous_curvature = 0.4;
  expectForcesAreMinusGradient(p, 1e-6);
}

TEST(MembraneModelGradient, DihedralBendingForcesAreMinusTheEnergyGradient) {
  MembraneParameters p;
  p.shear_modulus = 1e-12;
  p.area_dilation_ratio = 0.0;
  p.bending_modulus = 0.7;
  for (BendingScheme scheme : {BendingScheme::dihedral, BendingScheme::dihedral_tan}) {
    p.bending_scheme = scheme;
    p.shear_modulus = 1e-12;
    p.area_dilation_ratio = 0.0;
    p.volume_modulus = 0.0;
    expectForcesAreMinusGradient(p, 1e-6);
    p.shear_modulus = 1.0;
    p.area_dilation_ratio = 100.0;
    p.volume_modulus = 10.0;
    expectForcesAreMinusGradient(p, 1e-6);
  }
}

// Two triangles sharing the edge (0, 1), the second folded by `theta` about it (0: flat, the
// reference shape); its wing node 3 sits at x = wing_x.
TriangleMesh foldedHinge(double theta, double wing_x) {
  TriangleMesh m;
  m.x = {0.0, 1.0, 0.5, wing_x};
  m.y = {0.0, 0.0, 0.8, -0.8 * std::cos(theta)};
  m.z = {0.0, 0.0, 0.0, 0.8 * std::sin(theta)};
  m.triangles = {{0, 1, 2}, {1, 0, 3}};
  return m;
}

TEST(MembraneModelBending, HalfAngleTangentEnergyGrowsWithoutBoundAsAnEdgeFoldsFlat) {
  // Two triangles of a square folded about their shared edge: the Kantor-Nelson energy tends
  // to 2 kd, the tan^2 form (quadratic beyond 120 degrees) keeps growing; both agree for small
  // angles, and the tan^2 form is continuous at its switch.
  const auto energyAt = [](BendingScheme scheme, double theta) {
    const TriangleMesh m = foldedHinge(theta, 0.5);
    const TriangleMesh flat = foldedHinge(0.0, 0.5);
    MembraneParameters p;
    p.bending_modulus = 1.0;
    p.bending_scheme = scheme;
    const MembraneModel model(flat, p);
    return model.bendingEnergy(m.x.data(), m.y.data(), m.z.data());
  };
  const double small = 0.05;
  EXPECT_NEAR(energyAt(BendingScheme::dihedral_tan, small), energyAt(BendingScheme::dihedral, small),
              1e-3 * energyAt(BendingScheme::dihedral, small));
  EXPECT_LT(energyAt(BendingScheme::dihedral, 3.1), 2.0 * dihedralModulusForTest(1.0) + 1e-9);
  EXPECT_GT(energyAt(BendingScheme::dihedral_tan, 3.1), 10.0 * energyAt(BendingScheme::dihedral, 3.1));
  const double sw = 2.0 * kPi / 3.0;
  EXPECT_NEAR(energyAt(BendingScheme::dihedral_tan, sw + 1e-7), energyAt(BendingScheme::dihedral_tan, sw - 1e-7), 1e-5);
  EXPECT_NEAR(energyAt(BendingScheme::dihedral_tan, sw), 6.0 * dihedralModulusForTest(1.0), 1e-6);
}

TEST(MembraneModelGradient, DihedralHingeForceIsMinusTheEnergyGradientAtEveryFoldAngle) {
  // The dihedral schemes evaluate E'(θ) from the sine and cosine of θ (no atan2 below 120
  // degrees, the angle beyond): check the force on a hinge's wing node against a central
  // difference of the energy at convex and concave angles on both sides of the switch.
  for (BendingScheme scheme : {BendingScheme::dihedral, BendingScheme::dihedral_tan}) {
    for (double theta : {-3.0, -2.3, -1.2, -0.2, 0.04, 0.7, 1.9, 2.05, 2.15, 2.8, 3.05}) {
      TriangleMesh m = foldedHinge(theta, 0.45);
      const TriangleMesh flat = foldedHinge(0.0, 0.45);
      MembraneParameters p;
      p.shear_modulus = 1e-12;
      p.area_dilation_ratio = 0.0;
      p.bending_modulus = 1.0;
      p.bending_scheme = scheme;
      MembraneModel model(flat, p);
      std::vector<double> fx(4), fy(4), fz(4);
      model.computeForces(m.x.data(), m.y.data(), m.z.data(), fx.data(), fy.data(), fz.data());
      const double h = 1e-6;
      for (int dir = 0; dir < 3; ++dir) {
        std::vector<double>* coord = dir == 0 ? &m.x : dir == 1 ? &m.y : &m.z;
        const double c0 = (*coord)[3];
        (*coord)[3] = c0 + h;
        const double ep = model.energies(m.x.data(), m.y.data(), m.z.data()).total();
        (*coord)[3] = c0 - h;
        const double em = model.energies(m.x.data(), m.y.data(), m.z.data()).total();
        (*coord)[3] = c0;
        const double f = dir == 0 ? fx[3] : dir == 1 ? fy[3] : fz[3];
        EXPECT_NEAR(f, -(ep - em) / (2.0 * h), 1e-6 * (1.0 + std::abs(f)))
            << "scheme " << int(scheme) << " theta " << theta << " direction " << dir;
      }
    }
  }
}

TEST(MembraneModelGradient, VolumeAndAreaPenaltyForcesAreMinusTheEnergyGradient) {
  MembraneParameters p;
  p.shear_modulus = 1e-12;
  p.volume_modulus = 3.0;
  p.global_area_modulus = 5.0;
  expectForcesAreMinusGradient(p, 1e-6);
}

TEST(MembraneModelGradient, AllContributionsTogetherAreMinusTheEnergyGradient) {
  MembraneParameters p;
  p.bending_modulus = 0.05;
  p.spontaneous_curvature = -0.2;
  p.volume_modulus = 10.0;
  p.global_area_modulus = 2.0;
  expectForcesAreMinusGradient(p, 1e-6);
}

// ---- (c) bending of a sphere ---------------------------------------------------------------

TEST(MembraneModelBending, SphereBendingEnergyIsEightPiKbAt2562Nodes) {
  const TriangleMesh sphere = makeIcosphere(16, 2.0);
  MembraneParameters p;
  p.bending_modulus = 0.3;
  MembraneModel model(sphere, p);
  const double eb = model.bendingEnergy(sphere.x.data(), sphere.y.data(), sphere.z.data());
  EXPECT_NEAR(eb, 8.0 * kPi * 0.3, 0.005 * 8.0 * kPi * 0.3);
  std::vector<double> h(model.nodeCount());
  model.meanCurvature(sphere.x.data(), sphere.y.data(), sphere.z.data(), h.data());
  // H = 1/R > 0 with outward normals; the 12 five-valent nodes carry the largest error.
  std::vector<double> sorted = h;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_NEAR(sorted[sorted.size() / 2], 0.5, 0.01 * 0.5);
  EXPECT_GT(sorted.front(), 0.85 * 0.5);
  EXPECT_LT(sorted.back(), 1.2 * 0.5);
}

TEST(MembraneModelBending, DihedralSphereEnergyIsNearEightPiKb) {
  // kd = 2 sqrt(3) kb is exact for an even triangulation; the icosphere's twelve five-valent
  // nodes and uneven edges leave about one per cent.
  MembraneParameters p;
  p.bending_modulus = 0.3;
  p.bending_scheme = BendingScheme::dihedral;
  for (BendingScheme scheme : {BendingScheme::dihedral, BendingScheme::dihedral_tan}) {
    p.bending_scheme = scheme;
    for (int n : {8, 16}) {
      const TriangleMesh sphere = makeIcosphere(n, 2.0);
      const MembraneModel model(sphere, p);
      const double eb = model.bendingEnergy(sphere.x.data(), sphere.y.data(), sphere.z.data());
      EXPECT_NEAR(eb, 8.0 * kPi * 0.3, 0.02 * 8.0 * kPi * 0.3) << n;
    }
  }
}

TEST(MembraneModelSetUp, DihedralSchemeRefusesSpontaneousCurvature) {
  MembraneParameters p;
  p.bending_modulus = 1.0;
  p.bending_scheme = BendingScheme::dihedral;
  p.spontaneous_curvature = 0.1;
  EXPECT_THROW(MembraneModel(makeIcosphere(2, 1.0), p), std::invalid_argument);
}

TEST(MembraneModelBending, SphereBendingEnergyDoesNotDependOnTheRadius) {
  MembraneParameters p;
  p.bending_modulus = 1.0;
  const TriangleMesh a = makeIcosphere(8, 1.0), b = makeIcosphere(8, 5.0);
  const MembraneModel ma(a, p), mb(b, p);
  const double ea = ma.bendingEnergy(a.x.data(), a.y.data(), a.z.data());
  const double eb = mb.bendingEnergy(b.x.data(), b.y.data(), b.z.data());
  EXPECT_NEAR(ea, eb, 1e-9 * ea);
}

TEST(MembraneModelBending, ForcesOnASphereWithSpontaneousCurvatureAreRadialAndBalanced) {
  const double r = 2.0, kb = 0.5, c0 = 0.5;  // c0 R = 1
  TriangleMesh sphere = makeIcosphere(16, r);
  MembraneParameters p;
  p.shear_modulus = 1e-12;
  p.bending_modulus = kb;
  p.spontaneous_curvature = c0;
  MembraneModel model(sphere, p);
  const Forces f = forcesOf(model, sphere);
  double radial_sum = 0.0, max_tangential = 0.0, sum_radial_abs = 0.0;
  double net[3] = {0, 0, 0};
  for (std::size_t i = 0; i < sphere.nodeCount(); ++i) {
    const double nx = sphere.x[i] / r, ny = sphere.y[i] / r, nz = sphere.z[i] / r;
    const double fr = f.x[i] * nx + f.y[i] * ny + f.z[i] * nz;
    const double tx = f.x[i] - fr * nx, ty = f.y[i] - fr * ny, tz = f.z[i] - fr * nz;
    radial_sum += fr;
    sum_radial_abs += std::abs(fr);
    max_tangential = std::max(max_tangential, std::sqrt(tx * tx + ty * ty + tz * tz));
    net[0] += f.x[i];
    net[1] += f.y[i];
    net[2] += f.z[i];
  }
  // Continuum: E(R) = 2 pi kb (2 - c0 R)^2, so the total radial force is -dE/dR = 4 pi kb c0 (2 - c0 R).
  const double expected = 4.0 * kPi * kb * c0 * (2.0 - c0 * r);
  EXPECT_NEAR(radial_sum, expected, 0.01 * expected);
  const double mean_radial = sum_radial_abs / static_cast<double>(sphere.nodeCount());
  EXPECT_LT(max_tangential, 0.1 * mean_radial);
  for (double c : net) EXPECT_NEAR(c, 0.0, 1e-9 * sum_radial_abs);
}

// ---- (d) rigid motions, total force and torque ---------------------------------------------

TEST(MembraneModelInvariance, RigidMotionOfTheReferenceGivesZeroElasticForce) {
  const TriangleMesh ref = makeBiconcaveCell(8, 3.91);
  MembraneParameters p;
  p.area_dilation_ratio = 100.0;
  p.volume_modulus = 50.0;
  p.global_area_modulus = 10.0;
  MembraneModel model(ref, p);
  TriangleMesh moved = ref;
  rotateMesh(moved, Axis::x, 0.9);
  rotateMesh(moved, Axis::z, -2.3);
  translateMesh(moved, 10.0, -4.0, 7.5);
  const Forces f = forcesOf(model, moved);
  for (std::size_t i = 0; i < moved.nodeCount(); ++i) {
    EXPECT_NEAR(f.x[i], 0.0, 1e-10);
    EXPECT_NEAR(f.y[i], 0.0, 1e-10);
    EXPECT_NEAR(f.z[i], 0.0, 1e-10);
  }
  const MembraneHealth h = model.check(moved.x.data(), moved.y.data(), moved.z.data());
  EXPECT_TRUE(h.finite);
  EXPECT_EQ(h.inverted_triangles, 0);
  EXPECT_NEAR(h.volume_drift, 0.0, 1e-12);
  EXPECT_NEAR(h.area_drift, 0.0, 1e-12);
}

TEST(MembraneModelInvariance, BendingForcesRotateWithTheMembrane) {
  const TriangleMesh ref = makeBiconcaveCell(8, 3.91);
  MembraneParameters p;
  p.bending_modulus = 0.2;
  MembraneModel model(ref, p);
  const Forces f0 = forcesOf(model, ref);
  TriangleMesh moved = ref;
  const double a = 0.8;
  rotateMesh(moved, Axis::z, a);
  translateMesh(moved, 1.0, 2.0, 3.0);
  const Forces f1 = forcesOf(model, moved);
  double scale = 0.0;
  for (std::size_t i = 0; i < ref.nodeCount(); ++i) scale = std::max(scale, std::abs(f0.x[i]));
  for (std::size_t i = 0; i < ref.nodeCount(); ++i) {
    EXPECT_NEAR(f1.x[i], std::cos(a) * f0.x[i] - std::sin(a) * f0.y[i], 1e-9 * scale);
    EXPECT_NEAR(f1.y[i], std::sin(a) * f0.x[i] + std::cos(a) * f0.y[i], 1e-9 * scale);
    EXPECT_NEAR(f1.z[i], f0.z[i], 1e-9 * scale);
  }
}

TEST(MembraneModelInvariance, TotalForceAndTorqueVanishForAnyDeformation) {
  const TriangleMesh ref = makeBiconcaveCell(8, 3.91);
  MembraneParameters p;
  p.bending_modulus = 0.1;
  p.spontaneous_curvature = 0.3;
  p.volume_modulus = 20.0;
  p.global_area_modulus = 4.0;
  MembraneModel model(ref, p);
  TriangleMesh cur = perturbed(ref, 0.1, 3);
  rotateMesh(cur, Axis::y, 0.4);
  translateMesh(cur, 5.0, 1.0, -2.0);
  const Forces f = forcesOf(model, cur);
  double force[3] = {0, 0, 0}, torque[3] = {0, 0, 0}, scale = 0.0;
  for (std::size_t i = 0; i < cur.nodeCount(); ++i) {
    force[0] += f.x[i];
    force[1] += f.y[i];
    force[2] += f.z[i];
    torque[0] += cur.y[i] * f.z[i] - cur.z[i] * f.y[i];
    torque[1] += cur.z[i] * f.x[i] - cur.x[i] * f.z[i];
    torque[2] += cur.x[i] * f.y[i] - cur.y[i] * f.x[i];
    scale += std::sqrt(f.x[i] * f.x[i] + f.y[i] * f.y[i] + f.z[i] * f.z[i]);
  }
  ASSERT_GT(scale, 0.0);
  for (double c : force) EXPECT_NEAR(c, 0.0, 1e-10 * scale);
  for (double c : torque) EXPECT_NEAR(c, 0.0, 1e-9 * scale);
}

TEST(MembraneModelThreads, ParallelForcesEqualSerialForcesBitForBitOnAnyNumberOfThreads) {
  // A simulation's result must not depend on how many threads computed it: the parallel path
  // gathers each node's terms in the serial path's order, so the forces are identical, not
  // merely close (a rounding difference grows to ~1 % of Ta at a marginally steady high-Ca
  // node, simulator-log.md session 14).
  const TriangleMesh ref = makeBiconcaveCell(16, 3.91);
  const TriangleMesh cur = perturbed(ref, 0.05, 11);
  for (const BendingScheme scheme : {BendingScheme::dihedral_tan, BendingScheme::dihedral, BendingScheme::julicher}) {
    for (const ElasticLaw law : {ElasticLaw::skalak, ElasticLaw::neo_hookean}) {
      for (const bool penalties : {true, false}) {
        MembraneParameters p;
        p.law = law;
        p.bending_scheme = scheme;
        p.bending_modulus = 0.28;
        p.volume_modulus = penalties ? 100.0 : 0.0;
        p.global_area_modulus = penalties ? 10.0 : 0.0;
        MembraneModel serial(ref, p);
        const Forces a = forcesOf(serial, cur);
        for (const int threads : {2, 3}) {
          MembraneModel parallel(ref, p);
          parallel.setThreads(threads);
          const Forces b = forcesOf(parallel, cur);
          std::size_t differing = 0;
          for (std::size_t i = 0; i < cur.nodeCount(); ++i)
            differing += a.x[i] != b.x[i] || a.y[i] != b.y[i] || a.z[i] != b.z[i];
          EXPECT_EQ(differing, 0u) << "scheme " << static_cast<int>(scheme) << ", law " << static_cast<int>(law)
                                   << ", penalties " << penalties << ", " << threads << " threads";
          // Twice in a row: the scratch carries nothing over.
          const Forces again = forcesOf(parallel, cur);
          EXPECT_EQ(again.x, b.x);
        }
      }
    }
  }
  MembraneModel model(ref, MembraneParameters{});
  EXPECT_THROW(model.setThreads(0), std::invalid_argument);
}

// ---- health and bad input --------------------------------------------------------------------

TEST(MembraneModelHealth, ReportsNaNFoldedTrianglesAndDrift) {
  const TriangleMesh ref = makeIcosphere(4, 1.0);
  MembraneModel model(ref, MembraneParameters{});
  TriangleMesh cur = ref;
  scaleMesh(cur, 1.1);
  MembraneHealth h = model.check(cur.x.data(), cur.y.data(), cur.z.data());
  EXPECT_NEAR(h.volume_drift, 1.1 * 1.1 * 1.1 - 1.0, 1e-9);
  EXPECT_NEAR(h.area_drift, 1.1 * 1.1 - 1.0, 1e-9);
  EXPECT_EQ(h.inverted_triangles, 0);
  EXPECT_FALSE(h.ok(0.1));
  // Drag one node tangentially past a neighbour: the triangles around it fold over.
  cur = ref;
  const auto& t0 = ref.triangles[0];
  const int moved = t0[0], nb = t0[1];
  cur.x[moved] = 2.0 * ref.x[nb] - ref.x[moved];
  cur.y[moved] = 2.0 * ref.y[nb] - ref.y[moved];
  cur.z[moved] = 2.0 * ref.z[nb] - ref.z[moved];
  h = model.check(cur.x.data(), cur.y.data(), cur.z.data());
  EXPECT_GE(h.inverted_triangles, 1);
  cur.x[3] = std::nan("");
  h = model.check(cur.x.data(), cur.y.data(), cur.z.data());
  EXPECT_FALSE(h.finite);
}

TEST(MembraneModelSetUp, RejectsBadParametersAndBrokenMeshes) {
  const TriangleMesh sphere = makeIcosphere(2, 1.0);
  MembraneParameters p;
  p.shear_modulus = 0.0;
  EXPECT_THROW(MembraneModel(sphere, p), std::invalid_argument);
  p = MembraneParameters{};
  p.bending_modulus = -1.0;
  EXPECT_THROW(MembraneModel(sphere, p), std::invalid_argument);
  TriangleMesh flipped = sphere;
  std::swap(flipped.triangles[5][1], flipped.triangles[5][2]);
  EXPECT_THROW(MembraneModel(flipped, MembraneParameters{}), std::invalid_argument);
  TriangleMesh bad = sphere;
  bad.triangles[0][0] = 100000;
  EXPECT_THROW(MembraneModel(bad, MembraneParameters{}), std::invalid_argument);
  Sheet s = makeSheet(2);
  placeSheet(s, 1.0, 1.0);
  p = MembraneParameters{};
  p.volume_modulus = 1.0;
  EXPECT_THROW(MembraneModel(s.mesh, p), std::invalid_argument);  // open mesh has no volume
}

}  // namespace
}  // namespace parachute::membrane
