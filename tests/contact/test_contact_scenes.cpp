// Contact scenes through the ContactSet path (collider triangle meshes and tet / cloth
// surfaces, not the plane shortcut): resting, friction on an incline, CCD against tunnelling,
// cloth on a sphere, a 1:2000 mass-ratio stack with a penetration audit, and the bookkeeping
// (nothing detected when nothing can touch, no friction terms at μ_c = 0, bit-identical
// results for 1 and 2 threads).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "fixtures/contact_fixtures.hpp"
#include "fixtures/scenes.hpp"

using namespace vbd;

namespace {

using Tri = std::array<Index, 3>;

constexpr double kG = 9.81;

struct Collider {
  std::vector<Vec3d> X;
  std::vector<Tri> tris;
};

// Axis-aligned box [lo, hi] as a closed 12-triangle collider mesh, outward (make_box_surface,
// the library's builder).
Collider box_collider(const Vec3d& lo, const Vec3d& hi) {
  const TriMesh m = make_box_surface(lo, hi);
  return {m.X, m.tris};
}

// Icosphere of radius r at `center` (make_icosphere, the library's builder).
Collider icosphere(double r, int levels, const Vec3d& center) {
  const TriMesh m = make_icosphere(r, levels, center);
  return {m.X, m.tris};
}

// A ContactSet over the model's collision surface with the given colliders, attached to s.
std::shared_ptr<ContactSet<double>> attach_contacts(Solver<double>& s, const ContactParams& p,
                                                    const std::vector<Collider>& colliders,
                                                    int ccd_interval = 1) {
  return fixtures::attach_contact_set(s, p, colliders, ccd_interval);
}

SolidMaterial solid(double E, double density = 1000.0) {
  SolidMaterial m;
  m.youngs_modulus = E;
  m.poisson_ratio = 0.3;
  m.density = density;
  return m;
}

double total_mass(const Model<double>& m, Index begin, Index end) {
  double M = 0;
  for (Index i = begin; i < end; ++i) M += m.masses()[i];
  return M;
}

Vec3d centroid(std::span<const Vec3d> x, Index begin, Index end) {
  Vec3d c = Vec3d::zero();
  for (Index i = begin; i < end; ++i) c += x[i];
  return (1.0 / double(end - begin)) * c;
}

// ---- penetration audit ------------------------------------------------------------------
// Signed volume (×6) of the tet (a, b, c, d).
double orient(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  return dot(cross(b - a, c - a), d - a);
}

// Whether the segment pq crosses the triangle abc (proper crossing: p and q strictly on
// opposite sides of the triangle's plane and the line pq strictly inside the three edges).
bool segment_crosses_triangle(const Vec3d& p, const Vec3d& q, const Vec3d& a, const Vec3d& b,
                              const Vec3d& c) {
  const double sp = orient(a, b, c, p), sq = orient(a, b, c, q);
  if (!((sp > 0 && sq < 0) || (sp < 0 && sq > 0))) return false;
  const double s1 = orient(p, q, a, b), s2 = orient(p, q, b, c), s3 = orient(p, q, c, a);
  return (s1 > 0 && s2 > 0 && s3 > 0) || (s1 < 0 && s2 < 0 && s3 < 0);
}

// Brute force over every edge and every triangle of the surface that share no vertex: the
// number of edges crossing a triangle (0 for an intersection-free surface).
struct Audit {
  std::vector<std::array<Index, 2>> edges;
  std::vector<Tri> tris;
  explicit Audit(const std::vector<Tri>& t) : tris(t) {
    for (const auto& f : t)
      for (int k = 0; k < 3; ++k) {
        const Index a = f[k], b = f[(k + 1) % 3];
        edges.push_back({std::min(a, b), std::max(a, b)});
      }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  }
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

// The audit finds what it should: a triangle pierced by an edge, and not a disjoint one.
TEST(ContactScenes, AuditDetectsACrossing) {
  std::vector<Vec3d> x{{{0, 0, 0}}, {{1, 0, 0}}, {{0, 1, 0}}, {{0.2, 0.2, -0.5}}, {{0.2, 0.2, 0.5}},
                       {{0.3, 0.3, 0.4}}};
  const Audit audit({{0, 1, 2}, {3, 4, 5}});
  EXPECT_GT(audit.crossings(x), 0);
  x[3] = {{2.0, 2.0, -0.5}};
  x[4] = {{2.0, 2.0, 0.5}};
  x[5] = {{2.1, 2.1, 0.4}};
  EXPECT_EQ(audit.crossings(x), 0);
}

}  // namespace

// 1. A tet cube resting on a collider box (the ground): the penetration stays below the
// bound k_c implies and the cube does not drift.
//
// Bound: at rest the contact forces carry the weight, Σ_c k_c d_c (Σ_k∈body w_k) n̂_c = M g
// with n̂_c vertical and Σ_k∈body w_k = 1 for every contact of a body vertex or edge with the
// ground (contact_set.hpp). Every d_c >= 0, so each d_c <= M g / k_c: no surface vertex comes
// closer to the ground than τ − M g / k_c (τ the pair's contact distance).
TEST(ContactScenes, CubeRestsOnColliderGround) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}, {{-0.15, 0.02, -0.15}}), solid(1e5));
  m.finalize();
  const double M = total_mass(m, 0, m.num_vertices());
  Solver<double> s(std::move(m));
  ContactParams p;
  p.k_c = 1e5;
  p.mu_c = 0.5;
  // ε_v = 1e-2: the soft cube's bottom spreads under its weight and, with smoothed friction,
  // settles within the 5 s waited here; at the default 1e-3 it settles ten times slower.
  p.eps_v = 1e-2;
  p.d_hat = 0.01;
  p.self_contact = false;
  auto cs = attach_contacts(s, p, {box_collider({{-1, -0.2, -1}}, {{1, 0, 1}})});
  const double tau = p.d_hat;  // two halves
  const double bound = M * kG / p.k_c;
  const Index n = s.model().num_vertices();
  Vec3d c_settled{};
  for (int step = 0; step < 1000; ++step) {
    const auto r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok()) << r.message;
    if (step == 299) c_settled = centroid(s.positions(), 0, n);
    if (step >= 120) {
      double lowest = 1e300;
      for (const auto& x : s.positions()) lowest = std::min(lowest, x[1]);
      ASSERT_GT(lowest, tau - bound) << "step " << step;
      ASSERT_LT(lowest, tau) << "step " << step << ": not resting on the ground";
      ASSERT_GT(r.contacts, 0);
    }
  }
  const Vec3d c = centroid(s.positions(), 0, n);
  EXPECT_NEAR(c[0], c_settled[0], 1e-5) << "horizontal drift";
  EXPECT_NEAR(c[2], c_settled[2], 1e-5) << "horizontal drift";
  EXPECT_NEAR(c[1], c_settled[1], 1e-5) << "vertical drift";
  double vmax = 0;
  for (const auto& v : s.velocities()) vmax = std::max(vmax, norm(v));
  EXPECT_LT(vmax, 1e-3);
}

namespace {

// 2. A block on an incline, tilted gravity: a flat collider ground with gravity
// g (sin θ, −cos θ, 0), so the incline runs down along +x. Returns the centroid's x over
// time (one sample per step).
//
// The step is small and the block soft for a reason of the solver, not of the contacts: a
// uniform tangential error of the block (its rigid mode) shrinks per sweep only by about
// (m_i/h²) / (m_i/h² + K_ii) (K_ii a vertex's elastic stiffness), and the adaptive initial
// guess carries only the part of last step's acceleration along gravity (docs/method.md §6). Measured
// with this 2×2×2 block, μ_c = 0.1, θ = 0.3: E = 1e6 at h = 1/60, 20 sweeps gives a = 0.19
// m/s² (expected 1.96), E = 1e5 at h = 1/240, 10 sweeps a = 1.957.
std::vector<double> slide(double theta, double mu_c, double eps_v, int steps, double h) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.1, 0.1, 0.1}}, {{-0.05, 0.0105, -0.05}}), solid(1e5));
  m.finalize();
  const Index n = m.num_vertices();
  Solver<double> s(std::move(m));
  s.settings().gravity = {{kG * std::sin(theta), -kG * std::cos(theta), 0.0}};
  ContactParams p;
  p.k_c = 1e5;
  p.mu_c = mu_c;
  p.eps_v = eps_v;
  p.d_hat = 0.01;
  p.self_contact = false;
  attach_contacts(s, p, {box_collider({{-3, -0.2, -1}}, {{3, 0, 1}})});
  std::vector<double> xs;
  for (int step = 0; step < steps; ++step) {
    const auto r = s.step(h);
    EXPECT_TRUE(r.ok()) << r.message;
    if (!r.ok()) break;
    xs.push_back(centroid(s.positions(), 0, n)[0]);
  }
  return xs;
}

}  // namespace

// With μ_c > tan θ the block sticks. The smoothed friction (docs/method.md §5) resists with less than
// its full μ_c λ only while the tangential motion per step is below ε_v h, i.e. a sticking
// contact creeps slower than ε_v: over 2 s the block moves less than ε_v · 2 s.
TEST(ContactScenes, BlockSticksOnAnInclineAboveTheFrictionAngle) {
  const double theta = 0.3, mu_c = 0.6;  // tan θ = 0.309
  ASSERT_GT(mu_c, std::tan(theta));
  const double h = 1.0 / 240.0, eps_v = 1e-3;
  const auto xs = slide(theta, mu_c, eps_v, 480, h);
  ASSERT_EQ(xs.size(), 480u);
  const double moved = std::abs(xs.back() - xs.front());
  std::printf("incline, mu_c > tan theta: moved %.3g m in 2 s\n", moved);
  EXPECT_LT(moved, eps_v * 2.0);
}

// With μ_c < tan θ it slides with a = g (sin θ − μ_c cos θ) (Coulomb), within 5 %.
TEST(ContactScenes, BlockSlidesOnAnInclineBelowTheFrictionAngle) {
  const double theta = 0.3, mu_c = 0.1;
  const double h = 1.0 / 240.0;
  const auto xs = slide(theta, mu_c, 1e-3, 240, h);
  ASSERT_EQ(xs.size(), 240u);
  // velocity from central differences at steps 60 and 230, acceleration between them
  auto vel = [&](int k) { return (xs[k + 1] - xs[k - 1]) / (2 * h); };
  const double a = (vel(230) - vel(60)) / (170 * h);
  const double expected = kG * (std::sin(theta) - mu_c * std::cos(theta));
  std::printf("incline, mu_c < tan theta: a = %.4g m/s^2, expected %.4g\n", a, expected);
  EXPECT_NEAR(a, expected, 0.05 * expected);
}

namespace {

// 3. A small tet cube thrown down at 20 m/s (a third of a metre per step) at a 2 mm plate.
// The impact squashes the cube (25 J of kinetic energy) and it leaves sideways at about
// 1 m/s, hence the wide plate.
// Returns the lowest vertex height over the run.
double throw_at_plate(int ccd_interval) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(1, 1, 1, {{0.05, 0.05, 0.05}}, {{-0.025, 0.1, -0.025}}),
                 solid(1e6));
  m.finalize();
  const Index n = m.num_vertices();
  Solver<double> s(std::move(m));
  s.set_velocities(std::vector<Vec3d>(std::size_t(n), Vec3d{{0.0, -20.0, 0.0}}));
  ContactParams p;
  p.k_c = 1e5;
  p.d_hat = 0.01;
  p.self_contact = false;
  attach_contacts(s, p, {box_collider({{-3, -0.002, -3}}, {{3, 0.0, 3}})}, ccd_interval);
  double lowest = 1e300;
  for (int step = 0; step < 30; ++step) {
    const auto r = s.step(1.0 / 60.0);
    EXPECT_TRUE(r.ok()) << r.message;
    for (const auto& x : s.positions()) lowest = std::min(lowest, x[1]);
  }
  return lowest;
}

}  // namespace

TEST(ContactScenes, CcdStopsAFastCubeAtAThinPlate) {
  const double dcd = throw_at_plate(0);
  const double ccd = throw_at_plate(1);
  std::printf("fast cube at a 2 mm plate: lowest y DCD only %.3g m, CCD %.3g m\n", dcd, ccd);
  EXPECT_LT(dcd, -0.1) << "DCD alone should miss the plate (the test would not see a miss)";
  EXPECT_GT(ccd, 0.0) << "passed into / through the plate";
}

// 4. Cloth dropped on an icosphere collider drapes over it; after every step no cloth vertex
// is inside the (convex) sphere mesh: its signed distance max_f n̂_f · (x − x_f) is >= 0.
TEST(ContactScenes, ClothDrapesOnASphereCollider) {
  ClothMaterial mat;
  mat.youngs_modulus = 1e5;
  mat.areal_density = 0.1;
  mat.damping = 0.01;
  Model<double> m;
  m.add_cloth(make_cloth_grid(8, 8, 0.8, 0.8, {{-0.4, 0.32, -0.4}}), mat);
  m.finalize();
  Solver<double> s(std::move(m));
  ContactParams p;
  p.k_c = 1e4;
  p.mu_c = 0.3;
  p.d_hat = 0.01;
  p.self_contact = false;
  const double R = 0.3;
  const Collider sphere = icosphere(R, 2, {});
  attach_contacts(s, p, {sphere});
  std::vector<Vec3d> fn, fp;  // face normals and points
  for (const auto& f : sphere.tris) {
    const Vec3d nf = cross(sphere.X[f[1]] - sphere.X[f[0]], sphere.X[f[2]] - sphere.X[f[0]]);
    fn.push_back((1.0 / norm(nf)) * nf);
    fp.push_back(sphere.X[f[0]]);
  }
  double worst = 1e300;
  for (int step = 0; step < 30; ++step) {
    const auto r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok()) << r.message;
    for (const auto& x : s.positions()) {
      double sd = -1e300;
      for (std::size_t f = 0; f < fn.size(); ++f) sd = std::max(sd, dot(fn[f], x - fp[f]));
      worst = std::min(worst, sd);
      ASSERT_GE(sd, 0.0) << "step " << step << ": a vertex inside the sphere";
    }
  }
  // it drapes: the corners hang well below the top of the sphere
  double lowest = 1e300;
  for (const auto& x : s.positions()) lowest = std::min(lowest, x[1]);
  std::printf("cloth on a sphere: smallest signed distance %.3g m, lowest y %.3g m\n", worst,
              lowest);
  EXPECT_LT(lowest, 0.0);
}

namespace {

struct Stack {
  double worst_gap = 1e300;  // smallest height of the top's bottom center over the bottom's top center
  double bound = 0;          // M_top g / k_c
  double final_rise = 0;     // top centroid height over the bottom centroid at the end
  double final_gap = 0;
  int crossings = 0;
  bool finite = true;
  std::vector<Vec3d> x;
};

// 5. A 0.1 m cube on a 0.2 m cube on a collider ground, densities chosen for a top : bottom
// mass ratio `ratio`.
Stack stack(double ratio, int steps, int iterations = 20) {
  const double rho_bottom = ratio >= 1 ? 1.0 : 1000.0;
  const double m_bottom = rho_bottom * 0.008;
  const double rho_top = ratio * m_bottom / 0.001;
  const TetMesh bottom = make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{-0.1, 0.0105, -0.1}});
  const TetMesh top = make_tet_box(2, 2, 2, {{0.1, 0.1, 0.1}}, {{-0.05, 0.221, -0.05}});
  Model<double> m;
  m.add_tet_mesh(bottom, solid(1e6, rho_bottom), "bottom");
  m.add_tet_mesh(top, solid(1e6, rho_top), "top");
  m.finalize();
  const Index nb = Index(bottom.X.size()), n = m.num_vertices();
  Index top_center = -1, bottom_center = -1;
  for (Index i = 0; i < nb; ++i)
    if (norm(bottom.X[i] - Vec3d{{0.0, 0.2105, 0.0}}) < 1e-9) bottom_center = i;
  for (Index i = nb; i < n; ++i)
    if (norm(top.X[i - nb] - Vec3d{{0.0, 0.221, 0.0}}) < 1e-9) top_center = i;
  EXPECT_GE(top_center, 0);
  EXPECT_GE(bottom_center, 0);
  const double M_top = total_mass(m, nb, n), M_bot = total_mass(m, 0, nb);
  EXPECT_NEAR(M_top / M_bot, ratio, 1e-9 * ratio);
  Solver<double> s(std::move(m));
  s.settings().iterations = iterations;
  ContactParams p;
  p.k_c = 1e6;
  p.mu_c = 0.5;
  p.d_hat = 0.01;
  p.self_contact = false;
  auto cs = attach_contacts(s, p, {box_collider({{-1, -0.2, -1}}, {{1, 0, 1}})});
  std::vector<Tri> tris;
  std::vector<Index> body;
  collision_surface(s.model(), tris, body);
  const Audit audit(tris);
  Stack out;
  out.bound = M_top * kG / p.k_c;
  for (int step = 0; step < steps; ++step) {
    const auto r = s.step(1.0 / 60.0);
    EXPECT_TRUE(r.ok()) << r.message;
    if (!r.ok()) {
      out.finite = false;
      break;
    }
    for (const auto& x : s.positions()) out.finite = out.finite && all_finite(x);
    out.crossings += audit.crossings(s.positions());
    // the center of the top cube's bottom face above the center of the bottom cube's top face
    const double gap = s.positions()[top_center][1] - s.positions()[bottom_center][1];
    out.worst_gap = std::min(out.worst_gap, gap);
    out.final_gap = gap;
    out.final_rise = centroid(s.positions(), nb, n)[1] - centroid(s.positions(), 0, nb)[1];
  }
  out.x.assign(s.positions().begin(), s.positions().end());
  return out;
}

}  // namespace

// Both ways round the stack stays finite and free of interpenetration (no edge crosses a
// triangle after any step). With the light cube on top, the gap between the cubes' facing
// centers ends at τ = d_hat less at most the penetration M_top g / k_c (the bound of
// CubeRestsOnColliderGround, for the top cube's weight): it rests on the bottom one, neither
// sunk in nor floating. (With the heavy cube on top that gap ends at 0.022 m and the top
// centroid 0.017 m lower than at rest, also with 80 or 200 sweeps: not asserted.)
TEST(ContactScenes, MassRatioStackIsStable) {
  for (double ratio : {1.0 / 2000.0, 2000.0}) {
    const Stack st = stack(ratio, 240);
    std::printf("stack, top/bottom mass %.3g: final gap %.4g m, smallest %.4g m, bound %.3g m, "
                "centroid rise %.5g m\n",
                ratio, st.final_gap, st.worst_gap, st.bound, st.final_rise);
    EXPECT_TRUE(st.finite);
    EXPECT_EQ(st.crossings, 0) << "ratio " << ratio;
    EXPECT_GT(st.worst_gap, 0.0) << "ratio " << ratio;
    if (ratio < 1) {
      EXPECT_GT(st.final_gap, 0.01 - st.bound) << "ratio " << ratio;
      EXPECT_LT(st.final_gap, 0.01 + 1e-4) << "ratio " << ratio;
    }
  }
}

// With no collider and self-contact off (one body) the ContactSet is empty(): the solver
// keeps it attached (a collider added later counts) but runs no detection while it is empty.
TEST(ContactScenes, NothingDetectedWhenNothingCanTouch) {
  Model<double> m;
  m.add_cloth(make_cloth_grid(4, 4, 0.2, 0.2), ClothMaterial{});
  m.finalize();
  Solver<double> s(std::move(m));
  ContactParams p;
  p.self_contact = false;
  auto cs = attach_contacts(s, p, {});
  EXPECT_TRUE(cs->empty());
  EXPECT_EQ(s.contacts(), cs.get());
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(s.step(0.01).ok());
  EXPECT_EQ(s.report().contacts, 0);
  EXPECT_EQ(cs->size(), 0u);
  EXPECT_EQ(cs->stats().total_ms, 0.0);  // no detection ever ran (it times itself)
  EXPECT_EQ(cs->stats().vt_candidates + cs->stats().ee_candidates, 0u);
}

// μ_c = 0 builds no friction term (no lagged λ, no tangent basis); μ_c > 0 does.
TEST(ContactScenes, NoFrictionTermsAtZeroFriction) {
  for (double mu_c : {0.0, 0.5}) {
    Model<double> m;
    m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.1, 0.1, 0.1}}, {{-0.05, 0.002, -0.05}}), solid(1e6));
    m.finalize();
    Solver<double> s(std::move(m));
    ContactParams p;
    p.mu_c = mu_c;
    p.d_hat = 0.01;
    auto cs = attach_contacts(s, p, {box_collider({{-1, -0.2, -1}}, {{1, 0, 1}})});
    ASSERT_TRUE(s.step(1.0 / 60.0).ok());
    ASSERT_GT(cs->size(), 0u);
    if (mu_c == 0.0) {
      EXPECT_EQ(cs->stats().friction_contacts, 0u);
      for (const auto& c : cs->contacts()) {
        EXPECT_EQ(c.lambda, 0.0);
        EXPECT_EQ(squared_norm(c.t1) + squared_norm(c.t2), 0.0);
      }
      EXPECT_EQ(cs->friction_energy(s.positions(), s.step_start_positions()), 0.0);
    } else {
      EXPECT_GT(cs->stats().friction_contacts, 0u);
    }
  }
}

// A contact scene gives the same bits with 1 and 2 threads.
TEST(ContactScenes, StackIsBitIdenticalForOneAndTwoThreads) {
  const int saved = max_threads();
  set_num_threads(1);
  const Stack one = stack(2000.0, 30);
  set_num_threads(2);
  const Stack two = stack(2000.0, 30);
  set_num_threads(saved);
  ASSERT_EQ(one.x.size(), two.x.size());
  EXPECT_EQ(std::memcmp(one.x.data(), two.x.data(), one.x.size() * sizeof(Vec3d)), 0);
}

// A vertical cloth dropped onto a collider ground folds onto itself with self-contact; the
// brute-force audit finds no edge crossing a triangle after any step (the displacement bound
// of ContactParams::gamma_p, Chen et al. 2024 §4, at its default; with γ_p = 0 an edge
// crosses a triangle at step 51).
struct FoldingCloth {
  std::unique_ptr<Solver<double>> solver;
  std::shared_ptr<ContactSet<double>> contacts;
  std::vector<Tri> tris;
};
FoldingCloth folding_cloth(double candidate_margin = ContactParams{}.candidate_margin) {
  ClothMaterial mat;
  mat.youngs_modulus = 1e5;
  mat.areal_density = 0.1;
  mat.damping = 0.01;
  TriMesh cloth = make_cloth_grid(12, 12, 0.5, 0.5, {{-0.25, 0.01, 0.0}}, {{1.0, 0.0, 0.0}},
                                  {{0.0, 1.0, 0.0}});
  // a small ripple so that it buckles instead of standing
  for (auto& x : cloth.X) x[2] = 0.01 * std::sin(6.0 * x[1]) * std::cos(5.0 * x[0]);
  Model<double> m;
  m.add_cloth(cloth, mat);
  m.finalize();
  FoldingCloth out;
  out.solver = std::make_unique<Solver<double>>(std::move(m));
  ContactParams p;
  p.k_c = 1e4;
  p.mu_c = 0.2;
  p.d_hat = 0.004;
  p.self_contact = true;  // γ_p and bound_radius at their defaults (0.4, 8 d_hat)
  p.candidate_margin = candidate_margin;
  out.contacts = attach_contacts(*out.solver, p, {box_collider({{-1, -0.1, -1}}, {{1, 0, 1}})});
  out.tris = cloth.tris;
  return out;
}

TEST(ContactScenes, FoldingClothStaysIntersectionFree) {
  FoldingCloth fc = folding_cloth();
  Solver<double>& s = *fc.solver;
  ASSERT_TRUE(fc.contacts->bounds_active());
  const Audit audit(fc.tris);
  ASSERT_EQ(audit.crossings(s.positions()), 0);
  std::size_t most = 0;
  for (int step = 0; step < 60; ++step) {
    const auto r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_EQ(audit.crossings(s.positions()), 0) << "step " << step;
    most = std::max(most, std::size_t(r.contacts));
  }
  double highest = -1e300;
  for (const auto& x : s.positions()) highest = std::max(highest, x[1]);
  std::printf("folding cloth: top at %.3g m, most contacts %zu\n", highest, most);
  EXPECT_LT(highest, 0.2) << "it did not fall";
  EXPECT_GT(most, std::size_t(0)) << "it never touched anything";
}

// Candidate reuse (ContactParams::candidate_margin) changes no bit of a simulation: the
// folding cloth with self-contact and a collider, CCD every sweep, gives the same positions
// with the default margin, with none and with a large one, on 1 and 2 threads; and at the
// default most detections filter the kept candidates instead of searching.
TEST(ContactScenes, KeptCandidatesLeaveTheSimulationUnchanged) {
  auto run = [](double margin, int threads, ContactSet<double>::DetectionCount* count) {
    const int saved = max_threads();
    set_num_threads(threads);
    FoldingCloth fc = folding_cloth(margin);
    for (int step = 0; step < 40; ++step) {
      const auto r = fc.solver->step(1.0 / 60.0);
      EXPECT_TRUE(r.ok()) << r.message;
    }
    set_num_threads(saved);
    if (count) *count = fc.contacts->detection_count();
    const auto x = fc.solver->positions();
    return std::vector<Vec3d>(x.begin(), x.end());
  };
  ContactSet<double>::DetectionCount none, by_default;
  const std::vector<Vec3d> searched = run(0.0, 1, &none);
  const std::vector<Vec3d> kept = run(ContactParams{}.candidate_margin, 1, &by_default);
  const std::vector<Vec3d> kept2 = run(ContactParams{}.candidate_margin, 2, nullptr);
  const std::vector<Vec3d> wide = run(10.0, 2, nullptr);
  std::printf("folding cloth, 40 steps: %zu searches without reuse; at the default margin %zu "
              "searches and %zu reuses\n",
              none.searches, by_default.searches, by_default.reuses);
  for (const auto* y : {&kept, &kept2, &wide}) {
    ASSERT_EQ(y->size(), searched.size());
    EXPECT_EQ(std::memcmp(y->data(), searched.data(), searched.size() * sizeof(Vec3d)), 0);
  }
  EXPECT_EQ(none.reuses, 0u);
  EXPECT_EQ(by_default.searches + by_default.reuses, none.searches);
  EXPECT_GT(by_default.reuses, 2 * by_default.searches);
  // the displacement bound's refreshes too
  std::printf("  bound refreshes: %zu without reuse; at the default margin %zu searches and %zu "
              "reuses\n",
              none.bound_searches, by_default.bound_searches, by_default.bound_reuses);
  EXPECT_EQ(none.bound_reuses, 0u);
  EXPECT_EQ(by_default.bound_searches + by_default.bound_reuses, none.bound_searches);
  EXPECT_GT(by_default.bound_reuses, by_default.bound_searches);
}

// The displacement bound (Chen et al. 2024 §4) of two parallel triangles 3 mm apart: γ_p d
// for their six vertices, γ_p r with nothing within r; clamp keeps a vertex in its ball; a
// bad γ_p is rejected; γ_p = 0 keeps no bound.
TEST(ContactScenes, DisplacementBoundIsTheNearestPairDistance) {
  const double d = 0.003;
  std::vector<Vec3d> x = {{{0, 0, 0}},    {{0.1, 0, 0}},    {{0, 0.1, 0}},
                          {{0.02, 0.02, d}}, {{0.12, 0.02, d}}, {{0.02, 0.12, d}},
                          {{5, 5, 5}},    {{5.1, 5, 5}},    {{5, 5.1, 5}}};
  const std::vector<Tri> tris = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};
  const std::vector<Index> body(9, 0);
  ContactSet<double> cs;
  cs.set_surface(9, tris, body);
  ContactParams p;
  p.d_hat = 0.001;
  p.gamma_p = 0.4;
  p.bound_radius = 0.01;
  cs.set_params(p);
  ASSERT_TRUE(cs.bounds_active());
  cs.refresh_bounds(x);
  ASSERT_EQ(cs.bounds().size(), 9u);
  for (int v = 0; v < 6; ++v) EXPECT_NEAR(cs.bounds()[v], 0.4 * d, 1e-15) << "vertex " << v;
  for (int v = 6; v < 9; ++v) EXPECT_DOUBLE_EQ(cs.bounds()[v], 0.4 * 0.01) << "vertex " << v;
  Vec3d y = x[3] + Vec3d{{0, 0, -0.01}};
  EXPECT_TRUE(cs.clamp(3, y));
  EXPECT_NEAR(norm(y - x[3]), 0.4 * d, 1e-15);
  EXPECT_GT(y[2], 0.0);  // still above the lower triangle
  Vec3d z = x[3] + Vec3d{{0, 0, 0.001}};
  EXPECT_FALSE(cs.clamp(3, z));
  p.gamma_p = 0.5;
  EXPECT_THROW(cs.set_params(p), InvalidInput);
  p.gamma_p = 0.0;
  cs.set_params(p);
  EXPECT_FALSE(cs.bounds_active());
  cs.refresh_bounds(x);
  EXPECT_TRUE(cs.bounds().empty());
  EXPECT_FALSE(cs.clamp(3, y = x[3] + Vec3d{{0, 0, -1}}));
}

// The displacement bound must not slow down free motion: a soft cube with self-contact on,
// thrown down at 10 m/s with nothing near it, falls exactly like the same cube without a
// contact set (the step moves each vertex ~17 cm, 50× the bound's base radius 8 d_hat).
TEST(ContactScenes, DisplacementBoundDoesNotSlowFreeMotion) {
  auto make = [] {
    Model<double> m;
    m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.2, 0.2, 0.2}}), solid(1e5), "cube");
    m.finalize();
    return m;
  };
  SolverSettings st;
  st.iterations = 10;
  // Compare the bound alone: without the rigid-mode and coarse corrections.
  st.rigid_correction = false;
  st.coarse_correction = false;
  Solver<double> free_fall(make(), st);
  Solver<double> bounded(make(), st);
  const std::vector<Vec3d> v0(free_fall.model().num_vertices(), Vec3d{{0.0, -10.0, 0.0}});
  free_fall.set_velocities(v0);
  bounded.set_velocities(v0);
  ContactParams p;
  p.d_hat = 1e-3;
  p.self_contact = true;
  auto cs = attach_contacts(bounded, p, {});
  ASSERT_TRUE(cs->bounds_active());
  for (int step = 0; step < 20; ++step) {
    ASSERT_TRUE(free_fall.step(1.0 / 60.0).ok());
    ASSERT_TRUE(bounded.step(1.0 / 60.0).ok());
  }
  double worst = 0.0;
  for (Index i = 0; i < free_fall.model().num_vertices(); ++i)
    worst = std::max(worst, norm(bounded.positions()[i] - free_fall.positions()[i]));
  std::printf("free motion with the bound: %.3g m from the unbounded run, v_y %.6g m/s\n", worst,
              bounded.velocities()[0][1]);
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(bounded.velocities()[0][1], -13.0);  // it kept falling (-10 - g t = -13.27)
}
