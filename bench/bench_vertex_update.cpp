// Cost of one vertex block update: wall time of the sweeps / (sweeps × free vertices).
//
// Scene: a stable Neo-Hookean tet cube (make_tet_box, n³ vertices) clamped at its x = 0 face,
// sagging under gravity. For every size × precision × thread count:
//   * a fresh Solver on the shared model, `--warmup` full steps (so the body is deformed,
//     the caches and the OpenMP pool are warm),
//   * `--reps` repetitions of: begin_step (untimed), `--sweeps` sweep() calls (timed),
//     end_step (untimed); report_residual is off so no residual pass runs at all,
//   * the median and the minimum over the repetitions, in µs per vertex update.
//
//   bench_vertex_update [--sizes 10000,100000] [--reals float,double] [--threads 1,2]
//                       [--reps 7] [--sweeps 10] [--warmup 3] [--E 1e5] [--clock wall|cpu]
//                       [--csv PATH] [--scene box|cloth] [--damping K_D]
//
// --damping sets the material's Rayleigh k_d (seconds; default 0): the box's tets, or the
// cloth's membranes and hinges.
//
// --clock cpu times the sweeps in process CPU time (all threads summed): on a loaded machine
// it is steadier than wall time for 1 thread; for several threads it is the total CPU cost
// (OpenMP spin-waiting included), not the elapsed time.
//
// CSV (stdout and --csv, default bench/results/vertex_update.csv; '#' lines are comments):
//   scene,vertices,elements,colors,real,threads,sweeps,us_per_vertex_update_median,
//   us_per_vertex_update_min
// Progress and the coloring details also go to stderr.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "common.hpp"
#include "vbd/vbd.hpp"

namespace {

using namespace vbd;

struct Options {
  std::vector<long> sizes{10000, 100000};
  std::vector<std::string> reals{"float", "double"};
  std::vector<int> threads{1, 2};
  int reps = 7;
  int sweeps = 10;
  int warmup = 3;
  double youngs = 1e5;
  bool cpu_clock = false;  // --clock cpu: process CPU time instead of wall time
  std::string csv = "bench/results/vertex_update.csv";
  std::string scene = "box";  // box: SNH tet box (sizes = vertices); cloth: sizes = quads per side
  double damping = 0.0;       // Rayleigh k_d of every element, seconds
};

Options parse(int argc, char** argv) {
  Options o;
  CLI::App app{"Time of the vertex update (docs/method.md 5) per vertex, for model sizes, "
               "precisions and thread counts.",
               "bench_vertex_update"};
  app::set_help(app);
  app.add_option("--sizes", o.sizes, "model sizes: vertices of the box, or quads per side of the cloth (default 10000,100000)")
      ->delimiter(',')->check(app::at_least(1));
  app.add_option("--reals", o.reals, "precisions (default float,double)")
      ->delimiter(',')->check(CLI::IsMember({"float", "double"}));
  app.add_option("--threads", o.threads, "thread counts (default 1,2)")
      ->delimiter(',')->check(app::at_least(1));
  app.add_option("--reps", o.reps, "timed repetitions (default 7)")->check(app::at_least(1));
  app.add_option("--sweeps", o.sweeps, "sweeps per repetition (default 10)")->check(app::at_least(1));
  app.add_option("--warmup", o.warmup, "untimed repetitions first (default 3)")->check(app::at_least(0));
  app.add_option("--E", o.youngs, "Young's modulus in Pa (default 1e5)")->check(app::positive_number());
  app.add_option_function<std::string>("--clock", [&o](const std::string& c) { o.cpu_clock = c == "cpu"; },
                                       "wall or cpu (process CPU time) (default wall)")
      ->check(CLI::IsMember({"wall", "cpu"}));
  app.add_option("--csv", o.csv, "the CSV file (default bench/results/vertex_update.csv)");
  app.add_option("--scene", o.scene,
                 "box: an SNH tet box; cloth: a 1 m StVK cloth with dihedral bending, pinned at two "
                 "corners (default box)")
      ->check(CLI::IsMember({"box", "cloth"}));
  app.add_option("--damping", o.damping, "Rayleigh k_d in seconds of every element (default 0)")
      ->type_name("K_D")->check(app::number_in());
  bench::parse_or_exit(app, argc, argv);
  return o;
}

struct Measurement {
  double median_us, min_us;
  Index free_vertices;
};

template <typename Real>
Measurement measure(const std::shared_ptr<const Model<Real>>& model, const Options& o) {
  Solver<Real> s(model);
  s.settings().report_residual = false;
  s.settings().residual_tolerance = 0.0;
  s.settings().iterations = o.sweeps;
  const double h = 1.0 / 60.0;
  for (int k = 0; k < o.warmup; ++k) {
    const StepReport r = s.step(h);
    if (!r.ok()) throw std::runtime_error("warm-up step failed: " + r.message);
  }
  Index free = 0;
  for (auto c : model->constraints()) free += c != VertexConstraint::fixed;
  const bench::ClockKind clock = o.cpu_clock ? bench::ClockKind::cpu : bench::ClockKind::wall;
  std::vector<double> us;
  for (int rep = 0; rep < o.reps; ++rep) {
    s.begin_step(h);
    const double t0 = bench::now_ms(clock);
    for (int k = 0; k < o.sweeps; ++k)
      if (!s.sweep()) throw std::runtime_error("sweep failed: " + s.report().message);
    const double ms = bench::now_ms(clock) - t0;
    s.end_step();
    us.push_back(1e3 * ms / (double(o.sweeps) * double(free)));
  }
  // Sanity: the body must have moved (gravity) and stayed finite.
  double sag = 0;
  for (Index i = 0; i < model->num_vertices(); ++i) {
    if (!all_finite(s.positions()[i])) throw std::runtime_error("non-finite position");
    sag = std::max(sag, double(model->rest_positions()[i][1] - s.positions()[i][1]));
  }
  std::fprintf(stderr, "    max sag after %d steps: %.3g m\n", o.warmup + o.reps, sag);
  return {bench::median(us), bench::minimum(us), free};
}

template <typename Real>
std::shared_ptr<const Model<Real>> build(const TetMesh& mesh, double youngs, double damping) {
  SolidMaterial mat;
  mat.damping = damping;
  mat.model = SolidModel::stable_neo_hookean;
  mat.youngs_modulus = youngs;
  mat.poisson_ratio = 0.3;
  auto m = std::make_shared<Model<Real>>();
  m->add_tet_mesh(mesh, mat, "box");
  for (Index i = 0; i < m->num_vertices(); ++i)
    if (mesh.X[i][0] <= 1e-12) m->fix_vertex(i);
  m->finalize();
  return m;
}

// Coloring summary: all vertices and free vertices per color (the solver's groups).
template <typename Real>
std::string coloring_summary(const Model<Real>& m) {
  const Coloring& c = m.coloring();
  Index lo = std::numeric_limits<Index>::max(), hi = 0;
  std::string sizes;
  for (int k = 0; k < c.num_colors(); ++k) {
    Index free = 0;
    for (Index v : c.group(k)) free += m.constraints()[v] != VertexConstraint::fixed;
    lo = std::min(lo, free);
    hi = std::max(hi, free);
    if (k) sizes += ' ';
    sizes += std::to_string(c.color_size(k));
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "colors=%d balance=%.3f free_balance=%.3f sizes=[", c.num_colors(),
                c.balance_ratio(), lo > 0 ? double(hi) / double(lo) : 0.0);
  std::string out = buf;
  out += sizes;
  out += ']';
  return out;
}

template <typename Real>
std::shared_ptr<const Model<Real>> build_cloth(const TriMesh& mesh, double damping) {
  ClothMaterial mat;  // E t = 1e3 N/m, 0.2 kg/m², bending k = D/2
  mat.damping = damping;
  mat.youngs_modulus = 1e6;
  mat.thickness = 1e-3;
  mat.areal_density = 0.2;
  auto m = std::make_shared<Model<Real>>();
  m->add_cloth(mesh, mat, "cloth");
  const int n = int(std::lround(std::sqrt(double(mesh.X.size())))) - 1;
  m->fix_vertex(0);
  m->fix_vertex(n);
  m->finalize();
  return m;
}

template <typename Real>
void run_real(const TetMesh& mesh, const TriMesh& cloth, const std::string& real,
              const Options& o, bench::CsvWriter& out) {
  const bool is_cloth = o.scene == "cloth";
  const auto model = is_cloth ? build_cloth<Real>(cloth, o.damping) : build<Real>(mesh, o.youngs, o.damping);
  const std::string scene = is_cloth ? "stvk_cloth_bending_pinned" : "snh_box_clamped";
  const std::size_t nverts = is_cloth ? cloth.X.size() : mesh.X.size();
  const std::size_t nelems = model->num_elements();
  std::fprintf(stderr, "  %s: %s\n", real.c_str(), coloring_summary(*model).c_str());
  if (real == o.reals.front())
    out.comment(scene + " " + std::to_string(nverts) + " vertices: " + coloring_summary(*model));
  for (int t : o.threads) {
    set_num_threads(t);
    const int actual = max_threads();
    if (actual != t)
      std::fprintf(stderr, "    warning: asked for %d threads, running with %d\n", t, actual);
    std::fprintf(stderr, "  %s, %d thread(s) ...\n", real.c_str(), actual);
    const Measurement m = measure<Real>(model, o);
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s,%zu,%zu,%d,%s,%d,%d,%.5f,%.5f", scene.c_str(),
                  nverts, nelems, model->coloring().num_colors(), real.c_str(),
                  actual, o.sweeps, m.median_us, m.min_us);
    out.line(buf);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  bench::CsvWriter out = bench::open_csv_or_exit(o.csv);
  const int saved_threads = max_threads();
  char head[320];
  std::snprintf(head, sizeof head,
                "bench_vertex_update: us per vertex update = sweep %s time / (sweeps x free "
                "vertices); median and min over %d repetitions of %d sweeps after %d warm-up "
                                "steps (h = 1/60, E = %g Pa, nu = 0.3, k_d = %g s)",
                o.cpu_clock ? "process CPU" : "wall", o.reps, o.sweeps, o.warmup, o.youngs,
                o.damping);
  out.header(head, bench::command_line(argc, argv));
  out.comment("hardware threads: " + std::to_string(bench::hardware_threads()) +
              ", load average at start: " + bench::load_average());
  out.line("scene,vertices,elements,colors,real,threads,sweeps,us_per_vertex_update_median,"
           "us_per_vertex_update_min");
  try {
    for (long target : o.sizes) {
      TetMesh mesh;
      TriMesh cloth;
      if (o.scene == "cloth") {
        const int q = std::max(1, int(target));
        cloth = make_cloth_grid(q, q, 1.0, 1.0, {{0.0, 1.0, 0.0}});
        std::fprintf(stderr, "cloth %dx%d quads = %zu vertices, %zu triangles\n", q, q,
                     cloth.X.size(), cloth.tris.size());
      } else {
        const int n = std::max(2, int(std::lround(std::cbrt(double(target)))));  // per side
        mesh = make_tet_box(n - 1, n - 1, n - 1, {{1.0, 1.0, 1.0}});
        std::fprintf(stderr, "box %d^3 = %zu vertices, %zu tets\n", n, mesh.X.size(),
                     mesh.tets.size());
      }
      for (const auto& r : o.reals) {
        if (r == "float") run_real<float>(mesh, cloth, r, o, out);
        else run_real<double>(mesh, cloth, r, o, out);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  out.comment("load average at end: " + bench::load_average());
  set_num_threads(saved_threads);
  return 0;
}
