// SPDX-License-Identifier: GPL-3.0-or-later
// parachute_sim_bench: MLUPS of the lattice Boltzmann step (fast kernel next to the reference
// kernel, same run, same domain) and of the coupled IB solver, with 1 and 2 OpenMP threads,
// on the rbc_duct domain (square duct, `--across` nodes across, `--length` H long).
//
//   parachute_sim_bench [--across 28] [--length 5] [--seconds 2] [--threads 1,2] [--mesh 2562]
//
// Timings are wall-clock over whole steps after a warm-up; each figure is the best of 3 runs.
#include <parachute/lbm/DuctFlow.hpp>
#include <parachute/lbm/FluidSolver.hpp>

#if defined(PARACHUTE_BENCH_COUPLED)
#include <parachute/coupling/CoupledSolver.hpp>
#include <parachute/membrane/MembraneModel.hpp>
#include <parachute/membrane/MeshFactory.hpp>
#endif

#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

using namespace parachute;

namespace {

struct Options {
  int across = 28;
  double length_h = 5.0;
  double seconds = 2.0;
  std::vector<int> threads = {1, 2};
  int mesh_nodes = 2562;
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "parachute_sim_bench: %s\nusage: parachute_sim_bench [--across N] [--length H] "
               "[--seconds S] [--threads 1,2] [--mesh NODES]\n",
               why);
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int a = 1; a < argc; ++a) {
    const std::string k = argv[a];
    if (a + 1 >= argc) usage(("option " + k + " needs a value").c_str());
    const char* v = argv[++a];
    if (k == "--across") o.across = std::atoi(v);
    else if (k == "--length") o.length_h = std::atof(v);
    else if (k == "--seconds") o.seconds = std::atof(v);
    else if (k == "--mesh") o.mesh_nodes = std::atoi(v);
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
  if (o.across < 2 || o.length_h <= 0 || o.seconds <= 0 || o.threads.empty())
    usage("bad value");
  return o;
}

// The shipped rbc_duct lattice (calib_sim/cases/rbc_duct.toml): Re 0.5 and the membrane
// stiffness number K/eta = (1 + 2C) U / Ca = 1.2 at Ca 0.6, C 100, so U = 0.003582 at any
// resolution and nu = U H / Re (tau 1.188 at 32 across, as `parachute-sim describe` prints).
// Until 2026-12-17 the bench used Re 0.1 at U = 0.01 (tau 10.1 at 32 across, 48.5 inside the
// cell at lambda 5), where the coupled case diverged within a few hundred steps.
constexpr double kShippedU = 1.2 * 0.6 / 201.0;
constexpr double kShippedRe = 0.5;

lbm::LatticeConfig ductConfig(const Options& o, int threads, lbm::Kernel kernel, double u = kShippedU) {
  lbm::LatticeConfig c;
  c.ny = c.nz = o.across;
  c.nx = int(std::lround(o.length_h * o.across));
  c.geometry = lbm::Geometry::duct;
  const double nu = kShippedU * o.across / kShippedRe;
  c.tau = lbm::tauFromViscosity(nu);
  c.body_force_x = lbm::ductForceForMeanVelocity(c.ny, c.nz, u, nu);
  c.threads = threads;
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
  const auto probe = ductConfig(o, 1, lbm::Kernel::fast);
  const double nodes = double(probe.nx) * probe.ny * probe.nz;
  std::printf("rbc_duct domain: %d x %d x %d = %.0f fluid nodes (duct, walls y/z, periodic x), "
              "tau %.3f, double precision\n",
              probe.nx, probe.ny, probe.nz, nodes, probe.tau);
  std::printf("%-26s %8s %10s %10s %16s\n", "case", "threads", "MLUPS", "ms/step",
              "MLUPS/CPU-core");

  std::vector<double> ref(o.threads.size()), fast(o.threads.size()), coupled(o.threads.size(), 0.0);
  std::vector<double> ref_cpu(o.threads.size()), fast_cpu(o.threads.size()), variable(o.threads.size());
  for (std::size_t t = 0; t < o.threads.size(); ++t) {
    for (auto kernel : {lbm::Kernel::reference, lbm::Kernel::fast}) {
      lbm::FluidSolver f(ductConfig(o, o.threads[t], kernel));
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
      // The collision the coupled solver runs: per-node relaxation rates, here lambda 5 inside
      // a cell-sized ball (the fluid alone, no membrane).
      lbm::FluidSolver f(ductConfig(o, o.threads[t], lbm::Kernel::fast));
      std::vector<double> ratio(f.fieldSize(), 1.0);
      const double r_lu = 0.5 * o.across * 0.9, cx = 0.3 * f.nx(), cy = 0.5 * (f.ny() - 1), cz = 0.5 * (f.nz() - 1);
      for (int z = 0; z < f.nz(); ++z)
        for (int y = 0; y < f.ny(); ++y)
          for (int x = 0; x < f.nx(); ++x) {
            const double d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz);
            if (d2 < r_lu * r_lu) ratio[std::size_t(f.index(x, y, z))] = 5.0;
          }
      f.setViscosityRatio(ratio);
      const Rate rate = timeSteps([&](int n) { f.run(n); }, o.seconds);
      variable[t] = rate.steps_per_wall_s * nodes * 1e-6;
      std::printf("%-26s %8d %10.1f %10.3f %16.1f\n", "fluid, variable viscosity", o.threads[t], variable[t],
                  1e3 / rate.steps_per_wall_s, rate.steps_per_cpu_s * nodes * 1e-6);
    }
#if defined(PARACHUTE_BENCH_COUPLED)
    {
      // A resting biconcave cell (R0 = 3.91 um for H = 7 um) in the middle of the duct.
      const double dx_um = 7.0 / o.across;
      const int sub = int(std::lround(std::sqrt((o.mesh_nodes - 2) / 10.0)));
      auto mesh = membrane::makeBiconcaveCell(sub, 0.8 * 3.91 / dx_um);  // fits the 7 um duct
      membrane::rotateMesh(mesh, membrane::Axis::y, 1.5707963267948966);
      membrane::translateMesh(mesh, 0.3 * probe.nx, 0.5 * (probe.ny - 1), 0.5 * (probe.nz - 1));
      // rbc_duct membrane: Skalak, C = 100, bending, volume and area penalties, Ca = 0.6 at the
      // shipped stiffness number K/eta = 1.2 (ductConfig).
      const double nu = probe.viscosity(), u = kShippedU;
      membrane::MembraneParameters mp;
      mp.law = membrane::ElasticLaw::skalak;
      mp.shear_modulus = nu * u / 0.6;
      mp.area_dilation_ratio = 100.0;
      const double r0 = 3.91 / dx_um;
      mp.bending_modulus = 0.0033 * r0 * r0 * mp.shear_modulus;
      mp.volume_modulus = 10.0 * mp.shear_modulus;
      mp.global_area_modulus = 10.0 * mp.shear_modulus;
      auto model = membrane::MembraneModel(mesh, mp);
      coupling::CouplingConfig cc;
      cc.viscosity_ratio = 5.0;
      coupling::CoupledSolver s(ductConfig(o, o.threads[t], lbm::Kernel::fast, u), std::move(model),
                                std::move(mesh), cc);
      const Rate rate = timeSteps([&](int n) { s.step(n); }, o.seconds);
      const double sps = rate.steps_per_wall_s;
      coupled[t] = sps * nodes * 1e-6;
      const auto health = s.health();
      std::printf("%-26s %8d %10.1f %10.3f %16.1f   (%ld steps, %s)\n", "coupled (IB, lambda 5)",
                  o.threads[t], coupled[t], 1e3 / sps, rate.steps_per_cpu_s * nodes * 1e-6,
                  long(s.steps()), health.ok() ? "membrane healthy" : health.describe().c_str());
    }
#endif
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
