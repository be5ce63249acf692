// Nearly incompressible tets at a fixed number of sweeps (StepReport::near_incompressible,
// docs/method.md §15): a 1 x 0.1 x 0.1 m beam (E = 1e7, 10x2x2 cells, k_d = 0.01) clamped at
// x = 0 settles under gravity for --seconds at h = 1/60; its lowest point against the
// converged static sag (Newton, undamped, steps of 10 s from rest), and how many steps the
// report flagged. Not a timing: the figures are deterministic.
// Each case runs with the coarse correction off and on (--coarse 0,1).
//   bench_incompressible [--sweeps 20,100,500] [--nu 0.3,0.495,...] [--coarse 0,1]
//                        [--seconds 10] [--csv PATH]
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "common.hpp"
#include "fixtures/scenes.hpp"
#include "vbd/reference/newton.hpp"
#include "vbd/vbd.hpp"

using namespace vbd;
using namespace vbd::bench;

namespace {

struct Options {
  std::vector<int> sweeps{20, 100, 500};
  std::vector<double> nu{0.3, 0.495, 0.499, 0.4995, 0.4999, 0.49995, 0.49999, 0.4999999};
  std::vector<int> coarse{0, 1};
  double seconds = 10.0;
  std::string csv;
};

Model<double> beam(double nu, double damping) {
  SolidMaterial mat;
  mat.youngs_modulus = 1e7;
  mat.poisson_ratio = nu;
  mat.density = 1000.0;
  mat.damping = damping;
  return fixtures::clamped_beam<double>(10, 2, 2, {{1.0, 0.1, 0.1}}, mat);
}

double sag(std::span<const Vec3d> x) {
  double y = 0;
  for (const auto& p : x) y = std::min(y, p[1]);
  return -y;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Nearly incompressible tets at a fixed number of sweeps: a clamped beam settling "
               "against its converged static sag.",
               "bench_incompressible"};
  app::set_help(app);
  app.add_option("--sweeps", o.sweeps, "sweeps per step (default 20,100,500)")
      ->delimiter(',')->check(app::at_least(1));
  app.add_option("--nu", o.nu, "Poisson ratios (default 0.3,0.495,...,0.4999999)")
      ->delimiter(',')->check(app::number_in(0, false, 0.5, true));
  app.add_option("--coarse", o.coarse, "two-level correction: 0 (off), 1 (on) (default 0,1)")
      ->delimiter(',')->check(CLI::Range(0, 1));
  app.add_option("--seconds", o.seconds, "simulated seconds (default 10)")->check(app::positive_number());
  app.add_option("--csv", o.csv, "the CSV file (default: none)");
  parse_or_exit(app, argc, argv);
  CsvWriter csv = open_csv_or_exit(o.csv);
  csv.header("clamped beam settling at fixed sweeps against its converged static sag",
             command_line(argc, argv));
  csv.line("nu,lambda_over_mu,coarse_correction,sweeps,static_sag_m,settled_sag_m,percent_of_static,flagged_steps,steps");
  const double h = 1.0 / 60.0;
  const int steps = std::max(1, int(std::lround(o.seconds / h)));
  for (double nu : o.nu) {
    Solver<double> ref(beam(nu, 0.0));
    NewtonSettings ns;
    ns.max_iterations = 500;
    ns.tolerance = 1e-9;
    for (int k = 0; k < 3; ++k) {
      ref.begin_step(10.0);
      ref.set_iterate(newton_minimize(ref, ns).x);
      ref.end_step();
      ref.set_velocities(std::vector<Vec3d>(ref.model().num_vertices(), Vec3d::zero()));
    }
    const double s_static = sag(ref.positions());
    for (int coarse : o.coarse)
    for (int sweeps : o.sweeps) {
      Solver<double> s(beam(nu, 0.01));
      s.settings().iterations = sweeps;
      s.settings().coarse_correction = coarse == 1;
      int flagged = 0;
      for (int k = 0; k < steps; ++k) {
        const StepReport r = s.step(h);
        if (!r.ok()) {
          std::fprintf(stderr, "bench_incompressible: step failed: %s\n", r.message.c_str());
          return 1;
        }
        flagged += r.near_incompressible;
      }
      const double s_vbd = sag(s.positions());
      char buf[256];
      std::snprintf(buf, sizeof buf, "%.9g,%.6g,%d,%d,%.6g,%.6g,%.1f,%d,%d", nu, s.max_lame_ratio(),
                    coarse, sweeps, s_static, s_vbd, 100.0 * s_vbd / s_static, flagged, steps);
      csv.line(buf);
    }
  }
  return 0;
}
