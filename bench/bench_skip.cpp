// "Skip what the scene does not need": pairs of configurations that must cost the same.
//
// Each pair times A (the scene without a feature) against B (the same scene with the feature
// compiled in and configured, but unused), and reports the median over --reps of the paired
// ratio B/A; a pair passes when the ratio is at most 1 + --tolerance (3 %).
//
//   lean pairs     A is a hand-written sweep over the element types the scene uses and
//                  nothing else (inertia + elements + 3×3 solve, the same colors, the same
//                  chunking; no damping branch, no planes, no contacts, no constraint test,
//                  no other element blocks), B the library's Solver::sweep(). Both start from
//                  the same begin_step state; the CSV's `agree` column is the largest
//                  position difference between the two after the timed sweeps, relative to
//                  the largest displacement of the step (≈ rounding).
//   library pairs  A and B are both Solvers: contacts (none vs a ContactSet that nothing can
//                  reach), a plane nothing touches, bending hinges of stiffness 0 vs none.
//   pinned         B pins half of A's vertices; the ratio is per free vertex update (pinned
//                  vertices should cost nothing per sweep).
//   control        A against itself: the ratio's spread is the noise level of this machine.
//
// Timing: for every repetition, A and B in alternating order (AB, BA, AB, ...), each run from
// the same saved state: begin_step (untimed unless --mode step), --sweeps timed sweeps,
// end_step (untimed). Mode `step` (contact pairs) times whole steps (detection included).
// The ratio is the median of the per-repetition ratios, p25/p75 its spread.
//
//   bench_skip [--reps 21] [--sweeps 20] [--size 1000] [--cloth 48] [--threads 1]
//              [--tolerance 0.03] [--clock cpu|wall] [--pairs NAME,...]
//              [--csv bench/results/skip_pairs.csv]
//
// --clock cpu (default): process CPU time (for 1 thread: this benchmark's own time, far
// steadier on a shared machine); wall: elapsed time.
//
// CSV: pair,feature,mode,vertices,a_ms,b_ms,ratio,ratio_p25,ratio_p75,expected,agree,pass
// ('#' lines are comments: the command and the load average).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "common.hpp"
#include "vbd/vbd.hpp"

namespace {

using namespace vbd;
using Real = double;
using Vec3 = Vec3T<Real>;
using Mat3 = Mat3T<Real>;

struct Options {
  int reps = 21;
  int sweeps = 20;
  long size = 1000;  // tet box vertices (small enough for L2: steadier on a shared machine)
  int cloth = 48;    // cloth quads per side
  int threads = 1;
  double tolerance = 0.03;
  bool cpu_clock = true;
  std::vector<std::string> only;  // --pairs: run only these pairs
  std::string csv = "bench/results/skip_pairs.csv";
};

Options parse(int argc, char** argv) {
  Options o;
  CLI::App app{"Pairs of configurations that must cost the same (the solver skips what the scene "
               "does not need): time per sweep of each.",
               "bench_skip"};
  app::set_help(app);
  app.add_option("--reps", o.reps, "timed repetitions (default 21)")->check(app::at_least(1));
  app.add_option("--sweeps", o.sweeps, "sweeps per repetition (default 20)")->check(app::at_least(1));
  app.add_option("--size", o.size, "tet box vertices (default 1000)")->check(app::at_least(8));
  app.add_option("--cloth", o.cloth, "cloth quads per side (default 48)")->check(app::at_least(2));
  app.add_option("--threads", o.threads, "threads (default 1)")->check(app::at_least(1));
  app.add_option("--tolerance", o.tolerance, "relative difference a pair may show (default 0.03)")
      ->check(app::number_in());
  app.add_option("--csv", o.csv, "the CSV file (default bench/results/skip_pairs.csv)");
  app.add_option_function<std::string>("--clock", [&o](const std::string& c) { o.cpu_clock = c == "cpu"; },
                                       "cpu (process CPU time) or wall (default cpu)")
      ->check(CLI::IsMember({"cpu", "wall"}));
  app.add_option("--pairs", o.only, "run only these pairs (default: all)")->delimiter(',');
  bench::parse_or_exit(app, argc, argv);
  return o;
}

// ---- scenes -----------------------------------------------------------------------------

SolidMaterial box_material(double k_d = 0.0) {
  SolidMaterial m;
  m.youngs_modulus = 1e5;
  m.damping = k_d;
  return m;
}

// A unit SNH cube of ~n vertices, clamped at x = 0 when `clamp` (else free, resting on
// whatever the caller adds); `pin_half` fixes every vertex with x < 0.5 as well.
std::shared_ptr<Model<Real>> tet_box(long n, bool pin_half = false,
                                     std::function<void(Model<Real>&)> extra = {}) {
  const int k = std::max(2, int(std::lround(std::cbrt(double(n)))));
  const TetMesh mesh = make_tet_box(k - 1, k - 1, k - 1, {{1.0, 1.0, 1.0}});
  auto m = std::make_shared<Model<Real>>();
  m->add_tet_mesh(mesh, box_material(), "box");
  for (Index i = 0; i < m->num_vertices(); ++i)
    if (mesh.X[i][0] <= 1e-12 || (pin_half && mesh.X[i][0] < 0.5)) m->fix_vertex(i);
  if (extra) extra(*m);
  m->finalize();
  return m;
}

// A 1 m StVK cloth of q × q quads pinned at two corners; bending from the plate modulus
// unless `bending` is false (no hinges at all).
std::shared_ptr<Model<Real>> cloth(int q, bool bending,
                                   std::function<void(Model<Real>&, const TriMesh&)> extra = {}) {
  const TriMesh mesh = make_cloth_grid(q, q, 1.0, 1.0);
  ClothMaterial mat;
  mat.youngs_modulus = 1e5;
  mat.bending_stiffness = bending ? -1.0 : 0.0;
  auto m = std::make_shared<Model<Real>>();
  m->add_cloth(mesh, mat, "cloth");
  m->fix_vertex(0);
  m->fix_vertex(Index(q));
  if (extra) extra(*m, mesh);
  m->finalize();
  return m;
}

// ---- the lean reference sweep -----------------------------------------------------------

// Only what a scene of element types Es without damping, planes, contacts or constraints
// needs: per color, per free vertex: inertia + Σ incident elements, 3×3 solve, x += Δx.
template <typename... Es>
struct LeanSweep {
  const Model<Real>* model;
  std::vector<std::vector<Index>> groups;
  std::vector<Vec3> x, y;
  Real inv_h2 = 0;
  bool project = true;
  Real eps = 0;

  explicit LeanSweep(const Model<Real>& m) : model(&m) {
    const auto& col = m.coloring();
    for (int c = 0; c < col.num_colors(); ++c) {
      std::vector<Index> g;
      for (Index v : col.group(c))
        if (m.constraints()[v] != VertexConstraint::fixed) g.push_back(v);
      if (!g.empty()) groups.push_back(std::move(g));
    }
  }
  void begin(const Solver<Real>& s) {
    x.assign(s.positions().begin(), s.positions().end());
    y.assign(s.inertial_target().begin(), s.inertial_target().end());
    inv_h2 = Real(1) / (Real(s.step_size()) * Real(s.step_size()));
    project = s.settings().psd_projection;
    eps = std::max(Real(s.settings().singular_epsilon),
                   Real(10) * std::numeric_limits<Real>::epsilon());
  }
  template <bool PROJECT>
  void update(Index i) {
    const Real mh = model->masses()[i] * inv_h2;
    Vec3 f = (-mh) * (x[i] - y[i]);
    Mat3 H = Mat3::zero();
    add_diagonal(H, mh);
    (
        [&] {
          const auto& b = model->template block<Es>();
          for (const Incidence inc : b.incident(i)) {
            const auto& e = b.elements[inc.element];
            Vec3 xs[Es::VERTICES];
            for (int q = 0; q < Es::VERTICES; ++q) xs[q] = x[e.v[q]];
            Es::template accumulate<PROJECT>(e, xs, int(inc.local), f, H);
          }
        }(),
        ...);
    Vec3 dx;
    if (solve_symmetric3(H, f, eps, dx)) x[i] += dx;
  }
  void sweep() {
    for (const auto& group : groups) {
      const Index* verts = group.data();
      const std::size_t grain =
          std::max<std::size_t>(256, group.size() / (8 * std::size_t(std::max(1, max_threads()))));
      parallel_for(group.size(), grain, [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k) {
          if (project)
            update<true>(verts[k]);
          else
            update<false>(verts[k]);
        }
      });
    }
  }
};

// ---- timing -------------------------------------------------------------------------------

// Wall clock, or (--clock cpu, the default) the process CPU time: with one thread the CPU
// time of this benchmark alone, which other processes sharing the cores disturb far less.
bench::ClockKind g_clock = bench::ClockKind::cpu;

double now_ms() { return bench::now_ms(g_clock); }

// One timed configuration: run() restores the saved state and returns the timed ms.
struct Config {
  std::function<double()> run;
  std::function<double()> free_vertices;  // for per-vertex ratios
};

// A Solver config: warm-up steps, state saved; run = restore, then (mode sweep) begin_step,
// timed sweeps, end_step, or (mode step) timed steps.
struct SolverRun {
  std::unique_ptr<Solver<Real>> s;
  std::vector<Vec3> x0, v0;
  std::vector<Vec3> after;  // positions after the last timed sweeps (before end_step)
  Index free = 0;
};

std::shared_ptr<SolverRun> make_run(std::shared_ptr<const Model<Real>> m, int sweeps,
                                    std::function<void(Solver<Real>&)> setup = {}) {
  auto r = std::make_shared<SolverRun>();
  r->s = std::make_unique<Solver<Real>>(m);
  r->s->settings().report_residual = false;
  r->s->settings().iterations = sweeps;
  // The initial-guess energy guard runs without a ContactSet and not with one: off in every
  // run, so a step pair compares the contact work alone.
  r->s->settings().initial_guess_energy_guard = false;
  if (setup) setup(*r->s);
  for (int k = 0; k < 3; ++k) r->s->step(1.0 / 60.0);
  r->x0.assign(r->s->positions().begin(), r->s->positions().end());
  r->v0.assign(r->s->velocities().begin(), r->s->velocities().end());
  for (auto c : m->constraints()) r->free += c != VertexConstraint::fixed;
  return r;
}

double time_sweeps(SolverRun& r, int sweeps) {
  r.s->set_positions(r.x0);
  r.s->set_velocities(r.v0);
  r.s->begin_step(1.0 / 60.0);
  const double t0 = now_ms();
  for (int k = 0; k < sweeps; ++k) r.s->sweep();
  const double t1 = now_ms();
  r.after.assign(r.s->positions().begin(), r.s->positions().end());
  r.s->end_step();
  return t1 - t0;
}

double time_steps(SolverRun& r, int steps) {
  r.s->set_positions(r.x0);
  r.s->set_velocities(r.v0);
  const double t0 = now_ms();
  for (int k = 0; k < steps; ++k) r.s->step(1.0 / 60.0);
  return now_ms() - t0;
}

using bench::percentile;

struct Row {
  std::string pair, feature, mode;
  Index vertices;
  double a_ms, b_ms, ratio, p25, p75, expected, agree;
  bool pass;
};

// Times A and B interleaved; per repetition ratio = (B / b_work) / (A / a_work).
Row measure(const Options& o, const std::string& pair, const std::string& feature,
            const std::string& mode, Index vertices, const std::function<double()>& a,
            const std::function<double()>& b, double a_work = 1, double b_work = 1,
            double expected = 1) {
  std::vector<double> ta, tb, ratio;
  a();  // one untimed run each: caches, OpenMP pool
  b();
  for (int r = 0; r < o.reps; ++r) {
    double x, y;
    if (r % 2 == 0) {
      x = a();
      y = b();
    } else {
      y = b();
      x = a();
    }
    ta.push_back(x);
    tb.push_back(y);
    ratio.push_back((y / b_work) / (x / a_work));
  }
  Row row{pair,
          feature,
          mode,
          vertices,
          percentile(ta, 0.5),
          percentile(tb, 0.5),
          percentile(ratio, 0.5),
          percentile(ratio, 0.25),
          percentile(ratio, 0.75),
          expected,
          0.0,
          false};
  row.pass = row.ratio <= 1 + o.tolerance;
  std::fprintf(stderr, "%-28s A %8.3f ms  B %8.3f ms  B/A %.4f [%.4f, %.4f]  %s\n", pair.c_str(),
               row.a_ms, row.b_ms, row.ratio, row.p25, row.p75, row.pass ? "pass" : "FAIL");
  return row;
}

// Largest |x_a − x_b| relative to the largest step displacement |x_a − x^t|.
double agreement(std::span<const Vec3> xa, std::span<const Vec3> xb, std::span<const Vec3> x0) {
  double d = 0, scale = 0;
  for (std::size_t i = 0; i < xa.size(); ++i) {
    d = std::max(d, double(norm(xa[i] - xb[i])));
    scale = std::max(scale, double(norm(xa[i] - x0[i])));
  }
  return scale > 0 ? d / scale : d;
}

// Lean sweep (A) vs the library (B) on the same model. Both at the generic instruction set
// (vbd/core/simd.hpp): the lean sweep is compiled as generic code, and the pair measures the
// library's feature overhead, not its AVX2 copy.
template <typename... Es>
Row lean_pair(const Options& o, const std::string& pair, const std::string& feature,
              std::shared_ptr<const Model<Real>> m) {
  ScopedSimdLevel generic(SimdLevel::generic);
  auto lib = make_run(m, o.sweeps);
  LeanSweep<Es...> lean(*m);
  auto run_lean = [&] {
    lib->s->set_positions(lib->x0);
    lib->s->set_velocities(lib->v0);
    lib->s->begin_step(1.0 / 60.0);
    lean.begin(*lib->s);
    const double t0 = now_ms();
    for (int k = 0; k < o.sweeps; ++k) lean.sweep();
    const double ms = now_ms() - t0;
    lib->s->end_step();
    return ms;
  };
  auto run_lib = [&] { return time_sweeps(*lib, o.sweeps); };
  Row row = measure(o, pair, feature, "sweep", m->num_vertices(), run_lean, run_lib);
  run_lean();
  std::vector<Vec3> x_lean = lean.x;
  run_lib();
  row.agree = agreement(x_lean, lib->after, lib->x0);
  return row;
}

// Two Solvers on possibly different models.
Row library_pair(const Options& o, const std::string& pair, const std::string& feature,
                 const std::string& mode, std::shared_ptr<SolverRun> a,
                 std::shared_ptr<SolverRun> b, bool per_vertex = false, int steps = 3) {
  auto run = [&](SolverRun& r) {
    return mode == "step" ? time_steps(r, steps) : time_sweeps(r, o.sweeps);
  };
  const double aw = per_vertex ? double(a->free) : 1.0, bw = per_vertex ? double(b->free) : 1.0;
  Row row = measure(
      o, pair, feature, mode, a->s->model().num_vertices(), [&] { return run(*a); },
      [&] { return run(*b); }, aw, bw, 1.0);
  if (mode == "sweep" && a->s->model().num_vertices() == b->s->model().num_vertices() &&
      !per_vertex) {
    run(*a);
    run(*b);
    row.agree = agreement(a->after, b->after, a->x0);
  } else {
    row.agree = -1;  // different scenes: nothing to compare
  }
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  bench::CsvWriter out = bench::open_csv_or_exit(o.csv);
  set_num_threads(o.threads);
  g_clock = o.cpu_clock ? bench::ClockKind::cpu : bench::ClockKind::wall;
  const std::string load_before = bench::load_average();
  std::vector<Row> rows;
  auto want = [&](const char* name) {
    return o.only.empty() || std::find(o.only.begin(), o.only.end(), name) != o.only.end();
  };

  // control: the same configuration twice (noise level)
  if (want("control")) {
    auto m = tet_box(o.size);
    rows.push_back(library_pair(o, "control", "none (A = B)", "sweep", make_run(m, o.sweeps),
                                make_run(m, o.sweeps)));
  }
  // lean: a tet scene pays nothing for damping (k_d = 0), springs, membranes, bending,
  // planes, contacts, line/plane constraints
  if (want("tets_vs_lean"))
    rows.push_back(lean_pair<StableNeoHookeanTet<Real>>(
        o, "tets_vs_lean", "damping k_d=0, springs, cloth blocks, planes, contacts",
        tet_box(o.size)));
  // lean: a cloth pays nothing for the tet blocks (and damping, springs, planes, contacts)
  if (want("cloth_vs_lean"))
    rows.push_back(lean_pair<StVKMembrane<Real>, DihedralBending<Real>>(
        o, "cloth_vs_lean", "tets (and damping, springs, planes, contacts)", cloth(o.cloth, true)));
  // lean: a cloth without bending pays nothing for the bending code
  if (want("cloth_no_bending_vs_lean"))
    rows.push_back(lean_pair<StVKMembrane<Real>>(
        o, "cloth_no_bending_vs_lean", "bending (stiffness 0: no hinges)", cloth(o.cloth, false)));
  // library: hinges of stiffness 0 vs no hinges
  if (want("zero_stiffness_hinges")) {
    auto a = cloth(o.cloth, false);
    auto b = cloth(o.cloth, false, [](Model<Real>& m, const TriMesh& mesh) {
      const auto hinges = interior_hinges(mesh);
      std::vector<double> k(hinges.size(), 0.0), theta(hinges.size(), 0.0);
      m.add_bending_hinges(hinges, k, theta);
    });
    rows.push_back(library_pair(o, "zero_stiffness_hinges", "bending hinges with k = 0", "sweep",
                                make_run(a, o.sweeps), make_run(b, o.sweeps)));
  }
  // library: a plane (with friction) that nothing touches
  if (want("untouched_plane_friction")) {
    auto a = tet_box(o.size);
    auto b = tet_box(o.size, false, [](Model<Real>& m) {
      m.add_plane({{0.0, -10.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e6, 0.5);
    });
    rows.push_back(library_pair(o, "untouched_plane_friction",
                                "plane + friction mu_c=0.5, no contact", "sweep",
                                make_run(a, o.sweeps), make_run(b, o.sweeps)));
  }
  // library: a ContactSet that can form no pair (empty(): the solver drops it)
  if (want("contacts_impossible")) {
    auto m = tet_box(o.size);
    auto b = make_run(m, o.sweeps, [](Solver<Real>& s) {
      auto cs = std::make_shared<ContactSet<Real>>();
      std::vector<std::array<Index, 3>> tris;
      std::vector<Index> body;
      collision_surface(s.model(), tris, body);
      cs->set_surface(s.model().num_vertices(), tris, body);
      ContactParams p;
      p.self_contact = false;
      p.body_contact = false;
      cs->set_params(p);
      s.set_contacts(cs);
    });
    rows.push_back(library_pair(o, "contacts_impossible", "ContactSet, self/body contact off",
                                "step", make_run(m, o.sweeps), b));
  }
  // library: a ContactSet with a collider 100 m away (detection runs, finds nothing)
  if (want("contacts_far_collider")) {
    auto m = tet_box(o.size);
    auto b = make_run(m, o.sweeps, [](Solver<Real>& s) {
      auto cs = std::make_shared<ContactSet<Real>>();
      std::vector<std::array<Index, 3>> tris;
      std::vector<Index> body;
      collision_surface(s.model(), tris, body);
      cs->set_surface(s.model().num_vertices(), tris, body);
      ContactParams p;
      p.self_contact = false;
      p.body_contact = false;
      cs->set_params(p);
      cs->add_collider({{{100.0, 0.0, 0.0}}, {{101.0, 0.0, 0.0}}, {{100.0, 0.0, 1.0}}},
                       {{0, 1, 2}});
      s.set_contacts(cs);
    });
    rows.push_back(library_pair(o, "contacts_far_collider",
                                "ContactSet + collider 100 m away (DCD/step, CCD/sweep)", "step",
                                make_run(m, o.sweeps), b));
  }
  // pinned: half the vertices pinned cost nothing per sweep (ratio per free vertex update)
  if (want("half_pinned")) {
    auto a = make_run(tet_box(o.size), o.sweeps);
    auto b = make_run(tet_box(o.size, true), o.sweeps);
    Row row = library_pair(o, "half_pinned", "pinned vertices (per free vertex update)", "sweep", a,
                           b, true);
    row.expected = double(b->free) / double(a->free);  // B's time / A's time should be this
    rows.push_back(row);
  }

  const std::string load_after = bench::load_average();
  std::ostringstream opts;
  opts << "bench_skip --reps " << o.reps << " --sweeps " << o.sweeps << " --size " << o.size
       << " --cloth " << o.cloth << " --threads " << max_threads() << " --tolerance "
       << o.tolerance << " --clock " << (o.cpu_clock ? "cpu" : "wall");
  out.comment(opts.str());
  out.comment("double precision, h = 1/60, report_residual off; load average before: " +
              load_before + ", after: " + load_after);
  out.comment("ratio = median over repetitions of (B/A) (half_pinned: per free vertex update; "
              "expected = B's free / A's free vertices); pass = ratio <= 1 + tolerance");
  out.line("pair,feature,mode,vertices,a_ms,b_ms,ratio,ratio_p25,ratio_p75,expected,agree,pass");
  char buf[512];
  for (const auto& r : rows) {
    std::snprintf(buf, sizeof buf, "%s,\"%s\",%s,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3g,%s",
                  r.pair.c_str(), r.feature.c_str(), r.mode.c_str(), int(r.vertices), r.a_ms,
                  r.b_ms, r.ratio, r.p25, r.p75, r.expected, r.agree, r.pass ? "pass" : "FAIL");
    out.line(buf);
  }
  return 0;
}
