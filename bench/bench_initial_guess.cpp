// Cost of the energy guard on the adaptive initial guess (SolverSettings::
// initial_guess_energy_guard): per step, begin_step with the guard on and off, against one
// sweep and one objective evaluation, and the guard's share of a step of k sweeps.
//
// Scene: the stable Neo-Hookean tet cube of bench_vertex_update (n³ vertices, 1 m, clamped at
// x = 0, E = 1e5 Pa, ν = 0.3), h = 1/60, `--warmup` steps of 20 sweeps first. Then `--reps`
// times, for each sweep count k of `--sweeps`: one step with the guard off and one with it on
// (begin_step timed, one objective() timed, k sweeps timed one by one, end_step). Times are
// process CPU (std::clock, all threads summed) by default, which a loaded machine inflates
// less than wall time; --clock wall for wall time.
//
//   bench_initial_guess [--size 10000] [--sweeps 1,20] [--reps 15] [--warmup 3]
//                       [--threads 1] [--clock cpu|wall] [--csv PATH]
//
// CSV (stdout and --csv, default bench/results/initial_guess.csv; '#' lines are comments):
// vertices,tets,threads,sweeps,begin_off_ms,begin_on_ms,guard_ms,objective_ms,sweep_ms,
// guard_per_sweep,guard_share_of_step — medians; guard_ms = begin_on − begin_off;
// guard_share_of_step = guard_ms / (begin_off_ms + k sweep_ms). The step report's
// initial_guess_reset count (resets) is printed too: the cost is the same either way.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "common.hpp"
#include "vbd/vbd.hpp"

namespace {

using namespace vbd;

struct Options {
  long size = 10000;
  std::vector<int> sweeps{1, 20};
  int reps = 15;
  int warmup = 3;
  int threads = 1;
  bool cpu_clock = true;
  std::string csv = "bench/results/initial_guess.csv";
};

Options parse(int argc, char** argv) {
  Options o;
  CLI::App app{"Cost of the energy guard on the adaptive initial guess per step: begin_step with "
               "the guard on and off.",
               "bench_initial_guess"};
  app::set_help(app);
  app.add_option("--size", o.size, "tet box vertices (default 10000)")->check(app::at_least(8));
  app.add_option("--sweeps", o.sweeps, "sweeps per step (default 1,20)")
      ->delimiter(',')->check(app::at_least(1));
  app.add_option("--reps", o.reps, "timed repetitions (default 15)")->check(app::at_least(1));
  app.add_option("--warmup", o.warmup, "untimed repetitions first (default 3)")->check(app::at_least(0));
  app.add_option("--threads", o.threads, "threads (default 1)")->check(app::at_least(1));
  app.add_option_function<std::string>("--clock", [&o](const std::string& c) { o.cpu_clock = c == "cpu"; },
                                       "cpu (process CPU time) or wall (default cpu)")
      ->check(CLI::IsMember({"wall", "cpu"}));
  app.add_option("--csv", o.csv, "the CSV file");
  bench::parse_or_exit(app, argc, argv);
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  bench::CsvWriter out = bench::open_csv_or_exit(o.csv);
  const bench::ClockKind clock = o.cpu_clock ? bench::ClockKind::cpu : bench::ClockKind::wall;
  const int saved_threads = max_threads();
  set_num_threads(o.threads);

  const int n = std::max(2, int(std::lround(std::cbrt(double(o.size)))));
  const TetMesh mesh = make_tet_box(n - 1, n - 1, n - 1, {{1.0, 1.0, 1.0}});
  SolidMaterial mat;
  mat.model = SolidModel::stable_neo_hookean;
  mat.youngs_modulus = 1e5;
  mat.poisson_ratio = 0.3;
  auto model = std::make_shared<Model<double>>();
  model->add_tet_mesh(mesh, mat, "box");
  for (Index i = 0; i < model->num_vertices(); ++i)
    if (mesh.X[i][0] <= 1e-12) model->fix_vertex(i);
  model->finalize();

  char head[320];
  std::snprintf(head, sizeof head,
                "bench_initial_guess: adaptive-guess energy guard cost, %s time in ms, medians "
                "over %d repetitions; SNH box %d^3 clamped at x = 0, h = 1/60, %d warm-up steps",
                o.cpu_clock ? "process CPU" : "wall", o.reps, n, o.warmup);
  out.header(head, bench::command_line(argc, argv));
  out.comment("load average at start: " + bench::load_average());
  out.line("vertices,tets,threads,sweeps,begin_off_ms,begin_on_ms,guard_ms,objective_ms,sweep_ms,"
           "guard_per_sweep,guard_share_of_step");
  const double h = 1.0 / 60.0;
  for (int k : o.sweeps) {
    Solver<double> s(model);
    s.settings().report_residual = false;
    s.settings().iterations = 20;
    for (int w = 0; w < o.warmup; ++w)
      if (!s.step(h).ok()) {
        std::fprintf(stderr, "error: warm-up step failed: %s\n", s.report().message.c_str());
        return 1;
      }
    std::vector<double> begin_on, begin_off, objective, sweep;
    int resets = 0;
    for (int r = 0; r < o.reps; ++r) {
      for (int on = 0; on < 2; ++on) {
        s.settings().initial_guess_energy_guard = on != 0;
        double t0 = bench::now_ms(clock);
        s.begin_step(h);
        (on ? begin_on : begin_off).push_back(bench::now_ms(clock) - t0);
        resets += s.report().initial_guess_reset;
        t0 = bench::now_ms(clock);
        volatile double g = double(s.objective());
        (void)g;
        objective.push_back(bench::now_ms(clock) - t0);
        for (int j = 0; j < k; ++j) {
          t0 = bench::now_ms(clock);
          if (!s.sweep()) {
            std::fprintf(stderr, "error: sweep failed: %s\n", s.report().message.c_str());
            return 1;
          }
          sweep.push_back(bench::now_ms(clock) - t0);
        }
        s.end_step();
      }
    }
    const double off = bench::median(begin_off), on = bench::median(begin_on);
    const double guard = on - off, sw = bench::median(sweep);
    char line[320];
    std::snprintf(line, sizeof line, "%zu,%zu,%d,%d,%.4g,%.4g,%.4g,%.4g,%.4g,%.3g,%.3g",
                  mesh.X.size(), mesh.tets.size(), o.threads, k, off, on, guard,
                  bench::median(objective), sw, guard / sw, guard / (off + k * sw));
    out.line(line);
    std::fprintf(stderr, "  %d sweeps/step: guard = %.2f of a sweep, %.1f %% of a step (%d resets)\n",
                 k, guard / sw, 100.0 * guard / (off + k * sw), resets);
  }
  set_num_threads(saved_threads);
  return 0;
}
