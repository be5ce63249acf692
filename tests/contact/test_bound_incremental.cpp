// The displacement bound's incremental refresh (docs/method.md §14, "Incremental refresh"):
// after a sweep that clamped, only the clamped vertices and the vertices of their near pairs
// are re-anchored. Checked by brute force over every pair that can collide, on a folding
// cloth and on stacked cubes: (a) the bounds, anchored at different instants, keep the
// invariant max_A b + max_B b <= 2 γ_p d(anchors) of every vertex-triangle and edge-edge pair
// and every iterate stays in its balls; (b) no edge crosses a triangle over the folding run;
// (c) the incremental refreshes compute fewer pair distances than full ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "fixtures/scenes.hpp"

using namespace vbd;

namespace {

using Tri = std::array<Index, 3>;
using Edge2 = std::array<Index, 2>;

double orient(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  return dot(cross(b - a, c - a), d - a);
}

bool segment_crosses_triangle(const Vec3d& p, const Vec3d& q, const Vec3d& a, const Vec3d& b,
                              const Vec3d& c) {
  const double sp = orient(a, b, c, p), sq = orient(a, b, c, q);
  if (!((sp > 0 && sq < 0) || (sp < 0 && sq > 0))) return false;
  const double s1 = orient(p, q, a, b), s2 = orient(p, q, b, c), s3 = orient(p, q, c, a);
  return (s1 > 0 && s2 > 0 && s3 > 0) || (s1 < 0 && s2 < 0 && s3 < 0);
}

// The deformable surface: its triangles, unique edges and body of each vertex.
struct Surface {
  std::vector<Tri> tris;
  std::vector<Edge2> edges;
  std::vector<Index> body;
  bool self = true, bodies = true;
  void finish() {
    for (const auto& f : tris)
      for (int k = 0; k < 3; ++k) {
        const Index a = f[k], b = f[(k + 1) % 3];
        edges.push_back({std::min(a, b), std::max(a, b)});
      }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  }
  bool allowed(Index u, Index v) const { return body[u] == body[v] ? self : bodies; }
  int crossings(std::span<const Vec3d> x) const {
    int n = 0;
    for (const auto& e : edges)
      for (const auto& t : tris) {
        if (e[0] == t[0] || e[0] == t[1] || e[0] == t[2] || e[1] == t[0] || e[1] == t[1] ||
            e[1] == t[2])
          continue;
        if (segment_crosses_triangle(x[e[0]], x[e[1]], x[t[0]], x[t[1]], x[t[2]])) ++n;
      }
    return n;
  }
};

// The invariant of §14 over every pair that can collide, by brute force: the pair's
// distance d at the anchors (each vertex at its own, whenever it was set) and the bounds
// satisfy max_A b + max_B b <= 2 γ d (relative slack 1e-5 for the rounding the refresh's
// box tests allow), so that no configuration within the balls closes the pair; and every
// vertex of x lies in its ball.
struct InvariantCheck {
  long pairs = 0, within_r = 0, violations = 0, outside = 0;
  double worst = 0.0;  // largest (max_A b + max_B b) / (2 γ d)
};
void check_invariant(const ContactSet<double>& cs, const Surface& s, std::span<const Vec3d> x,
                     double gamma, InvariantCheck& out) {
  const auto b = cs.bounds();
  const auto a = cs.bound_anchor();
  ASSERT_EQ(b.size(), x.size());
  const double r = cs.bound_radius_now();
  auto test = [&](const Index* v, int na, double d2) {
    double ba = 0, bb = 0;
    for (int q = 0; q < na; ++q) ba = std::max(ba, b[v[q]]);
    for (int q = na; q < 4; ++q) bb = std::max(bb, b[v[q]]);
    const double d = std::sqrt(d2);
    ++out.pairs;
    if (d < r) ++out.within_r;
    const double ratio = (ba + bb) / (2.0 * gamma * d);
    out.worst = std::max(out.worst, ratio);
    if (!(ba + bb <= 2.0 * gamma * d * (1.0 + 1e-5))) ++out.violations;
  };
  std::vector<char> on(x.size(), 0);
  for (const auto& t : s.tris)
    for (Index v : t) on[v] = 1;
  for (Index p = 0; p < Index(x.size()); ++p) {
    if (!on[p]) continue;
    for (const auto& t : s.tris) {
      if (p == t[0] || p == t[1] || p == t[2] || !s.allowed(p, t[0])) continue;
      const Index v[4] = {p, t[0], t[1], t[2]};
      test(v, 1, point_triangle_squared_distance(a[p], a[t[0]], a[t[1]], a[t[2]]));
    }
  }
  for (std::size_t i = 0; i < s.edges.size(); ++i)
    for (std::size_t j = i + 1; j < s.edges.size(); ++j) {
      const Edge2 &e = s.edges[i], &f = s.edges[j];
      if (e[0] == f[0] || e[0] == f[1] || e[1] == f[0] || e[1] == f[1]) continue;
      if (!s.allowed(e[0], f[0])) continue;
      const Index v[4] = {e[0], e[1], f[0], f[1]};
      test(v, 2, edge_edge_squared_distance(a[e[0]], a[e[1]], a[f[0]], a[f[1]]));
    }
  for (Index v = 0; v < Index(x.size()); ++v)
    // (slack: a clamped x = a + (b / |d|) d, less a, is exact only to the rounding of a)
    if (on[v] && !(norm(x[v] - a[v]) <= b[v] * (1.0 + 1e-9) + 1e-15)) ++out.outside;
}

struct Box {
  std::vector<Vec3d> X;
  std::vector<Tri> tris;
};
Box ground() {
  const TriMesh m = make_box_surface({{-1, -0.1, -1}}, {{1, 0, 1}});
  return {m.X, m.tris};
}

std::shared_ptr<ContactSet<double>> attach(Solver<double>& s, const ContactParams& p,
                                           Surface& surf) {
  auto cs = std::make_shared<ContactSet<double>>();
  collision_surface(s.model(), surf.tris, surf.body);
  surf.finish();
  cs->set_surface(s.model().num_vertices(), surf.tris, surf.body);
  cs->set_params(p);
  const Box g = ground();
  const Index id = cs->add_collider(g.X, g.tris);
  cs->set_collider_pose(id, g.X);
  s.set_contacts(cs, 1);
  return cs;
}

// The folding cloth of ContactScenes.FoldingClothStaysIntersectionFree (12 x 12, dropped
// standing on a collider ground, self-contact).
std::unique_ptr<Solver<double>> folding_cloth() {
  ClothMaterial mat;
  mat.youngs_modulus = 1e5;
  mat.areal_density = 0.1;
  mat.damping = 0.01;
  TriMesh cloth = make_cloth_grid(12, 12, 0.5, 0.5, {{-0.25, 0.01, 0.0}}, {{1.0, 0.0, 0.0}},
                                  {{0.0, 1.0, 0.0}});
  for (auto& x : cloth.X) x[2] = 0.01 * std::sin(6.0 * x[1]) * std::cos(5.0 * x[0]);
  Model<double> m;
  m.add_cloth(cloth, mat);
  m.finalize();
  return std::make_unique<Solver<double>>(std::move(m));
}
ContactParams cloth_params(bool incremental) {
  ContactParams p;
  p.k_c = 1e4;
  p.mu_c = 0.2;
  p.d_hat = 0.004;
  p.self_contact = true;
  p.incremental_bound = incremental;
  return p;
}

// Three 0.1 m cubes stacked 2 mm apart above a collider ground, body-body contact.
std::unique_ptr<Solver<double>> cube_stack() {
  Model<double> m;
  SolidMaterial mat;
  mat.youngs_modulus = 1e5;
  mat.poisson_ratio = 0.3;
  mat.density = 1000.0;
  for (int k = 0; k < 3; ++k)
    m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.1, 0.1, 0.1}},
                                {{-0.05 + 0.01 * k, 0.004 + 0.102 * k, -0.05}}),
                   mat, "cube" + std::to_string(k));
  m.finalize();
  return std::make_unique<Solver<double>>(std::move(m));
}
ContactParams cube_params(bool incremental) {
  ContactParams p;
  p.k_c = 1e5;
  p.mu_c = 0.3;
  p.d_hat = 0.004;
  p.self_contact = false;
  p.incremental_bound = incremental;
  return p;
}

// Runs `steps` steps sweep by sweep; every `every`-th step checks the invariant after each
// sweep, and every step audits crossings.
struct RunResult {
  InvariantCheck inv;
  int crossings = 0, checks = 0;
  ContactSet<double>::DetectionCount count;
  std::vector<Vec3d> x;
};
RunResult run_steps(Solver<double>& s, ContactSet<double>& cs, const Surface& surf, double gamma, int steps,
        int every, int iterations) {
  RunResult out;
  s.settings().iterations = iterations;
  for (int step = 0; step < steps; ++step) {
    s.begin_step(1.0 / 60.0);
    for (int n = 0; n < iterations; ++n) {
      EXPECT_TRUE(s.sweep());
      if (every > 0 && step % every == 0) {
        check_invariant(cs, surf, s.positions(), gamma, out.inv);
        ++out.checks;
      }
    }
    const StepReport r = s.end_step();
    EXPECT_TRUE(r.ok()) << r.message;
    out.crossings += surf.crossings(s.positions());
  }
  out.count = cs.detection_count();
  out.x.assign(s.positions().begin(), s.positions().end());
  return out;
}

void print(const char* what, const RunResult& r) {
  std::printf("%s: %zu full refreshes, %zu incremental (%zu fell back), %zu re-anchored, "
              "%zu pair distances; invariant: %ld pairs checked (%ld within r), worst ratio "
              "%.4f, %ld violations, %ld outside; crossings %d\n",
              what, r.count.bound_searches + r.count.bound_reuses, r.count.bound_incremental,
              r.count.bound_fallbacks, r.count.bound_reanchored, r.count.bound_distances,
              r.inv.pairs, r.inv.within_r, r.inv.worst, r.inv.violations, r.inv.outside,
              r.crossings);
}

}  // namespace

// (a) + (b) on the folding cloth: the mixed-anchor bounds keep the invariant after every sweep
// checked, no iterate leaves its balls, and no edge crosses a triangle.
TEST(BoundIncremental, FoldingClothKeepsTheInvariant) {
  auto s = folding_cloth();
  Surface surf;
  const ContactParams p = cloth_params(true);
  auto cs = attach(*s, p, surf);
  ASSERT_TRUE(cs->bounds_active());
  const RunResult r = run_steps(*s, *cs, surf, p.gamma_p, 60, 6, 20);
  print("folding cloth, incremental", r);
  EXPECT_GT(r.count.bound_incremental, 0u);
  EXPECT_GT(r.count.bound_reanchored, 0u);
  EXPECT_GT(r.inv.within_r, 0);
  EXPECT_EQ(r.inv.violations, 0);
  EXPECT_EQ(r.inv.outside, 0);
  EXPECT_EQ(r.crossings, 0);
}

// (a) on stacked cubes (body-body pairs only).
TEST(BoundIncremental, CubeStackKeepsTheInvariant) {
  auto s = cube_stack();
  Surface surf;
  surf.self = false;
  const ContactParams p = cube_params(true);
  auto cs = attach(*s, p, surf);
  ASSERT_TRUE(cs->bounds_active());
  const RunResult r = run_steps(*s, *cs, surf, p.gamma_p, 40, 1, 20);
  print("cube stack, incremental", r);
  EXPECT_GT(r.count.bound_incremental, 0u);
  EXPECT_GT(r.inv.within_r, 0);
  EXPECT_EQ(r.inv.violations, 0);
  EXPECT_EQ(r.inv.outside, 0);
  EXPECT_EQ(r.crossings, 0);
}

// (c) The same folding run with full refreshes only computes more pair distances; both stay
// free of crossings. (The runs differ: different bounds clamp differently.)
TEST(BoundIncremental, DoesLessWorkThanTheFullRefresh) {
  RunResult res[2];
  for (int inc = 0; inc < 2; ++inc) {
    auto s = folding_cloth();
    Surface surf;
    auto cs = attach(*s, cloth_params(inc == 1), surf);
    res[inc] = run_steps(*s, *cs, surf, 0.4, 60, 0, 20);
  }
  print("folding cloth, full refreshes", res[0]);
  print("folding cloth, incremental   ", res[1]);
  EXPECT_EQ(res[0].count.bound_incremental, 0u);
  EXPECT_GT(res[1].count.bound_incremental, 0u);
  EXPECT_LT(res[1].count.bound_distances, res[0].count.bound_distances);
  EXPECT_EQ(res[0].crossings, 0);
  EXPECT_EQ(res[1].crossings, 0);
}

// The incremental refreshes give the same bits with 1 and 2 threads.
TEST(BoundIncremental, BitIdenticalForOneAndTwoThreads) {
  const int saved = max_threads();
  RunResult res[2];
  for (int t = 0; t < 2; ++t) {
    set_num_threads(t + 1);
    auto s = folding_cloth();
    Surface surf;
    auto cs = attach(*s, cloth_params(true), surf);
    res[t] = run_steps(*s, *cs, surf, 0.4, 40, 0, 20);
  }
  set_num_threads(saved);
  EXPECT_GT(res[0].count.bound_incremental, 0u);
  EXPECT_EQ(res[0].count.bound_incremental, res[1].count.bound_incremental);
  EXPECT_EQ(res[0].count.bound_distances, res[1].count.bound_distances);
  ASSERT_EQ(res[0].x.size(), res[1].x.size());
  EXPECT_EQ(std::memcmp(res[0].x.data(), res[1].x.data(), res[0].x.size() * sizeof(Vec3d)), 0);
}
