// Rigid motion in scenes with mesh contacts (a ContactSet), 20 sweeps and the adaptive guess,
// with SolverSettings::rigid_correction_contacts (the rigid correction with the contacts'
// terms): free fall while a ContactSet is attached, with and without a displacement bound, a
// spinning and drifting box, sliding down a collider mesh with and without friction against
// g (sin θ − μ cos θ), sticking above the friction angle, a stack that never interpenetrates,
// and the same bits with 1 and 2 threads; at the default settings (no correction with a
// ContactSet: the same bits as rigid_correction = false), a stack that settles. Each prints the
// figure it asserts.
// Also the correction's contact terms against finite differences (ContactSet::gap_derivatives,
// ContactRigidBody::system) and the per-body contact lists.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "fixtures/contact_fixtures.hpp"
#include "fixtures/scenes.hpp"
#include "vbd/reference/newton.hpp"
#include "vbd/solver/rigid_contacts.hpp"

using namespace vbd;

namespace {

constexpr double kG = 9.81;
using Tri = std::array<Index, 3>;

SolidMaterial solid(double E) {
  SolidMaterial m;
  m.youngs_modulus = E;
  m.poisson_ratio = 0.3;
  m.density = 1000.0;
  return m;
}

// A ContactSet over the model's surface with the given collider meshes, attached to s.
std::shared_ptr<ContactSet<double>> attach(Solver<double>& s, const ContactParams& p,
                                           const std::vector<TriMesh>& colliders) {
  return fixtures::attach_contact_set(s, p, colliders);
}

Vec3d centre_of_mass(const Solver<double>& s, Index begin, Index end) {
  const auto& m = s.model().masses();
  Vec3d c = Vec3d::zero();
  double M = 0;
  for (Index i = begin; i < end; ++i) {
    c += m[i] * s.positions()[i];
    M += m[i];
  }
  return (1.0 / M) * c;
}

Vec3d mean_velocity(const Solver<double>& s, Index begin, Index end) {
  const auto& m = s.model().masses();
  Vec3d p = Vec3d::zero();
  double M = 0;
  for (Index i = begin; i < end; ++i) {
    p += m[i] * s.velocities()[i];
    M += m[i];
  }
  return (1.0 / M) * p;
}

ContactParams params(double mu_c, double eps_v = 1e-2) {
  ContactParams p;
  p.k_c = 1e6;
  p.mu_c = mu_c;
  p.eps_v = eps_v;
  p.d_hat = 0.01;
  return p;
}

// A 0.1 m block (3×3×3 cells) resting on a flat collider box whose top is y = 0, gravity tilted
// by θ so the incline runs down along +x, bodies in contact corrected (rigid_correction_contacts):
// mean velocity along x at 0.5 s and at 1 s (h = 1/60); `x` gets the final positions.
std::pair<double, double> slide(double theta, double mu_c, double E,
                                std::vector<Vec3d>* x = nullptr) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.1, 0.1, 0.1}}, {{-0.05, 0.005, -0.05}}), solid(E));
  m.finalize();
  const Index n = m.num_vertices();
  Solver<double> s(std::move(m));
  s.settings().gravity = {{kG * std::sin(theta), -kG * std::cos(theta), 0.0}};
  s.settings().rigid_correction_contacts = true;
  attach(s, params(mu_c), {make_box_surface({{-4, -0.2, -1}}, {{4, 0, 1}})});
  double v1 = 0, v2 = 0;
  for (int k = 1; k <= 60; ++k) {
    const auto r = s.step(1.0 / 60.0);
    EXPECT_TRUE(r.ok()) << r.message;
    if (k == 30) v1 = mean_velocity(s, 0, n)[0];
    if (k == 60) v2 = mean_velocity(s, 0, n)[0];
  }
  if (x) x->assign(s.positions().begin(), s.positions().end());
  return {v1, v2};
}

}  // namespace

// A ContactSet whose collider is far below takes nothing from the fall: the centre of mass
// moves by h² g N(N+1)/2 after N steps from rest (exact implicit Euler of a free body).
TEST(RigidCorrectionContacts, StiffCubeFallsAsImplicitEulerWithAContactSet) {
  for (double E : {1e6, 1e9}) {
    Model<double> m;
    m.add_tet_mesh(make_tet_box(4, 4, 4, {{0.2, 0.2, 0.2}}, {{-0.1, 1.0, -0.1}}), solid(E));
    m.finalize();
    const Index n = m.num_vertices();
    Solver<double> s(std::move(m));
    s.settings().rigid_correction_contacts = true;
    attach(s, params(0.5), {make_box_surface({{-1, -20.2, -1}}, {{1, -20, 1}})});
    const double h = 1.0 / 60.0;
    const int N = 60;
    const Vec3d c0 = centre_of_mass(s, 0, n);
    for (int k = 0; k < N; ++k) ASSERT_TRUE(s.step(h).ok());
    const double fall = c0[1] - centre_of_mass(s, 0, n)[1];
    const double exact = h * h * kG * N * (N + 1) / 2.0;
    std::printf("free fall with a ContactSet, E = %.0e: %.6f m, implicit Euler %.6f m (%.3g %%)\n",
                E, fall, exact, 100.0 * (fall - exact) / exact);
    EXPECT_NEAR(fall, exact, 0.01 * exact);
  }
}

// Two cubes side by side, 5 cm apart (so the ContactSet keeps a displacement bound between the
// bodies), fall together: the bound must not slow the fall.
TEST(RigidCorrectionContacts, TwoCubesFallAsImplicitEulerUnderTheBound) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.1, 0.1, 0.1}}, {{-0.125, 1.0, -0.05}}), solid(1e7));
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.1, 0.1, 0.1}}, {{0.025, 1.0, -0.05}}), solid(1e7));
  m.finalize();
  const Index n = m.num_vertices();
  Solver<double> s(std::move(m));
  s.settings().rigid_correction_contacts = true;
  auto cs = attach(s, params(0.0), {});
  const double h = 1.0 / 60.0;
  const int N = 60;
  const Vec3d c0 = centre_of_mass(s, 0, n);
  bool bounded = false;
  for (int k = 0; k < N; ++k) {
    ASSERT_TRUE(s.step(h).ok());
    bounded = bounded || cs->bounds_active();
  }
  ASSERT_TRUE(bounded) << "the scene should hold a displacement bound";
  const double fall = c0[1] - centre_of_mass(s, 0, n)[1];
  const double exact = h * h * kG * N * (N + 1) / 2.0;
  std::printf("two cubes under the bound: %.6f m, implicit Euler %.6f m (%.3g %%)\n", fall, exact,
              100.0 * (fall - exact) / exact);
  EXPECT_NEAR(fall, exact, 0.01 * exact);
}

// A spinning, drifting box without gravity and a ContactSet with a collider it never reaches:
// the linear momentum is kept (the elastic forces sum to zero) and the motion follows exact
// implicit Euler (the Newton reference on a twin without contacts) within 1 % of the distance
// travelled.
TEST(RigidCorrectionContacts, SpinningDriftingBoxWithAContactSetFollowsImplicitEuler) {
  auto make = [] {
    Model<double> m;
    m.add_tet_mesh(make_tet_box(4, 2, 2, {{0.4, 0.2, 0.2}}, {{-0.2, -0.1, -0.1}}), solid(1e7));
    m.finalize();
    return m;
  };
  Solver<double> vbd(make());
  Solver<double> ref(make());
  vbd.settings().rigid_correction_contacts = true;
  attach(vbd, params(0.5), {make_box_surface({{-1, -10.2, -1}}, {{1, -10, 1}})});
  const Index n = vbd.model().num_vertices();
  for (auto* s : {&vbd, &ref}) {
    s->settings().gravity = Vec3d::zero();
    std::vector<Vec3d> v(static_cast<std::size_t>(n));
    const Vec3d v0{{1.0, 0.5, 0.0}}, w{{0.0, 2.0, 3.0}};
    for (Index i = 0; i < n; ++i) v[i] = v0 + cross(w, s->positions()[i]);
    s->set_velocities(v);
  }
  const Vec3d p0 = mean_velocity(vbd, 0, n);
  NewtonSettings ns;
  ns.tolerance = 1e-12;
  ns.max_iterations = 100;
  std::vector<Vec3d> x0(vbd.positions().begin(), vbd.positions().end());
  for (int k = 0; k < 60; ++k) {
    ASSERT_TRUE(vbd.step(1.0 / 60.0).ok());
    ref.begin_step(1.0 / 60.0);
    const auto r = newton_minimize(ref, ns);
    ASSERT_TRUE(r.converged);
    ref.set_iterate(r.x);
    ASSERT_TRUE(ref.end_step().ok());
  }
  const double dp = norm(mean_velocity(vbd, 0, n) - p0) / norm(p0);
  double travel = 0, err = 0;
  for (Index i = 0; i < n; ++i) {
    travel = std::max(travel, norm(ref.positions()[i] - x0[i]));
    err = std::max(err, norm(vbd.positions()[i] - ref.positions()[i]));
  }
  std::printf("spinning box with a ContactSet, 1 s: |dp|/|p| = %.3g, max distance to Newton %.3g m "
              "of %.3g m (%.3g %%)\n", dp, err, travel, 100 * err / travel);
  EXPECT_LT(dp, 1e-9);
  EXPECT_LT(err, 0.01 * travel);
}

// Frictionless collider mesh: a = g sin θ, for a soft and a stiff block.
TEST(RigidCorrectionContacts, BlockSlidesDownAFrictionlessColliderIncline) {
  const double theta = 0.3, expected = kG * std::sin(theta);
  for (double E : {1e6, 1e9}) {
    const auto [v1, v2] = slide(theta, 0.0, E);
    const double a = (v2 - v1) / 0.5;
    std::printf("collider incline, frictionless, E = %.0e: a = %.5f m/s^2, g sin = %.5f (%.3g %%)\n",
                E, a, expected, 100 * (a - expected) / expected);
    EXPECT_NEAR(a, expected, 0.01 * expected);
  }
}

// μ_c < tan θ on a collider mesh: Coulomb sliding, a = g (sin θ − μ_c cos θ).
TEST(RigidCorrectionContacts, BlockSlidesOnAColliderInclineBelowTheFrictionAngle) {
  const double theta = 0.3;
  for (double E : {1e6, 1e9})
    for (double mu : {0.1, 0.25}) {
      const auto [v1, v2] = slide(theta, mu, E);
      const double a = (v2 - v1) / 0.5;
      const double expected = kG * (std::sin(theta) - mu * std::cos(theta));
      std::printf("collider incline, E = %.0e mu_c = %.2f: a = %.5f m/s^2, expected %.5f (%.3g %%)\n",
                  E, mu, a, expected, 100 * (a - expected) / expected);
      EXPECT_NEAR(a, expected, 0.01 * expected);
    }
}

// μ_c > tan θ on a collider mesh, default ε_v: the block sticks (≤ 1 mm of creep in 2 s).
TEST(RigidCorrectionContacts, BlockSticksOnAColliderInclineAboveTheFrictionAngle) {
  const double theta = 0.3, mu = 0.6;
  ASSERT_GT(mu, std::tan(theta));
  for (double E : {1e6, 1e9}) {
    Model<double> m;
    m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.1, 0.1, 0.1}}, {{-0.05, 0.005, -0.05}}), solid(E));
    m.finalize();
    const Index n = m.num_vertices();
    Solver<double> s(std::move(m));
    s.settings().rigid_correction_contacts = true;
    attach(s, params(mu, ContactParams{}.eps_v), {make_box_surface({{-4, -0.2, -1}}, {{4, 0, 1}})});
    for (int k = 0; k < 30; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());  // settle, level
    s.settings().gravity = {{kG * std::sin(theta), -kG * std::cos(theta), 0.0}};
    const double x0 = centre_of_mass(s, 0, n)[0];
    for (int k = 0; k < 120; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
    const double moved = centre_of_mass(s, 0, n)[0] - x0;
    std::printf("collider incline, E = %.0e mu_c = %.2f: moved %.3g mm in 2 s\n", E, mu,
                1e3 * moved);
    EXPECT_LT(std::abs(moved), 1e-3);
  }
}

namespace {

struct Stack {
  std::unique_ptr<Solver<double>> solver;
  Index n0 = 0;  // the heavy cube's vertices are [0, n0), the light one's [n0, n)
};

// A light cube (0.1 m, 250 kg/m³) on a heavy one (0.2 m, 4000 kg/m³) on a collider floor,
// μ_c = 0.5, each placed just above its support; `contact_terms`: rigid_correction_contacts.
Stack stack(bool contact_terms) {
  Model<double> m;
  SolidMaterial heavy = solid(1e6), light = solid(1e6);
  heavy.density = 4000.0;
  light.density = 250.0;
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.2, 0.2, 0.2}}, {{-0.1, 0.006, -0.1}}), heavy);
  const Index n0 = m.num_vertices();
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.1, 0.1, 0.1}}, {{-0.05, 0.218, -0.05}}), light);
  m.finalize();
  Stack out;
  out.n0 = n0;
  out.solver = std::make_unique<Solver<double>>(std::move(m));
  out.solver->settings().rigid_correction_contacts = contact_terms;
  attach(*out.solver, params(0.5), {make_box_surface({{-1, -0.2, -1}}, {{1, 0, 1}})});
  return out;
}

}  // namespace

// The stack comes to rest: after 2 s every vertex moves slower than 1 cm/s, the light cube's
// lowest vertex is above the heavy one's highest by at least the pair's contact distance τ
// less 1 mm (no overlap of the bands), and its height stays put over the last half second.
TEST(DefaultSettingsContacts, StackOfTwoCubesSettles) {
  Stack st = stack(false);
  Solver<double>& s = *st.solver;
  const Index n0 = st.n0, n = s.model().num_vertices();
  double y_top = 0;
  for (int k = 1; k <= 120; ++k) {
    const auto r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok()) << r.message;
    if (k == 90) y_top = centre_of_mass(s, n0, n)[1];
  }
  double vmax = 0, top_of_lower = -1e300, bottom_of_upper = 1e300;
  for (Index i = 0; i < n; ++i) vmax = std::max(vmax, norm(s.velocities()[i]));
  for (Index i = 0; i < n0; ++i) top_of_lower = std::max(top_of_lower, s.positions()[i][1]);
  for (Index i = n0; i < n; ++i) bottom_of_upper = std::min(bottom_of_upper, s.positions()[i][1]);
  const double drift = centre_of_mass(s, n0, n)[1] - y_top;
  std::printf("stack: max speed %.3g m/s, gap %.3g mm, upper cube's drift over 0.5 s %.3g mm\n",
              vmax, 1e3 * (bottom_of_upper - top_of_lower), 1e3 * drift);
  EXPECT_LT(vmax, 1e-2);
  EXPECT_GT(bottom_of_upper - top_of_lower, params(0.5).d_hat - 1e-3);
  EXPECT_LT(std::abs(drift), 1e-3);
}

// At the default settings a ContactSet turns the rigid correction off: the same bits as with
// rigid_correction = false, with a displacement bound (the stack) and without (the block).
TEST(DefaultSettingsContacts, NoRigidCorrectionWithAContactSet) {
  std::vector<Vec3d> xs[2];
  for (int off = 0; off < 2; ++off) {
    Stack st = stack(false);
    st.solver->settings().rigid_correction = off == 0;
    for (int k = 0; k < 30; ++k) ASSERT_TRUE(st.solver->step(1.0 / 60.0).ok());
    xs[off].assign(st.solver->positions().begin(), st.solver->positions().end());
  }
  EXPECT_EQ(std::memcmp(xs[0].data(), xs[1].data(), xs[0].size() * sizeof(Vec3d)), 0);
  for (int off = 0; off < 2; ++off) {
    Model<double> m;
    m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.1, 0.1, 0.1}}, {{-0.05, 0.005, -0.05}}), solid(1e6));
    m.finalize();
    Solver<double> s(std::move(m));
    s.settings().rigid_correction = off == 0;
    s.settings().gravity = {{kG * std::sin(0.3), -kG * std::cos(0.3), 0.0}};
    attach(s, params(0.25), {make_box_surface({{-4, -0.2, -1}}, {{4, 0, 1}})});
    for (int k = 0; k < 30; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
    xs[off].assign(s.positions().begin(), s.positions().end());
  }
  EXPECT_EQ(std::memcmp(xs[0].data(), xs[1].data(), xs[0].size() * sizeof(Vec3d)), 0);
}

// With the contacts' terms the stack does not settle (docs/method.md §13, "Limits"), but the
// correction keeps the bound's guarantee: every step is ok and the light cube never sinks
// into the heavy one (its lowest vertex stays above the other's highest).
TEST(RigidCorrectionContacts, StackNeverInterpenetrates) {
  Stack st = stack(true);
  Solver<double>& s = *st.solver;
  const Index n0 = st.n0, n = s.model().num_vertices();
  double closest = 1e300;
  for (int k = 0; k < 120; ++k) {
    const auto r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok()) << r.message;
    double top = -1e300, bottom = 1e300;
    for (Index i = 0; i < n0; ++i) top = std::max(top, s.positions()[i][1]);
    for (Index i = n0; i < n; ++i) bottom = std::min(bottom, s.positions()[i][1]);
    closest = std::min(closest, bottom - top);
    ASSERT_GT(bottom - top, 0.0) << "step " << k;
  }
  std::printf("stack with the contacts' terms: smallest gap between the cubes %.3g mm\n",
              1e3 * closest);
}

// With the contacts' terms, the sliding block and the two-body stack (a contact joins the
// bodies) give the same bits with 1 and 2 threads.
TEST(RigidCorrectionContacts, SameBitsWithOneAndTwoThreads) {
  const int saved = max_threads();
  std::vector<Vec3d> one, two;
  set_num_threads(1);
  slide(0.3, 0.25, 1e6, &one);
  set_num_threads(2);
  slide(0.3, 0.25, 1e6, &two);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(Vec3d)), 0);
  std::vector<Vec3d> xs[2];
  for (int t = 1; t <= 2; ++t) {
    set_num_threads(t);
    Stack st = stack(true);
    for (int k = 0; k < 40; ++k) ASSERT_TRUE(st.solver->step(1.0 / 60.0).ok());
    xs[t - 1].assign(st.solver->positions().begin(), st.solver->positions().end());
  }
  set_num_threads(saved);
  EXPECT_EQ(std::memcmp(xs[0].data(), xs[1].data(), xs[0].size() * sizeof(Vec3d)), 0);
  std::printf("1 and 2 threads: %zu + %zu positions compared\n", one.size(), xs[0].size());
}

namespace {

// Two cubes of 4×4×4 cells, 0.2 m, the upper 4 mm above the lower, the lower 4 mm above a
// collider floor, with a contact distance of 1 cm (so both gaps are in the band) and
// self-contact (with 5 cm cells and a 6 cm band each cube also touches itself):
// after a DCD at x^t, contacts join the two bodies, a body and the floor, and a body and
// itself. x is x^t moved by a small shear, so friction is active.
struct Probe {
  Model<double> model;
  std::shared_ptr<ContactSet<double>> cs;
  std::vector<Vec3d> x_t, x, y;
  std::vector<Index> body_of;
  Index n0 = 0;
};

Probe probe() {
  Probe p;
  p.model.add_tet_mesh(make_tet_box(4, 4, 4, {{0.2, 0.2, 0.2}}, {{-0.1, 0.004, -0.1}}), solid(1e6));
  p.n0 = p.model.num_vertices();
  p.model.add_tet_mesh(make_tet_box(4, 4, 4, {{0.2, 0.2, 0.2}}, {{-0.05, 0.208, -0.12}}), solid(1e6));
  p.model.finalize();
  const Index n = p.model.num_vertices();
  p.cs = std::make_shared<ContactSet<double>>();
  std::vector<Tri> tris;
  std::vector<Index> body;
  collision_surface(p.model, tris, body);
  p.cs->set_surface(n, tris, body);
  ContactParams cp = params(0.4, 0.1);  // ε_v h = 1.7 mm: the probe's motions are in both regimes
  cp.d_hat = 0.06;
  p.cs->set_params(cp);
  const TriMesh floor = make_box_surface({{-1, -0.2, -1}}, {{1, 0, 1}});
  p.cs->set_collider_pose(p.cs->add_collider(floor.X, floor.tris), floor.X);
  p.x_t.assign(p.model.rest_positions().begin(), p.model.rest_positions().end());
  p.cs->detect_dcd(p.x_t, 1.0 / 60.0);
  p.x = p.x_t;
  p.y = p.x_t;
  for (Index i = 0; i < n; ++i) {
    const Vec3d q = p.x_t[i];
    p.x[i] = q + Vec3d{{0.01 * q[1] + 0.002, -0.001, 0.004 * q[0]}};
    p.y[i] = q + Vec3d{{0.0, -0.003, 0.0}};
  }
  p.body_of.assign(std::size_t(n), 1);
  for (Index i = 0; i < p.n0; ++i) p.body_of[std::size_t(i)] = 0;
  return p;
}

}  // namespace

// Each contact's energy as a function of its gap: gap_derivatives is the gradient and the
// Hessian of gap_energy (central differences, penalty and friction).
TEST(RigidContactTerms, GapDerivativesMatchFiniteDifferences) {
  Probe p = probe();
  const auto list = p.cs->contacts();
  ASSERT_GT(list.size(), 0u);
  int checked = 0, rubbing = 0, smoothed = 0, sliding = 0;
  const double eh = 0.1 / 60.0;  // ε_v h of the probe
  for (const auto& c : list) {
    const Vec3d s = p.cs->gap(c, p.x), st = p.cs->start_gap(c, p.x_t);
    const double u1 = dot(c.t1, s - st), u2 = dot(c.t2, s - st);
    const double len = std::sqrt(u1 * u1 + u2 * u2);
    if (c.lambda > 0 && std::abs(len - eh) < 1e-5) continue;  // at the regimes' seam f₁' jumps
    Vec3d g = Vec3d::zero();
    Mat3d H = Mat3d::zero();
    p.cs->gap_derivatives(c, s, st, g, H);
    const double e = 1e-7;
    for (int a = 0; a < 3; ++a) {
      Vec3d sp = s, sm = s;
      sp[a] += e;
      sm[a] -= e;
      const double fd = (p.cs->gap_energy(c, sp, st) - p.cs->gap_energy(c, sm, st)) / (2 * e);
      EXPECT_NEAR(g[a], fd, 1e-5 * (1.0 + std::abs(fd))) << "contact " << checked << " axis " << a;
      Vec3d gp = Vec3d::zero(), gm = Vec3d::zero();
      Mat3d Hs = Mat3d::zero();
      p.cs->gap_derivatives(c, sp, st, gp, Hs);
      p.cs->gap_derivatives(c, sm, st, gm, Hs);
      for (int b = 0; b < 3; ++b)
        EXPECT_NEAR(H(b, a), (gp[b] - gm[b]) / (2 * e), 1e-4 * (1.0 + std::abs(H(b, a))))
            << "contact " << checked << " H(" << b << ", " << a << ")";
    }
    ++checked;
    rubbing += c.lambda > 0 ? 1 : 0;
    smoothed += c.lambda > 0 && len < eh ? 1 : 0;
    sliding += c.lambda > 0 && len > eh ? 1 : 0;
  }
  std::printf("gap derivatives: %d contacts checked, %d with friction (%d below eps_v h, %d above)\n",
              checked, rubbing, smoothed, sliding);
  EXPECT_GT(smoothed, 0);
  EXPECT_GT(sliding, 0);
}

// The per-body lists hold every uncovered contact with a vertex in the body once, and a
// contact joining the two bodies in both; ContactRigidBody::system's g_q is the derivative of
// its energy along the rigid motions (central differences in t and θ), and its translation
// rows (∂/∂t of g_q: s moves by W t, exactly linear in t) the exact Hessian, for each body.
TEST(RigidContactTerms, BodySystemMatchesFiniteDifferencesOfItsEnergy) {
  Probe p = probe();
  const Index n = p.model.num_vertices();
  std::vector<Index> offsets;
  std::vector<RigidContactTerm> terms;
  gather_body_contacts(*p.cs, std::span<const Index>(p.body_of), 2, offsets, terms);
  ASSERT_EQ(offsets.size(), 3u);
  const auto list = p.cs->contacts();
  int joining = 0, self = 0, collider = 0;
  for (std::size_t k = 0; k < list.size(); ++k) {
    if (list[k].covered) continue;
    bool in[2] = {false, false}, col = false;
    for (Index v : list[k].v) {
      if (v >= n) col = true;
      else in[p.body_of[std::size_t(v)]] = true;
    }
    for (Index b = 0; b < 2; ++b) {
      int count = 0;
      for (Index j = offsets[std::size_t(b)]; j < offsets[std::size_t(b) + 1]; ++j)
        count += terms[std::size_t(j)].contact == Index(k) ? 1 : 0;
      EXPECT_EQ(count, in[b] ? 1 : 0) << "contact " << k << " body " << b;
    }
    joining += in[0] && in[1] ? 1 : 0;
    collider += col ? 1 : 0;
    self += !col && (in[0] != in[1]) ? 1 : 0;
  }
  std::printf("contacts: %d joining the bodies, %d with the floor, %d within one body\n", joining,
              collider, self);
  ASSERT_GT(joining, 0);
  ASSERT_GT(collider, 0);
  ASSERT_GT(self, 0);

  // Finite differences need a smooth energy: keep, in each body's list, the contacts at least
  // 0.1 mm from the penalty's kink (d = 0) and from the friction's seam (‖u‖ = ε_v h), far more
  // than the probes move them (under 1e-6 m).
  const double eh = 0.1 / 60.0;
  std::vector<Index> smooth_offsets{0};
  std::vector<RigidContactTerm> smooth;
  for (Index b = 0; b < 2; ++b) {
    for (Index j = offsets[std::size_t(b)]; j < offsets[std::size_t(b) + 1]; ++j) {
      const auto& c = list[std::size_t(terms[std::size_t(j)].contact)];
      const Vec3d sg = p.cs->gap(c, p.x), st = p.cs->start_gap(c, p.x_t);
      const double d = c.thickness - dot(c.n, sg);
      const double u1 = dot(c.t1, sg - st), u2 = dot(c.t2, sg - st);
      const double len = std::sqrt(u1 * u1 + u2 * u2);
      if (std::abs(d) > 1e-4 && (!(c.lambda > 0) || std::abs(len - eh) > 1e-4))
        smooth.push_back(terms[std::size_t(j)]);
    }
    smooth_offsets.push_back(Index(smooth.size()));
  }
  std::printf("kept %zu of %zu terms away from the kinks\n", smooth.size(), terms.size());
  offsets = smooth_offsets;
  terms = smooth;

  std::vector<double> mass(p.model.masses().begin(), p.model.masses().end());
  RigidStepView<double> view;
  view.x = p.x.data();
  view.y = p.y.data();
  view.x_t = p.x_t.data();
  view.mass = mass.data();
  view.inv_h2 = 3600.0;
  view.h = 1.0 / 60.0;
  for (Index b = 0; b < 2; ++b) {
    std::vector<Index> verts;
    for (Index i = 0; i < n; ++i)
      if (p.body_of[std::size_t(i)] == b) verts.push_back(i);
    const std::size_t t0 = std::size_t(offsets[std::size_t(b)]);
    const std::size_t t1 = std::size_t(offsets[std::size_t(b) + 1]);
    ContactRigidBody<double> body{view, verts.data(), Index(verts.size()), b, p.body_of.data(),
                                  *p.cs, std::span<RigidContactTerm>(terms.data() + t0, t1 - t0),
                                  std::span<const Vec3d>(p.x_t), false, nullptr, 0};
    const Vec3d x0 = body.first();
    const RigidMass rm = body.mass(x0);
    const Vec3d c = x0 + (1.0 / rm.m) * rm.moment;
    const RigidSystem sys = body.system(c);
    auto energy = [&](const double q[6]) {
      const Mat3d R = detail::rotation_of(Vec3d{{q[3], q[4], q[5]}});
      return body.energy(c, R, Vec3d{{q[0], q[1], q[2]}});
    };
    // steps: the friction's f₀ is cubic below ε_v h with a large third derivative, which a
    // gradient step must keep small; the Hessian's second differences are exact on cubics and
    // take a larger step against rounding
    double e = 1e-7;
    for (int a = 0; a < 6; ++a) {
      double qp[6] = {}, qm[6] = {};
      qp[a] = e;
      qm[a] = -e;
      const double fd = (energy(qp) - energy(qm)) / (2 * e);
      EXPECT_NEAR(sys.g[a], fd, 1e-5 * (1.0 + std::abs(fd))) << "body " << b << " g[" << a << "]";
    }
    e = 1e-5;
    for (int a = 0; a < 6; ++a)
      for (int k = 0; k <= std::min(a, 2); ++k) {
        double qpp[6] = {}, qpm[6] = {}, qmp[6] = {}, qmm[6] = {};
        qpp[a] += e, qpp[k] += e;
        qpm[a] += e, qpm[k] -= e;
        qmp[a] -= e, qmp[k] += e;
        qmm[a] -= e, qmm[k] -= e;
        const double fd = (energy(qpp) - energy(qpm) - energy(qmp) + energy(qmm)) / (4 * e * e);
        const double A = sys.A[a * (a + 1) / 2 + k];
        EXPECT_NEAR(A, fd, 1e-3 * (1.0 + std::abs(A))) << "body " << b << " H(" << a << ", " << k << ")";
      }
  }
}
