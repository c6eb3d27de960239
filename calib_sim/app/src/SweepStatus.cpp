// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/simapp/SweepStatus.hpp"

#include <parachute/simapp/CaseConfig.hpp>
#include <parachute/simapp/CaseRunner.hpp>
#include <parachute/simapp/MeshQuality.hpp>
#include <parachute/simapp/RotatedViews.hpp>
#include <parachute/simapp/RunOutput.hpp>
#include <parachute/simapp/SurfaceBuilder.hpp>
#include <parachute/simapp/Sweep.hpp>

#include <cmath>
#include <cstdio>
#include <limits>

#include <nlohmann/json.hpp>

namespace parachute::simapp {
namespace {

namespace fs = std::filesystem;

nlohmann::json readOrThrow(const fs::path& file) {
  try {
    return readJson(file);
  } catch (const std::exception& e) {
    throw CaseError(std::string("sweep status: ") + e.what());
  }
}

double numberOr(const nlohmann::json& j, const char* key, double fallback) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}

}  // namespace

const char* toString(CaseState s) noexcept {
  switch (s) {
    case CaseState::not_started: return "not started";
    case CaseState::in_progress: return "in progress";
    case CaseState::steady: return "steady";
    case CaseState::unsteady: return "unsteady";
    case CaseState::diverged: return "diverged";
  }
  return "?";
}

int SweepProgress::count(CaseState state) const noexcept {
  int n = 0;
  for (const auto& c : cases) n += c.state == state ? 1 : 0;
  return n;
}

SweepProgress readSweepProgress(const fs::path& dir) {
  const fs::path sweep_file = dir / "sweep.json";
  if (!fs::exists(sweep_file)) throw CaseError("sweep status: '" + dir.string() + "' is not a sweep folder (no sweep.json)");
  const nlohmann::json sweep = readOrThrow(sweep_file);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SweepProgress out;
  out.name = sweep.value("name", std::string());
  if (!sweep.contains("cases") || !sweep["cases"].is_array())
    throw CaseError("sweep status: '" + sweep_file.string() + "' lists no cases");
  for (const auto& c : sweep["cases"]) {
    CaseProgress p;
    p.folder = c.value("folder", std::string());
    p.capillary_number = numberOr(c, "capillary_number", nan);
    p.size_confinement = numberOr(c, "size_confinement", nan);
    p.taylor_deformation = p.confinement = p.velocity_ratio = p.residual = p.confirmation_ta_change =
        p.self_gap_lu = nan;
    const fs::path case_dir = dir / p.folder;
    p.pieces = earlierPieces(case_dir);
    double earlier_transits = 0.0;
    bool after_steady_piece = false;
    if (p.pieces > 0) {
      const nlohmann::json last = readOrThrow(case_dir / ("summary-" + std::to_string(p.pieces) + ".json"));
      earlier_transits = numberOr(last, "transits_total", numberOr(last, "transits", 0.0));
      after_steady_piece = last.value("status", std::string()) == "steady";
    }
    nlohmann::json record;
    if (fs::exists(case_dir / "summary.json")) {
      record = readOrThrow(case_dir / "summary.json");
      ++p.pieces;
      const std::string status = record.value("status", std::string());
      p.state = status == "diverged"                  ? CaseState::diverged
                : steadyUnderTheDuctCriterion(record) ? CaseState::steady
                                                      : CaseState::unsteady;
      p.transits = numberOr(record, "transits_total", earlier_transits + numberOr(record, "transits", 0.0));
      if (p.state == CaseState::unsteady) p.stop_reason = record.value("stop_reason", std::string());
      if (record.contains("confirmation")) {
        p.confirmation_ta_change = confirmationChange(record["confirmation"]).taylor_deformation;
        p.confirmation_agrees = confirmationAgrees(record["confirmation"], SweepOptions{}.confirm_tolerance);
      }
    } else if (fs::exists(case_dir / kProgressShapeFile)) {
      record = readOrThrow(case_dir / kProgressShapeFile);
      p.state = CaseState::in_progress;
      p.confirming = after_steady_piece;
      p.transits = earlier_transits + numberOr(record, "transits", 0.0);
      p.written_utc = record.value("written_utc", std::string());
    } else if (p.pieces > 0) {
      // An extension (or confirmation) that has begun and not yet written a progress shape, or
      // was stopped before it did (the next sweep run puts its last piece back and goes on).
      p.state = CaseState::in_progress;
      p.confirming = after_steady_piece;
      p.transits = earlier_transits;
      out.cases.push_back(p);
      continue;
    } else {
      out.cases.push_back(p);
      continue;
    }
    if (p.state != CaseState::diverged) {
      const NodeShape shape = nodeShapeOf(record);
      p.taylor_deformation = shape.taylor_deformation;
      p.confinement = shape.confinement;
      p.velocity_ratio = numberOr(record, "velocity_ratio", nan);
      p.residual = numberOr(record, "residual", nan);
    }
    if (p.state == CaseState::steady || p.state == CaseState::unsteady) {
      if (const auto gap = selfGapOfFinishedCase(record, case_dir)) {
        p.self_gap_lu = gap->lattice_units;
        p.self_gap_capped = gap->capped;
      }
    }
    out.cases.push_back(p);
  }
  return out;
}

std::vector<std::string> describeSweepProgress(const SweepProgress& s) {
  std::vector<std::string> lines;
  char buf[512];
  std::snprintf(buf, sizeof buf, "%-10s %8s %6s  %-12s %6s %8s %7s %7s %9s %9s %8s  %-16s %-10s %s", "case", "Ca",
                "size", "state", "pieces", "transits", "Ta", "eps", "U_cell/U", "residual", "self gap", "confirm",
                "stopped by", "progress written");
  lines.emplace_back(buf);
  auto num = [](double v, const char* f) {
    char b[32];
    if (std::isfinite(v)) std::snprintf(b, sizeof b, f, v);
    else std::snprintf(b, sizeof b, "-");
    return std::string(b);
  };
  // An unsteady piece ended at one of the case's limits: the transits (still relaxing) or the
  // wall time (the machine was slow or the rank stopped; the piece may be short of its transits).
  auto stoppedBy = [](const std::string& reason) -> std::string {
    if (reason == "max_transits") return "transits";
    if (reason == "max_wall_seconds") return "wall time";
    if (reason == "max_steps") return "steps";
    return reason;
  };
  for (const auto& c : s.cases) {
    const bool started = c.state != CaseState::not_started;
    // The confirmation: running, or the node's Ta change from the steady piece, in per cent,
    // and whether it confirmed the case or moved it further than the tolerance.
    const std::string confirm = c.confirming ? "running"
                                : std::isfinite(c.confirmation_ta_change)
                                    ? "Ta " + num(100.0 * c.confirmation_ta_change, "%+.2f") + "% " +
                                          (c.confirmation_agrees ? "agrees" : "moved")
                                    : "";
    const std::string self_gap = num(c.self_gap_lu, c.self_gap_capped ? ">%.0f" : "%.2f");
    std::snprintf(buf, sizeof buf, "%-10s %8.4g %6.3g  %-12s %6s %8s %7s %7s %9s %9s %8s  %-16s %-10s %s",
                  c.folder.c_str(), c.capillary_number, c.size_confinement, toString(c.state),
                  started ? std::to_string(c.pieces).c_str() : "-", started ? num(c.transits, "%.1f").c_str() : "-",
                  num(c.taylor_deformation, "%.4f").c_str(), num(c.confinement, "%.4f").c_str(),
                  num(c.velocity_ratio, "%.4f").c_str(), num(c.residual, "%.1e").c_str(), self_gap.c_str(),
                  confirm.c_str(),
                  stoppedBy(c.stop_reason).c_str(), c.written_utc.c_str());
    lines.emplace_back(buf);
  }
  const int total = static_cast<int>(s.cases.size());
  std::snprintf(buf, sizeof buf,
                "sweep '%s': %d cases: %d steady, %d unsteady (to extend with --extend-unsteady), %d diverged, "
                "%d in progress, %d not started; the surface needs all %d steady (or, with surface "
                "--exclude-unsteady-after N / --exclude-diverged, the unsteady ones after N pieces and the "
                "diverged ones past retrying left out)",
                s.name.c_str(), total, s.count(CaseState::steady), s.count(CaseState::unsteady),
                s.count(CaseState::diverged), s.count(CaseState::in_progress), s.count(CaseState::not_started), total);
  lines.emplace_back(buf);
  return lines;
}

}  // namespace parachute::simapp
