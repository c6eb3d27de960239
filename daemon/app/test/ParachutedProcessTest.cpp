// SPDX-License-Identifier: GPL-3.0-or-later
// parachuted as a process: bad input exits 2 with one line, SIGINT drains and writes every
// cell, and a separate subscriber process receives cells, summary and status over udpm.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "parachute/sinks/ResultsFile.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const char* const kUdpm = "udpm://239.255.76.67:7667?ttl=0";

fs::path tempDir() {
  const fs::path dir = fs::temp_directory_path() / ("parachuted-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

// Removes this process's temporary directory when its tests end (each CTest test is a process).
class TempDirCleanup final : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("parachuted-test-" + std::to_string(::getpid())), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const kTempDirCleanup = ::testing::AddGlobalTestEnvironment(new TempDirCleanup);

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A child process with stdout and stderr in files.
struct Child {
  pid_t pid = -1;
  fs::path out, err;
  int status = 0;

  Child() = default;
  Child(Child&& o) noexcept : pid(o.pid), out(std::move(o.out)), err(std::move(o.err)), status(o.status) {
    o.pid = -1;
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  Child& operator=(Child&&) = delete;
  /// A failed assertion must not leave a process behind.
  ~Child() {
    if (pid > 0 && ::kill(pid, SIGKILL) == 0) waitpid(pid, nullptr, 0);
  }

  static Child spawn(std::vector<std::string> args, const std::string& tag) {
    Child c;
    c.out = tempDir() / (tag + ".out");
    c.err = tempDir() / (tag + ".err");
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, c.out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, c.err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    EXPECT_EQ(posix_spawn(&c.pid, argv[0], &fa, nullptr, argv.data(), environ), 0) << args[0];
    posix_spawn_file_actions_destroy(&fa);
    return c;
  }
  /// Waits up to `limit`; kills the child if it is still running then. Returns the exit code,
  /// or -signal.
  int wait(std::chrono::seconds limit = 60s) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    for (;;) {
      const pid_t r = waitpid(pid, &status, WNOHANG);
      if (r == pid) break;
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        ADD_FAILURE() << "child did not finish in time; killed";
        break;
      }
      std::this_thread::sleep_for(20ms);
    }
    pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }
  std::string stdoutText() const { return slurp(out); }
  std::string stderrText() const { return slurp(err); }
};

std::vector<std::string> daemonArgs(std::vector<std::string> extra) {
  std::vector<std::string> a{PARACHUTED_EXE};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

// One set-up error: exit status 2 and exactly one line "parachuted: error: ..." on stderr.
void expectOneLineError(std::vector<std::string> extra, const std::vector<std::string>& parts,
                        const std::string& tag) {
  Child c = Child::spawn(daemonArgs(std::move(extra)), tag);
  EXPECT_EQ(c.wait(), 2);
  const std::string err = c.stderrText();
  std::vector<std::string> error_lines;
  std::istringstream lines(err);
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("parachuted: error: ", 0) == 0) error_lines.push_back(line);
  ASSERT_EQ(error_lines.size(), 1u) << err;
  for (const auto& p : parts) EXPECT_NE(error_lines[0].find(p), std::string::npos) << error_lines[0] << " lacks " << p;
}

TEST(Parachuted, HelpListsTheOptionsAndExitsZero) {
  Child c = Child::spawn(daemonArgs({"--help"}), "help");
  EXPECT_EQ(c.wait(), 0);
  const std::string out = c.stdoutText();
  for (const char* opt : {"--config", "--camera", "--surface", "--output", "--lcm-url", "--set", "--duration-s",
                          "--print-cells"})
    EXPECT_NE(out.find(opt), std::string::npos) << opt;
}

TEST(Parachuted, AnUnknownConfigKeyIsAOneLineErrorNamingFileAndKey) {
  const fs::path cfg = tempDir() / "typo.toml";
  std::ofstream(cfg) << "[measurement]\nsteady_x_umm = 300.0\n";
  expectOneLineError({"--config", cfg.string()}, {cfg.string(), "measurement.steady_x_umm"}, "unknown-key");
}

TEST(Parachuted, OutOfRangeValuesAreOneLineErrors) {
  expectOneLineError({"--set", "geometry.pixel_size_um=0"}, {"geometry.pixel_size_um", "--set"}, "px");
  expectOneLineError({"--set", "geometry.channel_size_um=-7"}, {"geometry.channel_size_um"}, "h");
  expectOneLineError({"--set", "measurement.viscosity_mPa_s=0"}, {"measurement.viscosity_mPa_s"}, "eta");
  expectOneLineError({"--set", "lcm.url=memq://", "--set", "measurement.steady_x_um=100000", "--output", ""},
                     {"measurement.steady_x_um"}, "xss");
}

TEST(Parachuted, AnRoiThatDoesNotFitTheFrameIsAOneLineError) {
  expectOneLineError({"--set", "camera.roi_width=100000", "--lcm-url", "memq://", "--output", ""}, {"100000"},
                     "roi");
}

TEST(Parachuted, AnLcmUrlThatCannotBeOpenedIsFatalAndLeavesNoResultsFile) {
  const fs::path out = tempDir() / "never.h5";
  fs::remove(out);
  expectOneLineError({"--camera", "synthetic:?duration_s=1", "--lcm-url", "nosuch://x", "--output", out.string()},
                     {"nosuch://x"}, "lcm");
  EXPECT_FALSE(fs::exists(out));
}

TEST(Parachuted, AMissingSurfaceFileIsAOneLineError) {
  expectOneLineError({"--surface", "/nonexistent/surface.h5", "--lcm-url", "memq://"}, {"/nonexistent/surface.h5"},
                     "surface");
}

TEST(Parachuted, SigintStopsCleanlyAndEveryMeasuredCellIsWritten) {
  const fs::path out = tempDir() / "sigint.h5";
  fs::remove(out);
  Child c = Child::spawn(daemonArgs({"--camera", "synthetic:?duration_s=30", "--lcm-url", "memq://", "--output",
                                     out.string(), "--set", "output.flush_interval_ms=100"}),
                         "sigint");
  // Wait (SWMR reads) until cells are being written, then interrupt mid-run.
  std::size_t seen = 0;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (seen < 20 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(100ms);
    try {
      parachute::sinks::ResultsFile rf(out, /*swmr=*/true);
      seen = rf.cells().size();
    } catch (const std::exception&) {
    }
  }
  ASSERT_GE(seen, 20u) << c.stderrText();
  ASSERT_EQ(::kill(c.pid, SIGINT), 0);
  EXPECT_EQ(c.wait(30s), 0) << c.stderrText();

  parachute::sinks::ResultsFile rf(out);
  EXPECT_FALSE(rf.writerStillOpen());
  const auto cells = rf.cells();
  const auto end = rf.runEnd();
  ASSERT_TRUE(end.has_value()) << "no /run_end row: the file was not closed cleanly";
  EXPECT_EQ(end->lost_cells, 0);
  EXPECT_EQ(end->lost_events_all_sinks, 0);
  EXPECT_EQ(end->cells_written, static_cast<std::int64_t>(cells.size()));
  EXPECT_GE(cells.size(), seen);
  // Every cell the pipeline made (its last status) is in the file, once.
  const auto status = rf.status();
  ASSERT_FALSE(status.empty());
  EXPECT_EQ(status.back().cells_total, static_cast<std::int64_t>(cells.size()));
  std::set<std::int64_t> ids;
  for (const auto& cell : cells) ids.insert(cell.cell_id);
  EXPECT_EQ(ids.size(), cells.size());
  // ... and the console's final summary counts the same cells.
  const std::string text = c.stdoutText();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex("cells: (\\d+) measured"))) << text;
  EXPECT_EQ(std::stoull(m[1]), cells.size());
  // The run was interrupted well before the camera's 30 s end of stream.
  EXPECT_LT(rf.summaries().back().elapsed_s, 25.0);
  // The URI the daemon opened: the configured one, plus the shipped surface for the synthetic
  // camera when one ships (effectiveCameraUri).
  EXPECT_EQ(rf.metadata().camera_uri.rfind("synthetic:?duration_s=30", 0), 0u) << rf.metadata().camera_uri;
  EXPECT_FALSE(rf.configToml().empty());
}

// Whether udpm multicast works on this machine's loopback at all (needs a multicast route on
// lo, e.g. `ip route add 239.0.0.0/8 dev lo`, on hosts without another multicast interface).
bool multicastWorks(std::string& why) {
  lcm::LCM lcm(kUdpm);
  if (!lcm.good()) {
    why = "LCM cannot open " + std::string(kUdpm);
    return false;
  }
  struct Probe {
    int got = 0;
    void on(const lcm::ReceiveBuffer*, const std::string&) { ++got; }
  } probe;
  lcm.subscribe("PARACHUTE_TEST_PROBE", &Probe::on, &probe);
  const char payload[] = "probe";
  for (int i = 0; i < 5 && probe.got == 0; ++i) {
    lcm.publish("PARACHUTE_TEST_PROBE", payload, sizeof payload);
    lcm.handleTimeout(200);
  }
  if (probe.got == 0) why = "a message published on " + std::string(kUdpm) + " did not come back";
  return probe.got > 0;
}

TEST(Parachuted, ASeparateSubscriberProcessReceivesCellsSummaryAndStatusOverUdpm) {
  std::string why;
  if (!multicastWorks(why))
    GTEST_SKIP() << "multicast on loopback not available (" << why
                 << "); run `ip route add 239.0.0.0/8 dev lo` as root to enable this test";
  Child watch = Child::spawn({PARACHUTE_WATCH_EXE, "--lcm-url", kUdpm, "--count", "5", "--require",
                              "summary,status", "--timeout-s", "40", "--quiet"},
                             "watch");
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (watch.stderrText().find("listening") == std::string::npos && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(20ms);
  Child daemon = Child::spawn(daemonArgs({"--camera", "synthetic:?duration_s=4", "--lcm-url", kUdpm, "--output", ""}),
                              "udpm-daemon");
  EXPECT_EQ(daemon.wait(60s), 0) << daemon.stderrText();
  EXPECT_EQ(watch.wait(60s), 0) << watch.stderrText() << watch.stdoutText();
  const std::string tally = watch.stdoutText();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(tally, m, std::regex("received: cells (\\d+) \\(batches (\\d+)\\), summaries (\\d+), statuses (\\d+)")))
      << tally;
  EXPECT_GE(std::stoll(m[1]), 5);
  EXPECT_GE(std::stoll(m[2]), 1);
  EXPECT_GE(std::stoll(m[3]), 1);
  EXPECT_GE(std::stoll(m[4]), 1);
}

}  // namespace
