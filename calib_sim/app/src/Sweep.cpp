// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/simapp/Sweep.hpp"

#include <parachute/Version.hpp>
#include <parachute/simapp/CaseRunner.hpp>
#include <parachute/simapp/CaseSetup.hpp>
#include <parachute/simapp/RunOutput.hpp>
#include <parachute/simapp/SurfaceBuilder.hpp>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <toml++/toml.h>

namespace parachute::simapp {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw CaseError("sweep '" + source + "': " + what);
}

std::vector<double> readAxis(const toml::node* node, const std::string& key, const std::string& source) {
  if (!node) fail(source, "missing table [" + key + "] (values = [...] or from/to/count/spacing)");
  const toml::table* t = node->as_table();
  if (!t) fail(source, "'" + key + "' must be a table with values = [...] or from/to/count/spacing");
  for (auto&& [k, v] : *t) {
    const std::string name(k.str());
    if (name != "values" && name != "from" && name != "to" && name != "count" && name != "spacing") {
      fail(source, "unknown key '" + key + "." + name + "' (expected values, or from, to, count, spacing)");
    }
  }
  std::vector<double> out;
  if (const toml::array* values = t->get_as<toml::array>("values")) {
    if (t->contains("from") || t->contains("to") || t->contains("count") || t->contains("spacing")) {
      fail(source, "'" + key + "': give either values or from/to/count, not both");
    }
    for (const auto& v : *values) {
      if (!(v.is_floating_point() || v.is_integer())) fail(source, "'" + key + ".values' must be numbers");
      out.push_back(*v.value<double>());
    }
  } else {
    const std::optional<double> from_v = t->get("from") ? t->get("from")->value<double>() : std::nullopt;
    const std::optional<double> to_v = t->get("to") ? t->get("to")->value<double>() : std::nullopt;
    const std::optional<std::int64_t> count_v =
        t->get("count") ? t->get("count")->value<std::int64_t>() : std::nullopt;
    if (!from_v || !to_v || !count_v) fail(source, "'" + key + "' needs values = [...] or from, to and count");
    const double from_x = *from_v, to_x = *to_v;
    const std::int64_t count_x = *count_v;
    const double* from = &from_x;
    const double* to = &to_x;
    const std::int64_t* count = &count_x;
    const std::string spacing = t->get("spacing") ? t->get("spacing")->value_or(std::string("?")) : "linear";
    if (spacing != "log" && spacing != "linear") {
      fail(source, "'" + key + ".spacing' = '" + spacing + "' must be log or linear");
    }
    if (*count < 1 || *count > 1000) fail(source, "'" + key + ".count' = " + std::to_string(*count) + " must be in [1, 1000]");
    if (spacing == "log" && (*from <= 0.0 || *to <= 0.0)) fail(source, "'" + key + "': log spacing needs from, to > 0");
    for (std::int64_t i = 0; i < *count; ++i) {
      const double w = *count == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(*count - 1);
      out.push_back(spacing == "log" ? std::exp(std::log(*from) + w * (std::log(*to) - std::log(*from)))
                                     : *from + w * (*to - *from));
    }
  }
  if (out.empty()) fail(source, "'" + key + "' has no values");
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!std::isfinite(out[i]) || out[i] <= 0.0) fail(source, "'" + key + "' values must be finite and > 0");
    if (i > 0 && !(out[i] > out[i - 1])) fail(source, "'" + key + "' values must be strictly increasing");
  }
  return out;
}

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Transits as the log shows them.
std::string transitsText(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

std::string clockIn(double seconds) {
  const std::time_t t = std::time(nullptr) + static_cast<std::time_t>(seconds);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[16];
  std::strftime(buf, sizeof buf, "%H:%M UTC", &tm);
  return buf;
}

std::string duration(double s) {
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(std::fmod(s, 3600) / 60));
  } else {
    std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(std::fmod(s, 60)));
  }
  return buf;
}

// "pid N on HOST": who holds a claim or the folder lock, for a person reading the file.
std::string thisProcess() {
  char host[256] = "?";
  ::gethostname(host, sizeof host - 1);
  return "pid " + std::to_string(::getpid()) + " on " + host;
}

// The units of work this run's ranks have claimed: DIR/.claims/<token>/<unit>, each created
// with O_EXCL, so exactly one rank gets it (Sweep.hpp).
class WorkClaims {
 public:
  WorkClaims(const fs::path& sweep_dir, const std::string& token, int rank)
      : folder_(sweep_dir / ".claims" / token), rank_(rank) {
    fs::create_directories(folder_);
  }

  /// True when this rank now owns `unit`; false when another rank of this run has it.
  bool take(const std::string& unit) const {
    const fs::path file = folder_ / unit;
    const int fd = ::open(file.c_str(), O_CREAT | O_EXCL | O_WRONLY, 0644);
    if (fd < 0) {
      if (errno == EEXIST) return false;
      throw CaseError("cannot create the sweep claim " + file.string() + ": " + std::strerror(errno));
    }
    const std::string who = "rank " + std::to_string(rank_) + " " + thisProcess() + "\n";
    const ssize_t written = ::write(fd, who.data(), who.size());
    ::close(fd);
    (void)written;  // the file's existence is the claim; its text is for a person looking
    return true;
  }

  bool taken(const std::string& unit) const { return fs::exists(folder_ / unit); }

  /// Rank 0: the claims of earlier (killed) runs, which hold nothing any more.
  static void removeOthers(const fs::path& sweep_dir, const std::string& token) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(sweep_dir / ".claims", ec)) {
      if (e.path().filename() != token && e.path().filename() != "lock") fs::remove_all(e.path(), ec);
    }
  }

 private:
  fs::path folder_;
  int rank_;
};

// An extension that was interrupted (killed, out of time) has already moved the previous piece's
// summary.json, run.log and final_shape.json to their "-K" names and not written new ones yet. Put
// the latest piece back, so that the case is again a finished piece that --extend-unsteady
// continues, instead of a case that starts again from rest (and later overwrites summary-K).
// An extension that left a progress_shape.json is not put back: it goes on from there.
void recoverInterruptedExtension(const fs::path& case_dir) {
  if (fs::exists(case_dir / "summary.json") || fs::exists(case_dir / kProgressShapeFile)) return;
  const int k = earlierPieces(case_dir);
  if (k == 0) return;
  const std::string n = std::to_string(k);
  if (!fs::exists(case_dir / ("final_shape-" + n + ".json"))) return;
  fs::rename(case_dir / ("final_shape-" + n + ".json"), case_dir / "final_shape.json");
  std::error_code ec;
  fs::rename(case_dir / ("run-" + n + ".log"), case_dir / "run.log", ec);  // replaces the interrupted log
  fs::rename(case_dir / ("summary-" + n + ".json"), case_dir / "summary.json");  // last: marks it finished
}

// The earlier_runs list of a case whose piece k_run is `previous` (its summary.json): the
// pieces before it, then a record of it.
nlohmann::json earlierRunsThrough(const nlohmann::json& previous, std::size_t k_run) {
  nlohmann::json earlier = previous.value("earlier_runs", nlohmann::json::array());
  earlier.push_back({{"status", previous.value("status", std::string())},
                     {"steps", previous.value("steps", 0)}, {"transits", previous.value("transits", 0.0)},
                     {"taylor_deformation", previous.value("taylor_deformation", 0.0)},
                     {"velocity_ratio", previous.value("velocity_ratio", 0.0)},
                     {"residual", previous.value("residual", 0.0)},
                     {"stop_reason", previous.value("stop_reason", std::string())},
                     {"git_commit", previous.value("git_commit", std::string())},
                     {"summary", "summary-" + std::to_string(k_run) + ".json"}});
  // The views a confirmation compares (confirmationRecord), where the piece recorded them.
  for (const char* key : {"taylor_deformation_xz", "confinement", "confinement_xz"}) {
    if (previous.contains(key)) earlier.back()[key] = previous[key];
  }
  return earlier;
}

// True if finished; throws if finished with other parameters.
bool finishedAndMatching(const fs::path& dir, const SweepPlan& plan, const SweepCase& c) {
  const fs::path file = dir / c.folder / "summary.json";
  if (!fs::exists(file)) return false;
  nlohmann::json s;
  try {
    s = readJson(file);
  } catch (const std::exception&) {
    return false;  // unreadable: run it again
  }
  const nlohmann::json expected = toJson(plan.caseConfig(c));
  if (!s.contains("parameters") || s["parameters"] != expected) {
    throw CaseError("sweep '" + plan.source + "': " + file.string() +
                    " was run with other parameters than this sweep's; use a fresh --out folder or remove it");
  }
  return true;
}

// A finished case that stopped unsteady at a limit (not diverged), or was called steady by the
// older criterion (x-y Ta and U_cell only), and left its final shape, with fewer than
// max_pieces pieces (0: no bound).
bool extendable(const fs::path& dir, const SweepCase& c, int max_pieces) {
  if (max_pieces > 0 && earlierPieces(dir / c.folder) + 1 >= max_pieces) return false;
  const nlohmann::json s = readJson(dir / c.folder / "summary.json");
  const std::string status = s.value("status", std::string());
  const bool continue_it = status == "unsteady" || (status == "steady" && !steadyUnderTheDuctCriterion(s));
  return continue_it && fs::exists(dir / c.folder / "final_shape.json");
}

// Whether the case is one of confirm_cases.
bool namedForConfirmation(const SweepCase& c, const SweepOptions& o) {
  return std::find(o.confirm_cases.begin(), o.confirm_cases.end(), c.folder) != o.confirm_cases.end();
}

// A steady case named in confirm_cases, with its final shape, that is not confirmed yet: no
// earlier piece was steady (its first confirmation), or its steady piece is not a confirmation
// that agrees with the steady piece before it (SweepOptions::confirm_tolerance) and the piece
// budget allows one more.
bool confirmable(const fs::path& dir, const SweepCase& c, const SweepOptions& o) {
  if (!namedForConfirmation(c, o)) return false;
  const nlohmann::json s = readJson(dir / c.folder / "summary.json");
  if (s.value("status", std::string()) != "steady" || !steadyUnderTheDuctCriterion(s)) return false;
  if (!fs::exists(dir / c.folder / "final_shape.json")) return false;
  if (s.contains("confirmation") && confirmationAgrees(s["confirmation"], o.confirm_tolerance)) return false;
  const auto earlier = s.value("earlier_runs", nlohmann::json::array());
  const bool earlier_steady = std::any_of(earlier.begin(), earlier.end(), [](const nlohmann::json& e) {
    return e.value("status", std::string()) == "steady";
  });
  if (!earlier_steady) return true;
  return o.max_pieces <= 0 || earlierPieces(dir / c.folder) + 1 < o.max_pieces;
}

// A diverged case that retry_diverged takes on again: it left a progress shape, and it has not
// been retried before (no diverged-1.json).
bool retryable(const fs::path& dir, const SweepCase& c, const SweepOptions& o) {
  if (!o.retry_diverged) return false;
  const fs::path case_dir = dir / c.folder;
  if (!fs::exists(case_dir / kProgressShapeFile) || fs::exists(case_dir / "diverged-1.json")) return false;
  return readJson(case_dir / "summary.json").value("status", std::string()) == "diverged";
}

// A finished case that this run goes on with: extended (unsteady) or confirmed (steady).
bool continuable(const fs::path& dir, const SweepCase& c, const SweepOptions& o) {
  return (o.extend_unsteady && extendable(dir, c, o.max_pieces)) || confirmable(dir, c, o);
}

// How far a confirmation piece moved the observables from the steady piece it went on from.
nlohmann::json confirmationRecord(const nlohmann::json& steady_piece, const nlohmann::json& now, double transits) {
  nlohmann::json out = {{"piece_min_transits", transits},
                        {"steady_piece", steady_piece.value("summary", std::string())}};
  for (const char* key : {"taylor_deformation", "taylor_deformation_xz", "confinement", "confinement_xz",
                          "velocity_ratio"}) {
    if (!steady_piece.contains(key) || !now.contains(key)) continue;
    const double before = steady_piece.at(key).get<double>(), after = now.at(key).get<double>();
    out[key] = {{"before", before}, {"after", after},
                {"relative_change", before != 0.0 ? (after - before) / std::fabs(before) : 0.0}};
  }
  return out;
}

}  // namespace

ConfirmationChange confirmationChange(const nlohmann::json& confirmation) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto relative = [](double before, double after) {
    return before != 0.0 ? (after - before) / std::fabs(before) : 0.0;
  };
  // The views of each side as a summary holds them, for nodeShapeOf.
  const auto side = [&](const char* when) {
    nlohmann::json views;
    for (const char* key : {"taylor_deformation", "taylor_deformation_xz", "confinement", "confinement_xz"}) {
      if (confirmation.contains(key) && confirmation[key].contains(when)) views[key] = confirmation[key][when];
    }
    return views;
  };
  const nlohmann::json before = side("before"), after = side("after");
  ConfirmationChange out{nan, nan, nan};
  if (before.contains("taylor_deformation") && after.contains("taylor_deformation")) {
    const NodeShape b = nodeShapeOf(before), a = nodeShapeOf(after);
    out.taylor_deformation = relative(b.taylor_deformation, a.taylor_deformation);
    if (before.contains("confinement") && after.contains("confinement"))
      out.confinement = relative(b.confinement, a.confinement);
  }
  if (confirmation.contains("velocity_ratio")) {
    const nlohmann::json& q = confirmation["velocity_ratio"];
    if (q.contains("before") && q.contains("after"))
      out.velocity_ratio = relative(q["before"].get<double>(), q["after"].get<double>());
  }
  return out;
}

bool confirmationAgrees(const nlohmann::json& confirmation, double tolerance) {
  const ConfirmationChange c = confirmationChange(confirmation);
  for (const double change : {c.taylor_deformation, c.confinement, c.velocity_ratio}) {
    if (std::isfinite(change) && !(std::fabs(change) <= tolerance)) return false;
  }
  return true;
}

namespace {

// The refinement pass of SweepOptions::refine_resolutions (declared before runSweep uses it).
template <class Say>
void refineSteadyCases(const SweepPlan& plan, const fs::path& dir, const SweepOptions& o, const WorkClaims& claims,
                       Say& say, SweepOutcome& out) {
  for (const int resolution : o.refine_resolutions) {
    for (const auto& c : plan.cases) {
      const fs::path case_dir = dir / c.folder;
      if (!fs::exists(case_dir / "summary.json") || !fs::exists(case_dir / "final_shape.json")) continue;
      if (!steadyUnderTheDuctCriterion(readJson(case_dir / "summary.json"))) continue;
      const CaseConfig base = plan.caseConfig(c);
      if (resolution <= base.resolution) {
        throw CaseError("sweep '" + plan.source + "': --refine " + std::to_string(resolution) +
                        " is not finer than the cases' resolution " + std::to_string(base.resolution));
      }
      const fs::path refine_dir = case_dir / ("refine-" + std::to_string(resolution));
      if (fs::exists(refine_dir / "summary.json")) continue;
      if (!claims.take("refine-" + std::to_string(resolution) + "-" + c.folder)) continue;
      std::vector<std::string> overrides = plan.overrides;
      overrides.push_back("capillary_number=" + number(c.capillary_number));
      overrides.push_back("confinement=" + number(c.confinement));
      overrides.push_back("name=\"" + plan.name + "/" + c.folder + "/refine-" + std::to_string(resolution) + "\"");
      overrides.push_back("resolution=" + std::to_string(resolution));
      fs::create_directories(refine_dir);
      std::ofstream log(refine_dir / "run.log", std::ios::trunc);
      RunOptions ro;
      ro.threads = o.threads;
      ro.snapshots = o.snapshots;
      ro.log = [&log](const std::string& line) { log << line << std::endl; };
      ro.initial_shape = case_dir / "final_shape.json";
      ro.initial_shape_label = "steady shape of " + c.folder;
      const auto t0 = std::chrono::steady_clock::now();
      std::string result;
      try {
        const nlohmann::json s = runCase(makeSetup(loadCase(plan.base_case, overrides)), refine_dir, ro);
        char buf[200];
        std::snprintf(buf, sizeof buf, "%s Ta %.4f U_cell/U %.4f", s.value("status", "?").c_str(),
                      s.value("taylor_deformation", 0.0), s.value("velocity_ratio", 0.0));
        result = buf;
      } catch (const SimulationError& e) {
        log << "diverged: " << e.what() << std::endl;
        writeJsonAtomically(refine_dir / "summary.json",
                            {{"status", "diverged"}, {"steady", false}, {"error", e.what()}, {"steps", e.step()}});
        result = std::string("DIVERGED: ") + e.what();
      }
      ++out.refined;
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      char line[400];
      std::snprintf(line, sizeof line, "%s/refine-%d %s in %.0f s", c.folder.c_str(), resolution, result.c_str(), wall);
      say(line);
    }
  }
}

}  // namespace

SweepFolderLock::SweepFolderLock(const fs::path& sweep_dir) {
  const fs::path file = sweep_dir / ".claims" / "lock";
  fs::create_directories(file.parent_path());
  fd_ = ::open(file.c_str(), O_CREAT | O_RDWR, 0644);
  if (fd_ < 0) throw CaseError("cannot open the sweep lock " + file.string() + ": " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int why = errno;
    std::string holder(200, '\0');
    const ssize_t n = ::pread(fd_, holder.data(), holder.size(), 0);
    holder.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    while (!holder.empty() && holder.back() == '\n') holder.pop_back();
    ::close(fd_);
    throw CaseError(sweep_dir.string() + " is in use by another sweep run (" +
                    (why == EWOULDBLOCK ? "it holds " + file.string() + (holder.empty() ? "" : ", " + holder)
                                        : std::string(std::strerror(why))) +
                    "); one sweep at a time may run into a folder");
  }
  const std::string who = thisProcess() + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    const ssize_t written = ::pwrite(fd_, who.data(), who.size(), 0);
    (void)written;  // the lock is the flock; the text is for the message above
  }
}

SweepFolderLock::~SweepFolderLock() { ::close(fd_); }

std::string newSweepRunToken() {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::system_clock::now().time_since_epoch()).count();
  return std::to_string(ns) + "-" + std::to_string(::getpid());
}

CaseConfig SweepPlan::caseConfig(const SweepCase& c) const {
  std::vector<std::string> o = overrides;
  o.push_back("capillary_number=" + number(c.capillary_number));
  o.push_back("confinement=" + number(c.confinement));
  o.push_back("name=\"" + name + "/" + c.folder + "\"");
  return loadCase(base_case, o);
}

nlohmann::json SweepPlan::toJson() const {
  nlohmann::json cases_json = nlohmann::json::array();
  for (const auto& c : cases) {
    cases_json.push_back({{"index", c.index}, {"folder", c.folder}, {"size_index", c.size_index},
                          {"ca_index", c.ca_index}, {"capillary_number", c.capillary_number},
                          {"size_confinement", c.confinement}});
  }
  nlohmann::json base = nlohmann::json::object();
  if (!cases.empty()) base = simapp::toJson(caseConfig(cases.front()));
  return {{"format", "parachute-sweep"},
          {"format_version", 1},
          {"name", name},
          {"description", description},
          {"source", source},
          {"base_case", base_case.string()},
          {"overrides", overrides},
          {"capillary_axis", capillary_axis},
          {"size_axis", size_axis},
          {"first_case_parameters", base},
          {"cases", cases_json}};
}

SweepPlan loadSweep(const fs::path& file, const std::vector<std::string>& cli_overrides) {
  SweepPlan plan;
  plan.source = file.string();
  if (!fs::is_regular_file(file)) fail(plan.source, "file not found");
  toml::table t;
  try {
    t = toml::parse_file(plan.source);
  } catch (const toml::parse_error& e) {
    fail(plan.source, "TOML syntax error at line " + std::to_string(e.source().begin.line) + ": " +
                          std::string(e.description()));
  }
  for (auto&& [k, v] : t) {
    const std::string key(k.str());
    static const char* known[] = {"base_case", "name", "description", "set", "capillary_number", "confinement"};
    if (std::find(std::begin(known), std::end(known), key) == std::end(known)) {
      fail(plan.source, "unknown key '" + key +
                            "' (expected base_case, name, description, set, [capillary_number], [confinement])");
    }
  }
  const auto base = t["base_case"].value<std::string>();
  if (!base) fail(plan.source, "missing base_case = \"<case file>\"");
  plan.base_case = fs::path(*base).is_absolute() ? fs::path(*base) : file.parent_path() / *base;
  plan.name = t["name"].value_or(file.stem().string());
  plan.description = t["description"].value_or(std::string());
  if (const toml::node* set = t.get("set")) {
    const toml::array* arr = set->as_array();
    if (!arr) fail(plan.source, "'set' must be an array of \"key=value\" strings");
    for (const auto& v : *arr) {
      if (!v.is_string()) fail(plan.source, "'set' must be an array of \"key=value\" strings");
      plan.overrides.push_back(*v.value<std::string>());
    }
  }
  plan.overrides.insert(plan.overrides.end(), cli_overrides.begin(), cli_overrides.end());
  plan.capillary_axis = readAxis(t.get("capillary_number"), "capillary_number", plan.source);
  plan.size_axis = readAxis(t.get("confinement"), "confinement", plan.source);
  int index = 0;
  for (std::size_t i = 0; i < plan.size_axis.size(); ++i) {
    for (std::size_t j = 0; j < plan.capillary_axis.size(); ++j) {
      SweepCase c;
      c.index = index++;
      c.size_index = static_cast<int>(i);
      c.ca_index = static_cast<int>(j);
      c.capillary_number = plan.capillary_axis[j];
      c.confinement = plan.size_axis[i];
      char folder[32];
      std::snprintf(folder, sizeof folder, "case-%04d", c.index);
      c.folder = folder;
      plan.cases.push_back(c);
    }
  }
  // Every grid point must be a valid case before anything runs.
  for (const auto& c : plan.cases) {
    try {
      const CaseConfig cfg = plan.caseConfig(c);
      if (cfg.kind != CaseKind::rbc_duct && cfg.kind != CaseKind::capsule_shear) {
        fail(plan.source, "base case kind '" + std::string(toString(cfg.kind)) +
                              "' has no capillary_number/confinement to sweep");
      }
      (void)makeSetup(cfg);
    } catch (const CaseError& e) {
      fail(plan.source, c.folder + " (Ca " + number(c.capillary_number) + ", eps " + number(c.confinement) +
                            "): " + e.what());
    }
  }
  return plan;
}

bool caseFinished(const fs::path& dir, const SweepCase& c) {
  const fs::path file = dir / c.folder / "summary.json";
  if (!fs::exists(file)) return false;
  try {
    (void)readJson(file);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

SweepOutcome runSweep(const SweepPlan& plan, const fs::path& dir, const SweepOptions& o) {
  const auto say = [&](const std::string& line) {
    if (o.log) o.log("[sweep " + std::to_string(o.rank) + "/" + std::to_string(o.ranks) + "] " + line);
  };
  for (const std::string& name : o.confirm_cases) {
    if (std::none_of(plan.cases.begin(), plan.cases.end(), [&](const SweepCase& c) { return c.folder == name; })) {
      throw CaseError("sweep '" + plan.source + "': --confirm names '" + name + "', which is not a case of this sweep (" +
                      plan.cases.front().folder + " ... " + plan.cases.back().folder + ")");
    }
  }
  if (!o.confirm_cases.empty() && !(o.confirm_transits > 0.0)) {
    throw CaseError("sweep '" + plan.source + "': --confirm-transits " + number(o.confirm_transits) + " is not positive");
  }
  if (!o.confirm_cases.empty() && !(o.confirm_tolerance > 0.0 && o.confirm_tolerance < 1.0)) {
    throw CaseError("sweep '" + plan.source + "': --confirm-tolerance " + number(o.confirm_tolerance) +
                    " is not a relative change between 0 and 1");
  }
  fs::create_directories(dir);
  const nlohmann::json plan_json = plan.toJson();
  const fs::path sweep_file = dir / "sweep.json";
  if (fs::exists(sweep_file)) {
    const nlohmann::json old = readJson(sweep_file);
    for (const char* key : {"capillary_axis", "size_axis", "cases", "first_case_parameters"}) {
      if (old.value(key, nlohmann::json()) != plan_json[key]) {
        throw CaseError("sweep '" + plan.source + "': " + dir.string() + " holds a different sweep ('" + key +
                        "' differs); use a fresh --out folder");
      }
    }
  } else if (o.rank == 0) {
    writeJsonAtomically(sweep_file, plan_json);
  }

  if (o.run_token.empty() && o.ranks > 1) {
    throw CaseError("sweep '" + plan.source + "': " + std::to_string(o.ranks) +
                    " ranks need one run token shared by all of them (SweepOptions::run_token)");
  }
  const std::string token = o.run_token.empty() ? newSweepRunToken() : o.run_token;
  std::optional<SweepFolderLock> folder_lock;
  if (o.rank == 0) {
    if (o.lock_folder) folder_lock.emplace(dir);
    WorkClaims::removeOthers(dir, token);
  }
  const WorkClaims claims(dir, token, o.rank);

  SweepOutcome out;
  out.total = static_cast<int>(plan.cases.size());
  // The cost of a case: its estimated steps per transit (the lattice velocity follows Ca at a
  // fixed stiffness number), since the transits to steady are alike; the ETA uses it too.
  std::vector<double> weight(plan.cases.size(), 0.0);
  for (const auto& c : plan.cases) {
    try {
      weight[static_cast<std::size_t>(c.index)] = std::max(1.0, makeSetup(plan.caseConfig(c)).estimated_transit_steps);
    } catch (const std::exception&) {
      // the case will fail when it runs, and say why; it costs nothing here
    }
  }
  // The units of one round: what is left to do, read without changing anything. Cases without
  // a summary (first pieces, killed pieces, interrupted extensions) and, with extend_unsteady,
  // the unsteady ones under max_pieces. With continuation a first piece belongs to its size
  // column's unit, in decreasing Ca, so a case can start from the steady shape of the next larger
  // Ca in its column (at the largest Ca the flow turns the resting disc into a parachute
  // fastest); otherwise, and for every extension, a case is a unit of its own. A unit's claim
  // names the piece it runs, so that a case that ends unsteady can be claimed again, for its next
  // piece, in a later round. First pieces before extensions, each largest cost first, so the
  // last units to start are short ones and the ranks finish close together. An interrupted
  // extension is put back together only by the rank that claims it.
  struct Unit {
    std::string claim;
    std::vector<const SweepCase*> cases;
    double weight = 0.0;
    bool extension = false;
  };
  const auto unitsLeft = [&](int* finished) {
    std::vector<Unit> units;
    for (const auto& c : plan.cases) {
      const bool done = finishedAndMatching(dir, plan, c);
      const bool retry = done && retryable(dir, c, o);
      const bool extension = done && !retry && continuable(dir, c, o);
      if (done && !extension && !retry) {
        if (finished) ++*finished;
        continue;
      }
      const int piece = earlierPieces(dir / c.folder) + (done && !retry ? 2 : 1);
      const std::string claim = retry ? c.folder + ".retry-1"
                                : o.continuation && piece == 1 ? "column-" + std::to_string(c.size_index)
                                                               : c.folder + ".piece-" + std::to_string(piece);
      auto u = std::find_if(units.begin(), units.end(), [&](const Unit& x) { return x.claim == claim; });
      if (u == units.end()) u = units.insert(units.end(), Unit{claim, {}, 0.0, extension});
      u->cases.push_back(&c);
      u->weight += weight[static_cast<std::size_t>(c.index)];
    }
    for (Unit& u : units) {
      std::stable_sort(u.cases.begin(), u.cases.end(),
                       [](const SweepCase* a, const SweepCase* b) { return a->ca_index > b->ca_index; });
    }
    std::stable_sort(units.begin(), units.end(), [](const Unit& a, const Unit& b) {
      return a.extension != b.extension ? !a.extension : a.weight > b.weight;
    });
    return units;
  };
  std::vector<Unit> units = unitsLeft(&out.skipped);
  std::size_t cases_left = 0;
  for (const Unit& u : units) cases_left += u.cases.size();
  say(std::to_string(out.total) + " cases, " + std::to_string(out.skipped) + " finished before (skipped), " +
      std::to_string(cases_left) + " to run in " + std::to_string(units.size()) + " claimable unit(s), " +
      std::to_string(o.threads) + " thread(s) per rank" + (o.continuation ? ", continuation along Ca" : "") +
      (o.extend_unsteady ? ", extending unsteady cases up to " + std::to_string(o.max_pieces) + " pieces" : ""));

  // The ETA: this rank's seconds per unit of estimated cost so far, times the cost of the units
  // nobody has claimed yet, shared by the ranks (the units in progress are not counted).
  double spent = 0.0, weight_done = 0.0;
  const auto runOne = [&](const SweepCase& c) {
    const fs::path case_dir = dir / c.folder;
    fs::create_directories(case_dir);
    recoverInterruptedExtension(case_dir);
    // A diverged case taken on again: its diverged summary is kept aside, and the case resumes
    // from its progress shape below, as a killed one does.
    nlohmann::json divergence;
    if (fs::exists(case_dir / "summary.json") && retryable(dir, c, o)) {
      divergence = readJson(case_dir / "summary.json");
      fs::rename(case_dir / "summary.json", case_dir / "diverged-1.json");
      ++out.retried;
    }
    bool extending = false, confirming = false;
    if (finishedAndMatching(dir, plan, c)) {
      confirming = confirmable(dir, c, o);
      extending = confirming || (o.extend_unsteady && extendable(dir, c, o.max_pieces));
      if (!extending) {  // an interrupted extension, put back, and this run does not extend it
        say(c.folder + ": the interrupted extension was put back to its last finished piece");
        return;
      }
    }
    nlohmann::json earlier = nlohmann::json::array();
    double transits_before = 0.0;
    const fs::path progress = case_dir / kProgressShapeFile;
    RunOptions::ResumePoint resume;
    if (extending) {
      std::error_code stale;
      fs::remove(progress, stale);
      const nlohmann::json previous = readJson(case_dir / "summary.json");
      transits_before = previous.value("transits_total", previous.value("transits", 0.0));
      const std::size_t k_run = previous.value("earlier_runs", nlohmann::json::array()).size() + 1;
      earlier = earlierRunsThrough(previous, k_run);
      fs::rename(case_dir / "summary.json", case_dir / ("summary-" + std::to_string(k_run) + ".json"));
      std::error_code ec;
      fs::rename(case_dir / "run.log", case_dir / ("run-" + std::to_string(k_run) + ".log"), ec);
      const fs::path own = case_dir / ("final_shape-" + std::to_string(k_run) + ".json");
      fs::rename(case_dir / "final_shape.json", own);
      // The piece's time series too, with the parts of its interruptions, so that the next
      // piece's own (and its parts) do not overwrite them: timeseries-<k>[-part-<j>].h5.
      fs::rename(case_dir / "timeseries.h5", case_dir / ("timeseries-" + std::to_string(k_run) + ".h5"), ec);
      for (int j = 1; fs::exists(case_dir / ("timeseries-part-" + std::to_string(j) + ".h5")); ++j) {
        fs::rename(case_dir / ("timeseries-part-" + std::to_string(j) + ".h5"),
                   case_dir / ("timeseries-" + std::to_string(k_run) + "-part-" + std::to_string(j) + ".h5"), ec);
      }
      ++(confirming ? out.confirmed : out.extended);
    } else if (fs::exists(progress)) {
      // Killed part-way (a first piece, or an extension): go on from the last progress shape.
      try {
        resume = resumePointFrom(progress);
      } catch (const std::exception& e) {
        throw CaseError("sweep '" + plan.source + "': " + e.what() + "; remove it to run the case again from rest");
      }
      if (resume.parameters != toJson(plan.caseConfig(c))) {
        throw CaseError("sweep '" + plan.source + "': " + progress.string() +
                        " was written with other parameters than this sweep's; remove it to run the case from rest");
      }
      const auto pieces = static_cast<std::size_t>(earlierPieces(case_dir));
      if (pieces > 0) {  // an interrupted extension: its pieces so far, as the extension had them
        const nlohmann::json previous = readJson(case_dir / ("summary-" + std::to_string(pieces) + ".json"));
        transits_before = previous.value("transits_total", previous.value("transits", 0.0));
        earlier = earlierRunsThrough(previous, pieces);
        // An interrupted confirmation goes on as one: the piece it continues was steady and named.
        confirming = previous.value("status", std::string()) == "steady" && namedForConfirmation(c, o);
      }
      std::error_code none;
      fs::rename(case_dir / "timeseries.h5",
                 case_dir / ("timeseries-part-" + std::to_string(resume.resumed.size() + 1) + ".h5"), none);
      ++out.resumed;
    }
    std::ofstream log(case_dir / "run.log", resume.active ? std::ios::app : std::ios::trunc);
    RunOptions ro;
    ro.threads = o.threads;
    ro.snapshots = o.snapshots;
    ro.log = [&log](const std::string& line) { log << line << std::endl; };
    ro.progress_every_transits = o.progress_every_transits;
    ro.earlier_transits = transits_before;
    if (confirming) ro.piece_min_transits = o.confirm_transits;
    if (resume.active) {
      ro.resume = resume;
      ro.initial_shape = progress;
      ro.initial_shape_label = "progress shape after " + transitsText(resume.transits) + " transits of this piece (" +
                               std::to_string(resume.steps) + " steps; the run was interrupted and resumes)";
    } else if (extending) {
      ro.initial_shape = case_dir / ("final_shape-" + std::to_string(earlier.size()) + ".json");
      ro.initial_shape_label = "own final shape after " + transitsText(transits_before) + " transits (run " +
                               std::to_string(earlier.size() + 1) + ")";
    } else if (o.continuation && c.ca_index + 1 < static_cast<int>(plan.capillary_axis.size())) {
      const SweepCase& before = plan.cases[static_cast<std::size_t>(c.index + 1)];
      const fs::path shape = dir / before.folder / "final_shape.json";
      if (fs::exists(shape)) {
        ro.initial_shape = shape;
        ro.initial_shape_label = "final shape of " + before.folder + " (Ca " + number(before.capillary_number) + ")";
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    char head[256];
    std::snprintf(head, sizeof head, "%s (Ca %.4g, eps %.3g): %s", c.folder.c_str(), c.capillary_number,
                  c.confinement, resume.active ? ((divergence.is_null() ? "resumed after " : "retried after its divergence from the progress shape at ") +
                                                  transitsText(resume.transits) + " transits").c_str()
                                               : confirming ? "confirming its steady piece"
                                               : extending  ? "extended"
                                                            : "started");
    say(head);
    std::string result;
    double piece_seconds = 0.0;  // the piece's wall seconds over all its parts (summary.json)
    try {
      const CaseSetup setup = makeSetup(plan.caseConfig(c));
      nlohmann::json s = runCase(setup, case_dir, ro);
      if (!earlier.empty()) {
        s["earlier_runs"] = earlier;
        s["transits_total"] = transits_before + s.value("transits", 0.0);
        if (confirming) s["confirmation"] = confirmationRecord(earlier.back(), s, o.confirm_transits);
      }
      if (fs::exists(case_dir / "diverged-1.json")) {
        const nlohmann::json d = divergence.is_null() ? readJson(case_dir / "diverged-1.json") : divergence;
        s["retried_after_divergence"] = nlohmann::json::array(
            {{{"summary", "diverged-1.json"}, {"error", d.value("error", std::string())}, {"step", d.value("steps", 0)}}});
      }
      if (!earlier.empty() || s.contains("retried_after_divergence")) writeJsonAtomically(case_dir / "summary.json", s);
      char buf[256];
      std::snprintf(buf, sizeof buf, "%s Ta %.4f eps %.4f U_cell/U %.4f residual %.1e, %lld steps, %.1f MLUPS",
                    s.value("status", "?").c_str(), s.value("taylor_deformation", 0.0), s.value("confinement", 0.0),
                    s.value("velocity_ratio", 0.0), s.value("residual", 0.0),
                    static_cast<long long>(s.value("steps", 0)), s.value("mlups", 0.0));
      result = buf;
      // A resumed piece cost its earlier parts too: the ETA counts what a whole piece costs.
      piece_seconds = s.value("wall_seconds", 0.0);
    } catch (const SimulationError& e) {
      ++out.diverged;
      log << "diverged: " << e.what() << std::endl;
      const CaseConfig cfg = plan.caseConfig(c);
      nlohmann::json s = {{"case", cfg.name}, {"kind", toString(cfg.kind)}, {"status", "diverged"},
                          {"steady", false}, {"error", e.what()}, {"steps", e.step()},
                          {"capillary_number", c.capillary_number}, {"size_confinement", c.confinement},
                          {"parameters", toJson(cfg)}, {"software_version", kVersion}, {"git_commit", kGitCommit}};
      writeJsonAtomically(case_dir / "summary.json", s);
      result = std::string("DIVERGED: ") + e.what();
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    spent += std::max(wall, piece_seconds);
    ++out.ran;
    int done = 0;
    for (const auto& any : plan.cases) done += caseFinished(dir, any) ? 1 : 0;
    weight_done += weight[static_cast<std::size_t>(c.index)];
    int unclaimed = 0;
    double weight_left = 0.0;
    for (const Unit& u : units) {
      if (claims.taken(u.claim)) continue;
      unclaimed += static_cast<int>(u.cases.size());
      weight_left += u.weight;
    }
    const double remaining =
        (weight_done > 0.0 ? spent / weight_done * weight_left : spent / out.ran * unclaimed) / std::max(1, o.ranks);
    char line[512];
    std::snprintf(line, sizeof line, "%s %s in %.0f s | %d/%d finished | unclaimed: %d, ETA %s (%s)",
                  c.folder.c_str(), result.c_str(), wall, done, out.total, unclaimed,
                  duration(remaining).c_str(), clockIn(remaining).c_str());
    say(line);
  };
  // Rounds: a rank claims what it can of this round's units; then, when extending, the cases that
  // have since ended unsteady make the next round. A rank stops when it could claim nothing.
  for (;;) {
    bool took = false;
    for (const Unit& u : units) {
      if (!claims.take(u.claim)) continue;
      took = true;
      for (const SweepCase* c : u.cases) runOne(*c);
    }
    if (!took || (!o.extend_unsteady && o.confirm_cases.empty() && !o.retry_diverged)) break;
    units = unitsLeft(nullptr);
  }
  refineSteadyCases(plan, dir, o, claims, say, out);
  return out;
}

}  // namespace parachute::simapp
