// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/simapp/CaseRunner.hpp>
#include <parachute/simapp/CaseConfig.hpp>
#include <parachute/simapp/RotatedViews.hpp>
#include <parachute/simapp/RunOutput.hpp>
#include <parachute/simapp/SurfaceBuilder.hpp>

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

namespace parachute::simapp {
namespace {

namespace fs = std::filesystem;

// A fake finished sweep: 5 Ca x 3 sizes, Ta rising with Ca and eps, U_cell/U falling with eps.
struct FakeSweep {
  fs::path dir;
  std::vector<double> ca = {0.2, 0.35, 0.6, 1.0, 1.6};
  std::vector<double> size = {0.9, 1.05, 1.2};
  double ta(double c, double e) const { return 0.35 * c / (c + 0.4) * e; }
  double ratio(double e) const { return 1.5 - 0.2 * e; }

  explicit FakeSweep(const std::string& name) {
    dir = fs::temp_directory_path() / ("parachute_simapp_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    nlohmann::json cases = nlohmann::json::array();
    int index = 0;
    for (std::size_t i = 0; i < size.size(); ++i) {
      for (std::size_t j = 0; j < ca.size(); ++j) {
        char folder[32];
        std::snprintf(folder, sizeof folder, "case-%04d", index);
        cases.push_back({{"index", index}, {"folder", folder}, {"size_index", i}, {"ca_index", j},
                         {"capillary_number", ca[j]}, {"size_confinement", size[i]}});
        fs::create_directories(dir / folder);
        writeJsonAtomically(dir / folder / "summary.json",
                            {{"status", "steady"}, {"steady", true}, {"capillary_number", ca[j]},
                             {"size_confinement", size[i]}, {"confinement", size[i] * 0.95},
                             {"taylor_deformation", ta(ca[j], size[i])}, {"velocity_ratio", ratio(size[i])},
                             {"cell_capillary_number", ca[j] * ratio(size[i])}, {"residual", 4e-4},
                             {"steps", 1000}, {"parameters", {{"resolution", 16}, {"mesh_nodes", 642}}},
                             {"silhouette_xy_over_h", {0.5, 0.0, 0.0, 0.5, -0.5, 0.0}},
                             {"steady_observables", kDuctSteadyObservables}});
        ++index;
      }
    }
    writeJsonAtomically(dir / "sweep.json", {{"name", "fake"}, {"description", "test"}, {"capillary_axis", ca},
                                            {"size_axis", size}, {"cases", cases}});
  }
  ~FakeSweep() { fs::remove_all(dir); }
};

TEST(SurfaceBuilder, BuildsTheSurfaceFromAFinishedSweep) {
  FakeSweep f("surface_ok");
  SurfaceBuildReport r;
  const auto s = buildSurface(f.dir, false, &r);
  EXPECT_TRUE(r.complete());
  EXPECT_EQ(r.total, 15);
  ASSERT_EQ(s.capillaryAxis().size(), 5u);
  ASSERT_EQ(s.sizeAxis().size(), 3u);
  const auto& n = s.node(1, 2);
  EXPECT_NEAR(n.taylor_deformation, f.ta(0.6, 1.05), 1e-12);
  EXPECT_NEAR(n.cell_capillary_number, 0.6 * f.ratio(1.05), 1e-12);
  EXPECT_NEAR(n.steady_residual, 4e-4, 1e-15);
  EXPECT_EQ(n.silhouette_xy_over_h.size(), 6u);
  const auto& p = s.provenance();
  EXPECT_EQ(p.name, "fake");
  EXPECT_FALSE(p.git_commit.empty());
  const auto params = nlohmann::json::parse(p.parameters_json);
  EXPECT_EQ(params["resolution"].get<int>(), 16);
  EXPECT_TRUE(params["complete"].get<bool>());
  EXPECT_EQ(params["nodes"].size(), 15u);
  // Saved and loaded back.
  const fs::path file = f.dir / "surface.h5";
  s.save(file);
  const auto back = surface::CalibrationSurface::load(file);
  EXPECT_NEAR(back.node(2, 4).taylor_deformation, f.ta(1.6, 1.2), 1e-12);
}

TEST(SurfaceBuilder, AveragesTheTwoViewsWhereTheSummaryHasBoth) {
  FakeSweep f("surface_views");
  auto s = readJson(f.dir / "case-0007" / "summary.json");  // size 1.05, Ca 0.6
  s["taylor_deformation_xz"] = f.ta(0.6, 1.05) + 0.04;
  s["confinement_xz"] = 1.05 * 0.95 - 0.02;
  writeJsonAtomically(f.dir / "case-0007" / "summary.json", s);
  const auto surf = buildSurface(f.dir, false);
  const auto& n = surf.node(1, 2);
  EXPECT_NEAR(n.taylor_deformation, f.ta(0.6, 1.05) + 0.02, 1e-12);
  EXPECT_NEAR(n.confinement, 1.05 * 0.95 - 0.01, 1e-12);
  // Each view is kept in the provenance; a node with one view is left as it was.
  const auto nodes = nlohmann::json::parse(surf.provenance().parameters_json)["nodes"];
  const auto& rec = nodes[7];
  EXPECT_NEAR(rec["taylor_deformation_xy"].get<double>(), f.ta(0.6, 1.05), 1e-12);
  EXPECT_NEAR(rec["taylor_deformation_xz"].get<double>(), f.ta(0.6, 1.05) + 0.04, 1e-12);
  EXPECT_NEAR(surf.node(1, 1).taylor_deformation, f.ta(f.ca[1], 1.05), 1e-12);
  // Half the views' difference is the node's orientation spread; Ta rises and eps falls from
  // the x-y to the x-z view here, so they are anti-correlated. One view: no spread.
  EXPECT_NEAR(n.taylor_orientation_sd, 0.02, 1e-12);
  EXPECT_NEAR(n.confinement_orientation_sd, 0.01, 1e-12);
  EXPECT_EQ(n.orientation_correlation, -1.0);
  EXPECT_NEAR(rec["taylor_orientation_sd"].get<double>(), 0.02, 1e-12);
  EXPECT_EQ(surf.node(1, 1).taylor_orientation_sd, 0.0);
  EXPECT_EQ(surf.node(1, 1).orientation_correlation, 0.0);
}

TEST(SurfaceBuilder, RecordsHowManyPiecesAndRestartsEachNodeTook) {
  // The re-simulation test may only pick a node that one run from rest reproduces.
  FakeSweep f("surface_pieces");
  auto s = readJson(f.dir / "case-0003" / "summary.json");
  s["earlier_runs"] = nlohmann::json::array({{{"steps", 500}}, {{"steps", 400}}});
  s["resumed"] = nlohmann::json::array({{{"transits", 2.0}}});
  writeJsonAtomically(f.dir / "case-0003" / "summary.json", s);
  const auto nodes = nlohmann::json::parse(buildSurface(f.dir, false).provenance().parameters_json)["nodes"];
  EXPECT_EQ(nodes[3]["pieces"].get<int>(), 3);
  EXPECT_EQ(nodes[3]["restarts"].get<int>(), 1);
  EXPECT_EQ(nodes[4]["pieces"].get<int>(), 1);
  EXPECT_EQ(nodes[4]["restarts"].get<int>(), 0);
}

TEST(SurfaceBuilder, ViewsOfAShippedCaseTurnedByZeroAndNinetyDegreesAreTheRunsOwnTwoViews) {
  // A finished case of the committed sweep: its final shape, measured again turned about the
  // channel axis, reproduces the x-y and x-z views its summary recorded during the run.
  const fs::path case_dir = fs::path(PARACHUTE_SWEEPS_DIR) / "default/case-0028";
  if (!fs::exists(case_dir / "final_shape.json")) GTEST_SKIP() << "no " << case_dir;
  const auto summary = readJson(case_dir / "summary.json");
  const RotatedViews v = rotatedViewsOfCase(case_dir, 4);
  ASSERT_EQ(v.angles_deg.size(), 4u);
  EXPECT_EQ(v.angles_deg[2], 90.0);
  EXPECT_NEAR(v.taylor_deformation[0], summary["taylor_deformation"].get<double>(), 2e-4);
  EXPECT_NEAR(v.confinement[0], summary["confinement"].get<double>(), 2e-4);
  EXPECT_NEAR(v.taylor_deformation[2], summary["taylor_deformation_xz"].get<double>(), 2e-4);
  EXPECT_NEAR(v.confinement[2], summary["confinement_xz"].get<double>(), 2e-4);
  // Turned by 45 degrees the shape is not a state of the square duct: its cross-section follows
  // the walls, and the diagonal view is wider than either wall-aligned one.
  EXPECT_GT(v.confinement[1], std::max(v.confinement[0], v.confinement[2]) + 0.01);
}

TEST(SurfaceBuilder, RotatedViewsOfACaseFolderWithoutAShapeNameTheFile) {
  FakeSweep f("surface_views_missing");
  try {
    (void)rotatedViewsOfCase(f.dir / "case-0001", 4);
    FAIL() << "no error";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("case-0001"), std::string::npos) << e.what();
  }
}

TEST(SurfaceBuilder, RefusesAnIncompleteSweepNamingTheMissingCase) {
  FakeSweep f("surface_missing");
  fs::remove(f.dir / "case-0007" / "summary.json");
  try {
    buildSurface(f.dir, false);
    FAIL();
  } catch (const SurfaceBuildError& e) {
    EXPECT_NE(std::string(e.what()).find("case-0007"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--allow-incomplete"), std::string::npos) << e.what();
  }
}

TEST(SurfaceBuilder, RefusesAnUnsteadyCase) {
  FakeSweep f("surface_unsteady");
  auto s = readJson(f.dir / "case-0003" / "summary.json");
  s["steady"] = false;
  s["status"] = "unsteady";
  writeJsonAtomically(f.dir / "case-0003" / "summary.json", s);
  EXPECT_THROW(buildSurface(f.dir, false), SurfaceBuildError);
}

TEST(SurfaceBuilder, RefusesACaseCalledSteadyOnlyByTheOlderCriterionNamingIt) {
  // Before 2026-12-17 a run was steady when the x-y Ta and U_cell held; eps and the x-z view
  // could still drift. Such a summary has no "steady_observables".
  FakeSweep f("surface_old_criterion");
  auto s = readJson(f.dir / "case-0004" / "summary.json");
  s.erase("steady_observables");
  writeJsonAtomically(f.dir / "case-0004" / "summary.json", s);
  try {
    buildSurface(f.dir, false);
    FAIL();
  } catch (const SurfaceBuildError& e) {
    EXPECT_NE(std::string(e.what()).find("case-0004 (steady on x-y Ta and U_cell only"), std::string::npos) << e.what();
  }
  SurfaceBuildReport r;
  EXPECT_FALSE(buildSurface(f.dir, true, &r).node(0, 4).steady);  // case 4 = size 0, Ca 4
  EXPECT_EQ(r.unsteady, 1);
}

TEST(SurfaceBuilder, IncompletePreviewIsLabelledAsSuch) {
  FakeSweep f("surface_preview");
  fs::remove(f.dir / "case-0007" / "summary.json");
  SurfaceBuildReport r;
  const auto s = buildSurface(f.dir, true, &r);
  EXPECT_EQ(r.missing, 1);
  EXPECT_NE(s.provenance().name.find("INCOMPLETE"), std::string::npos);
  EXPECT_NE(s.provenance().description.find("INCOMPLETE"), std::string::npos);
  EXPECT_FALSE(s.node(1, 2).steady);
  EXPECT_FALSE(nlohmann::json::parse(s.provenance().parameters_json)["complete"].get<bool>());
}

// A case still unsteady after `pieces` pieces (earlier_runs holds the pieces before the last).
void makeUnsteadyAfterPieces(const fs::path& summary_file, int pieces, double residual) {
  auto s = readJson(summary_file);
  s["steady"] = false;
  s["status"] = "unsteady";
  s["residual"] = residual;
  s["earlier_runs"] = nlohmann::json::array();
  for (int k = 1; k < pieces; ++k) s["earlier_runs"].push_back({{"piece", k}, {"status", "unsteady"}});
  writeJsonAtomically(summary_file, s);
}

TEST(SurfaceBuilder, LeavesOutACaseUnsteadyAfterItsWholePieceBudgetAndSaysSo) {
  FakeSweep f("surface_exhausted");
  makeUnsteadyAfterPieces(f.dir / "case-0006" / "summary.json", 4, 2.1e-3);  // size 1, Ca 1
  EXPECT_THROW(buildSurface(f.dir, false), SurfaceBuildError);                // off by default
  SurfaceBuildReport r;
  const auto s = buildSurface(f.dir, SurfaceBuildOptions{false, 4}, &r);
  EXPECT_TRUE(r.complete());
  EXPECT_EQ(r.excluded, 1);
  EXPECT_EQ(r.steady(), 14);
  EXPECT_FALSE(s.node(1, 1).steady);
  EXPECT_TRUE(s.node(1, 2).steady);
  EXPECT_EQ(s.provenance().name, "fake");  // not a preview
  EXPECT_NE(s.provenance().description.find("1 of 15 nodes left out"), std::string::npos) << s.provenance().description;
  EXPECT_NE(s.provenance().description.find("case-0006 (residual 2.1e-03 after 4 pieces)"), std::string::npos)
      << s.provenance().description;
  const auto params = nlohmann::json::parse(s.provenance().parameters_json);
  EXPECT_TRUE(params["complete"].get<bool>());
  ASSERT_EQ(params["excluded_unsteady"].size(), 1u);
  EXPECT_EQ(params["exclude_unsteady_after_pieces"].get<int>(), 4);
  EXPECT_EQ(params["nodes"][6]["excluded"].get<std::string>(), "unsteady after 4 pieces");
  EXPECT_EQ(params["nodes"][6]["pieces"].get<int>(), 4);
  // The table is built from the other nodes: a steady node of the excluded one's column looks up.
  const auto at = s.cellCapillaryNumber(f.ta(0.6, 1.05), 1.05 * 0.95);
  ASSERT_EQ(at.status, surface::LookupStatus::ok);
  EXPECT_NEAR(at.cell_capillary_number, 0.6 * f.ratio(1.05), 0.02 * 0.6 * f.ratio(1.05));
}

TEST(SurfaceBuilder, AnUnsteadyCaseWithPiecesLeftOrADivergedOneStillRefuses) {
  FakeSweep f("surface_not_exhausted");
  makeUnsteadyAfterPieces(f.dir / "case-0006" / "summary.json", 2, 2.1e-3);
  try {
    buildSurface(f.dir, SurfaceBuildOptions{false, 4});
    FAIL() << "a case with two pieces left was left out";
  } catch (const SurfaceBuildError& e) {
    EXPECT_NE(std::string(e.what()).find("case-0006 (residual 2.1e-03)"), std::string::npos) << e.what();
  }
  makeUnsteadyAfterPieces(f.dir / "case-0006" / "summary.json", 4, 2.1e-3);
  auto d = readJson(f.dir / "case-0009" / "summary.json");
  d["steady"] = false;
  d["status"] = "diverged";
  d["earlier_runs"] = nlohmann::json::array({{{"piece", 1}}, {{"piece", 2}}, {{"piece", 3}}});
  writeJsonAtomically(f.dir / "case-0009" / "summary.json", d);
  try {
    buildSurface(f.dir, SurfaceBuildOptions{false, 4});
    FAIL() << "a diverged case was left out";
  } catch (const SurfaceBuildError& e) {
    EXPECT_NE(std::string(e.what()).find("case-0009 (diverged)"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("case-0006"), std::string::npos) << e.what();
  }
  EXPECT_THROW(buildSurface(f.dir, SurfaceBuildOptions{false, -1}), SurfaceBuildError);
}

TEST(SurfaceBuilder, LeavesOutADivergedCaseOnlyOnceTheSweepCanDoNoMoreForIt) {
  FakeSweep f("surface_diverged");
  writeJsonAtomically(f.dir / "case-0008" / "summary.json",
                      {{"status", "diverged"}, {"steady", false}, {"error", "diverged at step 7: test"}});
  writeJsonAtomically(f.dir / "case-0008" / kProgressShapeFile, {{"transits", 28.4}});
  // It left a progress shape and was not retried: sweep --retry-diverged can still take it on.
  try {
    buildSurface(f.dir, SurfaceBuildOptions{false, 0, true});
    FAIL() << "a diverged case that can be retried was left out";
  } catch (const SurfaceBuildError& e) {
    EXPECT_NE(std::string(e.what()).find("case-0008 (diverged; sweep --retry-diverged can take it on again)"),
              std::string::npos)
        << e.what();
  }
  // Retried and diverged again: left out and named, with its error.
  writeJsonAtomically(f.dir / "case-0008" / "diverged-1.json", {{"status", "diverged"}});
  EXPECT_THROW(buildSurface(f.dir, false), SurfaceBuildError);  // off by default
  SurfaceBuildReport r;
  const auto s = buildSurface(f.dir, SurfaceBuildOptions{false, 0, true}, &r);
  EXPECT_TRUE(r.complete());
  EXPECT_EQ(r.excluded, 1);
  EXPECT_EQ(r.steady(), 14);
  EXPECT_FALSE(s.node(1, 3).steady);
  EXPECT_EQ(s.provenance().name, "fake");
  EXPECT_NE(s.provenance().description.find(
                "1 of 15 nodes left out, diverged: case-0008 (diverged again after its retry: diverged at step 7: test)"),
            std::string::npos)
      << s.provenance().description;
  const auto params = nlohmann::json::parse(s.provenance().parameters_json);
  ASSERT_EQ(params["excluded_diverged"].size(), 1u);
  EXPECT_EQ(params["nodes"][8]["excluded"].get<std::string>(), "diverged twice");
  // No progress shape to retry from: left out too.
  fs::remove(f.dir / "case-0008" / "diverged-1.json");
  fs::remove(f.dir / "case-0008" / kProgressShapeFile);
  const auto params2 =
      nlohmann::json::parse(buildSurface(f.dir, SurfaceBuildOptions{false, 0, true}).provenance().parameters_json);
  EXPECT_EQ(params2["nodes"][8]["excluded"].get<std::string>(), "diverged, no progress shape to retry from");
}

TEST(SurfaceBuilder, FolderWithoutSweepJsonIsAnError) {
  const fs::path d = fs::temp_directory_path() / ("parachute_simapp_nosweep_" + std::to_string(::getpid()));
  fs::create_directories(d);
  EXPECT_THROW(buildSurface(d, true), SurfaceBuildError);
  fs::remove_all(d);
}

}  // namespace
}  // namespace parachute::simapp
