// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/simapp/CaseRunner.hpp>
#include <parachute/simapp/MeshQuality.hpp>
#include <parachute/simapp/RotatedViews.hpp>
#include <parachute/simapp/RunOutput.hpp>
#include <parachute/simapp/Sweep.hpp>

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace parachute::simapp {
namespace {

namespace fs = std::filesystem;
const fs::path kData = PARACHUTE_APP_TEST_DATA;

fs::path freshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("parachute_simapp_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

TEST(RunCase, WritesASummaryWithTheObservablesAndTheTimeSeries) {
  const fs::path d = freshDir("run");
  RunOptions o;
  o.threads = 1;
  const auto s = runCase(makeSetup(loadCase(kData / "tiny_rbc_duct.toml")), d, o);
  const auto j = readJson(d / "summary.json");
  for (const char* key : {"capillary_number", "confinement", "size_confinement", "taylor_deformation", "velocity_ratio",
                          "cell_capillary_number", "steady", "steps", "wall_seconds", "mlups", "residual",
                          "parameters", "silhouette_xy_over_h", "taylor_deformation_xz", "confinement_xz",
                          "travel_um", "area_drift"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j, s);
  // What the call cost: CPU time of one thread cannot exceed the wall time it took (10 ms ticks).
  ASSERT_TRUE(j.contains("cpu_seconds_this_part"));
  EXPECT_GT(j["cpu_seconds_this_part"].get<double>(), 0.0);
  EXPECT_LE(j["cpu_seconds_this_part"].get<double>(), j["wall_seconds_this_part"].get<double>() + 0.05);
  // The quarter-turned view measures the same cell: a shape, not a number of another kind.
  EXPECT_GE(j["taylor_deformation_xz"].get<double>(), 0.0);
  EXPECT_LT(j["taylor_deformation_xz"].get<double>(), 1.0);
  EXPECT_GT(j["confinement_xz"].get<double>(), 0.3);
  EXPECT_LT(j["confinement_xz"].get<double>(), 1.5);
  // The cell was carried downstream: a positive distance, less than the centre line's speed allows.
  EXPECT_GT(j["travel_um"].get<double>(), 0.0);
  EXPECT_LT(j["travel_um"].get<double>(), 2.1 * j["mean_velocity_m_s"].get<double>() * 1e6 *
                                              j["steps"].get<double>() * j["setup"]["lattice"]["dt_s"].get<double>());
  EXPECT_NEAR(j["cell_capillary_number"].get<double>(),
              j["capillary_number"].get<double>() * j["velocity_ratio"].get<double>(), 1e-12);
  // How close the final membrane comes to itself: what status measures from the final shape,
  // and no less than the closest approach over the run.
  ASSERT_TRUE(j.contains("self_gap"));
  const double gap = j["self_gap"]["lattice_units"].get<double>();
  EXPECT_GT(gap, 0.0);
  EXPECT_LE(gap, kSelfGapSearchLu);
  EXPECT_LE(j["min_self_gap_lu"].get<double>(), gap);
  const SelfGap measured = selfGapOfCase(d);
  EXPECT_NEAR(measured.cappedDistance(), gap, 1e-6);
  EXPECT_DOUBLE_EQ(measured.search_radius, kSelfGapSearchLu);
  // Status and the surface read the summary's record back where the run wrote one.
  const auto reading = selfGapOfFinishedCase(j, d);
  ASSERT_TRUE(reading.has_value());
  EXPECT_DOUBLE_EQ(reading->lattice_units, gap);
  // A cell in Poiseuille flow moves faster than the mean flow.
  EXPECT_GT(j["velocity_ratio"].get<double>(), 1.0);
  EXPECT_LT(j["velocity_ratio"].get<double>(), 2.1);
  EXPECT_TRUE(fs::exists(d / "timeseries.h5"));
  EXPECT_TRUE(fs::exists(d / "mesh-final.vtk"));
  EXPECT_TRUE(fs::exists(d / "final_shape.json"));
  EXPECT_TRUE(fs::exists(d / "case.toml"));
  EXPECT_NO_THROW(loadCase(d / "case.toml"));
  fs::remove_all(d);
}

TEST(RunCase, FlowRateDriveHoldsTheMeanVelocityAtUAndAFixedGradientLetsTheCellSlowTheFlow) {
  RunOptions o;
  o.threads = 1;
  const fs::path d = freshDir("drive");
  const auto held = runCase(makeSetup(loadCase(kData / "tiny_rbc_duct.toml", {"run.max_steps=3000", "confinement=0.9"})), d, o);
  EXPECT_EQ(held["drive"], "flow_rate");
  EXPECT_NEAR(held["mean_flow_over_u"].get<double>(), 1.0, 2e-3);
  // The cell adds resistance: the gradient that holds U is larger than the empty duct's.
  EXPECT_GT(held["pressure_gradient_ratio"].get<double>(), 1.001);
  fs::remove_all(d);
  const auto fixed = runCase(
      makeSetup(loadCase(kData / "tiny_rbc_duct.toml", {"run.max_steps=3000", "confinement=0.9", "channel.drive=pressure"})),
      d, o);
  EXPECT_EQ(fixed["pressure_gradient_ratio"].get<double>(), 1.0);
  EXPECT_LT(fixed["mean_flow_over_u"].get<double>(), 0.999);
  fs::remove_all(d);
}

TEST(Sweep, PlanIsSizeMajorWithLogSpacedCapillaryNumbers) {
  const SweepPlan p = loadSweep(kData / "tiny_sweep.toml");
  ASSERT_EQ(p.cases.size(), 2u);
  EXPECT_EQ(p.cases[1].folder, "case-0001");
  EXPECT_DOUBLE_EQ(p.cases[1].confinement, 0.7);
  const SweepPlan shipped = loadSweep(fs::path(PARACHUTE_CASES_DIR) / "sweep.toml");
  ASSERT_GE(shipped.capillary_axis.size(), 8u);
  ASSERT_GE(shipped.size_axis.size(), 6u);
  EXPECT_NEAR(shipped.capillary_axis.front(), 0.2, 1e-12);
  EXPECT_NEAR(shipped.capillary_axis.back(), 1.6, 1e-12);
  const double r = shipped.capillary_axis[1] / shipped.capillary_axis[0];
  EXPECT_NEAR(shipped.capillary_axis[2] / shipped.capillary_axis[1], r, 1e-12);
  // Sizes within the issue's [0.8, 1.3]; 0.8 itself projects to eps 0.6-0.67 and is left out.
  EXPECT_NEAR(shipped.size_axis.front(), 0.9, 1e-12);
  EXPECT_NEAR(shipped.size_axis.back(), 1.3, 1e-12);
  EXPECT_NEAR(shipped.size_axis[1] - shipped.size_axis[0], 0.08, 1e-12);
}

TEST(Sweep, UnknownKeyInTheSweepFileIsAnError) {
  const fs::path d = freshDir("badsweep");
  fs::create_directories(d);
  fs::copy_file(kData / "tiny_rbc_duct.toml", d / "tiny_rbc_duct.toml");
  std::ofstream(d / "s.toml") << "base_case = \"tiny_rbc_duct.toml\"\n[capillary_number]\nvalues = [0.5]\n"
                                 "[confinement]\nvalus = [0.6]\n";
  try {
    loadSweep(d / "s.toml");
    FAIL();
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("confinement.valus"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(Sweep, SecondRunSkipsFinishedCases) {
  const fs::path d = freshDir("resume");
  const SweepPlan p = loadSweep(kData / "tiny_sweep.toml");
  SweepOptions o;
  o.snapshots = false;
  const SweepOutcome first = runSweep(p, d, o);
  EXPECT_EQ(first.ran, 2);
  EXPECT_EQ(first.skipped, 0);
  ASSERT_TRUE(fs::exists(d / "case-0000" / "summary.json"));
  ASSERT_TRUE(fs::exists(d / "case-0001" / "summary.json"));
  const auto stamp = fs::last_write_time(d / "case-0000" / "summary.json");
  const SweepOutcome second = runSweep(p, d, o);
  EXPECT_EQ(second.ran, 0);
  EXPECT_EQ(second.skipped, 2);
  EXPECT_EQ(fs::last_write_time(d / "case-0000" / "summary.json"), stamp);
  // An unfinished case (no summary) runs again; the finished one is kept.
  fs::remove(d / "case-0001" / "summary.json");
  const SweepOutcome third = runSweep(p, d, o);
  EXPECT_EQ(third.ran, 1);
  EXPECT_EQ(third.skipped, 1);
  fs::remove_all(d);
}

// The tiny sweep (200 steps: every case ends unsteady), its first pieces run into a fresh folder.
struct TinySweep {
  fs::path dir;
  SweepPlan plan;
  SweepOptions options;
  int first_ran = 0;
};

// The tiny sweep, nothing run yet, into a fresh folder.
TinySweep tinySweep(const std::string& name) {
  TinySweep t{freshDir(name), loadSweep(kData / "tiny_sweep.toml"), SweepOptions{}, 0};
  t.options.snapshots = false;
  t.options.max_pieces = 2;  // with extend_unsteady: one extension, the second piece
  return t;
}

TinySweep tinySweepAfterFirstPieces(const std::string& name) {
  TinySweep t = tinySweep(name);
  t.first_ran = runSweep(t.plan, t.dir, t.options).ran;
  return t;
}

TEST(Sweep, ExtendingRunsUnsteadyCasesAgainFromTheirOwnFinalShapeAndKeepsTheEarlierRun) {
  TinySweep t = tinySweepAfterFirstPieces("extend");
  ASSERT_EQ(t.first_ran, 2);
  const fs::path& d = t.dir;
  const SweepPlan& p = t.plan;
  SweepOptions& o = t.options;
  const auto first = nlohmann::json::parse(std::ifstream(d / "case-0000" / "summary.json"));
  ASSERT_EQ(first.at("status"), "unsteady");
  o.extend_unsteady = true;
  const SweepOutcome again = runSweep(p, d, o);
  EXPECT_EQ(again.ran, 2);
  EXPECT_EQ(again.extended, 2);
  EXPECT_EQ(again.skipped, 0);
  ASSERT_TRUE(fs::exists(d / "case-0000" / "summary-1.json"));
  ASSERT_TRUE(fs::exists(d / "case-0000" / "run-1.log"));
  EXPECT_TRUE(fs::exists(d / "case-0000" / "timeseries-1.h5"));  // the first piece's series, kept
  EXPECT_TRUE(fs::exists(d / "case-0000" / "timeseries.h5"));    // and the second's
  const auto second = nlohmann::json::parse(std::ifstream(d / "case-0000" / "summary.json"));
  ASSERT_EQ(second.at("earlier_runs").size(), 1u);
  EXPECT_EQ(second["earlier_runs"][0].at("steps"), first.at("steps"));
  EXPECT_NEAR(second.at("transits_total").get<double>(),
              first.at("transits").get<double>() + second.at("transits").get<double>(), 1e-9);
  EXPECT_NE(second.at("initial_state").get<std::string>().find("own final shape"), std::string::npos);
  // Without the option, the extended cases are finished and skipped.
  o.extend_unsteady = false;
  EXPECT_EQ(runSweep(p, d, o).skipped, 2);
  fs::remove_all(d);
}

TEST(Sweep, OneRunExtendsPieceAfterPieceUpToMaxPiecesAndAHigherBoundGoesOn) {
  TinySweep t = tinySweepAfterFirstPieces("extend_rounds");
  ASSERT_EQ(t.first_ran, 2);
  t.options.extend_unsteady = true;
  t.options.max_pieces = 4;
  std::vector<std::string> extended;
  t.options.log = [&](const std::string& line) {
    if (line.find(": extended") != std::string::npos) extended.push_back(line.substr(line.find("case-"), 9));
  };
  const SweepOutcome r = runSweep(t.plan, t.dir, t.options);
  EXPECT_EQ(r.extended, 6);  // pieces 2, 3 and 4 of both (every tiny piece ends unsteady)
  EXPECT_EQ(r.skipped, 0);
  // Round by round: both cases' piece 2, then both cases' piece 3, then piece 4.
  EXPECT_EQ(extended, (std::vector<std::string>{"case-0001", "case-0000", "case-0001", "case-0000", "case-0001",
                                                 "case-0000"}));
  const fs::path c0 = t.dir / "case-0000";
  EXPECT_TRUE(fs::exists(c0 / "summary-3.json"));
  EXPECT_FALSE(fs::exists(c0 / "summary-4.json"));
  EXPECT_EQ(readJson(c0 / "summary.json").at("earlier_runs").size(), 3u);
  // At the bound nothing runs; a higher one takes each case one piece further.
  EXPECT_EQ(runSweep(t.plan, t.dir, t.options).ran, 0);
  t.options.max_pieces = 5;
  EXPECT_EQ(runSweep(t.plan, t.dir, t.options).extended, 2);
  EXPECT_TRUE(fs::exists(c0 / "summary-4.json"));
  fs::remove_all(t.dir);
}

TEST(Sweep, ExtendsACaseThatTheOlderCriterionCalledSteadyAndKeepsOneThatTodaysCriterionDid) {
  TinySweep t = tinySweepAfterFirstPieces("extend_old_steady");
  ASSERT_EQ(t.first_ran, 2);
  const fs::path& d = t.dir;
  const SweepPlan& p = t.plan;
  SweepOptions& o = t.options;
  // Pretend case 0 was steady under the older criterion (no steady_observables), case 1 under today's.
  auto old = readJson(d / "case-0000" / "summary.json");
  old["status"] = "steady";
  old["steady"] = true;
  old.erase("steady_observables");
  writeJsonAtomically(d / "case-0000" / "summary.json", old);
  auto now = readJson(d / "case-0001" / "summary.json");
  ASSERT_EQ(now.at("steady_observables").size(), kDuctSteadyObservables.size());
  ASSERT_EQ(now.at("residuals").size(), kDuctSteadyObservables.size());
  now["status"] = "steady";
  now["steady"] = true;
  writeJsonAtomically(d / "case-0001" / "summary.json", now);
  EXPECT_FALSE(steadyUnderTheDuctCriterion(old));
  EXPECT_TRUE(steadyUnderTheDuctCriterion(now));
  o.extend_unsteady = true;
  const SweepOutcome again = runSweep(p, d, o);
  EXPECT_EQ(again.extended, 1);
  EXPECT_EQ(again.skipped, 1);
  EXPECT_TRUE(fs::exists(d / "case-0000" / "summary-1.json"));
  EXPECT_FALSE(fs::exists(d / "case-0001" / "summary-1.json"));
  fs::remove_all(d);
}

// Marks a finished tiny case steady under today's criterion (its residuals stay as they are).
void pretendSteady(const fs::path& summary_file) {
  auto s = readJson(summary_file);
  s["status"] = "steady";
  s["steady"] = true;
  writeJsonAtomically(summary_file, s);
  ASSERT_TRUE(steadyUnderTheDuctCriterion(s));
}

TEST(Sweep, ConfirmsANamedSteadyCaseOnceFromItsOwnShapeOverTheConfirmationsOwnTransits) {
  TinySweep t = tinySweepAfterFirstPieces("confirm");
  ASSERT_EQ(t.first_ran, 2);
  const fs::path& d = t.dir;
  SweepOptions& o = t.options;
  pretendSteady(d / "case-0000" / "summary.json");
  pretendSteady(d / "case-0001" / "summary.json");
  const auto steady = readJson(d / "case-0000" / "summary.json");
  o.confirm_cases = {"case-0000"};
  o.confirm_transits = 7.5;
  std::vector<std::string> lines;
  o.log = [&](const std::string& line) { lines.push_back(line); };
  const SweepOutcome r = runSweep(t.plan, d, o);
  EXPECT_EQ(r.confirmed, 1);
  EXPECT_EQ(r.extended, 0);
  EXPECT_EQ(r.skipped, 1);  // case-0001: steady, not named
  EXPECT_FALSE(fs::exists(d / "case-0001" / "summary-1.json"));
  EXPECT_TRUE(std::any_of(lines.begin(), lines.end(), [](const std::string& l) {
    return l.find("case-0000 (Ca 0.6, eps 0.6): confirming its steady piece") != std::string::npos;
  }));
  ASSERT_TRUE(fs::exists(d / "case-0000" / "summary-1.json"));
  const auto now = readJson(d / "case-0000" / "summary.json");
  ASSERT_EQ(now.at("earlier_runs").size(), 1u);
  EXPECT_EQ(now["earlier_runs"][0].at("status"), "steady");
  EXPECT_NE(now.at("initial_state").get<std::string>().find("own final shape"), std::string::npos);
  // The piece's own minimum, not the minimum less the transits travelled before.
  EXPECT_DOUBLE_EQ(now.at("min_transits_this_part").get<double>(), 7.5);
  const auto& c = now.at("confirmation");
  EXPECT_DOUBLE_EQ(c.at("piece_min_transits").get<double>(), 7.5);
  EXPECT_EQ(c.at("steady_piece"), "summary-1.json");
  const double before = steady.at("taylor_deformation").get<double>();
  const double after = now.at("taylor_deformation").get<double>();
  EXPECT_DOUBLE_EQ(c.at("taylor_deformation").at("before").get<double>(), before);
  EXPECT_DOUBLE_EQ(c.at("taylor_deformation").at("after").get<double>(), after);
  EXPECT_NEAR(c.at("taylor_deformation").at("relative_change").get<double>(), (after - before) / std::fabs(before),
              1e-12);
  EXPECT_TRUE(c.contains("velocity_ratio"));
  EXPECT_TRUE(c.contains("taylor_deformation_xz"));
  // The tiny piece ended unsteady, and without extend_unsteady nothing more runs.
  EXPECT_EQ(runSweep(t.plan, d, o).ran, 0);
  // Made steady again within the tolerance of the piece it went on from, it is confirmed: not
  // run a second time.
  // Every view and U_cell/U moved by `change` (relative) in the confirmation record.
  const auto setChanges = [&](double change) {
    auto s = readJson(d / "case-0000" / "summary.json");
    for (const char* key : {"taylor_deformation", "taylor_deformation_xz", "confinement", "confinement_xz",
                            "velocity_ratio"}) {
      auto& q = s["confirmation"][key];
      q["after"] = q.at("before").get<double>() * (1.0 + change);
      q["relative_change"] = change;
    }
    writeJsonAtomically(d / "case-0000" / "summary.json", s);
  };
  pretendSteady(d / "case-0000" / "summary.json");
  setChanges(0.004);
  EXPECT_EQ(runSweep(t.plan, d, o).ran, 0);
  // Steady but moved by more (case-0024 of the shipped sweep left a plateau by -27 %): it is
  // confirmed again from its new steady shape, compared with that one.
  setChanges(-0.27);
  o.max_pieces = 3;  // the tiny sweep's 2 are spent
  const auto moved = readJson(d / "case-0000" / "summary.json");
  lines.clear();
  const SweepOutcome again = runSweep(t.plan, d, o);
  EXPECT_EQ(again.confirmed, 1);
  ASSERT_TRUE(fs::exists(d / "case-0000" / "summary-2.json"));
  const auto third = readJson(d / "case-0000" / "summary.json");
  ASSERT_EQ(third.at("earlier_runs").size(), 2u);
  EXPECT_EQ(third.at("confirmation").at("steady_piece"), "summary-2.json");
  EXPECT_DOUBLE_EQ(third["confirmation"]["taylor_deformation"]["before"].get<double>(),
                   moved.at("taylor_deformation").get<double>());
  // Steady and moved again, but the piece budget is spent: left as it is.
  pretendSteady(d / "case-0000" / "summary.json");
  setChanges(0.05);
  EXPECT_EQ(runSweep(t.plan, d, o).ran, 0);
  o.max_pieces = 4;
  EXPECT_EQ(runSweep(t.plan, d, o).confirmed, 1);
  // A tolerance that is no relative change is an error naming the option.
  o.confirm_tolerance = 0.0;
  try {
    runSweep(t.plan, d, o);
    ADD_FAILURE() << "expected a CaseError";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("--confirm-tolerance 0 is not a relative change"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(Sweep, AConfirmationAgreesWhenTheNodesMeanTaEpsAndVelocityHoldEvenIfTheViewsMoveApart) {
  const auto record = [](double ta_xy, double ta_xz, double u_after) {
    return nlohmann::json{{"taylor_deformation", {{"before", 0.2347}, {"after", ta_xy}}},
                          {"taylor_deformation_xz", {{"before", 0.3075}, {"after", ta_xz}}},
                          {"confinement", {{"before", 0.8668}, {"after", 0.8688}}},
                          {"confinement_xz", {{"before", 0.7304}, {"after", 0.7283}}},
                          {"velocity_ratio", {{"before", 1.5010}, {"after", u_after}}}};
  };
  // case-0008 of the shipped sweep: x-y Ta -2.2 %, x-z +1.4 %, node Ta -0.16 %, eps -0.01 %,
  // U_cell/U -0.21 %: the shape turned a little about the axis; the node stayed put.
  const nlohmann::json turned = record(0.2296, 0.3118, 1.4978);
  const ConfirmationChange c = confirmationChange(turned);
  EXPECT_NEAR(c.taylor_deformation, (0.5 * (0.2296 + 0.3118) - 0.5 * (0.2347 + 0.3075)) / (0.5 * (0.2347 + 0.3075)), 1e-12);
  EXPECT_NEAR(c.velocity_ratio, 1.4978 / 1.5010 - 1.0, 1e-12);
  EXPECT_TRUE(confirmationAgrees(turned, 0.01));
  // Both views down by 5 %: the node moved.
  EXPECT_FALSE(confirmationAgrees(record(0.2347 * 0.95, 0.3075 * 0.95, 1.5010), 0.01));
  // U_cell/U alone by 2 %.
  EXPECT_FALSE(confirmationAgrees(record(0.2347, 0.3075, 1.5010 * 1.02), 0.01));
  // A record without U_cell/U or the x-z view: judged on what it has.
  nlohmann::json old = turned;
  old.erase("velocity_ratio");
  old.erase("taylor_deformation_xz");
  old.erase("confinement_xz");
  EXPECT_TRUE(std::isnan(confirmationChange(old).velocity_ratio));
  EXPECT_FALSE(confirmationAgrees(old, 0.01));  // the x-y view alone moved by -2.2 %
  EXPECT_TRUE(confirmationAgrees(old, 0.03));
}

TEST(Sweep, ConfirmingACaseThatIsNotInTheSweepIsAnErrorNamingIt) {
  TinySweep t = tinySweep("confirm_unknown");
  t.options.confirm_cases = {"case-0007"};
  try {
    runSweep(t.plan, t.dir, t.options);
    FAIL() << "no error";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("--confirm names 'case-0007', which is not a case of this sweep (case-0000 ... "
                                         "case-0001)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(t.dir / "case-0000"));
  fs::remove_all(t.dir);
}

TEST(Sweep, AnInterruptedExtensionIsContinuedFromTheLastFinishedPieceNotRestartedFromRest) {
  TinySweep t = tinySweepAfterFirstPieces("extend_interrupted");
  ASSERT_EQ(t.first_ran, 2);
  const fs::path& d = t.dir;
  const SweepPlan& p = t.plan;
  SweepOptions& o = t.options;
  const auto first = readJson(d / "case-0000" / "summary.json");
  // What an extension does before it runs, then killed: the piece moved aside, nothing new yet.
  const fs::path c0 = d / "case-0000";
  fs::rename(c0 / "summary.json", c0 / "summary-1.json");
  fs::rename(c0 / "run.log", c0 / "run-1.log");
  fs::rename(c0 / "final_shape.json", c0 / "final_shape-1.json");
  o.extend_unsteady = true;
  const SweepOutcome again = runSweep(p, d, o);
  EXPECT_EQ(again.extended, 2);  // case 0 recovered and extended, case 1 extended as usual
  const auto now = readJson(c0 / "summary.json");
  ASSERT_EQ(now.at("earlier_runs").size(), 1u);
  EXPECT_EQ(now["earlier_runs"][0].at("steps"), first.at("steps"));
  EXPECT_EQ(readJson(c0 / "summary-1.json").at("steps"), first.at("steps"));
  EXPECT_FALSE(fs::exists(c0 / "summary-2.json"));
  EXPECT_NE(now.at("initial_state").get<std::string>().find("own final shape"), std::string::npos);
  fs::remove_all(d);
}

// What a case killed part-way leaves: its progress shape (here the state at the end of its
// first piece, with that piece's counts) and no summary.
void leaveAsInterrupted(const fs::path& case_dir, const SweepPlan& p, const SweepCase& c) {
  const auto s = readJson(case_dir / "summary.json");
  auto shape = readJson(case_dir / "final_shape.json");
  shape["transits"] = s.at("transits");
  shape["steps"] = s.at("steps");
  shape["wall_seconds"] = s.at("wall_seconds");
  shape["parameters"] = toJson(p.caseConfig(c));
  writeJsonAtomically(case_dir / kProgressShapeFile, shape);
  fs::remove(case_dir / "summary.json");
  fs::remove(case_dir / "final_shape.json");
}

TEST(Sweep, AKilledCaseGoesOnFromItsProgressShapeWithItsLimitsCountedFromThePiecesStart) {
  TinySweep t = tinySweepAfterFirstPieces("progress_resume");
  ASSERT_EQ(t.first_ran, 2);
  const fs::path c0 = t.dir / "case-0000";
  const auto first = readJson(c0 / "summary.json");
  const std::string first_log = [&] {
    std::ifstream in(c0 / "run.log");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  ASSERT_FALSE(fs::exists(c0 / kProgressShapeFile)) << "a finished run removes its progress shape";
  leaveAsInterrupted(c0, t.plan, t.plan.cases[0]);
  const SweepOutcome again = runSweep(t.plan, t.dir, t.options);
  EXPECT_EQ(again.ran, 1);
  EXPECT_EQ(again.resumed, 1);
  EXPECT_EQ(again.skipped, 1);
  const auto now = readJson(c0 / "summary.json");
  ASSERT_EQ(now.at("resumed").size(), 1u);
  EXPECT_EQ(now["resumed"][0].at("steps"), first.at("steps"));
  // The tiny sweep's run.max_steps (200) was already spent: the resumed part stops after one
  // sample, and the summary counts the whole piece.
  const auto before = first.at("steps").get<std::int64_t>();
  EXPECT_GT(now.at("steps").get<std::int64_t>(), before);
  EXPECT_LE(now.at("steps").get<std::int64_t>(), before + now.at("sample_interval_steps").get<std::int64_t>());
  EXPECT_GE(now.at("transits").get<double>(), first.at("transits").get<double>());  // from its first sample on
  EXPECT_GT(now.at("wall_seconds").get<double>(), first.at("wall_seconds").get<double>());
  EXPECT_NE(now.at("initial_state").get<std::string>().find("resumes"), std::string::npos);
  EXPECT_FALSE(fs::exists(c0 / kProgressShapeFile));
  EXPECT_TRUE(fs::exists(c0 / "timeseries-part-1.h5"));
  std::ifstream in(c0 / "run.log");
  const std::string log(std::istreambuf_iterator<char>(in), {});
  EXPECT_EQ(log.rfind(first_log, 0), 0u) << "run.log is continued, not replaced";
  EXPECT_GT(log.size(), first_log.size());
  fs::remove_all(t.dir);
}

TEST(Sweep, AnExtensionCountsTheTransitsAlreadyTravelledAgainstTheMinimumButStillLetsTheFluidSettle) {
  const fs::path d = freshDir("extend_minimum");
  const SweepPlan p = loadSweep(kData / "tiny_sweep.toml", {"run.min_transits=10"});
  SweepOptions o;
  o.snapshots = false;
  o.max_pieces = 2;
  ASSERT_EQ(runSweep(p, d, o).ran, 2);
  const auto first = readJson(d / "case-0000" / "summary.json");
  EXPECT_DOUBLE_EQ(first.at("min_transits_this_part").get<double>(), 10.0);
  o.extend_unsteady = true;
  ASSERT_EQ(runSweep(p, d, o).extended, 2);
  const auto second = readJson(d / "case-0000" / "summary.json");
  const double travelled = first.at("transits").get<double>();
  ASSERT_GT(travelled, 0.0);
  EXPECT_NEAR(second.at("min_transits_this_part").get<double>(), std::max(10.0 - travelled, kResumeSettleTransits),
              1e-12);
  fs::remove_all(d);
}

TEST(Sweep, AProgressShapeFromOtherParametersIsAnErrorNamingTheFile) {
  TinySweep t = tinySweepAfterFirstPieces("progress_mismatch");
  ASSERT_EQ(t.first_ran, 2);
  const fs::path c1 = t.dir / "case-0001";
  leaveAsInterrupted(c1, t.plan, t.plan.cases[1]);
  auto shape = readJson(c1 / kProgressShapeFile);
  shape["parameters"]["capillary_number"] = 0.9;
  writeJsonAtomically(c1 / kProgressShapeFile, shape);
  try {
    runSweep(t.plan, t.dir, t.options);
    FAIL() << "resumed from another case's progress";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find((c1 / kProgressShapeFile).string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("other parameters"), std::string::npos) << e.what();
  }
  fs::remove_all(t.dir);
}

TEST(Sweep, AnExtensionKilledPartWayGoesOnFromItsProgressShapeAndKeepsItsEarlierRuns) {
  TinySweep t = tinySweepAfterFirstPieces("progress_extension");
  ASSERT_EQ(t.first_ran, 2);
  const fs::path c0 = t.dir / "case-0000";
  const auto first = readJson(c0 / "summary.json");
  t.options.extend_unsteady = true;
  ASSERT_EQ(runSweep(t.plan, t.dir, t.options).extended, 2);
  const auto second = readJson(c0 / "summary.json");
  leaveAsInterrupted(c0, t.plan, t.plan.cases[0]);  // the extension (piece 2), killed
  const SweepOutcome again = runSweep(t.plan, t.dir, t.options);
  EXPECT_EQ(again.resumed, 1);
  EXPECT_EQ(again.extended, 0);  // case 1 has its max_pieces = 2 pieces
  const auto now = readJson(c0 / "summary.json");
  ASSERT_EQ(now.at("earlier_runs").size(), 1u);
  EXPECT_EQ(now["earlier_runs"][0].at("steps"), first.at("steps"));
  ASSERT_EQ(now.at("resumed").size(), 1u);
  EXPECT_EQ(now["resumed"][0].at("steps"), second.at("steps"));
  EXPECT_NEAR(now.at("transits_total").get<double>(),
              first.at("transits").get<double>() + now.at("transits").get<double>(), 1e-9);
  EXPECT_FALSE(fs::exists(c0 / "summary-2.json"));
  EXPECT_TRUE(fs::exists(c0 / "timeseries-1.h5"));       // the first piece's series
  EXPECT_TRUE(fs::exists(c0 / "timeseries-part-1.h5"));  // the second piece's, before its kill
  EXPECT_TRUE(fs::exists(c0 / "timeseries.h5"));         // and after it
  fs::remove_all(t.dir);
}

TEST(Sweep, AnExtensionKeepsTheSeriesOfAnInterruptedEarlierPieceUnderThatPiecesNumber) {
  TinySweep t = tinySweepAfterFirstPieces("series_of_parts");
  ASSERT_EQ(t.first_ran, 2);
  const fs::path c0 = t.dir / "case-0000";
  leaveAsInterrupted(c0, t.plan, t.plan.cases[0]);  // the first piece, killed
  ASSERT_EQ(runSweep(t.plan, t.dir, t.options).resumed, 1);
  ASSERT_TRUE(fs::exists(c0 / "timeseries-part-1.h5"));
  t.options.extend_unsteady = true;
  ASSERT_EQ(runSweep(t.plan, t.dir, t.options).extended, 2);
  EXPECT_TRUE(fs::exists(c0 / "timeseries-1-part-1.h5"));  // piece 1 before its kill
  EXPECT_TRUE(fs::exists(c0 / "timeseries-1.h5"));         // piece 1 after it
  EXPECT_FALSE(fs::exists(c0 / "timeseries-part-1.h5"));   // piece 2 was not interrupted
  EXPECT_TRUE(fs::exists(c0 / "timeseries.h5"));           // piece 2
  fs::remove_all(t.dir);
}

TEST(Sweep, AConfirmationKilledPartWayGoesOnAsAConfirmationAndOneKilledBeforeItsFirstProgressShapeStartsAgain) {
  TinySweep t = tinySweepAfterFirstPieces("confirm_interrupted");
  ASSERT_EQ(t.first_ran, 2);
  const fs::path c0 = t.dir / "case-0000";
  pretendSteady(c0 / "summary.json");
  t.options.confirm_cases = {"case-0000"};
  t.options.confirm_transits = 7.5;
  ASSERT_EQ(runSweep(t.plan, t.dir, t.options).confirmed, 1);
  const auto killed = readJson(c0 / "summary.json");
  leaveAsInterrupted(c0, t.plan, t.plan.cases[0]);  // the confirmation (piece 2), killed part-way
  const SweepOutcome resumed = runSweep(t.plan, t.dir, t.options);
  EXPECT_EQ(resumed.resumed, 1);
  EXPECT_EQ(resumed.confirmed, 0);
  const auto now = readJson(c0 / "summary.json");
  ASSERT_EQ(now.at("earlier_runs").size(), 1u);
  EXPECT_EQ(now["earlier_runs"][0].at("status"), "steady");
  ASSERT_TRUE(now.contains("confirmation"));
  // Its own minimum still counts from the piece's start, across the interruption.
  EXPECT_NEAR(now.at("min_transits_this_part").get<double>(), 7.5 - killed.at("transits").get<double>(), 1e-12);
  // Killed before it wrote a progress shape: the steady piece is put back and confirmed again.
  fs::remove(c0 / "summary.json");
  fs::remove(c0 / "final_shape.json");
  std::error_code none;
  fs::remove(c0 / kProgressShapeFile, none);
  const SweepOutcome again = runSweep(t.plan, t.dir, t.options);
  EXPECT_EQ(again.confirmed, 1);
  EXPECT_TRUE(readJson(c0 / "summary.json").contains("confirmation"));
  EXPECT_FALSE(fs::exists(c0 / "summary-2.json"));
  fs::remove_all(t.dir);
}

// A case that diverged part-way: its progress shape is there (written before), and its summary
// is the one Sweep.cpp writes for a SimulationError.
void leaveAsDiverged(const fs::path& case_dir, const SweepPlan& p, const SweepCase& c, bool with_progress) {
  leaveAsInterrupted(case_dir, p, c);
  if (!with_progress) fs::remove(case_dir / kProgressShapeFile);
  writeJsonAtomically(case_dir / "summary.json",
                      {{"status", "diverged"}, {"steady", false}, {"error", "test: membrane nodes crossed a wall"},
                       {"steps", 123}, {"parameters", toJson(p.caseConfig(c))}});
}

TEST(Sweep, RetriesADivergedCaseOnceFromItsProgressShapeAndKeepsTheDivergence) {
  TinySweep t = tinySweepAfterFirstPieces("retry_diverged");
  ASSERT_EQ(t.first_ran, 2);
  const fs::path c0 = t.dir / "case-0000", c1 = t.dir / "case-0001";
  leaveAsDiverged(c0, t.plan, t.plan.cases[0], true);
  leaveAsDiverged(c1, t.plan, t.plan.cases[1], false);  // no progress shape: it would only repeat itself
  EXPECT_EQ(runSweep(t.plan, t.dir, t.options).ran, 0);  // off by default
  t.options.retry_diverged = true;
  std::vector<std::string> lines;
  t.options.log = [&](const std::string& line) { lines.push_back(line); };
  const SweepOutcome r = runSweep(t.plan, t.dir, t.options);
  EXPECT_EQ(r.retried, 1);
  EXPECT_EQ(r.resumed, 1);
  EXPECT_EQ(r.ran, 1);
  EXPECT_TRUE(std::any_of(lines.begin(), lines.end(), [](const std::string& l) {
    return l.find("case-0000 (Ca 0.6, eps 0.6): retried after its divergence from the progress shape") != std::string::npos;
  }));
  ASSERT_TRUE(fs::exists(c0 / "diverged-1.json"));
  EXPECT_EQ(readJson(c0 / "diverged-1.json").at("status"), "diverged");
  const auto now = readJson(c0 / "summary.json");
  EXPECT_NE(now.at("status"), "diverged");
  ASSERT_EQ(now.at("retried_after_divergence").size(), 1u);
  EXPECT_EQ(now["retried_after_divergence"][0].at("error"), "test: membrane nodes crossed a wall");
  EXPECT_EQ(now["retried_after_divergence"][0].at("step"), 123);
  EXPECT_EQ(now.at("resumed").size(), 1u);
  EXPECT_EQ(readJson(c1 / "summary.json").at("status"), "diverged");
  EXPECT_FALSE(fs::exists(c1 / "diverged-1.json"));
  // Once only: diverged again, it stays so.
  leaveAsDiverged(c0, t.plan, t.plan.cases[0], true);
  EXPECT_EQ(runSweep(t.plan, t.dir, t.options).ran, 0);
  EXPECT_EQ(readJson(c0 / "summary.json").at("status"), "diverged");
  fs::remove_all(t.dir);
}

TEST(RunCase, StartsFromAShapeOfAnotherResolutionAtTheSamePhysicalPlace) {
  const fs::path a = freshDir("seq_coarse");
  const fs::path b = freshDir("seq_fine");
  RunOptions o;
  o.threads = 1;
  o.snapshots = false;
  runCase(makeSetup(loadCase(kData / "tiny_rbc_duct.toml")), a, o);  // 10 nodes across H
  o.initial_shape = a / "final_shape.json";
  // One sample interval on a lattice 1.6x finer: the shape has had no time to change.
  const auto s = runCase(makeSetup(loadCase(kData / "tiny_rbc_duct.toml", {"resolution=16", "run.max_steps=1"})), b, o);
  EXPECT_NE(s.at("initial_state").get<std::string>().find("from 10 nodes across H"), std::string::npos);
  const auto coarse = readJson(a / "final_shape.json");
  const auto fine = readJson(b / "final_shape.json");
  const double h_um = 7.0;
  const auto um = [&](const nlohmann::json& j, const char* key, std::size_t i, bool about_axis) {
    const int r = j.at("resolution").get<int>();
    const double v = j.at(key)[i].get<double>() - (about_axis ? 0.5 * (r - 1) : 0.0);
    return v * h_um / r;
  };
  double worst_um = 0.0;
  for (std::size_t i = 0; i < coarse.at("x_rel").size(); ++i) {
    worst_um = std::max(worst_um, std::abs(um(coarse, "x_rel", i, false) - um(fine, "x_rel", i, false)));
    worst_um = std::max(worst_um, std::abs(um(coarse, "y", i, true) - um(fine, "y", i, true)));
    worst_um = std::max(worst_um, std::abs(um(coarse, "z", i, true) - um(fine, "z", i, true)));
  }
  // The cell is 4.2 um across; a start at the wrong scale or off the axis would be off by ~1 um.
  EXPECT_LT(worst_um, 0.05);
  // Another mesh is refused, naming the file.
  try {
    runCase(makeSetup(loadCase(kData / "tiny_rbc_duct.toml", {"mesh_nodes=162"})), b, o);
    FAIL() << "a shape of another mesh was accepted";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("final_shape.json"), std::string::npos) << e.what();
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Sweep, RefinesSteadyCasesAtFinerResolutionsFromTheirOwnShapeAndResumes) {
  const fs::path d = freshDir("refine");
  const SweepPlan p = loadSweep(kData / "tiny_sweep.toml");  // 10 nodes across, 200 steps: unsteady
  SweepOptions o;
  o.snapshots = false;
  ASSERT_EQ(runSweep(p, d, o).ran, 2);
  // Only steady cases are refined: mark case-0000 steady, as a finished sweep's would be.
  auto s = readJson(d / "case-0000" / "summary.json");
  s["steady"] = true;
  s["status"] = "steady";
  writeJsonAtomically(d / "case-0000" / "summary.json", s);
  o.refine_resolutions = {12};
  const SweepOutcome r = runSweep(p, d, o);
  EXPECT_EQ(r.ran, 0);
  EXPECT_EQ(r.refined, 1);
  const auto fine = readJson(d / "case-0000" / "refine-12" / "summary.json");
  EXPECT_EQ(fine.at("parameters").at("resolution").get<int>(), 12);
  EXPECT_NEAR(fine.at("capillary_number").get<double>(), s.at("capillary_number").get<double>(), 1e-12);
  EXPECT_NE(fine.at("initial_state").get<std::string>().find("steady shape of case-0000"), std::string::npos);
  EXPECT_NE(fine.at("initial_state").get<std::string>().find("from 10 nodes across H"), std::string::npos);
  EXPECT_FALSE(fs::exists(d / "case-0001" / "refine-12"));
  // Finished refinements are skipped; a resolution that is not finer is refused.
  EXPECT_EQ(runSweep(p, d, o).refined, 0);
  o.refine_resolutions = {10};
  EXPECT_THROW(runSweep(p, d, o), CaseError);
  fs::remove_all(d);
}

TEST(Sweep, RefusesAFolderHoldingAnotherSweep) {
  const fs::path d = freshDir("other");
  SweepOptions o;
  o.snapshots = false;
  runSweep(loadSweep(kData / "tiny_sweep.toml"), d, o);
  const SweepPlan changed = loadSweep(kData / "tiny_sweep.toml", {"viscosity_ratio=3"});
  EXPECT_THROW(runSweep(changed, d, o), CaseError);
  fs::remove_all(d);
}

// Claims are files DIR/.claims/<run token>/<unit> (Sweep.hpp); another rank of the same run
// holding one is simulated by creating its file.
void claimAsAnotherRank(const fs::path& dir, const std::string& token, const std::string& unit) {
  fs::create_directories(dir / ".claims" / token);
  std::ofstream(dir / ".claims" / token / unit) << "rank 0\n";
}

TEST(Sweep, ARankLeavesAColumnThatAnotherRankOfTheRunClaimedAndTakesTheNext) {
  TinySweep t = tinySweep("ranks");
  const fs::path& d = t.dir;
  const SweepPlan& p = t.plan;
  SweepOptions& o = t.options;
  o.ranks = 2;
  o.rank = 1;
  o.run_token = "run-a";
  claimAsAnotherRank(d, "run-a", "column-0");  // with continuation a unit is a size column
  const SweepOutcome r1 = runSweep(p, d, o);
  EXPECT_EQ(r1.ran, 1);
  EXPECT_FALSE(fs::exists(d / "case-0000" / "summary.json"));
  EXPECT_TRUE(fs::exists(d / "case-0001" / "summary.json"));
  EXPECT_TRUE(fs::exists(d / ".claims" / "run-a" / "column-1"));
  // The same run again: everything is claimed, nothing runs twice.
  EXPECT_EQ(runSweep(p, d, o).ran, 0);
  // A later run (another token) ignores the killed run's claims, and its rank 0 removes them.
  o.rank = 0;
  o.run_token = "run-b";
  EXPECT_EQ(runSweep(p, d, o).ran, 1);
  EXPECT_TRUE(fs::exists(d / "case-0000" / "summary.json"));
  EXPECT_FALSE(fs::exists(d / ".claims" / "run-a"));
  fs::remove_all(d);
}

TEST(Sweep, ASecondRunIntoAFolderInUseStopsNamingTheFolderAndTheHolder) {
  TinySweep t = tinySweep("in_use");
  const fs::path& d = t.dir;
  const SweepPlan& p = t.plan;
  SweepOptions& o = t.options;
  {
    const SweepFolderLock running(d);  // another run, in this process for the test
    try {
      runSweep(p, d, o);
      FAIL() << "ran beside another run";
    } catch (const CaseError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(d.string() + " is in use by another sweep run"), std::string::npos) << what;
      EXPECT_NE(what.find("pid " + std::to_string(::getpid())), std::string::npos) << what;
    }
    EXPECT_FALSE(fs::exists(d / "case-0000" / "run.log"));
    EXPECT_THROW(SweepFolderLock{d}, CaseError);
  }
  EXPECT_EQ(runSweep(p, d, o).ran, 2);  // released with its holder
  fs::remove_all(d);
}

TEST(Sweep, WithoutContinuationEachCaseIsAUnitAndTheCostliestRunsFirst) {
  const fs::path d = freshDir("units");
  fs::create_directories(d);
  const fs::path sweep_file = d / "two_ca.toml";
  std::ofstream(sweep_file) << "base_case = \"" << (kData / "tiny_rbc_duct.toml").string() << "\"\n"
                            << "set = [\"run.max_steps=100\"]\n[capillary_number]\nvalues = [0.3, 0.6]\n"
                            << "[confinement]\nvalues = [0.6, 0.7]\n";
  const SweepPlan p = loadSweep(sweep_file);
  const fs::path out = d / "out";
  SweepOptions o;
  o.snapshots = false;
  o.continuation = false;
  o.ranks = 2;
  o.rank = 1;
  o.run_token = "run-c";
  std::vector<std::string> started;
  o.log = [&](const std::string& line) {
    if (line.find(": started") != std::string::npos) started.push_back(line.substr(line.find("case-"), 9));
  };
  const SweepOutcome r = runSweep(p, out, o);
  EXPECT_EQ(r.ran, 4);
  // Steps per transit ~ cell radius / lattice velocity, and the velocity follows Ca: Ca 0.3
  // costs twice Ca 0.6, and the larger cell a little more. Index order would be 0, 1, 2, 3.
  EXPECT_EQ(started, (std::vector<std::string>{"case-0002", "case-0000", "case-0003", "case-0001"}));
  EXPECT_TRUE(fs::exists(out / ".claims" / "run-c" / "case-0000.piece-1"));
  // A second rank of the same run finds both claimed, and a single rank needs no token.
  o.rank = 0;
  EXPECT_EQ(runSweep(p, out, o).ran, 0);
  o.ranks = 1;
  o.run_token.clear();
  EXPECT_EQ(runSweep(p, out, o).skipped, 4);
  o.ranks = 2;
  EXPECT_THROW(runSweep(p, out, o), CaseError);  // several ranks, no shared token
  fs::remove_all(d);
}

}  // namespace
}  // namespace parachute::simapp
