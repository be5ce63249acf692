// Residual reduction per sweep, plain VBD vs Chebyshev-accelerated, on one implicit Euler
// step of a clamped stable Neo-Hookean beam (tests/fixtures clamped_beam).
//
// For every configuration a fresh solver runs `--warmup` ordinary steps (0 by default: the
// measured step starts from rest), then begin_step(1/60) (adaptive initial guess), then
// `--sweeps` sweeps; after each sweep it records ‖∇G(x)‖ / ‖∇G(x_init)‖ (residual_norm()
// divided by its value right after begin_step). Per configuration it also prints the average
// reduction factor per sweep, the geometric mean of r_{k+1}/r_k over the first 50 sweeps
// (= (r_50/r_0)^(1/50)).
//
//   bench_convergence [--E 1e5] [--nu 0.3] [--cells 20,5,5] [--size 1,0.25,0.25]
//                     [--sweeps 100] [--rhos 0.8,0.9,0.95] [--warmup 0] [--no-guard]
//                     [--csv PATH]
//
// CSV (stdout and --csv, default bench/results/convergence.csv; '#' lines are comments):
//   config,rho,iteration,relative_residual      (iteration 0 is x_init, = 1)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "common.hpp"
#include "fixtures/scenes.hpp"
#include "vbd/vbd.hpp"

namespace {

using namespace vbd;

struct Options {
  double youngs = 1e5, nu = 0.3;
  int nx = 20, ny = 5, nz = 5;
  Vec3d size{{1.0, 0.25, 0.25}};
  int sweeps = 100;
  std::vector<double> rhos{0.8, 0.9, 0.95};
  int warmup = 0;
  bool guard = true;
  std::string csv = "bench/results/convergence.csv";
};

Options parse(int argc, char** argv) {
  Options o;
  CLI::App app{"Residual reduction per sweep, plain VBD vs Chebyshev-accelerated, on one implicit "
               "Euler step of a clamped stable Neo-Hookean beam.",
               "bench_convergence"};
  app::set_help(app);
  app.add_option("--E", o.youngs, "Young's modulus in Pa (default 1e5)")->check(app::positive_number());
  app.add_option("--nu", o.nu, "Poisson ratio (default 0.3)")->check(app::number_in());
  app.add_option_function<std::vector<int>>(
         "--cells", [&o](const std::vector<int>& v) { o.nx = v[0], o.ny = v[1], o.nz = v[2]; },
         "cells nx,ny,nz (default 20,5,5)")
      ->type_name("NX,NY,NZ")->expected(3)->delimiter(',')->check(app::at_least(1));
  app.add_option_function<std::vector<double>>(
         "--size", [&o](const std::vector<double>& v) { o.size = Vec3d{{v[0], v[1], v[2]}}; },
         "lengths sx,sy,sz in m (default 1,0.25,0.25)")
      ->type_name("SX,SY,SZ")->expected(3)->delimiter(',')->check(app::positive_number());
  app.add_option("--sweeps", o.sweeps, "sweeps (default 100)")->check(app::at_least(1));
  app.add_option("--rhos", o.rhos, "Chebyshev spectral radii (default 0.8,0.9,0.95)")
      ->delimiter(',')->check(app::number_in(0, true, 1, true));
  app.add_option("--warmup", o.warmup, "untimed runs first (default 0)")->check(app::at_least(0));
  app.add_flag_callback("--no-guard", [&o] { o.guard = false; }, "no initial-guess energy guard")
      ->disable_flag_override();
  app.add_option("--csv", o.csv, "the CSV file (default bench/results/convergence.csv)");
  bench::parse_or_exit(app, argc, argv);
  return o;
}

struct Run {
  std::string config;
  double rho;  // 0 for plain
  std::vector<double> rel;  // rel[k] after k sweeps
  int restarts = 0;
  int first_restart = -1;  // sweep after which the guard first undid an extrapolation
  double initial_residual = 0;
};

Run run(const Options& o, const std::string& config, double rho) {
  SolidMaterial mat;
  mat.model = SolidModel::stable_neo_hookean;
  mat.youngs_modulus = o.youngs;
  mat.poisson_ratio = o.nu;
  Solver<double> s(fixtures::clamped_beam<double>(o.nx, o.ny, o.nz, o.size, mat));
  s.settings().report_residual = false;
  const double h = 1.0 / 60.0;
  for (int k = 0; k < o.warmup; ++k)
    if (!s.step(h).ok()) throw std::runtime_error("warm-up step failed");
  s.settings().chebyshev = rho > 0;
  s.settings().chebyshev_rho = rho > 0 ? rho : 0.95;
  s.settings().chebyshev_guard = o.guard;
  Run r{config, rho, {}, 0, -1, 0};
  s.begin_step(h);
  r.initial_residual = s.residual_norm();
  r.rel.push_back(1.0);
  for (int k = 0; k < o.sweeps; ++k) {
    if (!s.sweep()) throw std::runtime_error(config + ": sweep failed: " + s.report().message);
    r.rel.push_back(r.initial_residual > 0 ? s.residual_norm() / r.initial_residual : 0.0);
    if (r.first_restart < 0 && s.report().chebyshev_restarts > 0) r.first_restart = k + 1;
  }
  r.restarts = s.report().chebyshev_restarts;
  s.end_step();
  return r;
}

// Geometric mean of r_{k+1}/r_k for k < n, i.e. (r_n / r_0)^(1/n).
double mean_factor(const std::vector<double>& rel, int n) {
  n = std::min<int>(n, int(rel.size()) - 1);
  if (n < 1 || !(rel[n] > 0)) return 0.0;
  return std::pow(rel[n] / rel[0], 1.0 / n);
}

int sweeps_to(const std::vector<double>& rel, double tol) {
  for (std::size_t k = 0; k < rel.size(); ++k)
    if (rel[k] < tol) return int(k);
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  bench::CsvWriter out = bench::open_csv_or_exit(o.csv);
  std::vector<Run> runs;
  try {
    runs.push_back(run(o, "plain", 0.0));
    for (double rho : o.rhos) {
      char name[32];
      std::snprintf(name, sizeof name, "chebyshev_%g", rho);
      runs.push_back(run(o, name, rho));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }

  const int nv = (o.nx + 1) * (o.ny + 1) * (o.nz + 1);
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "bench_convergence: clamped SNH beam %dx%dx%d cells (%d vertices), size "
                "%gx%gx%g m, E = %g Pa, nu = %g, density 1000; one step h = 1/60 after %d "
                "warm-up steps, adaptive initial guess, Chebyshev guard %s, double",
                o.nx, o.ny, o.nz, nv, o.size[0], o.size[1], o.size[2], o.youngs, o.nu, o.warmup,
                o.guard ? "on" : "off");
  out.header(buf, bench::command_line(argc, argv));
  std::snprintf(buf, sizeof buf, "# initial residual |grad G(x_init)| = %.6g", runs[0].initial_residual);
  out.line(buf);
  out.line("config,rho,iteration,relative_residual");
  for (const Run& r : runs)
    for (std::size_t k = 0; k < r.rel.size(); ++k) {
      std::snprintf(buf, sizeof buf, "%s,%g,%zu,%.6e", r.config.c_str(), r.rho, k, r.rel[k]);
      out.line(buf);
    }
  out.line("# summary: config, mean reduction factor per sweep over sweeps 1-50 and 1-" +
           std::to_string(o.sweeps) +
           ", relative residual at the end, sweeps to 1e-2 / 1e-4 (-1: not reached), "
           "Chebyshev guard restarts (and the sweep of the first one)");
  for (const Run& r : runs) {
    std::snprintf(buf, sizeof buf, "#   %-16s factor50=%.4f factor%d=%.4f final=%.3e to1e-2=%d to1e-4=%d restarts=%d first_restart=%d",
                  r.config.c_str(), mean_factor(r.rel, 50), o.sweeps, mean_factor(r.rel, o.sweeps),
                  r.rel.back(), sweeps_to(r.rel, 1e-2), sweeps_to(r.rel, 1e-4), r.restarts, r.first_restart);
    out.line(buf);
    std::fprintf(stderr, "%s\n", buf + 2);
  }
  return 0;
}
