// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <unistd.h>

#include "parachute/surface/AnalyticSurface.hpp"
#include "parachute/surface/CalibrationSurface.hpp"

using namespace parachute::surface;

namespace {

std::filesystem::path tempFile(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("parachute_surface_" + std::to_string(::getpid()) + "_" + name);
}

// Exact inverse of the analytic model: given (Ta, eps) solve for (Ca, s) by Newton.
double exactCellCapillary(const AnalyticSurfaceModel& m, double ta, double eps) {
  double ca = 0.3, s = eps;
  for (int it = 0; it < 100; ++it) {
    const double f1 = m.taylor(ca, s) - ta, f2 = m.confinement(ca, s) - eps;
    const double h = 1e-7;
    const double a = (m.taylor(ca + h, s) - m.taylor(ca - h, s)) / (2 * h);
    const double b = (m.taylor(ca, s + h) - m.taylor(ca, s - h)) / (2 * h);
    const double c = (m.confinement(ca + h, s) - m.confinement(ca - h, s)) / (2 * h);
    const double d = (m.confinement(ca, s + h) - m.confinement(ca, s - h)) / (2 * h);
    const double det = a * d - b * c;
    ca -= (d * f1 - b * f2) / det;
    s -= (-c * f1 + a * f2) / det;
  }
  return ca * m.velocityRatio(ca, s);
}

}  // namespace

TEST(CalibrationSurface, LookUpRecoversTheAnalyticFunction) {
  const AnalyticSurfaceModel model;
  const auto surface = makeAnalyticSurface(model);
  for (double ta : {0.15, 0.25, 0.32, 0.4}) {
    for (double eps : {0.9, 1.04, 1.2}) {
      const auto q = surface.cellCapillaryNumber(ta, eps);
      ASSERT_EQ(q.status, LookupStatus::ok) << ta << " " << eps;
      const double exact = exactCellCapillary(model, ta, eps);
      EXPECT_NEAR(q.cell_capillary_number, exact, 0.01 * exact) << "Ta " << ta << " eps " << eps;
      EXPECT_GT(q.dca_dta, 0.0);
    }
  }
}

TEST(CalibrationSurface, AnswersOutsideDomainInsteadOfExtrapolating) {
  const auto surface = makeAnalyticSurface();
  EXPECT_EQ(surface.cellCapillaryNumber(0.32, 3.0).status, LookupStatus::outside_domain);
  EXPECT_EQ(surface.cellCapillaryNumber(0.99, 1.0).status, LookupStatus::outside_domain);
  EXPECT_EQ(surface.cellCapillaryNumber(-0.1, 1.0).status, LookupStatus::outside_domain);
  EXPECT_EQ(surface.cellCapillaryNumber(NAN, 1.0).status, LookupStatus::invalid_input);
  EXPECT_TRUE(std::isnan(surface.cellCapillaryNumber(0.99, 1.0).cell_capillary_number));
}

TEST(CalibrationSurface, ForwardIsTheInverseOfTheLookUp) {
  const auto surface = makeAnalyticSurface();
  for (double cac : {0.2, 0.385, 0.8}) {
    const auto f = surface.forward(cac, 1.04);
    ASSERT_TRUE(f.ok) << cac;
    const auto q = surface.cellCapillaryNumber(f.taylor_deformation, 1.04);
    ASSERT_EQ(q.status, LookupStatus::ok);
    EXPECT_NEAR(q.cell_capillary_number, cac, 1e-6 * cac);
    EXPECT_GT(f.velocity_ratio, 1.0);
  }
  EXPECT_FALSE(surface.forward(50.0, 1.04).ok);
}

TEST(CalibrationSurface, SavedFileLoadsWithTheSameChecksumAndAnswers) {
  const auto surface = makeAnalyticSurface();
  const auto file = tempFile("roundtrip.h5");
  surface.save(file);
  const auto loaded = CalibrationSurface::load(file);
  EXPECT_EQ(loaded.checksum(), surface.checksum());
  EXPECT_EQ(loaded.provenance().name, "analytic-demo");
  const auto a = surface.cellCapillaryNumber(0.3, 1.0), b = loaded.cellCapillaryNumber(0.3, 1.0);
  EXPECT_DOUBLE_EQ(a.cell_capillary_number, b.cell_capillary_number);
  std::filesystem::remove(file);
}

TEST(CalibrationSurface, CarriesTheNodesOrientationSpreadToEveryLookUpAndThroughItsFile) {
  const auto base = makeAnalyticSurface();
  EXPECT_EQ(base.cellCapillaryNumber(0.3, 1.0).taylor_orientation_sd, 0.0);  // no spread: none
  auto nodes = base.nodes();
  const std::size_t n_ca = base.capillaryAxis().size();
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    // Constant in Ca, linear in the size index: the table must carry both exactly at the nodes.
    nodes[k].taylor_orientation_sd = 0.01 + 0.002 * static_cast<double>(k / n_ca);
    nodes[k].confinement_orientation_sd = 0.02;
    nodes[k].orientation_correlation = -0.5;
  }
  const auto spread = CalibrationSurface::fromNodes(base.capillaryAxis(), base.sizeAxis(), nodes, base.provenance());
  EXPECT_NE(spread.checksum(), base.checksum());
  for (double ta : {0.15, 0.25, 0.32}) {
    for (double eps : {0.9, 1.04, 1.2}) {
      const auto q = spread.cellCapillaryNumber(ta, eps);
      ASSERT_EQ(q.status, LookupStatus::ok) << ta << " " << eps;
      EXPECT_DOUBLE_EQ(q.cell_capillary_number, base.cellCapillaryNumber(ta, eps).cell_capillary_number);
      EXPECT_NEAR(q.confinement_orientation_sd, 0.02, 1e-12);
      EXPECT_NEAR(q.orientation_correlation, -0.5, 1e-12);
      EXPECT_GE(q.taylor_orientation_sd, 0.01 - 1e-12);
      EXPECT_LE(q.taylor_orientation_sd, 0.01 + 0.002 * static_cast<double>(base.sizeAxis().size() - 1) + 1e-12);
    }
  }
  // At a node's own (Ta, eps) the lookup gives that node's spread (to the table's resolution).
  const std::size_t mid = nodes.size() / 2;
  const auto at = spread.cellCapillaryNumber(nodes[mid].taylor_deformation, nodes[mid].confinement);
  ASSERT_EQ(at.status, LookupStatus::ok);
  EXPECT_NEAR(at.taylor_orientation_sd, nodes[mid].taylor_orientation_sd, 1e-4);

  const auto file = tempFile("spread.h5");
  spread.save(file);
  const auto loaded = CalibrationSurface::load(file);
  EXPECT_EQ(loaded.checksum(), spread.checksum());
  EXPECT_DOUBLE_EQ(loaded.node(1, 2).taylor_orientation_sd, nodes[n_ca + 2].taylor_orientation_sd);
  EXPECT_DOUBLE_EQ(loaded.cellCapillaryNumber(0.3, 1.0).taylor_orientation_sd,
                   spread.cellCapillaryNumber(0.3, 1.0).taylor_orientation_sd);
  // One of the three datasets alone is a broken file.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  H5Ldelete(f, "/nodes/orientation_correlation", H5P_DEFAULT);
  H5Fclose(f);
  try {
    (void)CalibrationSurface::load(file);
    ADD_FAILURE() << "loaded a file with two of the three orientation datasets";
  } catch (const SurfaceError& e) {
    EXPECT_NE(std::string(e.what()).find("present together"), std::string::npos) << e.what();
  }
  std::filesystem::remove(file);

  nodes[3].taylor_orientation_sd = -0.01;
  EXPECT_THROW((void)CalibrationSurface::fromNodes(base.capillaryAxis(), base.sizeAxis(), nodes, {}), SurfaceError);
}

TEST(CalibrationSurface, CutsAColumnWhereTaStopsRisingAndSaysSo) {
  AnalyticSurfaceModel model;
  auto base = makeAnalyticSurface(model);
  auto nodes = base.nodes();
  // Make Ta fall at the last Ca of the first size column.
  const std::size_t n_ca = base.capillaryAxis().size();
  nodes[n_ca - 1].taylor_deformation = nodes[n_ca - 3].taylor_deformation;
  const auto cut = CalibrationSurface::fromNodes(base.capillaryAxis(), base.sizeAxis(), nodes, {});
  ASSERT_EQ(cut.warnings().size(), 1u);
  EXPECT_NE(cut.warnings()[0].find("does not rise"), std::string::npos);
}

// A grid like the simulator's (8 log-spaced Ca x 4 sizes) where Ta depends on the size far more
// strongly than on Ca, as in the simulated parachutes (+41 % from size 0.9 to 0.98 at Ca 0.66):
// adjacent columns then share only part of their Ta range.
struct SteepModel {
  double taylor(double ca, double s) const { return 0.5 * std::pow(s, 4.0) * ca / (ca + 0.35); }
  double confinement(double ca, double s) const { return 0.8 * s * (1.0 + 0.1 * taylor(ca, s)); }
  double velocityRatio(double ca, double s) const { return 1.55 - 0.25 * (s - 0.9) + 0.02 * ca; }
};

CalibrationSurface steepSurface(const SteepModel& m) {
  std::vector<double> ca, size = {0.9, 0.98, 1.06, 1.14};
  for (int i = 0; i < 8; ++i) ca.push_back(0.2 * std::pow(8.0, i / 7.0));
  SteadyStateFunctions f;
  f.taylor = [&m](double c, double s) { return m.taylor(c, s); };
  f.confinement = [&m](double c, double s) { return m.confinement(c, s); };
  f.velocity_ratio = [&m](double c, double s) { return m.velocityRatio(c, s); };
  return surfaceFromFunctions(ca, size, f, {});
}

TEST(CalibrationSurface, CoversTheParameterRangeBetweenColumnsWhereTaDependsStronglyOnSize) {
  const SteepModel m;
  const auto surface = steepSurface(m);
  EXPECT_TRUE(surface.warnings().empty());
  // Parameter points between the columns, including low Ca, where the cell's Ta lies below
  // the next larger column's smallest Ta (Ta(0.25, 0.94) < Ta(0.2, 0.98)): the look-up answers
  // there, and recovers Ca_cell.
  ASSERT_LT(m.taylor(0.25, 0.94), m.taylor(0.2, 0.98));
  double worst = 0.0;
  for (double s : {0.92, 0.94, 0.96, 1.0, 1.02, 1.1}) {
    for (double ca : {0.22, 0.25, 0.3, 0.5, 0.9, 1.3, 1.5}) {
      const auto q = surface.cellCapillaryNumber(m.taylor(ca, s), m.confinement(ca, s));
      ASSERT_EQ(q.status, LookupStatus::ok) << "Ca " << ca << " size " << s;
      const double exact = ca * m.velocityRatio(ca, s);
      worst = std::max(worst, std::fabs(q.cell_capillary_number / exact - 1.0));
      EXPECT_NEAR(q.cell_capillary_number, exact, 0.03 * exact) << "Ca " << ca << " size " << s;
      EXPECT_NEAR(q.velocity_ratio, m.velocityRatio(ca, s), 2e-3) << "Ca " << ca << " size " << s;
    }
  }
  std::printf("steep surface: worst relative Ca_cell error between the nodes %.4f\n", worst);
  // Beyond the simulated Ca range at a size: outside, never extrapolated.
  EXPECT_EQ(surface.cellCapillaryNumber(m.taylor(0.15, 0.94), m.confinement(0.15, 0.94)).status,
            LookupStatus::outside_domain);
  EXPECT_EQ(surface.cellCapillaryNumber(m.taylor(1.9, 1.0), m.confinement(1.9, 1.0)).status,
            LookupStatus::outside_domain);
}

TEST(CalibrationSurface, LeavesOutAFoldWhereTwoParameterPointsLookAlike) {
  // The measured eps of the third size falls back below the second's at high Ca: between them
  // the map (Ca, size) -> (Ta, eps) folds over, and there (Ta, eps) does not tell Ca apart.
  const SteepModel m;
  const auto base = steepSurface(m);
  auto nodes = base.nodes();
  for (std::size_t i = 4; i < 8; ++i) nodes[2 * 8 + i].confinement = nodes[1 * 8 + i].confinement - 0.01;
  const auto folded = CalibrationSurface::fromNodes(base.capillaryAxis(), base.sizeAxis(), nodes, {});
  bool said = false;
  for (const auto& w : folded.warnings()) said = said || w.find("fold") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST(CalibrationSurface, KeepsTheLongestRisingRunOfAColumnAndSaysWhichNodesItLeftOut) {
  // A branch of other shapes at low Ca: in the steep model's first size column, the two lowest
  // Ca have a larger Ta than the third (as a disc seen edge-on would). The column keeps Ca 3..8.
  const SteepModel m;
  const auto base = steepSurface(m);
  auto nodes = base.nodes();
  nodes[0].taylor_deformation = 0.40;
  nodes[1].taylor_deformation = 0.35;
  const auto s = CalibrationSurface::fromNodes(base.capillaryAxis(), base.sizeAxis(), nodes, {});
  ASSERT_EQ(s.warnings().size(), 1u);
  EXPECT_NE(s.warnings()[0].find("does not rise"), std::string::npos) << s.warnings()[0];
  EXPECT_NE(s.warnings()[0].find("left out Ca = 0.2"), std::string::npos) << s.warnings()[0];
  // The parachute branch between the first two sizes still answers, as before.
  const double ca = 0.9, size = 0.94;
  const auto q = s.cellCapillaryNumber(m.taylor(ca, size), m.confinement(ca, size));
  ASSERT_EQ(q.status, LookupStatus::ok);
  EXPECT_NEAR(q.cell_capillary_number, ca * m.velocityRatio(ca, size), 0.03 * ca * m.velocityRatio(ca, size));
  // Below the kept run's lowest Ca (0.33) that column does not reach, so neither does the domain.
  EXPECT_EQ(s.cellCapillaryNumber(m.taylor(0.22, 0.91), m.confinement(0.22, 0.91)).status,
            LookupStatus::outside_domain);
}

TEST(CalibrationSurface, RejectsAxesThatDoNotIncrease) {
  EXPECT_THROW(CalibrationSurface::fromNodes({0.5, 0.2}, {1.0, 1.1}, std::vector<SurfaceNode>(4), {}),
               SurfaceError);
  EXPECT_THROW(CalibrationSurface::fromNodes({0.2, 0.5}, {1.0, 1.1}, std::vector<SurfaceNode>(3), {}),
               SurfaceError);
}

class SurfaceFileErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = tempFile("bad.h5");
    makeAnalyticSurface().save(file_);
  }
  void TearDown() override { std::filesystem::remove(file_); }
  std::string loadError() {
    try {
      (void)CalibrationSurface::load(file_);
    } catch (const SurfaceError& e) {
      return e.what();
    }
    return "";
  }
  void edit(const std::function<void(hid_t)>& fn) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t f = H5Fopen(file_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    fn(f);
    H5Fclose(f);
  }
  std::filesystem::path file_;
};

TEST_F(SurfaceFileErrors, MissingDatasetIsNamed) {
  edit([](hid_t f) { H5Ldelete(f, "/nodes/taylor_deformation", H5P_DEFAULT); });
  const auto msg = loadError();
  EXPECT_NE(msg.find("/nodes/taylor_deformation"), std::string::npos) << msg;
  EXPECT_NE(msg.find(file_.string()), std::string::npos) << msg;
}

TEST_F(SurfaceFileErrors, NaNAtASteadyNodeIsNamed) {
  edit([](hid_t f) {
    const hid_t ds = H5Dopen2(f, "/nodes/velocity_ratio", H5P_DEFAULT);
    const hid_t space = H5Dget_space(ds);
    hsize_t dims[2];
    H5Sget_simple_extent_dims(space, dims, nullptr);
    std::vector<double> v(dims[0] * dims[1]);
    H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    v[5] = NAN;
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(space);
    H5Dclose(ds);
  });
  EXPECT_NE(loadError().find("NaN"), std::string::npos);
}

TEST_F(SurfaceFileErrors, WrongAxisShapeIsNamed) {
  edit([](hid_t f) {
    H5Ldelete(f, "/axes/capillary_number", H5P_DEFAULT);
    const hsize_t n = 3;
    const double v[3] = {0.1, 0.2, 0.3};
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t ds = H5Dcreate2(f, "/axes/capillary_number", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT,
                                H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(ds);
    H5Sclose(space);
  });
  EXPECT_NE(loadError().find("wrong shape"), std::string::npos);
}

TEST_F(SurfaceFileErrors, TruncatedOrMissingFileIsNamed) {
  const auto size = std::filesystem::file_size(file_);
  std::filesystem::resize_file(file_, size / 3);
  EXPECT_NE(loadError().find(file_.string()), std::string::npos);
  std::filesystem::remove(file_);
  EXPECT_NE(loadError().find("does not exist"), std::string::npos);
}
