// Cost of the rigid-mode correction (SolverSettings::rigid_correction) per step: a free tet
// box of --cells³ cells, with and without a ground plane with friction, 1 thread, the default
// 20 sweeps, ms per step with the correction off and on (minimum over --reps groups of 4
// steps, after 3 warm-up steps), and its centre-of-mass fall after those steps against exact
// implicit Euler.
//   bench_rigid_correction [--cells 8,21] [--reps 5] [--clock cpu|wall] [--csv PATH]
#include <cstdio>
#include <string>
#include <vector>

#include "common.hpp"
#include "vbd/vbd.hpp"

using namespace vbd;
using namespace vbd::bench;

namespace {

struct Options {
  std::vector<int> cells{8, 21};
  int reps = 5;
  ClockKind clock = ClockKind::cpu;
  std::string csv;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Cost of the rigid-mode correction per step: a free tet box, with and without a "
               "ground plane with friction.",
               "bench_rigid_correction"};
  app::set_help(app);
  app.add_option("--cells", o.cells, "cells per side of the box (default 8,21)")
      ->delimiter(',')->check(app::at_least(1));
  app.add_option("--reps", o.reps, "timed repetitions (default 5)")->check(app::at_least(1));
  app.add_option_function<std::string>(
         "--clock", [&o](const std::string& c) { o.clock = c == "cpu" ? ClockKind::cpu : ClockKind::wall; },
         "cpu (process CPU time) or wall (default cpu)")
      ->check(CLI::IsMember({"cpu", "wall"}));
  app.add_option("--csv", o.csv, "the CSV file (default: none)");
  parse_or_exit(app, argc, argv);
  set_num_threads(1);
  CsvWriter csv = open_csv_or_exit(o.csv);
  csv.header("rigid-mode correction cost, free SNH box, 20 sweeps, h = 1/60, 1 thread, load " +
                 load_average(),
             command_line(argc, argv));
  csv.line("cells,vertices,plane,rigid_correction,ms_per_step,fall_error_percent");
  SolidMaterial mat;
  mat.youngs_modulus = 1e6;
  for (int n : o.cells)
    for (int plane = 0; plane < 2; ++plane)
      for (int on = 0; on < 2; ++on) {
        Model<double> m;
        m.add_tet_mesh(make_tet_box(n, n, n, {{1, 1, 1}}, {{0, plane ? 0.0 : 10.0, 0}}), mat);
        if (plane) m.add_plane({{0, 0, 0}}, {{0, 1, 0}}, 1e6, 0.3);
        m.finalize();
        Solver<double> s(std::move(m));
        s.settings().rigid_correction = on == 1;
        const double h = 1.0 / 60.0;
        auto com_y = [&] {
          double c = 0, M = 0;
          for (Index i = 0; i < s.model().num_vertices(); ++i) {
            c += s.model().masses()[i] * s.positions()[i][1];
            M += s.model().masses()[i];
          }
          return c / M;
        };
        const double y0 = com_y();
        int steps = 0;
        auto step = [&] {
          if (!s.step(h).ok()) throw std::runtime_error("step failed");
          ++steps;
        };
        for (int k = 0; k < 3; ++k) step();
        double best = 1e300;
        for (int r = 0; r < o.reps; ++r) {
          const double t0 = now_ms(o.clock);
          for (int k = 0; k < 4; ++k) step();
          best = std::min(best, (now_ms(o.clock) - t0) / 4.0);
        }
        // free fall only: implicit Euler falls h² g N(N+1)/2 in N steps from rest
        const double exact = h * h * 9.81 * steps * (steps + 1) / 2.0;
        const double err = plane ? 0.0 : 100.0 * ((y0 - com_y()) - exact) / exact;
        char line[256];
        std::snprintf(line, sizeof line, "%d,%d,%d,%d,%.3f,%.3g", n, s.model().num_vertices(),
                      plane, on, best, err);
        csv.line(line);
      }
  return 0;
}
