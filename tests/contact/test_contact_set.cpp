// The contact set (vbd/contact/contact_set.hpp): detection against a brute-force enumeration
// with the exact distance queries, topological and body filtering, CCD catching what DCD at x
// misses, force = −∇energy per vertex (finite differences) for vertex–triangle, edge–edge,
// collider and friction contacts, friction direction, no silent drop of contacts,
// independence from the broad phase and from the thread count, and the snapshot rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "vbd/contact/contact_set.hpp"
#include "vbd/core/parallel.hpp"
#include "vbd/math/small_matrix.hpp"

namespace {

using namespace vbd;
using CS = ContactSet<double>;
using Tri = std::array<Index, 3>;

std::vector<BroadPhaseKind> all_kinds() {
  std::vector<BroadPhaseKind> k = {BroadPhaseKind::brute_force, BroadPhaseKind::sweep_and_prune};
  if (broad_phase_available(BroadPhaseKind::fcl)) k.push_back(BroadPhaseKind::fcl);
  return k;
}

// A soup of n separate triangles (3 own vertices each) of size ~size in the unit cube;
// triangle t belongs to body t % bodies.
struct Scene {
  std::vector<Vec3d> x;
  std::vector<Tri> tris;
  std::vector<Index> body;
};
Scene soup(std::mt19937& rng, int n, double size, int bodies) {
  std::uniform_real_distribution<double> u(0.0, 1.0), v(-1.0, 1.0);
  Scene s;
  for (int t = 0; t < n; ++t) {
    const Vec3d c{{u(rng), u(rng), u(rng)}};
    const Index base = Index(s.x.size());
    for (int k = 0; k < 3; ++k) {
      s.x.push_back(c + size * Vec3d{{v(rng), v(rng), v(rng)}});
      s.body.push_back(t % bodies);
    }
    s.tris.push_back({base, base + 1, base + 2});
  }
  return s;
}
// A crumpled strip: triangles (k, k+1, k+2) whose vertices are all within a small ball, so
// that nearly every pair is close, including those sharing vertices.
Scene crumpled_strip(std::mt19937& rng, int n, double radius) {
  std::uniform_real_distribution<double> v(-1.0, 1.0);
  Scene s;
  for (int k = 0; k < n + 2; ++k) {
    s.x.push_back(radius * Vec3d{{v(rng), v(rng), v(rng)}});
    s.body.push_back(0);
  }
  for (int k = 0; k < n; ++k) s.tris.push_back({k, k + 1, k + 2});
  return s;
}
std::vector<Vec3d> moved(std::mt19937& rng, const std::vector<Vec3d>& x, double amount) {
  std::uniform_real_distribution<double> v(-1.0, 1.0);
  std::vector<Vec3d> y = x;
  for (auto& p : y) p += amount * Vec3d{{v(rng), v(rng), v(rng)}};
  return y;
}

bool share_vertex(std::span<const Index> a, std::span<const Index> b) {
  for (Index i : a)
    for (Index j : b)
      if (i == j) return true;
  return false;
}

using Key = std::tuple<int, Index, Index>;  // kind, primitive[0], primitive[1]
std::set<Key> keys(const CS& cs) {
  std::set<Key> k;
  for (const auto& c : cs.contacts()) k.insert({int(c.kind), c.primitive[0], c.primitive[1]});
  return k;
}

// Every VT and EE pair of the set's primitives (brute force), filtered as the set filters
// (shared vertex, body flags), kept when `hit(kind, vertices)` says so.
template <typename Hit>
std::set<Key> reference_pairs(const CS& cs, const std::vector<Index>& body, bool self_contact,
                              bool body_contact, Hit&& hit) {
  std::set<Key> ref;
  const Index nv = cs.num_vertices();
  auto owner = [&](Index u) { return u < nv ? body[u] : Index(-1); };
  auto allowed = [&](Index a, Index b) {
    if (a < 0 && b < 0) return false;
    if (a < 0 || b < 0) return true;
    return a == b ? self_contact : body_contact;
  };
  std::set<Index> surface_vertices;
  for (const auto& t : cs.triangles())
    for (Index v : t) surface_vertices.insert(v);
  for (Index p : surface_vertices)
    for (std::size_t t = 0; t < cs.triangles().size(); ++t) {
      const auto& tri = cs.triangles()[t];
      if (share_vertex(std::span<const Index>(&p, 1), tri)) continue;
      if (!allowed(owner(p), owner(tri[0]))) continue;
      const Index vs[4] = {p, tri[0], tri[1], tri[2]};
      if (hit(ContactKind::vertex_triangle, vs)) ref.insert({0, p, Index(t)});
    }
  const auto& e = cs.edges();
  for (std::size_t a = 0; a < e.size(); ++a)
    for (std::size_t b = a + 1; b < e.size(); ++b) {
      if (share_vertex(e[a], e[b])) continue;
      if (!allowed(owner(e[a][0]), owner(e[b][0]))) continue;
      const Index vs[4] = {e[a][0], e[a][1], e[b][0], e[b][1]};
      if (hit(ContactKind::edge_edge, vs)) ref.insert({1, Index(a), Index(b)});
    }
  return ref;
}

// The displacement bounds and their anchors of two sets, bit for bit.
void expect_same_bounds(const CS& a, const CS& b) {
  ASSERT_EQ(a.bounds().size(), b.bounds().size());
  ASSERT_EQ(a.bound_anchor().size(), b.bound_anchor().size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.bounds().size(); ++i)
    differ += std::memcmp(&a.bounds()[i], &b.bounds()[i], sizeof(double)) != 0 ? 1 : 0;
  EXPECT_EQ(differ, 0u) << "of " << a.bounds().size() << " bounds";
  EXPECT_EQ(std::memcmp(a.bound_anchor().data(), b.bound_anchor().data(),
                        a.bound_anchor().size() * sizeof(Vec3d)),
            0);
}

void expect_identical(const CS& a, const CS& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    const auto& p = a.contacts()[k];
    const auto& q = b.contacts()[k];
    EXPECT_EQ(p.kind, q.kind);
    for (int j = 0; j < 2; ++j) EXPECT_EQ(p.primitive[j], q.primitive[j]);
    for (int j = 0; j < 4; ++j) {
      EXPECT_EQ(p.v[j], q.v[j]);
      EXPECT_EQ(p.w[j], q.w[j]);
    }
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(p.n[d], q.n[d]);
      EXPECT_EQ(p.t1[d], q.t1[d]);
      EXPECT_EQ(p.t2[d], q.t2[d]);
    }
    EXPECT_EQ(p.thickness, q.thickness);
    EXPECT_EQ(p.lambda, q.lambda);
    EXPECT_EQ(p.toi, q.toi);
    EXPECT_EQ(p.covered, q.covered);
  }
}

// ---- detection ------------------------------------------------------------------------

TEST(ContactSet, DcdFindsExactlyThePairsWithinThickness) {
  std::mt19937 rng(3);
  for (BroadPhaseKind kind : all_kinds()) {
    SCOPED_TRACE(to_string(kind));
    for (int flags = 0; flags < 4; ++flags) {
      const bool self = flags & 1, bodies = flags & 2;
      Scene s = soup(rng, 300, 0.05, 3);
      CS cs(kind);
      ContactParams p;
      p.d_hat = 0.04;
      p.self_contact = self;
      p.body_contact = bodies;
      cs.set_params(p);
      cs.set_surface(Index(s.x.size()), s.tris, s.body);
      cs.set_thickness(1, 0.03);  // body 1 thicker: pair distance 0.02 + 0.03 with body 0
      if (!self && !bodies) {
        EXPECT_TRUE(cs.empty());
        cs.detect_dcd(s.x, 0.01);
        EXPECT_EQ(cs.size(), 0u);
        continue;
      }
      EXPECT_FALSE(cs.empty());
      cs.detect_dcd(s.x, 0.01);
      auto tau = [&](Index u) { return s.body[u] == 1 ? 0.03 : 0.02; };
      const auto ref = reference_pairs(cs, s.body, self, bodies, [&](ContactKind k, const Index* v) {
        const double t = tau(v[0]) + tau(v[2]);
        const double d2 =
            k == ContactKind::vertex_triangle
                ? point_triangle_squared_distance(s.x[v[0]], s.x[v[1]], s.x[v[2]], s.x[v[3]])
                : edge_edge_squared_distance(s.x[v[0]], s.x[v[1]], s.x[v[2]], s.x[v[3]]);
        return d2 < t * t;
      });
      EXPECT_GT(ref.size(), 20u);
      EXPECT_EQ(keys(cs), ref);
      EXPECT_EQ(cs.size(), cs.stats().vt_contacts + cs.stats().ee_contacts);
      for (const auto& c : cs.contacts()) {
        EXPECT_NEAR(c.thickness, tau(c.v[0]) + tau(c.v[2]), 1e-15);
        EXPECT_NEAR(norm(c.n), 1.0, 1e-12);
        EXPECT_EQ(c.toi, 0.0);
      }
    }
  }
}

TEST(ContactSet, TopologicalFilteringOnACrumpledStrip) {
  std::mt19937 rng(11);
  Scene s = crumpled_strip(rng, 60, 0.01);
  CS cs;
  ContactParams p;
  p.d_hat = 0.05;  // everything is within the thickness of everything
  cs.set_params(p);
  cs.set_surface(Index(s.x.size()), s.tris, s.body);
  cs.detect_dcd(s.x, 0.01);
  ASSERT_GT(cs.size(), 0u);
  for (const auto& c : cs.contacts()) {
    // four distinct vertices: no primitive pair that shares a vertex
    std::set<Index> v(c.v, c.v + 4);
    EXPECT_EQ(v.size(), 4u);
  }
  // and every pair that does not share a vertex is there
  const auto ref = reference_pairs(cs, s.body, true, true, [](ContactKind, const Index*) { return true; });
  EXPECT_EQ(keys(cs), ref);
}

TEST(ContactSet, DcdFindsANearVertexAndNotAFarOne) {
  // Collider: a big triangle in z = 0. Deformable: two triangles, one with a vertex 0.4 mm
  // above the collider, the other 5 mm above it (d_hat = 1 mm).
  CS cs;
  ContactParams p;
  p.d_hat = 1e-3;
  cs.set_params(p);
  const std::vector<Vec3d> ground = {{{-1, -1, 0}}, {{1, -1, 0}}, {{0, 1, 0}}};
  cs.add_collider(ground, {{0, 1, 2}});
  std::vector<Vec3d> x = {{{0, 0, 4e-4}},  {{0.1, 0, 0.2}}, {{0, 0.1, 0.2}},
                          {{0.3, 0, 5e-3}}, {{0.4, 0, 0.2}}, {{0.3, 0.1, 0.2}}};
  const std::vector<Tri> tris = {{0, 1, 2}, {3, 4, 5}};
  const std::vector<Index> body = {0, 0, 0, 1, 1, 1};
  cs.set_surface(6, tris, body);
  EXPECT_FALSE(cs.empty());
  cs.detect_dcd(x, 0.01);
  ASSERT_EQ(cs.size(), 1u);
  const auto& c = cs.contacts()[0];
  EXPECT_EQ(c.kind, ContactKind::vertex_triangle);
  EXPECT_EQ(c.v[0], 0);
  EXPECT_EQ(c.v[1], cs.collider_vertex_offset(0));
  EXPECT_NEAR(c.n[2], 1.0, 1e-15);  // the face normal, on the vertex's side
  EXPECT_TRUE(cs.in_contact(0));
  EXPECT_FALSE(cs.in_contact(3));
  // The contact pushes vertex 0 up by k_c (τ − 4e-4).
  Vec3d f = Vec3d::zero();
  Mat3d H = Mat3d::zero();
  EXPECT_TRUE(cs.accumulate(0, x, x, f, H));
  EXPECT_NEAR(f[2], p.k_c * (1e-3 - 4e-4), 1e-9);
  EXPECT_NEAR(H(2, 2), p.k_c, 1e-9);
  EXPECT_NEAR(cs.energy(x), 0.5 * p.k_c * 6e-4 * 6e-4, 1e-12);
}

TEST(ContactSet, CcdCatchesAFastVertexThroughATriangle) {
  for (BroadPhaseKind kind : all_kinds()) {
    SCOPED_TRACE(to_string(kind));
    // Deformable triangle in z = 0 (body 0) and a small triangle (body 1) whose vertex 3
    // falls from z = +0.5 to z = −0.5 in one step.
    std::vector<Vec3d> x_t = {{{-1, -1, 0}},   {{1, -1, 0}},    {{0, 1, 0}},
                              {{0.1, 0, 0.5}}, {{0.1, 0, 2.0}}, {{0.2, 0.1, 2.0}}};
    std::vector<Vec3d> x = x_t;
    for (int k = 3; k < 6; ++k) x[k][2] -= 1.0;
    const std::vector<Tri> tris = {{0, 1, 2}, {3, 4, 5}};
    const std::vector<Index> body = {0, 0, 0, 1, 1, 1};
    CS cs(kind);
    ContactParams p;
    p.d_hat = 1e-2;
    cs.set_params(p);
    cs.set_surface(6, tris, body);
    cs.detect_dcd(x, 0.01);  // DCD at x: the vertex is 0.5 below, far from the triangle
    EXPECT_EQ(cs.size(), 0u);
    cs.detect_ccd(x_t, x, 0.01);
    ASSERT_GE(cs.size(), 1u);
    const auto& c = cs.contacts()[0];
    EXPECT_EQ(c.kind, ContactKind::vertex_triangle);
    EXPECT_EQ(c.v[0], 3);
    EXPECT_GT(c.toi, 0.0);
    EXPECT_LT(c.toi, 0.5);        // before the crossing at t = 0.5
    EXPECT_NEAR(c.n[2], 1.0, 1e-15);  // the side it came from
    // At x it is 0.5 below: d = τ + 0.5, the force pushes it back up.
    Vec3d f = Vec3d::zero();
    Mat3d H = Mat3d::zero();
    cs.accumulate(3, x, x_t, f, H);
    EXPECT_NEAR(f[2], p.k_c * (0.5 + 1e-2), 1e-6);
    EXPECT_TRUE(cs.stats().ccd);
  }
}

TEST(ContactSet, CcdWithAKinematicCollider) {
  // A vertex at rest, a collider triangle sweeping through it from below in one step.
  CS cs;
  ContactParams p;
  p.d_hat = 1e-3;
  cs.set_params(p);
  const std::vector<Vec3d> c0 = {{{-1, -1, -0.3}}, {{1, -1, -0.3}}, {{0, 1, -0.3}}};
  std::vector<Vec3d> c1 = c0;
  for (auto& v : c1) v[2] += 0.6;
  const Index id = cs.add_collider(c0, {{0, 1, 2}});
  cs.set_collider_pose(id, c0, c1);
  const std::vector<Vec3d> x = {{{0, 0, 0}}, {{0.2, 0, 1}}, {{0, 0.2, 1}}};
  cs.set_surface(3, std::vector<Tri>{{0, 1, 2}}, std::vector<Index>{0, 0, 0});
  cs.detect_dcd(x, 0.01);
  EXPECT_EQ(cs.size(), 0u);  // at t the collider is 0.3 below
  cs.detect_ccd(x, x, 0.01);
  ASSERT_EQ(cs.size(), 1u);
  // The frame at the toi: the face still below the vertex, n̂ from the face to the vertex.
  EXPECT_NEAR(cs.contacts()[0].n[2], 1.0, 1e-15);
  // The collider at t + h is 0.3 above the vertex: the face carries it up, k_c (0.3 + τ).
  Vec3d f = Vec3d::zero();
  Mat3d H = Mat3d::zero();
  cs.accumulate(0, x, x, f, H);
  EXPECT_NEAR(f[2], p.k_c * (0.3 + 1e-3), 1e-6);
}

// ---- response: force = −∇energy, Hessian ----------------------------------------------

// Central differences of energy (+ friction energy) with respect to vertex i.
Vec3d fd_gradient(const CS& cs, std::vector<Vec3d> x, const std::vector<Vec3d>& x_t, Index i,
                  double eps) {
  Vec3d g{};
  for (int d = 0; d < 3; ++d) {
    const double x0 = x[i][d];
    x[i][d] = x0 + eps;
    const double ep = cs.energy(x) + cs.friction_energy(x, x_t);
    x[i][d] = x0 - eps;
    const double em = cs.energy(x) + cs.friction_energy(x, x_t);
    x[i][d] = x0;
    g[d] = (ep - em) / (2 * eps);
  }
  return g;
}

// For every vertex in a contact: f = −∇E (FD), H = −∂f/∂x_i (FD) when `exact_hessian`,
// H symmetric PSD always, local_energy = the incident contacts' energy.
void check_response(CS& cs, const std::vector<Vec3d>& x, const std::vector<Vec3d>& x_t,
                    bool exact_hessian) {
  cs.snapshot(x);
  int checked = 0;
  for (Index i = 0; i < cs.num_vertices(); ++i) {
    if (!cs.in_contact(i)) continue;
    ++checked;
    Vec3d f = Vec3d::zero();
    Mat3d H = Mat3d::zero();
    cs.accumulate(i, x, x_t, f, H);
    // the explicit-others form reads the same positions
    Vec3d f2 = Vec3d::zero();
    Mat3d H2 = Mat3d::zero();
    cs.accumulate(i, x[i], x, x_t, f2, H2);
    for (int d = 0; d < 3; ++d) EXPECT_EQ(f[d], f2[d]);
    const Vec3d g = fd_gradient(cs, x, x_t, i, 1e-7);
    const double scale = std::max(1.0, norm(f));
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(f[d], -g[d], 1e-5 * scale) << "vertex " << i;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(H(r, c), H(c, r), 1e-9 * (1 + std::abs(H(r, c))));
    for (int trial = 0; trial < 8; ++trial) {
      const Vec3d v{{std::sin(1.0 + trial), std::cos(2.0 * trial), std::sin(3.0 * trial + 0.5)}};
      EXPECT_GE(dot(v, H * v), -1e-9);
    }
    if (exact_hessian) {
      for (int d = 0; d < 3; ++d) {
        const double eps = 1e-7;
        std::vector<Vec3d> xp = x, xm = x;
        xp[i][d] += eps;
        xm[i][d] -= eps;
        Vec3d fp = Vec3d::zero(), fm = Vec3d::zero();
        Mat3d Hs = Mat3d::zero();
        cs.accumulate(i, xp[i], x, x_t, fp, Hs);
        cs.accumulate(i, xm[i], x, x_t, fm, Hs);
        for (int r = 0; r < 3; ++r)
          EXPECT_NEAR(H(r, d), -(fp[r] - fm[r]) / (2 * eps), 1e-4 * std::max(1.0, std::abs(H(r, d))));
      }
    }
    // local energy at x_i: the sum over the incident contacts (compared through a move of x_i)
    std::vector<Vec3d> xq = x;
    xq[i] += Vec3d{{1e-4, -2e-4, 1.5e-4}};
    const double dl = cs.local_energy(i, xq[i], x_t) - cs.local_energy(i, x[i], x_t);
    const double dg = (cs.energy(xq) + cs.friction_energy(xq, x_t)) -
                      (cs.energy(x) + cs.friction_energy(x, x_t));
    EXPECT_NEAR(dl, dg, 1e-9 * std::max(1.0, std::abs(dg)));
  }
  EXPECT_GT(checked, 0);
}

TEST(ContactSet, VertexTriangleForceIsMinusEnergyGradient) {
  // Vertex 3 above triangle (0, 1, 2), within the thickness; its own triangle far above.
  const std::vector<Vec3d> x_t = {{{0, 0, 0}},      {{1, 0, 0}},      {{0, 1, 0}},
                                  {{0.3, 0.2, 0.01}}, {{0.3, 3, 3}}, {{3, 0.2, 3}}};
  const std::vector<Tri> tris = {{0, 1, 2}, {3, 4, 5}};
  const std::vector<Index> body = {0, 0, 0, 1, 1, 1};
  CS cs;
  ContactParams p;
  p.d_hat = 0.05;
  p.k_c = 1e3;
  cs.set_params(p);
  cs.set_surface(6, tris, body);
  cs.detect_dcd(x_t, 0.01);
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_EQ(cs.contacts()[0].kind, ContactKind::vertex_triangle);
  std::mt19937 rng(5);
  const std::vector<Vec3d> x = moved(rng, x_t, 0.005);  // generic, still pressing
  EXPECT_GT(cs.energy(x), 0.0);
  check_response(cs, x, x_t, true);
}

TEST(ContactSet, EdgeEdgeForceIsMinusEnergyGradient) {
  // Two vertical triangles whose edges (0, 1) and (3, 4) cross 0.03 apart.
  const std::vector<Vec3d> x_t = {{{-1, 0, 0.03}}, {{1, 0, 0.03}}, {{0, 0, 1}},
                                  {{0, -1, 0}},    {{0, 1, 0}},    {{0, 0, -1}}};
  const std::vector<Tri> tris = {{0, 1, 2}, {3, 4, 5}};
  const std::vector<Index> body = {0, 0, 0, 1, 1, 1};
  CS cs;
  ContactParams p;
  p.d_hat = 0.1;
  p.k_c = 1e3;
  cs.set_params(p);
  cs.set_surface(6, tris, body);
  cs.detect_dcd(x_t, 0.01);
  ASSERT_EQ(cs.size(), 1u);
  const auto& c = cs.contacts()[0];
  EXPECT_EQ(c.kind, ContactKind::edge_edge);
  EXPECT_NEAR(c.n[2], 1.0, 1e-12);
  std::mt19937 rng(6);
  const std::vector<Vec3d> x = moved(rng, x_t, 0.01);
  EXPECT_GT(cs.energy(x), 0.0);
  check_response(cs, x, x_t, true);
}

TEST(ContactSet, ManyContactsForceIsMinusEnergyGradient) {
  // A random soup with many contacts, a collider and friction: every vertex checked.
  std::mt19937 rng(9);
  Scene s = soup(rng, 150, 0.08, 2);
  CS cs;
  ContactParams p;
  p.d_hat = 0.06;
  p.k_c = 1e3;
  p.mu_c = 0.4;
  p.eps_v = 0.1;
  cs.set_params(p);
  cs.add_collider({{{-1, -1, 0.5}}, {{3, -1, 0.5}}, {{-1, 3, 0.5}}}, {{0, 1, 2}});
  cs.set_surface(Index(s.x.size()), s.tris, s.body);
  cs.detect_dcd(s.x, 0.01);
  ASSERT_GT(cs.size(), 30u);
  const std::vector<Vec3d> x = moved(rng, s.x, 0.003);
  check_response(cs, x, s.x, false);  // friction's Hessian is the lagged approximation
}

TEST(ContactSet, FrictionOpposesTangentialMotionAndVanishesWithoutMu) {
  for (double mu : {0.0, 0.5}) {
    SCOPED_TRACE(mu);
    CS cs;
    ContactParams p;
    p.d_hat = 1e-2;
    p.k_c = 1e4;
    p.mu_c = mu;
    p.eps_v = 1e-2;
    cs.set_params(p);
    cs.add_collider({{{-5, -5, 0}}, {{5, -5, 0}}, {{0, 5, 0}}}, {{0, 1, 2}});
    // vertex 0 pressed 4 mm into the 10 mm contact distance (its triangle rises away)
    const std::vector<Vec3d> x_t = {{{0, 0, 6e-3}}, {{0.5, 0, 1}}, {{0, 0.5, 1}}};
    cs.set_surface(3, std::vector<Tri>{{0, 1, 2}}, std::vector<Index>{0, 0, 0});
    const double h = 0.01;
    cs.detect_dcd(x_t, h);
    ASSERT_EQ(cs.size(), 1u);
    const auto& c = cs.contacts()[0];
    if (mu == 0.0) {
      EXPECT_EQ(c.lambda, 0.0);
      EXPECT_EQ(squared_norm(c.t1), 0.0);
    } else {
      EXPECT_NEAR(c.lambda, p.k_c * 4e-3, 1e-9);
    }
    for (double slide : {1e-5, 1e-3}) {  // below and above ε_v h = 1e-4
      std::vector<Vec3d> x = x_t;
      x[0] += Vec3d{{slide, 0.5 * slide, 0}};
      Vec3d f = Vec3d::zero();
      Mat3d H = Mat3d::zero();
      cs.accumulate(0, x, x_t, f, H);
      const double normal = p.k_c * 4e-3;
      EXPECT_NEAR(f[2], normal, 1e-9);
      const Vec3d ft{{f[0], f[1], 0}};
      const Vec3d dir{{x[0][0] - x_t[0][0], x[0][1] - x_t[0][1], 0}};
      if (mu == 0.0) {
        EXPECT_EQ(f[0], 0.0);
        EXPECT_EQ(f[1], 0.0);
        EXPECT_EQ(cs.friction_energy(x, x_t), 0.0);
        EXPECT_NEAR(H(0, 0), 0.0, 1e-12);
      } else {
        // anti-parallel to the motion
        EXPECT_NEAR(dot(ft, dir), -norm(ft) * norm(dir), 1e-12 * norm(ft) * norm(dir));
        // sliding: |f_t| = μ λ; sticking (s < ε_v h): μ λ f₁(s) < μ λ
        const double s = norm(dir), eh = p.eps_v * h;
        const double f1 = s < eh ? 2 * s / eh - s * s / (eh * eh) : 1.0;
        EXPECT_NEAR(norm(ft), mu * normal * f1, 1e-9 * mu * normal);
        EXPECT_GT(H(0, 0), 0.0);
      }
    }
  }
}

// ---- robustness, growth, determinism ----------------------------------------------------

TEST(ContactSet, TenThousandContactsOnOneVertexAreAllKept) {
  // A collider fan of 10,000 triangles around the origin; a deformable vertex 0.3 τ above the
  // fan's center is within the thickness of every one of them.
  const int n = 10000;
  std::vector<Vec3d> fan = {{{0, 0, 0}}};
  std::vector<Tri> fan_tris;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * std::numbers::pi * k / n;
    fan.push_back({{std::cos(a), std::sin(a), 0}});
  }
  for (int k = 0; k < n; ++k) fan_tris.push_back({0, 1 + k, 1 + (k + 1) % n});
  CS cs;
  ContactParams p;
  p.d_hat = 1e-2;
  cs.set_params(p);
  cs.add_collider(fan, fan_tris);
  const std::vector<Vec3d> x = {{{0, 0, 3e-3}}, {{3, 0, 5}}, {{0, 3, 5}}};
  cs.set_surface(3, std::vector<Tri>{{0, 1, 2}}, std::vector<Index>{0, 0, 0});
  cs.detect_dcd(x, 0.01);
  // (vertex 0, fan triangle) pairs; the fan's center against the deformable triangle and the
  // edge–edge pairs at the center come on top.
  std::size_t vertex_0_on_fan = 0;
  for (const auto& inc : cs.incident(0)) {
    const auto& c = cs.contacts()[inc.contact];
    if (c.kind == ContactKind::vertex_triangle && c.v[0] == 0) ++vertex_0_on_fan;
  }
  EXPECT_EQ(vertex_0_on_fan, std::size_t(n));
  EXPECT_GE(cs.stats().vt_contacts, std::size_t(n));
  EXPECT_GE(cs.incident(0).size(), std::size_t(n));
  EXPECT_EQ(cs.size(), cs.stats().vt_contacts + cs.stats().ee_contacts);
  // all n push the vertex up
  Vec3d f = Vec3d::zero();
  Mat3d H = Mat3d::zero();
  cs.accumulate(0, x, x, f, H);
  EXPECT_GE(f[2], n * p.k_c * (1e-2 - 3e-3) * (1 - 1e-9));
}

TEST(ContactSet, SameContactsForEveryBroadPhase) {
  std::mt19937 rng(21);
  Scene s = soup(rng, 400, 0.05, 2);
  const std::vector<Vec3d> x = moved(rng, s.x, 0.03);
  const std::vector<Vec3d> ground = {{{-1, -1, 0.4}}, {{2, -1, 0.4}}, {{-1, 2, 0.6}}};
  std::vector<Vec3d> ground1 = ground;
  for (auto& v : ground1) v[2] += 0.1;
  ContactParams p;
  p.d_hat = 0.02;
  p.mu_c = 0.3;
  auto make = [&](BroadPhaseKind kind) {
    auto cs = std::make_unique<CS>(kind);
    cs->set_params(p);
    cs->set_surface(Index(s.x.size()), s.tris, s.body);
    cs->set_collider_pose(cs->add_collider(ground, {{0, 1, 2}}), ground, ground1);
    return cs;
  };
  auto ref = make(BroadPhaseKind::brute_force);
  for (BroadPhaseKind kind : all_kinds()) {
    SCOPED_TRACE(to_string(kind));
    auto cs = make(kind);
    for (int round = 0; round < 2; ++round) {  // the second round refits the broad phase
      ref->detect_dcd(s.x, 0.01);
      cs->detect_dcd(s.x, 0.01);
      EXPECT_GT(cs->size(), 10u);
      expect_identical(*cs, *ref);
      ref->detect_ccd(s.x, x, 0.01);
      cs->detect_ccd(s.x, x, 0.01);
      EXPECT_GT(cs->size(), 10u);
      expect_identical(*cs, *ref);
    }
  }
  // CCD against a brute-force enumeration of the pairs ACCD says hit (with the collider).
  ref->detect_ccd(s.x, x, 0.01);
  const Index nv = Index(s.x.size());
  auto at = [&](Index u, bool end) {
    return u < nv ? (end ? x[u] : s.x[u]) : (end ? ground1[u - nv] : ground[u - nv]);
  };
  const auto expected = reference_pairs(*ref, s.body, true, true, [&](ContactKind k, const Index* v) {
    Vec3d a[4], b[4];
    for (int q = 0; q < 4; ++q) {
      a[q] = at(v[q], false);
      b[q] = at(v[q], true);
    }
    const auto r = k == ContactKind::vertex_triangle
                       ? point_triangle_ccd(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3], 0.02,
                                            0.1, 1.0, p.ccd_max_iterations)
                       : edge_edge_ccd(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3], 0.02, 0.1,
                                       1.0, p.ccd_max_iterations);
    return r.hit;
  });
  EXPECT_EQ(keys(*ref), expected);
}

// Candidate reuse (ContactParams::candidate_margin): over a run of detections whose
// positions move by less and by more than the margin, with DCD and CCD, a moving collider
// that leaves reach and comes back, and setters called in between, the contacts, the
// covered flags, the candidate counts and the incidence are those of a set that searches
// every time, for every broad phase and margin; and the kept candidates are both reused and
// searched again.
TEST(ContactSet, KeptCandidatesGiveTheSearchsContacts) {
  std::mt19937 rng(5);
  const Scene s = soup(rng, 300, 0.05, 2);
  const std::vector<Vec3d> ground = {{{-1, -1, 0.45}}, {{2, -1, 0.45}}, {{-1, 2, 0.55}}};
  ContactParams p;
  p.d_hat = 0.02;
  p.mu_c = 0.3;
  auto make = [&](BroadPhaseKind kind, double margin) {
    auto cs = std::make_unique<CS>(kind);
    ContactParams q = p;
    q.candidate_margin = margin;
    cs->set_params(q);
    cs->set_surface(Index(s.x.size()), s.tris, s.body);
    cs->set_collider_pose(cs->add_collider(ground, {{0, 1, 2}}), ground);
    return cs;
  };
  const Index nv = Index(s.x.size());
  for (BroadPhaseKind kind : all_kinds()) {
    for (double margin : {0.5, 1.0, 8.0}) {
      SCOPED_TRACE(std::string(to_string(kind)) + ", margin " + std::to_string(margin));
      auto ref = make(kind, 0.0);
      auto cs = make(kind, margin);
      std::mt19937 walk(11);
      std::vector<Vec3d> x_t = s.x;
      std::vector<Vec3d> g0 = ground;
      for (int k = 0; k < 40; ++k) {
        SCOPED_TRACE("detection " + std::to_string(k));
        // mostly motions well inside the margin (a step's sweeps), now and then one beyond it
        const bool big = k % 7 == 6 || k == 10;
        const std::vector<Vec3d> x = moved(walk, x_t, big ? 0.05 : 2e-4);
        std::vector<Vec3d> g1 = g0;
        for (auto& v : g1) v[2] += k % 9 == 8 ? 0.04 : 1e-4;
        // At 10 the collider is out of reach (a search keeps no collider pair); at 11 it is
        // back while the surface barely moved: the kept list lacks its pairs.
        std::vector<Vec3d> far = g0;
        for (auto& v : far) v[2] += 5.0;
        const std::size_t reused = cs->detection_count().reuses;
        const std::size_t bound_searched = cs->detection_count().bound_searches;
        for (CS* c : {ref.get(), cs.get()}) {
          if (k == 10) c->set_collider_pose(0, far, far);
          else c->set_collider_pose(0, g0, g1);
          if (k == 15) c->set_body_contacts(1, false);
          if (k == 20) c->set_body_contacts(1, true);
          if (k == 25) c->set_collider_enabled(0, false);
          if (k == 28) c->set_collider_enabled(0, true);
          if (k == 32) c->set_thickness(0, 0.006);           // not the largest: same margin
          if (k == 34) c->set_collider_thickness(0, 0.008);  // the same
          if (k == 36) {
            ContactParams q = c->params();
            q.mu_c = 0.1;
            c->set_params(q);
          }
          if (k % 3 == 0) c->detect_dcd(x_t, 0.01);
          else c->detect_ccd(x_t, x, 0.01);
        }
        expect_identical(*cs, *ref);
        // The displacement bound keeps its pairs with the same margin: the same bounds, bit
        // for bit, at x^t (detect_dcd refreshed them) and at x.
        expect_same_bounds(*cs, *ref);
        for (CS* c : {ref.get(), cs.get()}) c->refresh_bounds(x);
        expect_same_bounds(*cs, *ref);
        EXPECT_EQ(cs->stats().vt_candidates, ref->stats().vt_candidates);
        EXPECT_EQ(cs->stats().ee_candidates, ref->stats().ee_candidates);
        EXPECT_EQ(cs->stats().candidates_reused, cs->detection_count().reuses == reused + 1);
        for (Index i = 0; i < cs->num_vertices(); ++i) {
          ASSERT_EQ(cs->incident(i).size(), ref->incident(i).size());
          for (std::size_t e = 0; e < cs->incident(i).size(); ++e) {
            EXPECT_EQ(cs->incident(i)[e].contact, ref->incident(i)[e].contact);
            EXPECT_EQ(cs->incident(i)[e].local, ref->incident(i)[e].local);
          }
        }
        // the detections right after a setter, and the collider's return, search
        if (k == 11 || k == 15 || k == 20 || k == 25 || k == 28 || k == 32 || k == 34 || k == 36) {
          EXPECT_FALSE(cs->stats().candidates_reused);
        }
        // and the first refresh after a setter that changes which pairs can collide
        if (k == 15 || k == 20 || k == 36) {
          EXPECT_GT(cs->detection_count().bound_searches, bound_searched);
        }
        if (k == 11) {
          std::size_t with_collider = 0;
          for (const auto& c : ref->contacts())
            for (Index u : c.v) with_collider += u >= nv ? 1 : 0;
          EXPECT_GT(with_collider, 0u);
        }
        if (k == 10) x_t = x;  // x^t of a new step, after the big motion
        else if (k % 4 == 3) x_t = x;
        g0 = k == 10 ? g0 : g1;
      }
      EXPECT_GT(ref->size(), 10u);
      EXPECT_EQ(ref->detection_count().reuses, 0u);
      EXPECT_GE(cs->detection_count().reuses, 15u);
      EXPECT_GE(cs->detection_count().searches, 10u);
      EXPECT_EQ(cs->detection_count().searches + cs->detection_count().reuses, 40u);
      // 40 refreshes, and one in each of the 14 DCDs
      const auto& n = cs->detection_count();
      EXPECT_EQ(ref->detection_count().bound_reuses, 0u);
      EXPECT_EQ(n.bound_searches + n.bound_reuses, 54u);
      EXPECT_GE(n.bound_reuses, 20u);
    }
  }
}

// 100 triangles of one body, for the sets of keeping_and_not.
Scene small_soup() {
  std::mt19937 rng(8);
  return soup(rng, 100, 0.05, 1);
}

// Two sets over s with d_hat = 0.03: ref keeps nothing (candidate_margin 0), cs keeps at the
// default margin.
void keeping_and_not(const Scene& s, CS& ref, CS& cs) {
  ContactParams p;
  p.d_hat = 0.03;
  ContactParams q = p;
  q.candidate_margin = 0.0;
  ref.set_params(q);
  cs.set_params(p);
  for (CS* c : {&ref, &cs}) c->set_surface(Index(s.x.size()), s.tris, s.body);
}

// The displacement bound keeps no pairs where a grown box would reach 1e28 in magnitude (a
// broad phase may clamp its coordinates there): each refresh searches, and gives the bounds
// of a set that never keeps any. Then the back-off of a list that served once.
TEST(ContactSet, KeptBoundPairsFarFromTheOrigin) {
  const Scene s = small_soup();
  CS ref, cs;
  keeping_and_not(s, ref, cs);
  ASSERT_TRUE(cs.bounds_active());
  std::vector<Vec3d> x = s.x;
  for (CS* c : {&ref, &cs}) c->refresh_bounds(x);
  for (CS* c : {&ref, &cs}) c->refresh_bounds(x);
  expect_same_bounds(cs, ref);
  EXPECT_EQ(cs.detection_count().bound_searches, 1u);
  EXPECT_EQ(cs.detection_count().bound_reuses, 1u);
  x[7][2] = 2e28;  // one vertex far away: nothing is kept
  for (int k = 0; k < 2; ++k) {
    for (CS* c : {&ref, &cs}) c->refresh_bounds(x);
    expect_same_bounds(cs, ref);
  }
  EXPECT_EQ(cs.detection_count().bound_searches, 3u);
  EXPECT_EQ(cs.detection_count().bound_reuses, 1u);
  // Back: the first search keeps nothing (the back-off after a list that served one refresh
  // only), the next keeps pairs again, and the third refresh filters them.
  x = s.x;
  for (int k = 0; k < 3; ++k) {
    for (CS* c : {&ref, &cs}) c->refresh_bounds(x);
    expect_same_bounds(cs, ref);
  }
  EXPECT_EQ(cs.detection_count().bound_searches, 5u);
  EXPECT_EQ(cs.detection_count().bound_reuses, 2u);
}

// A position that is not finite is never kept: the next detections search again, and give
// the contacts of a set that searches every time.
TEST(ContactSet, KeptCandidatesAfterANonFinitePosition) {
  const Scene s = small_soup();
  CS ref, cs;
  keeping_and_not(s, ref, cs);
  std::vector<Vec3d> bad = s.x;
  bad[4][1] = std::nan("");
  for (CS* c : {&ref, &cs}) c->detect_ccd(s.x, s.x, 0.01);
  const std::size_t searched = cs.detection_count().searches;
  for (CS* c : {&ref, &cs}) c->detect_ccd(s.x, bad, 0.01);
  expect_identical(cs, ref);
  EXPECT_EQ(cs.detection_count().searches, searched + 1);
  for (CS* c : {&ref, &cs}) c->detect_ccd(s.x, s.x, 0.01);
  EXPECT_EQ(cs.detection_count().searches, searched + 2);
  expect_identical(cs, ref);
  EXPECT_GT(cs.size(), 0u);
}

TEST(ContactSet, DetectionIsIndependentOfTheThreadCount) {
  std::mt19937 rng(13);
  Scene s = soup(rng, 3000, 0.03, 3);
  const std::vector<Vec3d> x = moved(rng, s.x, 0.02);
  ContactParams p;
  p.d_hat = 0.01;
  p.mu_c = 0.2;
  auto run = [&](int threads, bool ccd) {
    set_num_threads(threads);
    auto cs = std::make_unique<CS>();
    cs->set_params(p);
    cs->set_surface(Index(s.x.size()), s.tris, s.body);
    if (ccd) cs->detect_ccd(s.x, x, 0.01);
    else cs->detect_dcd(s.x, 0.01);
    return cs;
  };
  const int saved = max_threads();
  for (bool ccd : {false, true}) {
    auto one = run(1, ccd);
    auto two = run(2, ccd);
    EXPECT_GT(one->size(), 1000u);  // > 2 chunks of the narrow phase
    expect_identical(*one, *two);
    for (Index i = 0; i < one->num_vertices(); ++i) {
      ASSERT_EQ(one->incident(i).size(), two->incident(i).size());
      for (std::size_t k = 0; k < one->incident(i).size(); ++k)
        EXPECT_EQ(one->incident(i)[k].contact, two->incident(i)[k].contact);
    }
  }
  set_num_threads(saved);
}

// ---- the snapshot rule ----------------------------------------------------------------

TEST(ContactSet, AccumulateReadsOtherVerticesFromTheSnapshot) {
  const std::vector<Vec3d> x_t = {{{0, 0, 0}},        {{1, 0, 0}},   {{0, 1, 0}},
                                  {{0.3, 0.2, 0.01}}, {{0.3, 3, 3}}, {{3, 0.2, 3}}};
  CS cs;
  ContactParams p;
  p.d_hat = 0.05;
  cs.set_params(p);
  cs.set_surface(6, std::vector<Tri>{{0, 1, 2}, {3, 4, 5}}, std::vector<Index>{0, 0, 0, 1, 1, 1});
  cs.detect_dcd(x_t, 0.01);  // snapshots x_t
  ASSERT_EQ(cs.size(), 1u);
  auto force_on_3 = [&](const std::vector<Vec3d>& x) {
    Vec3d f = Vec3d::zero();
    Mat3d H = Mat3d::zero();
    cs.accumulate(3, x, x_t, f, H);
    return f;
  };
  const Vec3d f0 = force_on_3(x_t);
  // Another vertex of the contact moves (as a same-color neighbour would, in parallel): vertex
  // 3 does not see it until the snapshot is refreshed.
  std::vector<Vec3d> x = x_t;
  x[0][2] += 0.02;
  EXPECT_EQ(force_on_3(x)[2], f0[2]);
  cs.snapshot(x, std::vector<Index>{0});  // publish vertex 0 (its color is done)
  EXPECT_GT(force_on_3(x)[2], f0[2]);
  // Its own position is always read from x.
  std::vector<Vec3d> y = x;
  y[3][2] += 0.005;
  EXPECT_LT(force_on_3(y)[2], force_on_3(x)[2]);
  cs.snapshot(x_t);
  EXPECT_EQ(force_on_3(x_t)[2], f0[2]);
}

TEST(ContactSet, ParallelSweepWithTheSnapshotIsDeterministic) {
  // The protocol of the top of contact_set.hpp in a miniature VBD loop. Colors as a mesh
  // coloring gives them (a triangle's vertices in distinct colors: vertex k of every triangle
  // in color k), so most contacts couple two vertices of one color, updated in parallel in
  // place. Bit-identical for 1 and 2 threads, with and without CCD re-detection; and with
  // the contacts of one DCD held fixed, G = inertia + contact energy goes down.
  std::mt19937 rng(17);
  Scene s = soup(rng, 800, 0.05, 2);
  const double h = 0.01, m = 1e-3;
  ContactParams p;
  p.d_hat = 0.02;
  p.k_c = 1e3;
  p.mu_c = 0.3;
  std::vector<std::vector<Index>> colors(3);
  for (std::size_t i = 0; i < s.x.size(); ++i) colors[i % 3].push_back(Index(i));
  const std::vector<Vec3d>& x_t = s.x;
  const std::vector<Vec3d>& y = x_t;  // inertial target
  auto objective = [&](const CS& cs, const std::vector<Vec3d>& x) {
    double g = cs.energy(x) + cs.friction_energy(x, x_t);
    for (std::size_t i = 0; i < x.size(); ++i) g += 0.5 * m / (h * h) * squared_norm(x[i] - y[i]);
    return g;
  };
  auto simulate = [&](int threads, bool ccd) {
    set_num_threads(threads);
    CS cs;
    cs.set_params(p);
    cs.set_surface(Index(s.x.size()), s.tris, s.body);
    std::vector<Vec3d> x = x_t;
    cs.detect_dcd(x_t, h);
    cs.snapshot(x);
    const double g0 = objective(cs, x);
    for (int sweep = 0; sweep < 8; ++sweep) {
      if (ccd && sweep % 4 == 0) cs.detect_ccd(x_t, x, h);
      else cs.snapshot(x);
      for (const auto& group : colors) {
        parallel_for(group.size(), 64, [&](std::size_t b, std::size_t e) {
          for (std::size_t k = b; k < e; ++k) {
            const Index i = group[k];
            Vec3d f = (-m / (h * h)) * (x[i] - y[i]);
            Mat3d H = Mat3d::zero();
            add_diagonal(H, m / (h * h));
            cs.accumulate(i, x, x_t, f, H);
            x[i] += inverse(H) * f;  // while same-color partners read the snapshot
          }
        });
        cs.snapshot(x, group);  // publish the color
      }
    }
    return std::make_tuple(x, g0, objective(cs, x));
  };
  const int saved = max_threads();
  for (bool ccd : {false, true}) {
    SCOPED_TRACE(ccd ? "with CCD" : "DCD only");
    const auto [x1, g0, g1] = simulate(1, ccd);
    const auto [x2, g0b, g2] = simulate(2, ccd);
    ASSERT_EQ(x1.size(), x2.size());
    EXPECT_EQ(std::memcmp(x1.data(), x2.data(), x1.size() * sizeof(Vec3d)), 0);
    EXPECT_EQ(g1, g2);
    if (!ccd) {
      EXPECT_GT(g0, 0.0);
      EXPECT_LT(g1, 0.5 * g0);
    }
  }
  set_num_threads(saved);
}

TEST(ContactSet, EmptyAndInvalidInput) {
  CS cs;
  EXPECT_TRUE(cs.empty());  // no surface
  const std::vector<Index> body = {0, 0, 0, 1, 1, 1};
  const std::vector<Tri> tris = {{0, 1, 2}, {3, 4, 5}};
  ContactParams p;
  p.self_contact = false;
  p.body_contact = false;
  cs.set_params(p);
  cs.set_surface(6, tris, body);
  EXPECT_TRUE(cs.empty());
  p.body_contact = true;  // two bodies: body–body contact possible
  cs.set_params(p);
  EXPECT_FALSE(cs.empty());
  p.body_contact = false;
  cs.set_params(p);
  cs.add_collider({{{0, 0, 0}}, {{1, 0, 0}}, {{0, 1, 0}}}, {{0, 1, 2}});
  EXPECT_FALSE(cs.empty());  // a collider

  EXPECT_THROW(cs.set_surface(6, std::vector<Tri>{{0, 1, 1}}, body), InvalidInput);
  EXPECT_THROW(cs.set_surface(6, std::vector<Tri>{{0, 1, 6}}, body), InvalidInput);
  EXPECT_THROW(cs.set_surface(6, std::vector<Tri>{{0, 1, 3}}, body), InvalidInput);  // 2 bodies
  EXPECT_THROW(cs.set_surface(5, tris, body), InvalidInput);
  EXPECT_THROW(cs.add_collider({{{0, 0, 0}}}, {{0, 0, 0}}), InvalidInput);
  EXPECT_THROW(cs.set_collider_pose(0, std::vector<Vec3d>(2)), InvalidInput);
  EXPECT_THROW(cs.set_collider_pose(7, std::vector<Vec3d>(3)), InvalidInput);
  EXPECT_THROW(cs.set_thickness(0, -1.0), InvalidInput);
  for (double bad : {-1.0, std::nan(""), HUGE_VAL}) {
    ContactParams q;
    q.candidate_margin = bad;
    EXPECT_THROW(cs.set_params(q), InvalidInput) << bad;
  }
  p.k_c = 0;
  EXPECT_THROW(cs.set_params(p), InvalidInput);
  std::vector<Vec3d> x(6, Vec3d::zero());
  EXPECT_THROW(cs.detect_dcd(std::span<const Vec3d>(x.data(), 5), 0.01), InvalidInput);
  EXPECT_THROW(cs.detect_dcd(x, 0.0), InvalidInput);
}

TEST(ContactSet, FloatInstantiation) {
  ContactSet<float> cs;
  ContactParams p;
  p.d_hat = 1e-2;
  cs.set_params(p);
  cs.add_collider({{{-1, -1, 0}}, {{1, -1, 0}}, {{0, 1, 0}}}, {{0, 1, 2}});
  const std::vector<Vec3f> x = {{{0, 0, 4e-3f}}, {{0.2f, 0, 1}}, {{0, 0.2f, 1}}};
  cs.set_surface(3, std::vector<Tri>{{0, 1, 2}}, std::vector<Index>{0, 0, 0});
  cs.detect_dcd(x, 0.01f);
  ASSERT_EQ(cs.size(), 1u);
  Vec3f f = Vec3f::zero();
  Mat3f H = Mat3f::zero();
  cs.accumulate(0, x, x, f, H);
  EXPECT_NEAR(f[2], 1e5f * 6e-3f, 1e-1f);
}

// In float too the displacement bounds are the same bits with and without kept pairs: a soup
// of two bodies, 20 refreshes after small motions and now and then a larger one.
TEST(ContactSet, KeptBoundPairsInFloat) {
  std::mt19937 rng(21);
  const Scene s = soup(rng, 300, 0.05, 2);
  ContactParams p;
  p.d_hat = 0.01;
  ContactSet<float> ref, cs;
  ContactParams q = p;
  q.candidate_margin = 0.0;
  ref.set_params(q);
  cs.set_params(p);
  for (auto* c : {&ref, &cs}) c->set_surface(Index(s.x.size()), s.tris, s.body);
  ASSERT_TRUE(cs.bounds_active());
  std::vector<Vec3d> x = s.x;
  for (int k = 0; k < 20; ++k) {
    x = moved(rng, x, k % 6 == 5 ? 0.02 : 2e-4);
    std::vector<Vec3f> xf(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) xf[i] = cast<float>(x[i]);
    for (auto* c : {&ref, &cs}) c->refresh_bounds(xf);
    ASSERT_EQ(cs.bounds().size(), ref.bounds().size());
    EXPECT_EQ(std::memcmp(cs.bounds().data(), ref.bounds().data(),
                          cs.bounds().size() * sizeof(float)),
              0)
        << "refresh " << k;
  }
  EXPECT_GE(cs.detection_count().bound_reuses, 5u);
  EXPECT_EQ(ref.detection_count().bound_reuses, 0u);
}

}  // namespace

// ---- the first stage (body and collider boxes) ------------------------------------------

namespace first_stage {

// Two deformable unit squares (bodies 0 and 1, the second 10 m away in x) and two collider
// squares: one 100 m away, one over body 0 shifted by (0.25, 0.25) in x, y (so that vertex–
// triangle and crossing edge–edge pairs exist) at a gap g above it, g a hair below or above
// the contact distance τ = d_hat. The detection must find exactly the pairs a brute-force
// enumeration finds, whatever the first stage decides.
std::vector<Vec3d> square(double x0, double y0, double z) {
  return {{{x0, y0, z}}, {{x0 + 1, y0, z}}, {{x0 + 1, y0 + 1, z}}, {{x0, y0 + 1, z}}};
}
const std::vector<Tri> square_tris = {{0, 1, 2}, {0, 2, 3}};

}  // namespace first_stage

TEST(ContactSet, FirstStageMatchesTheFullDetectionAtTheContactDistance) {
  using namespace first_stage;
  const double d_hat = 1e-3;  // τ of a pair: d_hat / 2 + d_hat / 2
  std::vector<Tri> tris = square_tris;
  for (const Tri& t : square_tris) tris.push_back({t[0] + 4, t[1] + 4, t[2] + 4});
  const std::vector<Index> body = {0, 0, 0, 0, 1, 1, 1, 1};
  int checked_hits = 0, checked_misses = 0;
  for (BroadPhaseKind kind : all_kinds())
    for (double z0 : {0.0, 1000.0})
      for (double delta : {-1e-3, -1e-7, 1e-7, 1e-3})
        for (int mode = 0; mode < 3; ++mode)  // DCD; CCD body moving; CCD collider moving
          for (int flags = 0; flags < 4; ++flags) {
            const bool self = flags & 1, bodies = flags & 2;
            const double g = d_hat * (1 + delta);
            std::vector<Vec3d> x = square(0, 0, z0), far = square(10, 0, z0);
            x.insert(x.end(), far.begin(), far.end());
            std::vector<Vec3d> x_t = x;
            if (mode == 1)
              for (auto& p : x_t) p[2] -= 0.5;
            const std::vector<Vec3d> c_far = square(100, 0, z0);
            const std::vector<Vec3d> c1 = square(0.25, 0.25, z0 + g);
            std::vector<Vec3d> c0 = c1;
            if (mode == 2)
              for (auto& p : c0) p[2] += 0.5;
            CS cs(kind);
            ContactParams p;
            p.d_hat = d_hat;
            p.self_contact = self;
            p.body_contact = bodies;
            cs.set_params(p);
            cs.set_surface(8, tris, body);
            cs.add_collider(c_far, square_tris);
            const Index id = cs.add_collider(c1, square_tris);
            cs.set_collider_pose(id, c0, c1);
            if (mode == 0) cs.detect_dcd(x, 0.01);
            else cs.detect_ccd(x_t, x, 0.01);
            const Index nv = 8;
            auto at = [&](Index u, bool end) {
              if (u < nv) return end ? x[u] : x_t[u];
              u -= nv;
              if (u < 4) return c_far[u];
              return end ? c1[u - 4] : c0[u - 4];
            };
            const auto ref = reference_pairs(cs, body, self, bodies, [&](ContactKind k,
                                                                         const Index* v) {
              Vec3d a[4], b[4];
              for (int q = 0; q < 4; ++q) {
                a[q] = at(v[q], mode == 0);
                b[q] = at(v[q], true);
              }
              if (mode == 0) {
                const double d2 = k == ContactKind::vertex_triangle
                                      ? point_triangle_squared_distance(a[0], a[1], a[2], a[3])
                                      : edge_edge_squared_distance(a[0], a[1], a[2], a[3]);
                return d2 < d_hat * d_hat;
              }
              const auto r = k == ContactKind::vertex_triangle
                                 ? point_triangle_ccd(a[0], a[1], a[2], a[3], b[0], b[1], b[2],
                                                      b[3], d_hat, p.ccd_s, 1.0,
                                                      p.ccd_max_iterations)
                                 : edge_edge_ccd(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3],
                                                 d_hat, p.ccd_s, 1.0, p.ccd_max_iterations);
              return r.hit;
            });
            SCOPED_TRACE(::testing::Message() << "broad phase " << to_string(kind) << ", z0 "
                                              << z0 << ", delta " << delta << ", mode " << mode
                                              << ", self " << self << ", bodies " << bodies);
            EXPECT_EQ(keys(cs), ref);
            if (delta < 0) {
              // just touching: vertex–triangle and edge–edge pairs with the near collider
              EXPECT_GT(cs.stats().vt_contacts, 0u);
              EXPECT_GT(cs.stats().ee_contacts, 0u);
              ++checked_hits;
            } else if (delta > 1e-4) {
              EXPECT_EQ(cs.size(), 0u);  // clearly missing
              ++checked_misses;
            }
          }
  EXPECT_GT(checked_hits, 0);
  EXPECT_GT(checked_misses, 0);
}

TEST(ContactSet, FirstStageSkipsTheBroadPhaseForAFarCollider) {
  // Nothing but a collider 100 m away can touch the body: no candidate at all, DCD or CCD,
  // and no displacement bound to keep.
  using namespace first_stage;
  CS cs;
  ContactParams p;
  p.self_contact = false;
  p.body_contact = false;
  cs.set_params(p);
  const std::vector<Vec3d> x = square(0, 0, 0);
  std::vector<Vec3d> y = x;
  for (auto& q : y) q[2] += 0.1;
  cs.set_surface(4, square_tris, std::vector<Index>(4, 0));
  cs.add_collider(square(100, 0, 0), square_tris);
  EXPECT_FALSE(cs.empty());
  EXPECT_FALSE(cs.bounds_active());
  for (int k = 0; k < 3; ++k) {
    cs.detect_dcd(x, 0.01);
    EXPECT_EQ(cs.size(), 0u);
    EXPECT_EQ(cs.stats().vt_candidates + cs.stats().ee_candidates, 0u);
    EXPECT_EQ(cs.stats().boxes_ms + cs.stats().broad_phase_ms + cs.stats().narrow_phase_ms, 0.0);
    EXPECT_TRUE(cs.bounds().empty());
    cs.detect_ccd(x, y, 0.01);
    EXPECT_EQ(cs.size(), 0u);
    EXPECT_EQ(cs.stats().boxes_ms + cs.stats().broad_phase_ms + cs.stats().narrow_phase_ms, 0.0);
  }
  // The collider moved next to the body: found again.
  cs.set_collider_pose(0, square(0.25, 0.25, 5e-4));
  cs.detect_dcd(x, 0.01);
  EXPECT_GT(cs.size(), 0u);
}

// ---- the displacement bound's search ------------------------------------------------------

TEST(ContactSet, BoundsEqualABruteForceSearch) {
  // b_v = γ min(r, d_min(v)) over every pair that can collide, enumerated by brute force:
  // the pruned search (probe triangles, per-vertex radius) must give exactly these values,
  // on jittered cloth grids (nearest neighbours much closer than r) and on triangle soups.
  std::mt19937 rng(29);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  auto grid = [&](Scene& s, int n, double y, Index body) {
    const Index base = Index(s.x.size());
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j) {
        s.x.push_back({{i / double(n) + 0.2 * jitter(rng) / n, y + 0.01 * jitter(rng),
                        j / double(n) + 0.2 * jitter(rng) / n}});
        s.body.push_back(body);
      }
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const Index a = base + i * (n + 1) + j, b = a + n + 1;
        s.tris.push_back({a, b, a + 1});
        s.tris.push_back({a + 1, b, b + 1});
      }
  };
  struct Case {
    Scene s;
    bool self, bodies;
  };
  std::vector<Case> cases;
  for (int k = 0; k < 3; ++k) {
    Case c{Scene{}, k != 1, k != 0};
    grid(c.s, 12, 0.0, 0);
    grid(c.s, 12, 0.03, k == 0 ? 0 : 1);  // a second layer 3 cm above
    cases.push_back(std::move(c));
  }
  cases.push_back({soup(rng, 200, 0.05, 3), true, true});
  cases.push_back({crumpled_strip(rng, 40, 0.2), true, false});
  for (const Case& c : cases) {
    CS cs;
    ContactParams p;
    p.d_hat = 0.01;  // r = 8 d_hat = 0.08, well above the grids' nearest distances
    p.self_contact = c.self;
    p.body_contact = c.bodies;
    cs.set_params(p);
    cs.set_surface(Index(c.s.x.size()), c.s.tris, c.s.body);
    ASSERT_TRUE(cs.bounds_active());
    // Three refreshes: at x, at x again (each vertex's witness now sets its first radius),
    // and after a small motion (the witnesses of the last positions, kept pairs or not).
    const std::vector<Vec3d> moved_x = moved(rng, c.s.x, 0.003);
    int below_cap = 0;
    for (const std::vector<Vec3d>* xs : {&c.s.x, &c.s.x, &moved_x}) {
      const auto& x = *xs;
      cs.refresh_bounds(x);
      const double r = cs.bound_radius_now(), gamma = p.gamma_p, cap = gamma * r;
      std::vector<double> expected(x.size(), std::numeric_limits<double>::infinity());
      for (const Tri& t : c.s.tris)
        for (Index v : t) expected[v] = cap;
      auto lower = [&](const Index* v, double d2) {
        const double b = gamma * std::sqrt(d2);
        if (b < cap)
          for (int q = 0; q < 4; ++q) expected[v[q]] = std::min(expected[v[q]], b);
      };
      reference_pairs(cs, c.s.body, c.self, c.bodies, [&](ContactKind k, const Index* v) {
        lower(v, k == ContactKind::vertex_triangle
                     ? point_triangle_squared_distance(x[v[0]], x[v[1]], x[v[2]], x[v[3]])
                     : edge_edge_squared_distance(x[v[0]], x[v[1]], x[v[2]], x[v[3]]));
        return false;
      });
      ASSERT_EQ(cs.bounds().size(), expected.size());
      below_cap = 0;
      for (std::size_t v = 0; v < expected.size(); ++v) {
        EXPECT_EQ(cs.bounds()[v], expected[v]) << "vertex " << v;
        below_cap += expected[v] < cap ? 1 : 0;
      }
    }
    EXPECT_GT(below_cap, int(c.s.x.size()) / 4);  // the pairs, not the cap, set the bounds
  }
}
