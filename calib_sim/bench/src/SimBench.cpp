// SPDX-License-Identifier: GPL-3.0-or-later
// parachute_sim_bench: MLUPS of the lattice Boltzmann step (fast kernel next to the reference
// kernel, same run, same domain) and of the coupled IB solver, with 1 and 2 OpenMP threads,
// on the rbc_duct domain. The domain, tau, force, membrane and coupling come from the case
// file (default: the shipped calib_sim/cases/rbc_duct.toml) through the same CaseSetup and
// solver factory (simapp/CaseSolvers.hpp) that parachute-sim runs, so the bench times the
// configuration of the sweep.
//
//   parachute_sim_bench [--case FILE] [--set key=value ...] [--across N] [--length H]
//                       [--mesh NODES] [--seconds 2] [--threads 1,2]
//
// --across, --length (in channel sizes H) and --mesh are short for --set resolution=N,
// channel.length_um=H*size and mesh_nodes=NODES. Timings are wall-clock over whole steps after
// a warm-up; each figure is the best of 3 runs.
#include <parachute/lbm/FluidSolver.hpp>

#include <parachute/simapp/CaseConfig.hpp>
#include <parachute/simapp/CaseSetup.hpp>
#include <parachute/simapp/CaseSolvers.hpp>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <string>
#include <vector>

using namespace parachute;

namespace {

struct Options {
  std::string case_file = PARACHUTE_SHIPPED_DUCT_CASE;
  std::vector<std::string> sets;
  double length_h = 0.0;  // 0: the case's
  double seconds = 2.0;
  std::vector<int> threads = {1, 2};
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "parachute_sim_bench: %s\nusage: parachute_sim_bench [--case FILE] [--set key=value ...] "
               "[--across N] [--length H] [--mesh NODES] [--seconds S] [--threads 1,2]\n",
               why);
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int a = 1; a < argc; ++a) {
    const std::string k = argv[a];
    if (a + 1 >= argc) usage(("option " + k + " needs a value").c_str());
    const char* v = argv[++a];
    if (k == "--case") o.case_file = v;
    else if (k == "--set") o.sets.emplace_back(v);
    else if (k == "--across") o.sets.push_back(std::string("resolution=") + v);
    else if (k == "--mesh") o.sets.push_back(std::string("mesh_nodes=") + v);
    else if (k == "--length") o.length_h = std::atof(v);
    else if (k == "--seconds") o.seconds = std::atof(v);
    else if (k == "--threads") {
      o.threads.clear();
      for (const char* p = v; *p;) {
        o.threads.push_back(std::atoi(p));
        const char* c = std::strchr(p, ',');
        if (!c) break;
        p = c + 1;
      }
    } else
      usage(("unknown option " + k).c_str());
  }
  if (o.length_h < 0 || o.seconds <= 0 || o.threads.empty() ||
      std::any_of(o.threads.begin(), o.threads.end(), [](int t) { return t < 1; }))
    usage("bad value (--length > 0, --seconds > 0, --threads a list of counts >= 1)");
  return o;
}

// The case in lattice units, as parachute-sim would run it. --length needs the channel size
// of the case, so the case is read once without it.
simapp::CaseSetup loadSetup(const Options& o) {
  std::vector<std::string> sets = o.sets;
  if (o.length_h > 0) {
    const simapp::CaseConfig plain = simapp::loadCase(o.case_file, sets);
    sets.push_back("channel.length_um=" + std::to_string(o.length_h * plain.channel.size_um));
  }
  const simapp::CaseConfig config = simapp::loadCase(o.case_file, sets);
  if (config.kind != simapp::CaseKind::rbc_duct)
    throw simapp::CaseError("case '" + config.source + "': the bench times rbc_duct cases only");
  return simapp::makeSetup(config);
}

// The fluid alone on the case's lattice: its tau and the series force for its U.
lbm::LatticeConfig ductConfig(const simapp::CaseSetup& s, int threads, lbm::Kernel kernel) {
  lbm::LatticeConfig c = simapp::latticeOf(s, lbm::Geometry::duct, threads);
  c.body_force_x = s.body_force_lu;
  c.kernel = kernel;
  return c;
}

double cpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Rate {
  double steps_per_wall_s = 0.0;  // best of 3
  double steps_per_cpu_s = 0.0;   // steps per second of CPU time summed over threads (best of 3)
};

// Best rates of 3 timed runs of `step`, each >= seconds/3. The CPU-time rate is what one
// core delivers when it is not shared: on a loaded machine it is the better per-core figure.
Rate timeSteps(const std::function<void(int)>& step, double seconds) {
  using clock = std::chrono::steady_clock;
  step(5);  // warm-up
  auto t0 = clock::now();
  step(5);
  double per = std::chrono::duration<double>(clock::now() - t0).count() / 5.0;
  const int n = std::max(5, int(seconds / 3.0 / std::max(per, 1e-9)));
  Rate best;
  for (int r = 0; r < 3; ++r) {
    t0 = clock::now();
    const double c0 = cpuSeconds();
    step(n);
    const double dt = std::chrono::duration<double>(clock::now() - t0).count();
    const double dc = cpuSeconds() - c0;
    best.steps_per_wall_s = std::max(best.steps_per_wall_s, n / dt);
    best.steps_per_cpu_s = std::max(best.steps_per_cpu_s, n / dc);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const Options o = parse(argc, argv);
  simapp::CaseSetup setup;
  try {
    setup = loadSetup(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parachute_sim_bench: %s\n", e.what());
    return 2;
  }
  const auto probe = ductConfig(setup, 1, lbm::Kernel::fast);
  const double nodes = double(probe.nx) * probe.ny * probe.nz;
  std::printf("case %s\n", setup.config.source.c_str());
  for (const auto& line : setup.describe()) std::printf("  %s\n", line.c_str());
  std::printf("rbc_duct domain: %d x %d x %d = %.0f fluid nodes (duct, walls y/z, periodic x), "
              "tau %.3f, double precision\n",
              probe.nx, probe.ny, probe.nz, nodes, probe.tau);
  std::printf("%-26s %8s %10s %10s %16s\n", "case", "threads", "MLUPS", "ms/step",
              "MLUPS/CPU-core");

  std::vector<double> ref(o.threads.size()), fast(o.threads.size()), coupled(o.threads.size(), 0.0);
  std::vector<double> ref_cpu(o.threads.size()), fast_cpu(o.threads.size()), variable(o.threads.size());
  for (std::size_t t = 0; t < o.threads.size(); ++t) {
    for (auto kernel : {lbm::Kernel::reference, lbm::Kernel::fast}) {
      lbm::FluidSolver f(ductConfig(setup, o.threads[t], kernel));
      const Rate rate = timeSteps([&](int n) { f.run(n); }, o.seconds);
      const double sps = rate.steps_per_wall_s;
      const double mlups = sps * nodes * 1e-6;
      (kernel == lbm::Kernel::fast ? fast : ref)[t] = mlups;
      (kernel == lbm::Kernel::fast ? fast_cpu : ref_cpu)[t] = rate.steps_per_cpu_s * nodes * 1e-6;
      std::printf("%-26s %8d %10.1f %10.3f %16.1f\n",
                  kernel == lbm::Kernel::fast ? "fluid, fast kernel" : "fluid, reference kernel",
                  o.threads[t], mlups, 1e3 / sps, rate.steps_per_cpu_s * nodes * 1e-6);
    }
    {
      // The collision the coupled solver runs: per-node relaxation rates, here lambda inside
      // a ball of the cell's radius (the fluid alone, no membrane).
      lbm::FluidSolver f(ductConfig(setup, o.threads[t], lbm::Kernel::fast));
      std::vector<double> ratio(f.fieldSize(), 1.0);
      const double r_lu = std::min(setup.cell_radius_lu, 0.45 * f.ny());
      const double cx = 0.5 * f.nx(), cy = 0.5 * (f.ny() - 1), cz = 0.5 * (f.nz() - 1);
      for (int z = 0; z < f.nz(); ++z)
        for (int y = 0; y < f.ny(); ++y)
          for (int x = 0; x < f.nx(); ++x) {
            const double d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz);
            if (d2 < r_lu * r_lu) ratio[std::size_t(f.index(x, y, z))] = setup.config.viscosity_ratio;
          }
      f.setViscosityRatio(ratio);
      const Rate rate = timeSteps([&](int n) { f.run(n); }, o.seconds);
      variable[t] = rate.steps_per_wall_s * nodes * 1e-6;
      std::printf("%-26s %8d %10.1f %10.3f %16.1f\n", "fluid, variable viscosity", o.threads[t], variable[t],
                  1e3 / rate.steps_per_wall_s, rate.steps_per_cpu_s * nodes * 1e-6);
    }
    {
      // The case's cell as it enters the channel, its membrane and coupling (CaseSolvers), at
      // the series force (parachute-sim refines the force first; that does not change a step's cost).
      const auto resting = simapp::restingDuctCell(setup);
      coupling::CoupledSolver s = simapp::makeDuctSolver(setup, resting, simapp::enteringDuctCell(setup, resting),
                                                         setup.body_force_lu, o.threads[t]);
      const Rate rate = timeSteps([&](int n) { s.step(n); }, o.seconds);
      const double sps = rate.steps_per_wall_s;
      coupled[t] = sps * nodes * 1e-6;
      const auto health = s.health();
      std::printf("%-26s %8d %10.1f %10.3f %16.1f   (%ld steps, %s)\n", "coupled (IB)",
                  o.threads[t], coupled[t], 1e3 / sps, rate.steps_per_cpu_s * nodes * 1e-6,
                  long(s.steps()), health.ok() ? "membrane healthy" : health.describe().c_str());
    }
  }
  std::printf("\n");
  for (std::size_t t = 0; t < o.threads.size(); ++t)
    std::printf("threads %d: fast / reference = %.2f x (wall), %.2f x (CPU time)%s\n", o.threads[t],
                fast[t] / ref[t], fast_cpu[t] / ref_cpu[t],
                coupled[t] > 0 ? (", coupled / fluid = " + std::to_string(coupled[t] / fast[t])).c_str()
                               : "");
  if (o.threads.size() > 1)
    std::printf("speed-up %d -> %d threads: fast %.2f x, reference %.2f x%s\n", o.threads.front(),
                o.threads.back(), fast.back() / fast.front(), ref.back() / ref.front(),
                coupled.front() > 0
                    ? (", coupled " + std::to_string(coupled.back() / coupled.front()) + " x").c_str()
                    : "");
  // Per node update of the fast kernel: 19 loads + 19 stores of populations, 3 force loads,
  // 4 stores of u and rho (8 bytes each), about 330 floating-point operations.
  const double bytes = (19 + 19 + 3 + 4) * 8.0, flops = 330.0;
  std::printf("fast kernel traffic ~%.0f B and ~%.0f flop per node update: at %.1f MLUPS that is "
              "%.1f GB/s and %.1f GFLOP/s\n",
              bytes, flops, fast.back(), fast.back() * bytes * 1e-3, fast.back() * flops * 1e-3);
  return 0;
}
