// SPDX-License-Identifier: GPL-3.0-or-later
// parachute-sim: runs simulation cases, sweeps them over MPI ranks, and builds the calibration
// surface from a finished sweep. See docs/design/simulator.md.
#include <parachute/Version.hpp>
#include <parachute/simapp/CaseConfig.hpp>
#include <parachute/simapp/CaseRunner.hpp>
#include <parachute/simapp/CaseSetup.hpp>
#include <parachute/simapp/RotatedViews.hpp>
#include <parachute/simapp/SurfaceBuilder.hpp>
#include <parachute/simapp/SweepStatus.hpp>
#include <parachute/simapp/Sweep.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#ifdef _OPENMP
#include <omp.h>
#endif
#ifdef PARACHUTE_HAVE_MPI
#include <mpi.h>
#endif

namespace {

using namespace parachute::simapp;

int defaultThreads() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

void setThreads(int threads) {
#ifdef _OPENMP
  omp_set_num_threads(threads);
#else
  (void)threads;
#endif
}

void printLine(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

#ifdef PARACHUTE_HAVE_MPI
// A rank that has run out of work waits for the others asleep: MPI_Barrier would poll, and burn
// a core that a rank still computing (or another job) could use, for as long as a case takes.
void waitForTheOtherRanks() {
  MPI_Request all_here;
  MPI_Ibarrier(MPI_COMM_WORLD, &all_here);
  for (int done = 0;;) {
    MPI_Test(&all_here, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
}
#endif

// Launched by mpirun? (OpenMPI and PMIx set these.) A plain start runs as one rank without
// initialising MPI, so `sweep` works on a machine without a launcher.
bool underMpiLauncher() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") || std::getenv("PMI_RANK");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"parachute-sim: immersed-boundary lattice Boltzmann simulator of one cell in a channel"};
  app.set_version_flag("--version", std::string(parachute::kVersion) + " (" + parachute::kGitCommit + ")");
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads, "OpenMP threads per process (default: OMP_NUM_THREADS or all cores)")
      ->check(CLI::NonNegativeNumber);

  std::string case_file, out_dir;
  std::vector<std::string> sets;
  bool no_snapshots = false;
  CLI::App* run = app.add_subcommand("run", "run one case");
  run->add_option("case", case_file, "case file (TOML)")->required();
  run->add_option("--set", sets, "override a case key, key=value (repeatable)");
  run->add_option("--out", out_dir, "output folder")->required();
  run->add_flag("--no-snapshots", no_snapshots, "write no VTK mesh snapshots");
  std::string initial_shape;
  run->add_option("--initial-shape", initial_shape,
                  "rbc_duct: start from this final_shape.json (rescaled to the reference volume), not the resting disc")
      ->check(CLI::ExistingFile);
  double run_progress_every = 0.0;
  run->add_option("--progress-every", run_progress_every,
                  "rbc_duct: write DIR/progress_shape.json and the time series so far every this many transits "
                  "(a killed run can be started again from the shape with --initial-shape; 0: never)")
      ->check(CLI::NonNegativeNumber);

  std::string sweep_file, sweep_out;
  std::vector<std::string> sweep_sets;
  bool dry_run = false;
  CLI::App* sweep = app.add_subcommand("sweep", "run a grid of cases (resumable; under mpirun: over ranks)");
  sweep->add_option("sweep", sweep_file, "sweep file (TOML)")->required();
  sweep->add_option("--set", sweep_sets, "override a key of every case, key=value (repeatable)");
  sweep->add_option("--out", sweep_out, "sweep folder")->required();
  sweep->add_flag("--dry-run", dry_run, "list the cases and their state, run nothing");
  sweep->add_flag("--no-snapshots", no_snapshots, "write no VTK mesh snapshots");
  bool no_continuation = false;
  sweep->add_flag("--no-continuation", no_continuation,
                  "start every case from the resting disc (default: from the previous Ca's final shape)");
  bool extend_unsteady = false;
  sweep->add_flag("--extend-unsteady", extend_unsteady,
                  "run the cases that ended unsteady again from their own final shape (another run's transits), "
                  "piece after piece up to --max-pieces");
  int max_pieces = SweepOptions{}.max_pieces;
  sweep->add_option("--max-pieces", max_pieces,
                    "with --extend-unsteady: extend a case while it has fewer pieces than this, also when it "
                    "ends unsteady during this run (0: no bound)")
      ->check(CLI::NonNegativeNumber);
  std::vector<std::string> confirm_cases;
  sweep->add_option("--confirm", confirm_cases,
                    "run these steady cases (folders: case-0032,case-0041) on for one more piece from their own "
                    "final shape to see that they stay put; again while a confirmation moves them further than "
                    "--confirm-tolerance (within --max-pieces)")
      ->delimiter(',');
  double confirm_transits = SweepOptions{}.confirm_transits;
  sweep->add_option("--confirm-transits", confirm_transits,
                    "with --confirm: the transits the piece must travel before it may be called steady again")
      ->check(CLI::PositiveNumber);
  double confirm_tolerance = SweepOptions{}.confirm_tolerance;
  sweep->add_option("--confirm-tolerance", confirm_tolerance,
                    "with --confirm: the relative change of x-y Ta, x-z Ta and U_cell/U within which a confirmation "
                    "agrees with the steady piece it ran on from (default 0.01)")
      ->check(CLI::Range(0.0, 1.0));
  bool retry_diverged = false;
  sweep->add_flag("--retry-diverged", retry_diverged,
                  "run a case that diverged once more from its last progress shape (the fluid from rest), once");
  double progress_every = SweepOptions{}.progress_every_transits;
  sweep->add_option("--progress-every", progress_every,
                    "write each case's progress_shape.json every this many transits, so that a killed sweep "
                    "resumes its cases from there (0: never)")
      ->check(CLI::NonNegativeNumber);
  std::vector<int> refine;
  sweep->add_option("--refine", refine,
                    "then run every steady case again at these finer resolutions (nodes across H, e.g. 28,32) "
                    "from its own shape, into case-XXXX/refine-N/")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);

  std::string surface_dir, surface_out;
  bool allow_incomplete = false;
  CLI::App* surf = app.add_subcommand("surface", "build the calibration surface from a finished sweep");
  surf->add_option("dir", surface_dir, "sweep folder")->required();
  surf->add_option("--out", surface_out, "surface file (HDF5)")->required();
  surf->add_flag("--allow-incomplete", allow_incomplete,
                 "build a preview from an incomplete sweep (named and described as incomplete)");
  int exclude_unsteady_after = 0;
  surf->add_option("--exclude-unsteady-after", exclude_unsteady_after,
                   "leave out, and name in the surface, cases still unsteady after this many pieces (the "
                   "sweep's --max-pieces); other unsteady cases still refuse")
      ->check(CLI::PositiveNumber);
  bool exclude_diverged = false;
  surf->add_flag("--exclude-diverged", exclude_diverged,
                 "leave out, and name in the surface, cases that diverged and could not be retried (or diverged "
                 "again after sweep --retry-diverged)");

  std::string status_dir;
  CLI::App* status = app.add_subcommand("status", "where a sweep folder stands, case by case (read from its files)");
  status->add_option("dir", status_dir, "sweep folder")->required();

  std::string views_dir;
  int views_angles = 12;
  CLI::App* views = app.add_subcommand(
      "views", "Ta and eps of a finished rbc_duct case's final shape turned about the channel axis (a diagnostic)");
  views->add_option("case_dir", views_dir, "case folder (case.toml, final_shape.json)")->required();
  views->add_option("--angles", views_angles, "views over 180 degrees")->check(CLI::Range(1, 360));

  CLI::App* describe = app.add_subcommand("describe", "print a case's lattice set-up without running it");
  describe->add_option("case", case_file, "case file (TOML)")->required();
  describe->add_option("--set", sets, "override a case key, key=value (repeatable)");

  CLI::App* keys = app.add_subcommand("keys", "list every case-file key");

  CLI11_PARSE(app, argc, argv);
  if (threads <= 0) threads = defaultThreads();
  setThreads(threads);

  try {
    if (*keys) {
      for (const auto& k : caseSchema()) std::printf("%-32s [%s] %s\n", k.key.c_str(), k.kinds.c_str(), k.help.c_str());
      return 0;
    }
    if (*status) {
      for (const auto& line : describeSweepProgress(readSweepProgress(status_dir))) std::printf("%s\n", line.c_str());
      return 0;
    }
    if (*views) {
      const RotatedViews v = rotatedViewsOfCase(views_dir, views_angles);
      std::printf("# %s: final shape turned by theta about the channel axis (0: x-y view, 90: x-z view)\n",
                  views_dir.c_str());
      std::printf("theta_deg,taylor_deformation,confinement\n");
      for (std::size_t k = 0; k < v.angles_deg.size(); ++k)
        std::printf("%.2f,%.5f,%.5f\n", v.angles_deg[k], v.taylor_deformation[k], v.confinement[k]);
      return 0;
    }
    if (*describe) {
      const CaseSetup setup = makeSetup(loadCase(case_file, sets));
      for (const auto& line : setup.describe()) printLine(line);
      return 0;
    }
    if (*run) {
      const CaseSetup setup = makeSetup(loadCase(case_file, sets));
      RunOptions o;
      o.threads = threads;
      o.snapshots = !no_snapshots;
      o.log = printLine;
      o.initial_shape = initial_shape;
      o.progress_every_transits = run_progress_every;
      const auto s = runCase(setup, out_dir, o);
      std::printf("%s: %s", setup.config.name.c_str(), s.value("status", "?").c_str());
      if (s.contains("taylor_deformation")) std::printf("  Ta %.4f", s["taylor_deformation"].get<double>());
      if (s.contains("confinement")) std::printf("  eps %.4f", s["confinement"].get<double>());
      if (s.contains("velocity_ratio")) std::printf("  U_cell/U %.4f", s["velocity_ratio"].get<double>());
      if (s.contains("cell_capillary_number")) std::printf("  Ca_cell %.4f", s["cell_capillary_number"].get<double>());
      if (s.contains("steps")) std::printf("  %lld steps", static_cast<long long>(s["steps"].get<std::int64_t>()));
      if (s.contains("wall_seconds")) std::printf("  %.1f s", s["wall_seconds"].get<double>());
      if (s.contains("mlups")) std::printf("  %.2f MLUPS", s["mlups"].get<double>());
      std::printf("\n  -> %s/summary.json\n", out_dir.c_str());
      return 0;
    }
    if (*surf) {
      SurfaceBuildReport report;
      const auto surface = buildSurface(surface_dir, SurfaceBuildOptions{allow_incomplete, exclude_unsteady_after, exclude_diverged}, &report);
      surface.save(surface_out);
      std::printf("surface '%s' (%d of %d nodes steady%s%s) -> %s\n", surface.provenance().name.c_str(),
                  report.steady(), report.total,
                  report.excluded > 0 ? ("; " + std::to_string(report.excluded) + " left out (see the description)").c_str() : "",
                  report.complete() ? "" : "; INCOMPLETE PREVIEW", surface_out.c_str());
      for (const auto& w : surface.warnings()) std::printf("  warning: %s\n", w.c_str());
      return 0;
    }
    if (*sweep) {
      int rank = 0, ranks = 1;
#ifdef PARACHUTE_HAVE_MPI
      const bool mpi = underMpiLauncher();
      if (mpi) {
        MPI_Init(&argc, &argv);
        MPI_Comm_rank(MPI_COMM_WORLD, &rank);
        MPI_Comm_size(MPI_COMM_WORLD, &ranks);
      }
#else
      if (underMpiLauncher()) {
        std::fprintf(stderr, "parachute-sim: built without MPI; every rank would run the whole sweep\n");
        return 2;
      }
#endif
      int rc = 0;
      try {
        const SweepPlan plan = loadSweep(sweep_file, sweep_sets);
        if (dry_run) {
          if (rank == 0) {
            for (const auto& c : plan.cases) {
              std::printf("%s  Ca %-8.4g eps %-6.3g %s\n", c.folder.c_str(), c.capillary_number, c.confinement,
                          caseFinished(sweep_out, c) ? "finished"
                          : std::filesystem::exists(std::filesystem::path(sweep_out) / c.folder / kProgressShapeFile)
                              ? "interrupted (resumes)" : "pending");
            }
          }
        } else {
          SweepOptions o;
          o.rank = rank;
          o.ranks = ranks;
          // Rank 0 takes the folder's lock before any rank claims anything, then hands its run
          // token to the others (an empty one if it could not: then every rank stops).
          std::optional<SweepFolderLock> folder_lock;
          std::string lock_failure;
          o.run_token = newSweepRunToken();
          if (rank == 0) {
            try {
              folder_lock.emplace(sweep_out);
            } catch (const std::exception& e) {
              lock_failure = e.what();
              o.run_token.clear();
            }
          }
          o.lock_folder = false;
#ifdef PARACHUTE_HAVE_MPI
          if (mpi) {
            char token[64] = {};
            o.run_token.copy(token, sizeof token - 1);
            MPI_Bcast(token, sizeof token, MPI_CHAR, 0, MPI_COMM_WORLD);
            o.run_token = token;
          }
#endif
          if (!lock_failure.empty()) throw CaseError(lock_failure);
          if (o.run_token.empty()) throw CaseError("rank 0 could not start the run (see its message)");
          o.threads = threads;
          o.snapshots = !no_snapshots;
          o.continuation = !no_continuation;
          o.extend_unsteady = extend_unsteady;
          o.max_pieces = max_pieces;
          o.confirm_cases = confirm_cases;
          o.confirm_transits = confirm_transits;
          o.confirm_tolerance = confirm_tolerance;
          o.retry_diverged = retry_diverged;
          o.refine_resolutions = refine;
          o.progress_every_transits = progress_every;
          o.log = printLine;
          const SweepOutcome r = runSweep(plan, sweep_out, o);
          printLine("[sweep " + std::to_string(rank) + "/" + std::to_string(ranks) + "] done: ran " +
                    std::to_string(r.ran) + " (" + std::to_string(r.diverged) + " diverged, " + std::to_string(r.extended) + " extended, " + std::to_string(r.confirmed) + " confirmed, " + std::to_string(r.retried) + " retried, " + std::to_string(r.resumed) + " resumed, " + std::to_string(r.refined) + " refinement runs), skipped " +
                    std::to_string(r.skipped) + " of " + std::to_string(r.total));
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "parachute-sim sweep: %s\n", e.what());
        rc = 1;
      }
#ifdef PARACHUTE_HAVE_MPI
      if (mpi) {
        if (rc != 0) MPI_Abort(MPI_COMM_WORLD, rc);
        waitForTheOtherRanks();
        MPI_Finalize();
      }
#endif
      return rc;
    }
  } catch (const CaseError& e) {
    std::fprintf(stderr, "parachute-sim: %s\n", e.what());
    return 1;
  } catch (const SimulationError& e) {
    std::fprintf(stderr, "parachute-sim: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parachute-sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
