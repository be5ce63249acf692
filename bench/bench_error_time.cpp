// Run time against error for one implicit Euler step: VBD configurations and the reference
// methods, per scene. Writes a CSV and a log–log PNG (error against time, one curve per
// configuration) per scene, a summary CSV, and prints a markdown table of the time needed to
// reach a relative position error of 1e-2, 1e-4 and 1e-6.
//
// Method of measurement, per scene:
//  1. Warm-up: `warmup` steps of the exact implicit Euler step (each step minimized by
//     NewtonReference to ‖∇G‖ <= 1e-10 ‖∇G(x_init)‖), so the measured step starts
//     mid-motion, not at rest. Gives the start state (x^t, v^t) at time t.
//  2. Reference: begin_step from that state (double) and x* = Newton's minimizer of G to
//     ‖∇G‖ <= 1e-12 ‖∇G(x_init)‖ (or as far as double resolves).
//  3. For every configuration and every iteration count k of a geometric grid (1, 2, 3, 4, 6,
//     8, 12, ... up to the cap): the wall time of one whole step (begin_step + k iterations +
//     end_step) from the restored (x^t, v^t), `--reps` times; the CSV has the median and the
//     minimum. Iterative methods are timed piecewise in one cap-iteration step per repetition
//     (the clock stopped while the error at a grid point is read), which is the same as
//     timing a separate k-iteration step; XPBD with substeps and Newton run a separate step
//     per k. The state after k iterations is compared with x* by the docs/method.md §11 measures
//     (vbd::measure_step_error on a double solver holding the same begun step): relative
//     position error ‖x − x*‖/‖x* − x_init‖, relative residual ‖∇G(x)‖/‖∇G(x_init)‖ and
//     relative energy gap (G(x) − G*)/(G(x_init) − G*).
//  The initial guess of the measured step is Initialization::inertia (x^t + h v^t) for every
//  configuration: restoring a state resets the last step's acceleration that the adaptive
//  guess needs, and every method must start from the same x_init.
//
// Configurations: vbd (double, PSD projection on, no line search, no Chebyshev), vbd_float,
// vbd_cheb_<rho> for each --rhos value (guard on), vbd_linesearch, vbd_no_psd; jacobi
// (JacobiVbd, ω = 2/3: VBD without the coloring) and gradient_descent (Armijo) on the same
// begun step; xpbd (XpbdSolver, one substep, k constraint passes) and xpbd_substeps (k
// substeps of h/k, one pass each) — XPBD solves a different problem (its constraint energy,
// and with substeps a different time discretization), so its error against x* does not go
// to 0: it measures how far its step lands from the implicit Euler step; newton
// (NewtonReference limited to k iterations: sparse LDLT with a fresh factorization each
// iteration, Armijo line search; serial Eigen, double); newton_tuned (TunedNewton, the same
// iteration with the pattern and the symbolic factorization built once per model, untimed,
// and a numeric refactorization per iteration); newton_cholmod (the same with CHOLMOD's
// supernodal LLᵀ, where the build has CHOLMOD); newton_pcg_jacobi and newton_pcg_vbd
// (NewtonPcg: inexact Newton, CG on the element-by-element PSD-projected Hessian,
// Eisenstat–Walker forcing, preconditioned by block Jacobi or by one colored symmetric block
// Gauss–Seidel (VBD) sweep). "Best Newton" at a tolerance is the fastest of the newton*
// configurations there.
//
//   bench_error_time [--scenes a,b,...] [--quick] [--out DIR] [--threads N] [--reps N]
//                    [--max-sweeps N] [--newton-max N] [--rhos 0.9,0.95,0.99]
//
// Files (DIR = bench/results by default): error_time_<scene>.csv, error_time_<scene>.png,
// error_time_summary.csv. '#' lines in the CSVs are comments.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <random>
#include <stdexcept>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "common.hpp"
#include "plot.hpp"
#include "vbd/reference/ablations.hpp"
#include "vbd/reference/error.hpp"
#include "vbd/reference/newton.hpp"
#include "vbd/reference/newton_pcg.hpp"
#include "vbd/reference/newton_tuned.hpp"
#include "vbd/reference/xpbd.hpp"
#include "vbd/vbd.hpp"
#include "vbd_png/png.hpp"

namespace {

using namespace vbd;
using Clock = bench::WallClock;

const char* const ALL_SCENES[] = {"beam_sag",    "beam_twist",     "beam_stiff",
                                  "beam_fine",   "beam_stiff_10x", "ball_drop",
                                  "random_init", "cloth_drape",    "cloth_drape_64",
                                  "cloth_stiff_bending"};
constexpr double TOLS[] = {1e-2, 1e-4, 1e-6};

struct Options {
  std::vector<std::string> scenes;
  bool quick = false;
  std::string out = "bench/results";
  int threads = 1;
  int reps = 3;
  int max_sweeps = 1024;
  int newton_max = 64;
  double rep_limit_s = 1.0;  // no further repetition after one that took longer
  std::vector<double> rhos{0.9, 0.95, 0.99};
};

Options parse(int argc, char** argv) {
  Options o;
  CLI::App app{"Run time against error for one implicit Euler step: VBD configurations and the "
               "reference methods, per scene; a CSV and a log-log PNG.",
               "bench_error_time"};
  app::set_help(app);
  CLI::Option* scenes = app.add_option("--scenes", o.scenes, "scenes (default: all; with --quick, all but beam_stiff_10x and cloth_drape_64)")
      ->delimiter(',')
      ->check(CLI::IsMember(std::vector<std::string>(std::begin(ALL_SCENES), std::end(ALL_SCENES))));
  app.add_flag("--quick", o.quick, "1 rep, at most 32 sweeps and 6 Newton iterations, one rho, not the two large scenes")
      ->disable_flag_override();
  app.add_option("--out", o.out, "output directory")->type_name("DIR");
  app.add_option("--threads", o.threads, "threads")->check(app::at_least(1));
  CLI::Option* reps = app.add_option("--reps", o.reps, "repetitions (default 3)")->check(app::at_least(1));
  CLI::Option* sweeps = app.add_option("--max-sweeps", o.max_sweeps, "most sweeps (default 1024)")
                            ->check(app::at_least(1));
  CLI::Option* newton = app.add_option("--newton-max", o.newton_max, "most Newton iterations (default 64)")
                            ->check(app::at_least(1));
  app.add_option("--rep-limit", o.rep_limit_s,
                 "no further repetition after one that took longer, in seconds (default 1)")
      ->type_name("SECONDS")->check(app::number_in(0, false, std::numeric_limits<double>::infinity(), true));
  CLI::Option* rhos = app.add_option("--rhos", o.rhos, "Chebyshev spectral radii (default 0.9,0.95,0.99)")
                          ->delimiter(',')->check(app::number_in(0, true, 1, true));
  bench::parse_or_exit(app, argc, argv);
  if (o.quick) {  // --quick sets what was not given
    if (reps->count() == 0) o.reps = 1;
    if (sweeps->count() == 0) o.max_sweeps = 32;
    if (newton->count() == 0) o.newton_max = 6;
    if (rhos->count() == 0) o.rhos = {0.95};
  }
  if (o.scenes.empty()) o.scenes.assign(std::begin(ALL_SCENES), std::end(ALL_SCENES));
  if (o.quick && !scenes->count())  // the two large scenes' exact warm-up alone takes a minute
    std::erase_if(o.scenes, [](const std::string& n) {
      return n == "beam_stiff_10x" || n == "cloth_drape_64";
    });
  return o;
}

using bench::median;
using bench::minimum;

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// ---- scenes ----------------------------------------------------------------------------

// Vertices whose positions a scene prescribes over time (beam_twist's turning end).
struct Driven {
  std::vector<Index> vertices;
  std::vector<Vec3d> rest;
  RigidMotion motion;
};

struct Scene {
  std::string name, description;
  std::shared_ptr<const Model<double>> model_d;
  std::shared_ptr<const Model<float>> model_f;
  double h = 1.0 / 60.0;
  Vec3d gravity{{0.0, -9.81, 0.0}};
  int warmup = 0;
  std::vector<Vec3d> x0, v0;  // initial state (rest / zero when empty)
  Driven driven;
};

// A model built for both precisions from the same description.
template <typename Build>
void build_models(Scene& s, Build&& build) {
  Model<double> md;
  Model<float> mf;
  build(md);
  build(mf);
  md.finalize();
  mf.finalize();
  s.model_d = std::make_shared<const Model<double>>(std::move(md));
  s.model_f = std::make_shared<const Model<float>>(std::move(mf));
}

SolidMaterial snh(double E, double nu) {
  SolidMaterial m;
  m.model = SolidModel::stable_neo_hookean;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  m.density = 1000.0;
  return m;
}

// res: cells across the beam's width (4: 20x4x4 cells; 8: 40x8x8, the high-resolution one);
// nx_cells > 0: nx_cells x res x res cells instead.
Scene beam_scene(const std::string& name, double E, bool twist, int res = 4, int nx_cells = 0) {
  Scene s;
  s.name = name;
  const int nx = nx_cells > 0 ? nx_cells : 5 * res, ny = res, nz = res;
  const Vec3d size{{1.0, 0.2, 0.2}};
  const TetMesh mesh = make_tet_box(nx, ny, nz, size, {{0.0, -0.1, -0.1}});
  const SolidMaterial mat = snh(E, 0.3);
  const double omega = std::numbers::pi;  // rad/s: half a turn per second
  for (std::size_t v = 0; v < mesh.X.size(); ++v)
    if (twist && mesh.X[v][0] >= size[0] - 1e-12) {
      s.driven.vertices.push_back(Index(v));
      s.driven.rest.push_back(mesh.X[v]);
    }
  s.driven.motion.axis = {{1.0, 0.0, 0.0}};
  s.driven.motion.angular_velocity = omega;
  build_models(s, [&](auto& m) {
    m.add_tet_mesh(mesh, mat, "beam");
    for (std::size_t v = 0; v < mesh.X.size(); ++v)
      if (mesh.X[v][0] <= 1e-12 || (twist && mesh.X[v][0] >= size[0] - 1e-12))
        m.fix_vertex(Index(v));
  });
  s.warmup = twist ? 20 : 12;
  s.description = "1 x 0.2 x 0.2 m beam, " + std::to_string(nx) + "x" + std::to_string(ny) +
                  "x" + std::to_string(nz) + " cells (" + std::to_string(mesh.X.size()) +
                  " vertices), stable Neo-Hookean E = " + fmt("%g", E) +
                  " Pa, nu = 0.3, 1000 kg/m^3, clamped at x = 0" +
                  (twist ? ", the x = 1 end clamped and turned about x at pi rad/s" : "") +
                  ", gravity -y, h = 1/60, " + std::to_string(s.warmup) + " warm-up steps";
  return s;
}

Scene ball_scene() {
  Scene s;
  s.name = "ball_drop";
  const double r = 0.15;
  const TetMesh mesh = make_tet_ball(r, 8, {{0.0, r + 0.02, 0.0}});
  const SolidMaterial mat = snh(5e4, 0.4);
  double mass = 0.0;
  build_models(s, [&](auto& m) {
    m.add_tet_mesh(mesh, mat, "ball");
    mass = 0.0;
    for (auto mi : m.masses()) mass += double(mi);
    m.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e4 * mass, 0.0);
  });
  s.v0.assign(mesh.X.size(), Vec3d{{0.0, -2.0, 0.0}});
  s.warmup = 4;
  s.description = "ball r = 0.15 m, 8 cells across (" + std::to_string(mesh.X.size()) +
                  " vertices), stable Neo-Hookean E = 5e4 Pa, nu = 0.4, 1000 kg/m^3, lowest "
                  "point 0.02 m above the ground plane y = 0 (k_c = " +
                  fmt("%g", 1e4 * mass) + " N/m, no friction) moving down at 2 m/s; h = 1/60, " +
                  std::to_string(s.warmup) + " warm-up steps (it is squashed on the ground)";
  return s;
}

Scene random_scene() {
  Scene s;
  s.name = "random_init";
  const int n = 6;
  const double edge = 0.5;
  const TetMesh mesh = make_tet_box(n, n, n, {{edge, edge, edge}}, {{-0.5 * edge, 0.5, -0.5 * edge}});
  const SolidMaterial mat = snh(1e5, 0.3);
  build_models(s, [&](auto& m) { m.add_tet_mesh(mesh, mat, "cube"); });
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(-0.5 * edge, 0.5 * edge);
  s.x0.resize(mesh.X.size());
  for (auto& x : s.x0) x = {{u(rng), 0.75 + u(rng), u(rng)}};
  s.gravity = Vec3d::zero();
  s.warmup = 2;
  s.description = "0.5 m cube, 6^3 cells (" + std::to_string(mesh.X.size()) +
                  " vertices), stable Neo-Hookean E = 1e5 Pa, nu = 0.3, 1000 kg/m^3, every "
                  "vertex placed uniformly at random in the cube's box (seed 12345), at rest, "
                  "no gravity; h = 1/60, " + std::to_string(s.warmup) +
                  " warm-up (recovery) steps";
  return s;
}

// n x n quads; bending < 0: dihedral bending from E and t, else that hinge stiffness (N m).
Scene cloth_scene(const std::string& name, int n = 20, double bending = -1.0) {
  Scene s;
  s.name = name;
  const TriMesh mesh = make_cloth_grid(n, n, 1.0, 1.0, {{-0.5, 1.5, 0.5}}, {{1.0, 0.0, 0.0}},
                                       {{0.0, 0.0, -1.0}});
  ClothMaterial mat;
  mat.youngs_modulus = 1e6;
  mat.poisson_ratio = 0.3;
  mat.thickness = 1e-3;
  mat.areal_density = 0.2;
  mat.model = MembraneModel::stvk;
  mat.bending_stiffness = bending;
  build_models(s, [&](auto& m) {
    m.add_cloth(mesh, mat, "cloth");
    m.fix_vertex(0);
    m.fix_vertex(n);
  });
  s.warmup = 20;
  ClothMaterial thin = mat;
  thin.bending_stiffness = -1.0;
  s.description = "1 x 1 m cloth, " + std::to_string(n) + "x" + std::to_string(n) +
                  " quads (" + std::to_string(mesh.X.size()) +
                  " vertices), StVK membrane E = 1e6 Pa, nu = 0.3, t = 1 mm, 0.2 kg/m^2, " +
                  (bending < 0 ? std::string("dihedral bending from E and t")
                               : "stiff dihedral bending k = " + fmt("%g", bending) + " N m (" +
                                     fmt("%.0f", bending / bending_stiffness_of(thin)) +
                                     "x the value from E and t)") +
                  ", no damping, released horizontal, pinned at two corners; h = 1/60, " +
                  std::to_string(s.warmup) + " warm-up steps (mid-swing)";
  return s;
}

Scene make_scene(const std::string& name) {
  if (name == "beam_sag") return beam_scene(name, 1e5, false);
  if (name == "beam_twist") return beam_scene(name, 1e5, true);
  if (name == "beam_stiff") return beam_scene(name, 1e6, false);
  if (name == "beam_fine") return beam_scene(name, 1e5, false, 8);
  // beam_stiff with 10x its vertices: 42x10x10 cells, 5203 vertices (525 x 9.9).
  if (name == "beam_stiff_10x") return beam_scene(name, 1e6, false, 10, 42);
  if (name == "ball_drop") return ball_scene();
  if (name == "random_init") return random_scene();
  if (name == "cloth_drape_64") return cloth_scene(name, 64);
  if (name == "cloth_stiff_bending") return cloth_scene(name, 20, 1e-2);
  return cloth_scene("cloth_drape");
}

// ---- state handling ----------------------------------------------------------------------

struct StartState {
  std::vector<Vec3d> x, v;
  double t = 0.0;
};

template <typename Real>
std::vector<Vec3T<Real>> to_real(const std::vector<Vec3d>& x) {
  std::vector<Vec3T<Real>> out(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) out[i] = cast<Real>(x[i]);
  return out;
}

template <typename Real>
std::vector<Vec3d> to_double(std::span<const Vec3T<Real>> x) {
  std::vector<Vec3d> out(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) out[i] = cast<double>(x[i]);
  return out;
}

// Puts (x^t, v^t) into the solver and the driven vertices' targets for time t + h.
template <typename SolverT>
void restore(SolverT& s, const Scene& sc, const StartState& st) {
  using Real = typename SolverT::Real;
  s.set_positions(to_real<Real>(st.x));
  s.set_velocities(to_real<Real>(st.v));
  for (std::size_t k = 0; k < sc.driven.vertices.size(); ++k)
    s.set_kinematic_target(sc.driven.vertices[k],
                           cast<Real>(sc.driven.motion.at(sc.driven.rest[k], st.t + sc.h)));
}

// Warm-up with exact (Newton) steps: the start state of the measured step.
StartState warm_up(const Scene& sc) {
  SolverSettings set;
  set.gravity = sc.gravity;
  set.report_residual = false;
  Solver<double> s(sc.model_d, set);
  StartState st;
  st.x = sc.x0.empty() ? sc.model_d->rest_positions() : sc.x0;
  st.v = sc.v0.empty() ? std::vector<Vec3d>(st.x.size(), Vec3d::zero()) : sc.v0;
  NewtonSettings ns;
  ns.tolerance = 1e-10;
  ns.max_iterations = 200;
  for (int k = 0; k < sc.warmup; ++k) {
    restore(s, sc, st);
    s.begin_step(sc.h);
    const auto r = newton_minimize(s, ns);
    s.set_iterate(r.x);
    s.end_step();
    st.x.assign(s.positions().begin(), s.positions().end());
    st.v.assign(s.velocities().begin(), s.velocities().end());
    st.t += sc.h;
  }
  return st;
}

// ---- measurement ---------------------------------------------------------------------------

struct Point {
  int k = 0;  // iterations (sweeps / Newton iterations)
  double t_median_ms = 0, t_min_ms = 0;
  StepError err;
  int restarts = 0;
  int reps = 0;  // repetitions timed
};

struct Curve {
  std::string config, real;
  std::vector<Point> points;
};

// Reference: a double solver holding the begun measured step, x_init and x*.
struct Reference {
  std::unique_ptr<Solver<double>> solver;
  std::vector<Vec3d> x_init, x_star;
  NewtonResult<double> newton;
};

Reference make_reference(const Scene& sc, const StartState& st) {
  Reference ref;
  SolverSettings set;
  set.gravity = sc.gravity;
  set.initialization = Initialization::inertia;
  set.report_residual = false;
  ref.solver = std::make_unique<Solver<double>>(sc.model_d, set);
  restore(*ref.solver, sc, st);
  ref.solver->begin_step(sc.h);
  ref.x_init.assign(ref.solver->positions().begin(), ref.solver->positions().end());
  NewtonSettings ns;
  ns.tolerance = 1e-12;
  ns.max_iterations = 300;
  ref.newton = newton_minimize(*ref.solver, ns);
  ref.x_star = ref.newton.x;
  return ref;
}

std::vector<int> sweep_grid(int cap) {
  std::vector<int> g;
  for (int p = 1; p <= cap; p *= 2) {
    g.push_back(p);
    const int q = p + p / 2;  // 1.5 p
    if (p >= 2 && q <= cap) g.push_back(q);
  }
  g.push_back(cap);
  std::sort(g.begin(), g.end());
  g.erase(std::unique(g.begin(), g.end()), g.end());
  return g;
}

// One step of an iterative method, timed piecewise: begin() + the first k of `cap` calls of
// iter() + end(), for every k of the grid, in one step per repetition (the clock stops while
// the error at a grid point is read, on the first repetition; the iterates are the same every
// repetition, the methods being deterministic). Equivalent to timing a separate k-iteration
// step for each k, at the cost of one cap-iteration step. iter() returning false (a
// non-finite value) ends the curve there.
template <typename Restore, typename Begin, typename Iter, typename End, typename Positions,
          typename Extra>
Curve measure_piecewise(const std::string& config, const std::string& real, int cap,
                        const Options& o, Reference& ref, Restore&& restore_state, Begin&& begin,
                        Iter&& iter, End&& end, Positions&& positions, Extra&& extra) {
  const std::vector<int> grid = sweep_grid(cap);
  Curve c{config, real, {}};
  std::vector<std::vector<double>> times(grid.size());  // [grid point][rep]
  std::size_t reached = grid.size();
  for (int r = 0; r < o.reps; ++r) {
    const auto rep_start = Clock::now();
    restore_state();
    const auto t0 = Clock::now();
    begin();
    double acc = bench::ms_since(t0);
    std::vector<double> at(grid.size(), 0.0);
    std::size_t g = 0;
    bool failed = false;
    for (int k = 1; k <= grid.back() && g < reached; ++k) {
      const auto a = Clock::now();
      const bool ok = iter();
      acc += bench::ms_since(a);
      if (!ok) {
        if (r == 0)
          std::fprintf(stderr, "  %s: non-finite value at iteration %d\n", config.c_str(), k);
        reached = g;
        failed = true;
        break;
      }
      if (k == grid[g]) {
        at[g] = acc;
        if (r == 0) {
          Point p;
          p.k = k;
          const std::vector<Vec3d> x = positions();
          p.err = measure_step_error(*ref.solver, x, ref.x_star, ref.x_init);
          p.restarts = extra();
          c.points.push_back(p);
        }
        ++g;
      }
    }
    double t_end = 0.0;
    if (!failed) {
      const auto a = Clock::now();
      end();
      t_end = bench::ms_since(a);
    }
    for (std::size_t q = 0; q < std::min(reached, grid.size()); ++q)
      times[q].push_back(at[q] + t_end);
    if (bench::seconds_since(rep_start) > o.rep_limit_s) break;
  }
  c.points.resize(std::min(c.points.size(), reached));
  for (std::size_t q = 0; q < c.points.size(); ++q) {
    c.points[q].t_median_ms = median(times[q]);
    c.points[q].t_min_ms = minimum(times[q]);
    c.points[q].reps = int(times[q].size());
  }
  return c;
}

template <typename Real>
const std::shared_ptr<const Model<Real>>& model_of(const Scene& sc) {
  if constexpr (std::is_same_v<Real, float>) return sc.model_f;
  else return sc.model_d;
}

template <typename Real>
const char* real_name() {
  return std::is_same_v<Real, float> ? "float" : "double";
}

// VBD: begin_step, sweeps, end_step (what Solver::step does without a tolerance).
template <typename Real>
Curve measure_vbd(const Scene& sc, const StartState& st, Reference& ref, const Options& o,
                  const std::string& config, const SolverSettings& settings) {
  Solver<Real> s(model_of<Real>(sc), settings);
  return measure_piecewise(
      config, real_name<Real>(), o.max_sweeps, o, ref, [&] { restore(s, sc, st); },
      [&] { s.begin_step(sc.h); }, [&] { return s.sweep(); }, [&] { s.end_step(); },
      [&] { return to_double<Real>(s.positions()); },
      [&] { return s.report().chebyshev_restarts; });
}

// Jacobi VBD and gradient descent iterate on a Solver's begun step.
template <typename Method>
Curve measure_on_solver(const Scene& sc, const StartState& st, Reference& ref, const Options& o,
                        const std::string& config, const SolverSettings& settings, Method& m) {
  Solver<double> s(sc.model_d, settings);
  return measure_piecewise(
      config, "double", o.max_sweeps, o, ref,
      [&] {
        restore(s, sc, st);
        if constexpr (requires { m.reset(); }) m.reset();
      },
      [&] { s.begin_step(sc.h); }, [&] { return m.iterate(s); }, [&] { s.end_step(); },
      [&] { return to_double<double>(s.positions()); }, [] { return 0; });
}

// XPBD, one substep of h: k Gauss–Seidel passes over the constraints.
Curve measure_xpbd(const Scene& sc, const StartState& st, Reference& ref, const Options& o) {
  XpbdSettings xs;
  xs.gravity = sc.gravity;
  XpbdSolver<double> s(sc.model_d, xs);
  return measure_piecewise(
      "xpbd", "double", o.max_sweeps, o, ref, [&] { restore(s, sc, st); },
      [&] { s.begin_step(sc.h); }, [&] { return s.iterate(); }, [&] { s.end_step(); },
      [&] { return to_double<double>(s.positions()); }, [] { return 0; });
}

// XPBD with k substeps of h/k, one pass each (the usual way to use it): a separate step per k.
Curve measure_xpbd_substeps(const Scene& sc, const StartState& st, Reference& ref,
                            const Options& o) {
  XpbdSettings xs;
  xs.gravity = sc.gravity;
  xs.iterations = 1;
  XpbdSolver<double> s(sc.model_d, xs);
  Curve c{"xpbd_substeps", "double", {}};
  for (int k : sweep_grid(o.max_sweeps)) {
    s.settings().substeps = k;
    std::vector<double> times;
    bool failed = false;
    for (int r = 0; r < o.reps && !failed; ++r) {
      restore(s, sc, st);
      const auto t0 = Clock::now();
      failed = !s.step(sc.h).ok();
      times.push_back(bench::ms_since(t0));
      if (times.back() > 1e3 * o.rep_limit_s) break;
    }
    if (failed) {
      std::fprintf(stderr, "  xpbd_substeps: step failed with %d substeps\n", k);
      break;
    }
    Point p;
    p.k = k;
    p.t_median_ms = median(times);
    p.t_min_ms = minimum(times);
    p.reps = int(times.size());
    p.err = measure_step_error(*ref.solver, std::span<const Vec3d>(s.positions()), ref.x_star,
                               ref.x_init);
    c.points.push_back(p);
  }
  return c;
}

// A Newton method limited to k iterations: a separate step per k (its iterations cannot be
// interrupted). Stops once Newton stalls at double resolution. solve(solver, settings) runs
// the method on the solver's begun step.
template <typename Solve>
Curve measure_newton_curve(const Scene& sc, const StartState& st, Reference& ref,
                           const Options& o, Solver<double>& s, const std::string& name,
                           Solve&& solve) {
  Curve c{name, "double", {}};
  for (int k : sweep_grid(o.newton_max)) {
    NewtonSettings ns;
    ns.max_iterations = k;
    ns.tolerance = 0.0;
    std::vector<double> times;
    NewtonResult<double> r;
    for (int rep = 0; rep < o.reps; ++rep) {
      restore(s, sc, st);
      const auto t0 = Clock::now();
      s.begin_step(sc.h);
      r = solve(s, ns);
      s.set_iterate(r.x);
      s.end_step();
      times.push_back(bench::ms_since(t0));
      if (times.back() > 1e3 * o.rep_limit_s) break;
    }
    Point p;
    p.k = r.iterations;
    p.t_median_ms = median(times);
    p.t_min_ms = minimum(times);
    p.reps = int(times.size());
    p.err = measure_step_error(*ref.solver, std::span<const Vec3d>(s.positions()), ref.x_star,
                               ref.x_init);
    c.points.push_back(p);
    if (r.iterations < k) break;  // stalled: more iterations change nothing
  }
  return c;
}

SolverSettings newton_settings(const Scene& sc) {
  SolverSettings set;
  set.gravity = sc.gravity;
  set.initialization = Initialization::inertia;
  set.report_residual = false;
  return set;
}

// NewtonReference: a fresh sparse matrix, ordering and factorization every iteration.
Curve measure_newton(const Scene& sc, const StartState& st, Reference& ref, const Options& o) {
  Solver<double> s(sc.model_d, newton_settings(sc));
  return measure_newton_curve(sc, st, ref, o, s, "newton",
                              [](const Solver<double>& sv, const NewtonSettings& ns) {
                                return newton_minimize(sv, ns);
                              });
}

// TunedNewton (reference/newton_tuned.hpp): the pattern, its ordering and symbolic
// factorization are built once per model, outside the timing, as a simulation does once for
// all its steps; each iteration refactorizes numerically only.
Curve measure_newton_tuned(const Scene& sc, const StartState& st, Reference& ref,
                           const Options& o) {
  Solver<double> s(sc.model_d, newton_settings(sc));
  TunedNewton<double> tuned(s.model());
  return measure_newton_curve(sc, st, ref, o, s, "newton_tuned",
                              [&](const Solver<double>& sv, const NewtonSettings& ns) {
                                return tuned.solve(sv.inertial_target(), sc.h, sv.positions(),
                                                   ns);
                              });
}

// TunedNewton with CHOLMOD's supernodal LLᵀ (where the build has CHOLMOD): the analysis
// (ordering, supernodes) once per model, untimed; a numeric factorization per iteration.
Curve measure_newton_cholmod(const Scene& sc, const StartState& st, Reference& ref,
                             const Options& o) {
  Solver<double> s(sc.model_d, newton_settings(sc));
  TunedNewton<double> tuned(s.model(), NewtonFactorization::cholmod_supernodal);
  return measure_newton_curve(sc, st, ref, o, s, "newton_cholmod",
                              [&](const Solver<double>& sv, const NewtonSettings& ns) {
                                return tuned.solve(sv.inertial_target(), sc.h, sv.positions(),
                                                   ns);
                              });
}

// NewtonPcg (reference/newton_pcg.hpp), Eisenstat–Walker forcing, with preconditioner `pre`;
// its per-model set-up (projections, storage) untimed.
Curve measure_newton_pcg(const Scene& sc, const StartState& st, Reference& ref, const Options& o,
                         PcgPreconditioner pre, const std::string& name) {
  Solver<double> s(sc.model_d, newton_settings(sc));
  NewtonPcgSettings ps;
  ps.preconditioner = pre;
  NewtonPcg<double> pcg(s.model(), ps);
  return measure_newton_curve(sc, st, ref, o, s, name,
                              [&](const Solver<double>& sv, const NewtonSettings& ns) {
                                return NewtonResult<double>(pcg.solve(
                                    sv.inertial_target(), sc.h, sv.positions(), ns));
                              });
}

// First measured point reaching the tolerance (by relative position error).
const Point* first_below(const Curve& c, double tol) {
  for (const Point& p : c.points)
    if (p.err.position <= tol) return &p;
  return nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  set_num_threads(o.threads);
  const std::string cmd = bench::command_line(argc, argv);
  try {
    std::filesystem::create_directories(o.out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: cannot create the output directory %s: %s\n", o.out.c_str(),
                 e.what());
    return 1;
  }

  struct SceneResult {
    std::string name;
    std::vector<Curve> curves;
  };
  std::vector<SceneResult> results;
  const auto t_start = Clock::now();
  try {
    for (const std::string& name : o.scenes) {
      const auto ts = Clock::now();
      const std::string load_before = bench::load_average();
      const Scene sc = make_scene(name);
      std::fprintf(stderr, "%s: %s\n", sc.name.c_str(), sc.description.c_str());
      const StartState st = warm_up(sc);
      Reference ref = make_reference(sc, st);
      std::fprintf(stderr, "  x*: %d Newton iterations, |grad G| %.3e -> %.3e (relative %.2e), |x* - x_init| = %.4g m\n",
                   ref.newton.iterations, ref.newton.initial_gradient, ref.newton.gradient,
                   ref.newton.gradient / ref.newton.initial_gradient,
                   std::sqrt([&] {
                     double s2 = 0;
                     for (std::size_t i = 0; i < ref.x_star.size(); ++i)
                       s2 += squared_norm(ref.x_star[i] - ref.x_init[i]);
                     return s2;
                   }()));

      SolverSettings base;
      base.gravity = sc.gravity;
      base.initialization = Initialization::inertia;
      base.report_residual = false;
      base.residual_tolerance = 0.0;
      SceneResult res{sc.name, {}};
      auto note = [&](const Curve& c) {
        if (c.points.empty()) {
          std::fprintf(stderr, "  %-16s no point (failed at the first iteration)\n", c.config.c_str());
          return;
        }
        const Point& last = c.points.back();
        std::fprintf(stderr, "  %-16s k=%-5d %9.3f ms  pos %.3e  res %.3e  gap %.3e\n",
                     c.config.c_str(), last.k, last.t_median_ms, last.err.position,
                     last.err.residual, last.err.energy_gap);
      };
      res.curves.push_back(measure_vbd<double>(sc, st, ref, o, "vbd", base));
      note(res.curves.back());
      res.curves.push_back(measure_vbd<float>(sc, st, ref, o, "vbd_float", base));
      note(res.curves.back());
      for (double rho : o.rhos) {
        SolverSettings s = base;
        s.chebyshev = true;
        s.chebyshev_rho = rho;
        res.curves.push_back(measure_vbd<double>(sc, st, ref, o, "vbd_cheb_" + fmt("%g", rho), s));
        note(res.curves.back());
      }
      {
        SolverSettings s = base;
        s.line_search = true;
        res.curves.push_back(measure_vbd<double>(sc, st, ref, o, "vbd_linesearch", s));
        note(res.curves.back());
      }
      {
        SolverSettings s = base;
        s.psd_projection = false;
        res.curves.push_back(measure_vbd<double>(sc, st, ref, o, "vbd_no_psd", s));
        note(res.curves.back());
      }
      {
        JacobiVbd<double> jacobi;
        res.curves.push_back(measure_on_solver(sc, st, ref, o, "jacobi", base, jacobi));
        note(res.curves.back());
        GradientDescent<double> gd;
        res.curves.push_back(measure_on_solver(sc, st, ref, o, "gradient_descent", base, gd));
        note(res.curves.back());
      }
      res.curves.push_back(measure_xpbd(sc, st, ref, o));
      note(res.curves.back());
      res.curves.push_back(measure_xpbd_substeps(sc, st, ref, o));
      note(res.curves.back());
      res.curves.push_back(measure_newton(sc, st, ref, o));
      note(res.curves.back());
      res.curves.push_back(measure_newton_tuned(sc, st, ref, o));
      note(res.curves.back());
      if (cholmod_available()) {
        res.curves.push_back(measure_newton_cholmod(sc, st, ref, o));
        note(res.curves.back());
      }
      res.curves.push_back(
          measure_newton_pcg(sc, st, ref, o, PcgPreconditioner::block_jacobi, "newton_pcg_jacobi"));
      note(res.curves.back());
      res.curves.push_back(
          measure_newton_pcg(sc, st, ref, o, PcgPreconditioner::vbd, "newton_pcg_vbd"));
      note(res.curves.back());
      // Curves without a single point (a configuration that failed at k = 1) are dropped.
      std::erase_if(res.curves, [](const Curve& c) { return c.points.empty(); });

      // CSV.
      const std::string csv_path = o.out + "/error_time_" + sc.name + ".csv";
      bench::CsvWriter out(csv_path, /*echo=*/false);
      out.header("bench_error_time, scene " + sc.name + ": " + sc.description, cmd);
      out.comment("threads " + std::to_string(o.threads) + ", reps " + std::to_string(o.reps) +
               " (fewer, column reps, after a repetition longer than " +
               fmt("%g", o.rep_limit_s) +
               " s; time = median and min of one whole step: begin_step + k iterations + "
               "end_step, state restored untimed before each), load average before " +
               load_before + ", after " + bench::load_average());
      out.comment("the measured step starts from a state after the warm-up (exact implicit "
               "Euler steps), initial guess x_init = x^t + h v^t (Initialization::inertia) "
               "for every configuration");
      out.comment("errors against x* = Newton minimizer of G (" +
               std::to_string(ref.newton.iterations) + " iterations, |grad G| " +
               fmt("%.3e", ref.newton.initial_gradient) + " -> " +
               fmt("%.3e", ref.newton.gradient) + ", relative " +
               fmt("%.2e", ref.newton.gradient / ref.newton.initial_gradient) +
               "): rel_position = |x - x*|/|x* - x_init|, rel_residual = "
               "|grad G(x)|/|grad G(x_init)|, rel_energy_gap = (G(x) - G*)/(G(x_init) - G*) "
               "(docs/method.md §11); G and grad G in double");
      out.comment("iterations: VBD sweeps or Newton iterations; chebyshev_restarts: times the "
               "Chebyshev guard undid an extrapolation in the step");
      out.line("scene,config,real,iterations,time_ms_median,time_ms_min,reps,rel_position,"
               "rel_residual,rel_energy_gap,chebyshev_restarts");
      for (const Curve& c : res.curves)
        for (const Point& p : c.points) {
          char buf[320];
          std::snprintf(buf, sizeof buf, "%s,%s,%s,%d,%.6g,%.6g,%d,%.6e,%.6e,%.6e,%d",
                        sc.name.c_str(), c.config.c_str(), c.real.c_str(), p.k, p.t_median_ms,
                        p.t_min_ms, p.reps, p.err.position, p.err.residual, p.err.energy_gap,
                        p.restarts);
          out.line(buf);
        }

      // Plot: relative position error against median time.
      bench::LogLogPlot plot;
      plot.title = sc.name + ": relative position error |x - x*|/|x* - x_init| vs time per step";
      plot.x_label = "wall time of one step [ms] (median of " + std::to_string(o.reps) + ", " +
                     std::to_string(o.threads) + " thread" + (o.threads > 1 ? "s" : "") + ")";
      plot.y_label = "relative position error";
      for (const Curve& c : res.curves) {
        bench::Series s{c.config, {}, {}};
        for (const Point& p : c.points) {
          s.x.push_back(p.t_median_ms);
          s.y.push_back(p.err.position);
        }
        plot.series.push_back(std::move(s));
      }
      const auto rgb = bench::render(plot);
      const std::string png_path = o.out + "/error_time_" + sc.name + ".png";
      io::write_png(png_path, plot.width, plot.height, rgb);
      std::fprintf(stderr, "  wrote %s, %s (%.1f s)\n", csv_path.c_str(), png_path.c_str(),
                   bench::seconds_since(ts));
      results.push_back(std::move(res));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }

  // Summary CSV and the markdown table.
  const std::string sum_path = o.out + "/error_time_summary.csv";
  bench::CsvWriter sum = bench::open_csv_or_exit(sum_path, /*echo=*/false);
  sum.header("bench_error_time summary: first measured point whose relative position error is "
             "<= tol (time = median ms of the whole step; -1: not reached within the cap)",
             cmd);
  sum.comment("config best_newton: the fastest newton* configuration at that tolerance, named "
              "in the column winner (empty on the other rows)");
  sum.line("scene,config,tol,iterations,time_ms,winner");
  std::printf("Time per step (ms, median) to reach a relative position error of 1e-2 / 1e-4 / "
              "1e-6 (iterations in brackets; '-' = not reached within %d sweeps / %d Newton "
              "iterations). %d thread(s).\n\n",
              o.max_sweeps, o.newton_max, o.threads);
  std::printf("| scene | method | 1e-2 | 1e-4 | 1e-6 |\n|---|---|---|---|---|\n");
  for (const SceneResult& r : results)
    for (const Curve& c : r.curves) {
      std::printf("| %s | %s |", r.name.c_str(), c.config.c_str());
      for (double tol : TOLS) {
        const Point* p = first_below(c, tol);
        sum.line(r.name + ',' + c.config + ',' + fmt("%g", tol) + ',' +
                 std::to_string(p ? p->k : -1) + ',' + (p ? fmt("%.6g", p->t_median_ms) : "-1") +
                 ',');
        if (p) std::printf(" %.3g (%d) |", p->t_median_ms, p->k);
        else std::printf(" - |");
      }
      std::printf("\n");
    }
  // Where VBD loses: best VBD configuration against the best Newton per tolerance.
  std::printf("\nBest VBD configuration (vbd*, jacobi) against the best Newton (the fastest of "
              "the newton* configurations at that tolerance; ratio = VBD time / Newton "
              "time):\n\n");
  auto is_newton = [](const Curve& c) { return c.config.rfind("newton", 0) == 0; };
  auto is_vbd = [](const Curve& c) {
    return c.config.rfind("vbd", 0) == 0 || c.config == "jacobi";
  };
  for (const SceneResult& r : results) {
    for (double tol : TOLS) {
      const Point* best = nullptr;
      const Curve* best_c = nullptr;
      const Point* np = nullptr;
      const Curve* np_c = nullptr;
      for (const Curve& c : r.curves) {
        const Point* p = first_below(c, tol);
        if (!p) continue;
        if (is_newton(c)) {
          if (!np || p->t_median_ms < np->t_median_ms) np = p, np_c = &c;
        } else if (is_vbd(c) && (!best || p->t_median_ms < best->t_median_ms)) {
          best = p, best_c = &c;
        }
      }
      std::string line = "- " + r.name + ", " + fmt("%g", tol) + ": ";
      if (best) line += best_c->config + " " + fmt("%.3g", best->t_median_ms) + " ms";
      else line += "no VBD configuration within " + std::to_string(o.max_sweeps) + " sweeps";
      if (np) line += ", " + np_c->config + " " + fmt("%.3g", np->t_median_ms) + " ms";
      else line += ", newton not reached";
      if (best && np) line += " (ratio " + fmt("%.2f", best->t_median_ms / np->t_median_ms) + ")";
      std::printf("%s\n", line.c_str());
      sum.line(r.name + ",best_newton," + fmt("%g", tol) + ',' + std::to_string(np ? np->k : -1) +
               ',' + (np ? fmt("%.6g", np->t_median_ms) : "-1") + ',' +
               (np ? np_c->config : std::string()));
    }
  }
  std::fprintf(stderr, "total %.1f s; wrote %s\n",
               bench::seconds_since(t_start), sum_path.c_str());
  return 0;
}
