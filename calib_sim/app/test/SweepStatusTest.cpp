// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/simapp/CaseConfig.hpp>
#include <parachute/simapp/CaseRunner.hpp>
#include <parachute/simapp/RunOutput.hpp>
#include <parachute/simapp/SweepStatus.hpp>

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace parachute::simapp {
namespace {

namespace fs = std::filesystem;

// A sweep folder of 2 sizes x 3 Ca with one case in each state (and one extension running).
struct SweepFolder {
  fs::path dir = fs::temp_directory_path() / ("parachute_sweep_status_" + std::to_string(::getpid()));
  SweepFolder() {
    fs::remove_all(dir);
    nlohmann::json cases = nlohmann::json::array();
    for (int i = 0; i < 6; ++i) {
      const std::string folder = "case-000" + std::to_string(i);
      cases.push_back({{"index", i}, {"folder", folder}, {"size_index", i / 3}, {"ca_index", i % 3},
                       {"capillary_number", 0.2 * (1 + i % 3)}, {"size_confinement", 0.9 + 0.1 * (i / 3)}});
      fs::create_directories(dir / folder);
    }
    writeJsonAtomically(dir / "sweep.json", {{"name", "tiny"}, {"cases", cases}});
    const nlohmann::json steady = {{"status", "steady"}, {"steady", true}, {"transits", 45.0},
                                   {"taylor_deformation", 0.20}, {"taylor_deformation_xz", 0.24},
                                   {"confinement", 0.80}, {"confinement_xz", 0.78}, {"velocity_ratio", 1.5},
                                   {"residual", 8e-4}, {"steady_observables", kDuctSteadyObservables}};
    writeJsonAtomically(dir / "case-0000" / "summary.json", steady);
    nlohmann::json unsteady = steady;
    unsteady["status"] = "unsteady";
    unsteady["steady"] = false;
    unsteady["transits"] = 60.0;
    unsteady["residual"] = 2e-3;
    unsteady["stop_reason"] = "max_wall_seconds";
    writeJsonAtomically(dir / "case-0001" / "summary.json", unsteady);
    writeJsonAtomically(dir / "case-0002" / "summary.json", {{"status", "diverged"}, {"steady", false}});
    writeJsonAtomically(dir / "case-0003" / kProgressShapeFile,
                        {{"transits", 12.5}, {"written_utc", "2026-12-18T03:00:00Z"}});  // an older file: no Ta
    // case-0004: an extension under way after a 60-transit first piece.
    writeJsonAtomically(dir / "case-0004" / "summary-1.json", unsteady);
    writeJsonAtomically(dir / "case-0004" / kProgressShapeFile,
                        {{"transits", 8.0}, {"taylor_deformation", 0.30}, {"confinement", 0.9},
                         {"velocity_ratio", 1.4}, {"residual", 1.5e-3}, {"written_utc", "2026-12-18T03:10:00Z"}});
    // case-0005: not started.
  }
  ~SweepFolder() { fs::remove_all(dir); }
};

TEST(SweepStatus, TellsEachCasesStateFromTheFolderAlone) {
  SweepFolder f;
  const SweepProgress p = readSweepProgress(f.dir);
  ASSERT_EQ(p.cases.size(), 6u);
  EXPECT_EQ(p.cases[0].state, CaseState::steady);
  EXPECT_NEAR(p.cases[0].taylor_deformation, 0.22, 1e-12);  // the surface's node: mean of the views
  EXPECT_NEAR(p.cases[0].confinement, 0.79, 1e-12);
  EXPECT_EQ(p.cases[0].pieces, 1);
  EXPECT_EQ(p.cases[1].state, CaseState::unsteady);
  EXPECT_DOUBLE_EQ(p.cases[1].transits, 60.0);
  EXPECT_EQ(p.cases[1].stop_reason, "max_wall_seconds");
  EXPECT_EQ(p.cases[0].stop_reason, "");
  EXPECT_EQ(p.cases[2].state, CaseState::diverged);
  EXPECT_TRUE(std::isnan(p.cases[2].taylor_deformation));
  EXPECT_EQ(p.cases[3].state, CaseState::in_progress);
  EXPECT_DOUBLE_EQ(p.cases[3].transits, 12.5);
  EXPECT_TRUE(std::isnan(p.cases[3].taylor_deformation));
  EXPECT_EQ(p.cases[3].written_utc, "2026-12-18T03:00:00Z");
  EXPECT_EQ(p.cases[4].state, CaseState::in_progress);
  EXPECT_EQ(p.cases[4].pieces, 1);
  EXPECT_DOUBLE_EQ(p.cases[4].transits, 68.0);  // the first piece's 60 and this one's 8
  EXPECT_NEAR(p.cases[4].taylor_deformation, 0.30, 1e-12);
  EXPECT_EQ(p.cases[5].state, CaseState::not_started);
  EXPECT_EQ(p.count(CaseState::in_progress), 2);
  const auto lines = describeSweepProgress(p);
  ASSERT_EQ(lines.size(), 8u);
  EXPECT_NE(lines.back().find("1 steady, 1 unsteady"), std::string::npos) << lines.back();
  EXPECT_NE(lines.back().find("2 in progress, 1 not started"), std::string::npos) << lines.back();
  EXPECT_NE(lines[1].find("0.2200"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find("wall time"), std::string::npos) << lines[2];
  EXPECT_EQ(lines[1].find("wall time"), std::string::npos) << lines[1];
}

TEST(SweepStatus, ShowsARunningConfirmationAndHowFarAFinishedOneMovedTheNodesTa) {
  SweepFolder f;
  // case-0000: confirmed, the views 0.20 / 0.24 -> 0.21 / 0.24 (node 0.22 -> 0.225, +2.27 %).
  auto confirmed = readJson(f.dir / "case-0000" / "summary.json");
  writeJsonAtomically(f.dir / "case-0000" / "summary-1.json", confirmed);
  confirmed["taylor_deformation"] = 0.21;
  confirmed["confirmation"] = {{"taylor_deformation", {{"before", 0.20}, {"after", 0.21}}},
                               {"taylor_deformation_xz", {{"before", 0.24}, {"after", 0.24}}},
                               {"confinement", {{"before", 0.80}, {"after", 0.80}}},
                               {"confinement_xz", {{"before", 0.78}, {"after", 0.78}}}};
  writeJsonAtomically(f.dir / "case-0000" / "summary.json", confirmed);
  // case-0005: a confirmation under way after a steady piece.
  writeJsonAtomically(f.dir / "case-0005" / "summary-1.json", readJson(f.dir / "case-0000" / "summary-1.json"));
  writeJsonAtomically(f.dir / "case-0005" / kProgressShapeFile, {{"transits", 4.0}, {"written_utc", "2026-12-18T21:00:00Z"}});
  const SweepProgress p = readSweepProgress(f.dir);
  EXPECT_NEAR(p.cases[0].confirmation_ta_change, 0.005 / 0.22, 1e-12);
  EXPECT_FALSE(p.cases[0].confirming);
  EXPECT_TRUE(p.cases[5].confirming);
  EXPECT_FALSE(p.cases[4].confirming);  // an extension of an unsteady piece
  EXPECT_TRUE(std::isnan(p.cases[1].confirmation_ta_change));
  const auto lines = describeSweepProgress(p);
  // x-y Ta moved by +5 %, beyond the 1 % tolerance: a named case is confirmed again.
  EXPECT_FALSE(p.cases[0].confirmation_agrees);
  EXPECT_NE(lines[1].find("Ta +2.27% moved"), std::string::npos) << lines[1];
  EXPECT_NE(lines[6].find("running"), std::string::npos) << lines[6];
  EXPECT_EQ(lines[5].find("running"), std::string::npos) << lines[5];
}

TEST(SweepStatus, AnExtensionBeforeItsFirstProgressShapeIsInProgressNotNotStarted) {
  SweepFolder f;
  // case-0005: piece 1 finished unsteady and moved aside; piece 2 has written nothing yet.
  writeJsonAtomically(f.dir / "case-0005" / "summary-1.json", readJson(f.dir / "case-0001" / "summary.json"));
  const SweepProgress p = readSweepProgress(f.dir);
  EXPECT_EQ(p.cases[5].state, CaseState::in_progress);
  EXPECT_EQ(p.cases[5].pieces, 1);
  EXPECT_DOUBLE_EQ(p.cases[5].transits, 60.0);
  EXPECT_FALSE(p.cases[5].confirming);
  EXPECT_EQ(p.count(CaseState::not_started), 0);
}

TEST(SweepStatus, ShowsHowCloseAFinishedShapeComesToItself) {
  SweepFolder f;
  auto steady = readJson(f.dir / "case-0000" / "summary.json");
  steady["self_gap"] = {{"lattice_units", 0.125}, {"um", 0.03}, {"capped", false}, {"nodes", {1, 2}}};
  writeJsonAtomically(f.dir / "case-0000" / "summary.json", steady);
  auto unsteady = readJson(f.dir / "case-0001" / "summary.json");
  unsteady["self_gap"] = {{"lattice_units", 4.0}, {"um", 1.0}, {"capped", true}, {"nodes", nullptr}};
  writeJsonAtomically(f.dir / "case-0001" / "summary.json", unsteady);
  const SweepProgress p = readSweepProgress(f.dir);
  EXPECT_DOUBLE_EQ(p.cases[0].self_gap_lu, 0.125);
  EXPECT_FALSE(p.cases[0].self_gap_capped);
  EXPECT_TRUE(p.cases[1].self_gap_capped);
  EXPECT_TRUE(std::isnan(p.cases[2].self_gap_lu));  // diverged
  EXPECT_TRUE(std::isnan(p.cases[4].self_gap_lu));  // in progress
  const auto lines = describeSweepProgress(p);
  EXPECT_NE(lines[0].find("self gap"), std::string::npos) << lines[0];
  EXPECT_NE(lines[1].find(" 0.12 "), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find(" >4 "), std::string::npos) << lines[2];
}

TEST(SweepStatus, MeasuresTheSelfGapOfACaseFinishedBeforeItWasRecorded) {
  // A committed steady case of the shipped sweep has case.toml and final_shape.json but no
  // "self_gap" in its summary: status measures it from those two files.
  const fs::path committed = fs::path(PARACHUTE_SWEEPS_DIR) / "default" / "case-0020";
  if (!fs::exists(committed / "final_shape.json")) GTEST_SKIP() << "no " << committed;
  SweepFolder f;
  fs::copy_file(committed / "case.toml", f.dir / "case-0000" / "case.toml");
  fs::copy_file(committed / "final_shape.json", f.dir / "case-0000" / "final_shape.json");
  const SweepProgress p = readSweepProgress(f.dir);
  EXPECT_TRUE(std::isfinite(p.cases[0].self_gap_lu));
  EXPECT_GT(p.cases[0].self_gap_lu, 0.0);
  EXPECT_TRUE(std::isnan(p.cases[1].self_gap_lu));  // no shape to measure
}

TEST(SweepStatus, AFolderWithoutSweepJsonIsAnErrorNamingIt) {
  const fs::path empty = fs::temp_directory_path() / ("parachute_no_sweep_" + std::to_string(::getpid()));
  fs::create_directories(empty);
  try {
    readSweepProgress(empty);
    ADD_FAILURE() << "no error";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find(empty.string()), std::string::npos) << e.what();
  }
  fs::remove_all(empty);
}

TEST(SweepStatus, AnUnreadableSummaryIsAnErrorNamingTheFile) {
  SweepFolder f;
  { std::ofstream(f.dir / "case-0005" / "summary.json") << "{ not json"; }
  try {
    readSweepProgress(f.dir);
    ADD_FAILURE() << "no error";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("case-0005"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace parachute::simapp
