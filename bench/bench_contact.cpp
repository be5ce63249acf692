// Where the time of a step with mesh contacts goes: broad phase, narrow phase, contact
// response and the rest of the solver, per step, for cloth with self-contact and a stack of
// soft cubes (docs/method.md §5, §8, §9; Chen et al. 2024, Algorithm 1).
//
// Cases (all double precision, h = 1/60, `--iterations` sweeps per step, CCD every
// `--ccd-interval` sweeps and DCD at every step start, as Solver::set_contacts does):
//   cloth64, cloth256  a 1 x 1 m cloth of n x n quads ((n+1)^2 vertices; cotton-like StVK
//                      membrane E = 1e6 Pa, t = 1 mm, 0.2 kg/m^2, dihedral bending), lying on
//                      the ground plane folded in half: the bottom layer at y = 1 mm, a
//                      half-cylinder crease of radius r = 1.5 (1/n) / pi, the top layer
//                      2 r above, all moving down at 0.5 m/s at the start, so the top layer
//                      lands on the bottom one within the first steps. Self-contact on (k_c = 1e4
//                      N/m, d_hat = 1 mm, mu_c = 0.3); the ground is a Model plane (part of
//                      "rest", not of the contact set).
//   cubes              3 cubes of 0.3 m, 6^3 cells each (343 vertices, 1080 tets each;
//                      stable Neo-Hookean E = 2e5 Pa, nu = 0.35, 500 kg/m^3), stacked 4.5 mm
//                      apart (inside the 5 mm contact distance) on the ground plane, each
//                      turned a little about y: body-body contact from the first step
//                      (k_c = 2e4 N/m per kg of a cube, d_hat = 5 mm, mu_c = 0.5).
//
// What is measured, per step (steady_clock wall time, ms):
//   step      begin_step + the sweeps + end_step (residual reporting off).
//   broad     ContactStats::boxes_ms + broad_phase_ms of every detection in the step (the DCD
//             in begin_step and each CCD at the start of a sweep): boxes, refit, pair query,
//             filtering and sorting of the candidates.
//   narrow    ContactStats::narrow_phase_ms of the same detections: the distance / CCD
//             queries, contact frames and the per-vertex incidence.
//   bound     ContactSet::DetectionCount::bound_ms over the step: the displacement bound's
//             refreshes (docs/method.md §14), the one after the DCD and those at the start of
//             sweeps after a clamp; `refreshes` counts them as searches / reuses of the kept
//             pairs.
//   response  the contact work inside the sweeps (accumulate() of each vertex in contact and
//             the snapshots between colors), measured as
//               (sweep time of the solver with contacts − its detection and bound refresh
//                time in the sweeps)
//               − (sweep time of a twin solver without contacts over the same model,
//                  started each step from the same x^t, v^t, doing the same sweeps).
//             The twin does exactly the same element work per vertex; the difference is the
//             contact response. It is a difference of two timings, so on a busy machine it
//             is noisy (it can come out slightly negative when contacts are few).
//   rest      step − broad − narrow − bound − response (elements, inertia, plane contacts,
//             the initial guess, end_step).
// Shares are of the summed step time of the case. `contacts` is StepReport::contacts at the
// end of the step; `candidates` the broad-phase pairs summed over the step's detections.
//
//   bench_contact [--cases cloth64,cloth256,cubes] [--steps 24,3,30] [--warmup 1]
//                 [--iterations 10] [--ccd-interval 5] [--threads 1]
//                 [--csv bench/results/contact_shares.csv]
//
// --steps gives the measured steps of each case in the order of --cases; --warmup untimed
// steps run first (the first detection builds the broad-phase trees).
//
// CSV ('#' lines are comments): one row per measured step and one `all` row per case:
//   case,vertices,surface_triangles,threads,iterations,ccd_interval,step,step_ms,broad_ms,
//   narrow_ms,bound_ms,response_ms,rest_ms,broad_pct,narrow_pct,bound_pct,response_pct,
//   rest_pct,contacts,candidates,detections,bound_searches,bound_reuses
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "common.hpp"
#include "vbd/vbd.hpp"

namespace {

using namespace vbd;
using Clock = bench::WallClock;

struct Options {
  std::vector<std::string> cases{"cloth64", "cloth256", "cubes"};
  std::vector<int> steps{24, 3, 30};
  int warmup = 1;
  int iterations = 10;
  int ccd_interval = 5;
  int threads = 1;
  std::string csv = "bench/results/contact_shares.csv";
};

Options parse(int argc, char** argv) {
  Options o;
  CLI::App app{"Shares of a step with mesh contacts: broad phase, narrow phase, contact response "
               "and the rest of the solver.",
               "bench_contact"};
  app::set_help(app);
  app.add_option("--cases", o.cases, "cases (default cloth64,cloth256,cubes)")
      ->delimiter(',')->check(CLI::IsMember({"cloth64", "cloth256", "cubes"}));
  app.add_option("--steps", o.steps, "timed steps, one count per case (default 24,3,30)")
      ->delimiter(',')->check(app::at_least(0));
  app.add_option("--warmup", o.warmup, "untimed steps first (default 1)")->check(app::at_least(0));
  app.add_option("--iterations", o.iterations, "sweeps per step (default 10)")->check(app::at_least(1));
  app.add_option("--ccd-interval", o.ccd_interval, "sweeps between CCD passes (default 5)")
      ->check(app::at_least(0));
  app.add_option("--threads", o.threads, "threads (default 1)")->check(app::at_least(1));
  app.add_option("--csv", o.csv, "the CSV file, \"\": none (default bench/results/contact_shares.csv)");
  // One count per case: a check of two options together, which CLI11 has no validator for.
  bench::parse_or_exit(app, argc, argv, [&o] {
    if (o.steps.size() != o.cases.size())
      throw bench::UsageError("--steps: expected one count per case (" +
                              std::to_string(o.cases.size()) + " in --cases), got " +
                              std::to_string(o.steps.size()));
  });
  return o;
}

// A case: the model, its initial positions and the configured contact set.
struct Case {
  std::string name, description;
  std::shared_ptr<const Model<double>> model;
  std::vector<Vec3d> x0;
  Vec3d v0{};  // initial velocity of every vertex
  std::shared_ptr<ContactSet<double>> contacts;
  std::size_t surface_triangles = 0;
};

std::shared_ptr<ContactSet<double>> make_contacts(const Model<double>& model,
                                                  const ContactParams& p,
                                                  std::size_t& triangles) {
  auto cs = std::make_shared<ContactSet<double>>();
  std::vector<std::array<Index, 3>> tris;
  std::vector<Index> body;
  collision_surface(model, tris, body);
  cs->set_surface(model.num_vertices(), tris, body);
  cs->set_params(p);
  triangles = tris.size();
  return cs;
}

Case folded_cloth(int n) {
  ClothMaterial mat;
  mat.youngs_modulus = 1e6;
  mat.poisson_ratio = 0.3;
  mat.thickness = 1e-3;
  mat.areal_density = 0.2;
  mat.damping = 0.01;
  mat.model = MembraneModel::stvk;
  mat.bending_stiffness = -1.0;
  // Flat at rest in the xz plane, x in [-0.5, 0.5], normal +y.
  const TriMesh mesh = make_cloth_grid(n, n, 1.0, 1.0, {{-0.5, 0.0, 0.5}}, {{1.0, 0.0, 0.0}},
                                       {{0.0, 0.0, -1.0}});
  auto model = std::make_shared<Model<double>>();
  model->add_cloth(mesh, mat, "cloth");
  double mass = 0.0;
  for (double m : model->masses()) mass += m;
  model->add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e4 * mass, 0.5);
  model->finalize();

  // Folded over along x: arc length s = x + 0.5 runs along the bottom layer (s < a), a half
  // circle of radius r, then back along the top layer. Isometric: no membrane strain.
  const double pi = std::numbers::pi;
  const double r = 1.5 / (n * pi), y0 = 1e-3, a = 0.5 * (1.0 - pi * r);
  Case c;
  c.x0.resize(mesh.X.size());
  for (std::size_t v = 0; v < mesh.X.size(); ++v) {
    const double s = mesh.X[v][0] + 0.5, z = mesh.X[v][2];
    double x, y;
    if (s <= a) {
      x = s;
      y = y0;
    } else if (s <= a + pi * r) {
      const double phi = (s - a) / r;
      x = a + r * std::sin(phi);
      y = y0 + r * (1.0 - std::cos(phi));
    } else {
      x = a - (s - a - pi * r);
      y = y0 + 2.0 * r;
    }
    c.x0[v] = {{x - 0.5, y, z}};
  }
  // Moving down at 0.5 m/s (as if dropped from about 1.3 cm): the top layer reaches the bottom
  // one within the first steps at both resolutions.
  c.v0 = {{0.0, -0.5, 0.0}};
  ContactParams p;
  p.k_c = 1e4;
  p.mu_c = 0.3;
  p.d_hat = 1e-3;  // well below the edge length (3.9 mm at n = 256)
  p.self_contact = true;
  p.body_contact = false;
  c.contacts = make_contacts(*model, p, c.surface_triangles);
  c.name = "cloth" + std::to_string(n);
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "1x1 m cloth %dx%d quads (%d vertices) folded in half on the ground, crease "
                "r = %.2f mm, falling at 0.5 m/s, self-contact k_c = 1e4 N/m, d_hat = 1 mm, mu_c = 0.3",
                n, n, (n + 1) * (n + 1), r * 1e3);
  c.description = buf;
  c.model = std::move(model);
  return c;
}

Case cube_stack() {
  const int n = 6;
  const double edge = 0.3, gap = 4.5e-3;
  SolidMaterial mat;
  mat.youngs_modulus = 2e5;
  mat.poisson_ratio = 0.35;
  mat.density = 500.0;
  mat.damping = 0.005;
  mat.model = SolidModel::stable_neo_hookean;
  auto model = std::make_shared<Model<double>>();
  for (int k = 0; k < 3; ++k) {
    const double bottom = 1e-3 + k * (edge + gap);
    TetMesh mesh = make_tet_box(n, n, n, {{edge, edge, edge}}, {{-0.5 * edge, bottom, -0.5 * edge}});
    // Turned about the vertical axis through its centre by 10 k degrees.
    const double ang = 10.0 * k * std::numbers::pi / 180.0, cs = std::cos(ang), sn = std::sin(ang);
    for (auto& x : mesh.X) x = {{cs * x[0] + sn * x[2], x[1], -sn * x[0] + cs * x[2]}};
    model->add_tet_mesh(mesh, mat, "cube" + std::to_string(k));
  }
  double mass = 0.0;
  for (double m : model->masses()) mass += m;
  model->add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e4 * mass, 0.5);
  model->finalize();
  Case c;
  c.x0 = model->rest_positions();
  ContactParams p;
  p.k_c = 2e4 * mass / 3.0;
  p.mu_c = 0.5;
  p.d_hat = 5e-3;
  p.self_contact = false;
  p.body_contact = true;
  c.contacts = make_contacts(*model, p, c.surface_triangles);
  c.name = "cubes";
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "3 stacked SNH cubes 0.3 m, 6^3 cells each (%d vertices), 4.5 mm apart, "
                "body-body contact k_c = %.3g N/m, d_hat = 5 mm, mu_c = 0.5",
                model->num_vertices(), p.k_c);
  c.description = buf;
  c.model = std::move(model);
  return c;
}

struct StepTimes {
  double step = 0, broad = 0, narrow = 0, bound = 0, response = 0, rest = 0;
  int bound_searches = 0, bound_reuses = 0;
  long long contacts = 0, candidates = 0;
  int detections = 0;
};

struct CaseResult {
  Case c;
  std::vector<StepTimes> steps;
};

void add_detection(const ContactSet<double>& cs, StepTimes& t) {
  const ContactStats& st = cs.stats();
  t.broad += st.boxes_ms + st.broad_phase_ms;
  t.narrow += st.narrow_phase_ms;
  t.candidates += (long long)(st.vt_candidates + st.ee_candidates);
  ++t.detections;
}

CaseResult run_case(Case c, int steps, const Options& o) {
  const double h = 1.0 / 60.0;
  SolverSettings settings;
  settings.iterations = o.iterations;
  settings.report_residual = false;
  Solver<double> solver(c.model, settings);
  Solver<double> twin(c.model, settings);  // no contacts: the same element work
  solver.set_positions(c.x0);
  solver.set_velocities(std::vector<Vec3d>(c.x0.size(), c.v0));
  solver.set_contacts(c.contacts, o.ccd_interval);
  if (!solver.contacts()) throw std::runtime_error(c.name + ": the contact set is empty");

  CaseResult r;
  for (int k = 0; k < o.warmup; ++k)
    if (!solver.step(h).ok()) throw std::runtime_error(c.name + ": warm-up step failed");
  for (int k = 0; k < steps; ++k) {
    // The twin first, from the same state.
    twin.set_positions(solver.positions());
    twin.set_velocities(solver.velocities());
    twin.begin_step(h);
    double twin_sweeps = 0;
    for (int n = 0; n < o.iterations; ++n) {
      const auto t0 = Clock::now();
      if (!twin.sweep()) throw std::runtime_error(c.name + ": twin sweep failed");
      twin_sweeps += bench::ms_since(t0);
    }
    twin.end_step();

    StepTimes t;
    double sweeps = 0, detect_in_sweeps = 0;
    const auto count0 = c.contacts->detection_count();
    const auto t_begin = Clock::now();
    solver.begin_step(h);
    add_detection(*c.contacts, t);  // the DCD
    const double bound_in_dcd = c.contacts->detection_count().bound_ms - count0.bound_ms;
    for (int n = 0; n < o.iterations; ++n) {
      const auto t0 = Clock::now();
      if (!solver.sweep())
        throw std::runtime_error(c.name + ": sweep failed: " + solver.report().message);
      sweeps += bench::ms_since(t0);
      if (o.ccd_interval > 0 && n % o.ccd_interval == 0) {
        if (!c.contacts->stats().ccd) throw std::logic_error("expected a CCD in this sweep");
        const double before = t.broad + t.narrow;
        add_detection(*c.contacts, t);
        detect_in_sweeps += t.broad + t.narrow - before;
      }
    }
    const StepReport rep = solver.end_step();
    t.step = bench::ms_since(t_begin);
    if (!rep.ok()) throw std::runtime_error(c.name + ": step failed: " + rep.message);
    // the displacement bound's refreshes: one in the DCD (part of neither broad nor narrow)
    // and those at the start of sweeps
    const auto& count1 = c.contacts->detection_count();
    t.bound = count1.bound_ms - count0.bound_ms;
    t.bound_searches = int(count1.bound_searches - count0.bound_searches);
    t.bound_reuses = int(count1.bound_reuses - count0.bound_reuses);
    t.response = sweeps - detect_in_sweeps - twin_sweeps - (t.bound - bound_in_dcd);
    t.rest = t.step - t.broad - t.narrow - t.bound - t.response;
    t.contacts = rep.contacts;
    r.steps.push_back(t);
  }
  r.c = std::move(c);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  set_num_threads(o.threads);
  const std::string load_before = bench::load_average();

  std::vector<CaseResult> results;
  try {
    for (std::size_t k = 0; k < o.cases.size(); ++k) {
      const std::string& name = o.cases[k];
      Case c = name == "cloth64" ? folded_cloth(64) : name == "cloth256" ? folded_cloth(256)
                                                                          : cube_stack();
      std::fprintf(stderr, "%s: %s, %d steps...\n", name.c_str(), c.description.c_str(),
                   o.steps[k]);
      results.push_back(run_case(std::move(c), o.steps[k], o));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }

  bench::CsvWriter file = bench::open_csv_or_exit(o.csv, /*echo=*/false);
  const int threads = max_threads();
  file.comment("bench_contact: share of step time in broad phase, narrow phase, displacement "
               "bound refreshes, contact response (sweeps with contacts - detection - refreshes "
               "- the same sweeps of a twin solver without contacts) and the rest; wall time, "
               "h = 1/60, double");
  for (const auto& r : results) file.comment(r.c.name + ": " + r.c.description);
  file.comment("command: " + bench::command_line(argc, argv));
  file.comment("load average before: " + load_before + ", after: " + bench::load_average());
  file.line("case,vertices,surface_triangles,threads,iterations,ccd_interval,step,step_ms,"
            "broad_ms,narrow_ms,bound_ms,response_ms,rest_ms,broad_pct,narrow_pct,bound_pct,"
            "response_pct,rest_pct,contacts,candidates,detections,bound_searches,bound_reuses");
  auto row = [&](const CaseResult& r, const std::string& step, const StepTimes& t,
                 double contacts, double candidates, double detections, double searches,
                 double reuses) {
    char buf[512];
    const double s = t.step > 0 ? 100.0 / t.step : 0.0;
    std::snprintf(buf, sizeof buf,
                  "%s,%d,%zu,%d,%d,%d,%s,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.2f,%.2f,%.2f,%.2f,%.2f,"
                  "%.1f,%.1f,%.1f,%.1f,%.1f",
                  r.c.name.c_str(), r.c.model->num_vertices(), r.c.surface_triangles, threads,
                  o.iterations, o.ccd_interval, step.c_str(), t.step, t.broad, t.narrow, t.bound,
                  t.response, t.rest, t.broad * s, t.narrow * s, t.bound * s, t.response * s,
                  t.rest * s, contacts, candidates, detections, searches, reuses);
    file.line(buf);
  };

  std::printf("bench_contact (%d thread%s, %d sweeps/step, CCD every %d sweeps, load %s)\n",
              threads, threads == 1 ? "" : "s", o.iterations, o.ccd_interval,
              bench::load_average().c_str());
  std::printf("%-9s %8s %6s %10s %7s %7s %7s %9s %7s %10s %12s %11s\n", "case", "vertices",
              "steps", "ms/step", "broad", "narrow", "bound", "response", "rest", "contacts",
              "candidates", "refreshes");
  for (const auto& r : results) {
    StepTimes sum;
    for (std::size_t k = 0; k < r.steps.size(); ++k) {
      const StepTimes& t = r.steps[k];
      row(r, std::to_string(k), t, double(t.contacts), double(t.candidates), t.detections,
          t.bound_searches, t.bound_reuses);
      sum.step += t.step;
      sum.broad += t.broad;
      sum.narrow += t.narrow;
      sum.bound += t.bound;
      sum.bound_searches += t.bound_searches;
      sum.bound_reuses += t.bound_reuses;
      sum.response += t.response;
      sum.rest += t.rest;
      sum.contacts += t.contacts;
      sum.candidates += t.candidates;
      sum.detections += t.detections;
    }
    const double n = double(std::max<std::size_t>(1, r.steps.size()));
    row(r, "all", sum, double(sum.contacts) / n, double(sum.candidates) / n,
        double(sum.detections) / n, sum.bound_searches / n, sum.bound_reuses / n);
    const double s = sum.step > 0 ? 100.0 / sum.step : 0.0;
    char refreshes[64];
    std::snprintf(refreshes, sizeof refreshes, "%.1f / %.1f", sum.bound_searches / n,
                  sum.bound_reuses / n);
    std::printf("%-9s %8d %6zu %10.2f %6.1f%% %6.1f%% %6.1f%% %8.1f%% %6.1f%% %10.0f %12.0f %11s\n",
                r.c.name.c_str(), r.c.model->num_vertices(), r.steps.size(), sum.step / n,
                sum.broad * s, sum.narrow * s, sum.bound * s, sum.response * s, sum.rest * s,
                double(sum.contacts) / n, double(sum.candidates) / n, refreshes);
    // the displacement bound's work over the whole run, warm-up included (docs/method.md §14)
    const auto& dc = r.c.contacts->detection_count();
    std::printf("%-9s bound refreshes: %zu full (%zu searches, %zu reuses), %zu incremental "
                "(%zu fell back to the full one), %zu vertices re-anchored, %zu pair distances\n",
                r.c.name.c_str(), dc.bound_searches + dc.bound_reuses, dc.bound_searches,
                dc.bound_reuses, dc.bound_incremental, dc.bound_fallbacks, dc.bound_reanchored,
                dc.bound_distances);
  }
  std::printf("(contacts: held at the end of a step, average; candidates: broad-phase pairs "
              "per step over its %s detections; refreshes: of the displacement bound per step, "
              "searches / reuses of the kept pairs)\n",
              o.ccd_interval > 0 ? "DCD + CCD" : "DCD");
  if (!o.csv.empty()) std::printf("CSV: %s\n", o.csv.c_str());
  return 0;
}
