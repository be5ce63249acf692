// Rigid (low-frequency) motion at the settings a user gets by default (20 sweeps, adaptive
// guess, rigid-mode correction): free fall, sliding with and without friction, a spinning and
// drifting body, each against theory or the Newton reference (exact implicit Euler). Also the
// step reports of steps that solved nothing, settings validation and movable solvers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "fixtures/scenes.hpp"
#include "vbd/reference/newton.hpp"

using namespace vbd;

namespace {

constexpr double kG = 9.81;

SolidMaterial solid(double E, double damping = 0.0, double nu = 0.3) {
  SolidMaterial m;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  m.density = 1000.0;
  m.damping = damping;
  return m;
}

template <typename Real>
Vec3d centre_of_mass(const Solver<Real>& s) {
  const auto& m = s.model().masses();
  Vec3d c = Vec3d::zero();
  double M = 0;
  for (Index i = 0; i < s.model().num_vertices(); ++i) {
    c += double(m[i]) * cast<double>(s.positions()[i]);
    M += double(m[i]);
  }
  return (1.0 / M) * c;
}

template <typename Real>
Vec3d momentum(const Solver<Real>& s) {
  const auto& m = s.model().masses();
  Vec3d p = Vec3d::zero();
  for (Index i = 0; i < s.model().num_vertices(); ++i)
    p += double(m[i]) * cast<double>(s.velocities()[i]);
  return p;
}

template <typename Real>
Vec3d mean_velocity(const Solver<Real>& s) {
  double M = 0;
  for (auto mi : s.model().masses()) M += double(mi);
  return (1.0 / M) * momentum(s);
}

// 4×4×4-cell tet cube of 0.2 m (125 vertices, 320 tets) at height 1 m.
template <typename Real>
Model<Real> cube(const SolidMaterial& mat) {
  Model<Real> m;
  m.add_tet_mesh(make_tet_box(4, 4, 4, {{0.2, 0.2, 0.2}}, {{-0.1, 1.0, -0.1}}), mat);
  m.finalize();
  return m;
}

// Free fall of a stiff cube for 1 s at h = 1/60: implicit Euler moves a free body's centre
// of mass exactly by h v^t + h² g per step, i.e. by h² g N(N+1)/2 after N steps from rest.
template <typename Real>
void free_fall(double E, double damping) {
  Solver<Real> s(cube<Real>(solid(E, damping)));
  const double h = 1.0 / 60.0;
  const int N = 60;
  const Vec3d c0 = centre_of_mass(s);
  for (int k = 0; k < N; ++k) {
    const auto r = s.step(h);
    ASSERT_TRUE(r.ok()) << r.message;
  }
  const double fall = c0[1] - centre_of_mass(s)[1];
  const double exact = h * h * kG * N * (N + 1) / 2.0;
  std::printf("free fall E = %.0e k_d = %.2g (%s): %.6f m, implicit Euler %.6f m (%.3g %%)\n", E,
              damping, sizeof(Real) == 4 ? "float" : "double", fall, exact,
              100.0 * (fall - exact) / exact);
  EXPECT_NEAR(fall, exact, 0.01 * exact);
  // no sideways drift
  EXPECT_LT(std::abs(centre_of_mass(s)[0] - c0[0]), 1e-3 * exact);
}

}  // namespace

TEST(DefaultSettings, StiffCubeFallsAsImplicitEuler) {
  for (double E : {1e6, 1e9, 1e12}) free_fall<double>(E, 0.0);
}
TEST(DefaultSettings, DampedStiffCubeFallsAsImplicitEuler) { free_fall<double>(1e9, 0.1); }
TEST(DefaultSettings, FloatStiffCubeFallsAsImplicitEuler) {
  free_fall<float>(1e9, 0.0);
  free_fall<float>(1e9, 0.1);
}

namespace {

// A 0.1 m block (E = 1e6) on the ground plane y = 0 under gravity tilted by θ, so the incline
// runs down along +x; returns its mean velocity along x at 0.5 s and at 1 s.
std::pair<double, double> slide(double theta, double mu_c, double eps_v, double E = 1e6) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.1, 0.1, 0.1}}, {{-0.05, 0.0, -0.05}}), solid(E));
  m.add_plane({{0, 0, 0}}, {{0, 1, 0}}, 1e6, mu_c, eps_v);
  m.finalize();
  Solver<double> s(std::move(m));
  s.settings().gravity = {{kG * std::sin(theta), -kG * std::cos(theta), 0.0}};
  const double h = 1.0 / 60.0;
  double v1 = 0, v2 = 0;
  for (int k = 1; k <= 60; ++k) {
    const auto r = s.step(h);
    EXPECT_TRUE(r.ok()) << r.message;
    if (k == 30) v1 = mean_velocity(s)[0];
    if (k == 60) v2 = mean_velocity(s)[0];
  }
  return {v1, v2};
}

}  // namespace

// Frictionless: a = g sin θ (the plane's penalty holds the block up, nothing acts along it).
TEST(DefaultSettings, BlockSlidesDownAFrictionlessIncline) {
  const double theta = 0.3;
  const auto [v1, v2] = slide(theta, 0.0, 1e-2);
  const double a = (v2 - v1) / 0.5, expected = kG * std::sin(theta);
  std::printf("frictionless incline: a = %.5f m/s^2, g sin(theta) = %.5f (%.3g %%)\n", a, expected,
              100 * (a - expected) / expected);
  EXPECT_NEAR(a, expected, 0.01 * expected);
}

// μ_c < tan θ: Coulomb sliding, a = g (sin θ − μ_c cos θ).
TEST(DefaultSettings, BlockSlidesWithFrictionBelowTheFrictionAngle) {
  const double theta = 0.3;
  for (double mu : {0.1, 0.25}) {
    const auto [v1, v2] = slide(theta, mu, 1e-2);
    const double a = (v2 - v1) / 0.5;
    const double expected = kG * (std::sin(theta) - mu * std::cos(theta));
    std::printf("incline mu_c = %.2f: a = %.5f m/s^2, g (sin - mu cos) = %.5f (%.3g %%)\n", mu, a,
                expected, 100 * (a - expected) / expected);
    EXPECT_NEAR(a, expected, 0.01 * expected);
  }
}

// μ_c > tan θ: the block sticks. Smoothed friction lets a sticking contact creep at about
// 0.3 ε_v (f1(s/ε) = tan θ / μ_c); at the default ε_v = 1e-3 m/s that is under 1 mm in 2 s.
TEST(DefaultSettings, BlockSticksAboveTheFrictionAngle) {
  const double theta = 0.3, mu = 0.6;
  ASSERT_GT(mu, std::tan(theta));
  for (double E : {1e6, 1e9}) {
    Model<double> m;
    m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.1, 0.1, 0.1}}, {{-0.05, 0.0, -0.05}}), solid(E));
    m.add_plane({{0, 0, 0}}, {{0, 1, 0}}, 1e6, mu);  // default ε_v
    m.finalize();
    Solver<double> s(std::move(m));
    // settle on level ground for 0.5 s, then tilt: friction's normal force is lagged from
    // the step's start, so a block placed just touching slides freely in its first step
    for (int k = 0; k < 30; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
    s.settings().gravity = {{kG * std::sin(theta), -kG * std::cos(theta), 0.0}};
    const double x0 = centre_of_mass(s)[0];
    for (int k = 0; k < 120; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
    const double moved = centre_of_mass(s)[0] - x0;
    std::printf("incline E = %.0e mu_c = %.2f: moved %.3g mm in 2 s\n", E, mu, 1e3 * moved);
    EXPECT_LT(std::abs(moved), 1e-3);
  }
}

// A stiff block (E = 1e9) slides as fast as a soft one: its rigid mode is the slowest of all
// for the sweeps alone.
TEST(DefaultSettings, StiffBlockSlidesAsFastAsASoftOne) {
  const double theta = 0.3, mu = 0.1;
  const auto [v1, v2] = slide(theta, mu, 1e-2, 1e9);
  const double a = (v2 - v1) / 0.5;
  const double expected = kG * (std::sin(theta) - mu * std::cos(theta));
  std::printf("stiff block, incline mu_c = %.2f: a = %.5f m/s^2, expected %.5f (%.3g %%)\n", mu,
              a, expected, 100 * (a - expected) / expected);
  EXPECT_NEAR(a, expected, 0.01 * expected);
}

// A spinning, drifting box without gravity: implicit Euler keeps the linear momentum exactly
// (the elastic forces sum to zero), and the motion follows the Newton reference (exact
// implicit Euler of the same steps) within 1 % of the distance travelled.
TEST(DefaultSettings, SpinningDriftingBoxFollowsImplicitEuler) {
  auto make = [] {
    Model<double> m;
    m.add_tet_mesh(make_tet_box(4, 2, 2, {{0.4, 0.2, 0.2}}, {{-0.2, -0.1, -0.1}}), solid(1e7));
    m.finalize();
    return m;
  };
  Solver<double> vbd(make());
  Solver<double> ref(make());
  for (auto* s : {&vbd, &ref}) {
    s->settings().gravity = Vec3d::zero();
    std::vector<Vec3d> v(s->model().num_vertices());
    const Vec3d v0{{1.0, 0.5, 0.0}}, w{{0.0, 2.0, 3.0}};
    for (Index i = 0; i < s->model().num_vertices(); ++i)
      v[i] = v0 + cross(w, s->positions()[i]);
    s->set_velocities(v);
  }
  const Vec3d p0 = momentum(vbd);
  const double h = 1.0 / 60.0;
  NewtonSettings ns;
  ns.tolerance = 1e-12;
  ns.max_iterations = 100;
  std::vector<Vec3d> x0(vbd.positions().begin(), vbd.positions().end());
  for (int k = 0; k < 60; ++k) {
    ASSERT_TRUE(vbd.step(h).ok());
    ref.begin_step(h);
    const auto r = newton_minimize(ref, ns);
    ASSERT_TRUE(r.converged);
    ref.set_iterate(r.x);
    ASSERT_TRUE(ref.end_step().ok());
  }
  const Vec3d p1 = momentum(vbd);
  const double dp = norm(p1 - p0) / norm(p0);
  double travel = 0, err = 0;
  for (Index i = 0; i < vbd.model().num_vertices(); ++i) {
    travel = std::max(travel, norm(ref.positions()[i] - x0[i]));
    err = std::max(err, norm(vbd.positions()[i] - ref.positions()[i]));
  }
  std::printf("spinning box, 1 s: |dp|/|p| = %.3g, max distance to Newton %.3g m of %.3g m (%.3g %%)\n",
              dp, err, travel, 100 * err / travel);
  EXPECT_LT(dp, 1e-9);
  EXPECT_LT(err, 0.01 * travel);
}

// A pinned body has no free rigid mode: nothing is corrected, and a pinned cube's fixed
// vertices stay exactly where they are.
TEST(RigidCorrection, LeavesPinnedBodiesAlone) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}), solid(1e6));
  m.fix_vertex(0);
  m.finalize();
  const Vec3d X0 = m.rest_positions()[0];
  Solver<double> s(std::move(m));
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  EXPECT_EQ(s.positions()[0][0], X0[0]);
  EXPECT_EQ(s.positions()[0][1], X0[1]);
  EXPECT_EQ(s.positions()[0][2], X0[2]);
}

// The correction is a descent step: with it, G at the end of a step is never above G
// without it (same guess, same sweeps).
TEST(RigidCorrection, LowersTheObjective) {
  for (int sweeps : {1, 5, 20}) {
    double G[2];
    for (int on = 0; on < 2; ++on) {
      Solver<double> s(cube<double>(solid(1e8)));
      s.settings().iterations = sweeps;
      s.settings().rigid_correction = on == 1;
      s.settings().coarse_correction = false;  // the rigid correction alone
      s.settings().initialization = Initialization::previous_position;
      s.begin_step(1.0 / 60.0);
      for (int k = 0; k < sweeps; ++k) ASSERT_TRUE(s.sweep());
      ASSERT_TRUE(s.end_step().ok());  // applies the last correction
      G[on] = double(s.objective());   // G of the step just ended
    }
    std::printf("%d sweeps: G without %.6g, with %.6g\n", sweeps, G[0], G[1]);
    EXPECT_LE(G[1], G[0]);
  }
}

// Bit-identical with 1 and 2 threads, several bodies.
TEST(RigidCorrection, SameBitsWithOneAndTwoThreads) {
  auto run = [](int threads) {
    set_num_threads(threads);
    Model<double> m;
    for (int b = 0; b < 3; ++b)
      m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.1, 0.1, 0.1}}, {{0.3 * b, 0.2, 0.0}}), solid(1e7));
    m.add_plane({{0, 0, 0}}, {{0.1, 1, 0}}, 1e6, 0.2);
    m.finalize();
    Solver<double> s(std::move(m));
    for (int k = 0; k < 30; ++k) EXPECT_TRUE(s.step(1.0 / 60.0).ok());
    return std::vector<Vec3d>(s.positions().begin(), s.positions().end());
  };
  const int t0 = max_threads();
  const auto a = run(1), b = run(2);
  set_num_threads(t0);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(a[i][c], b[i][c]) << i;
}

// ---- steps that solved nothing are reported ----------------------------------------------

TEST(StepReport, OverflowingStiffnessIsNoProgressNotOk) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}), solid(1e200));
  m.fix_vertex(0);
  m.finalize();
  Solver<double> s(std::move(m));
  const std::vector<Vec3d> x0(s.positions().begin(), s.positions().end());
  const auto r = s.step(1.0 / 60.0);
  std::printf("E = 1e200: status %s, %s\n", to_string(r.status), r.message.c_str());
  EXPECT_FALSE(r.ok());
  // the state is the step's start, not a half-solved one
  for (std::size_t i = 0; i < x0.size(); ++i) EXPECT_EQ(s.positions()[i][1], x0[i][1]);
}

TEST(StepReport, StiffPinnedBeamAtFewSweepsIsFlaggedStalled) {
  Model<double> m = fixtures::clamped_beam<double>(8, 2, 2, {{0.8, 0.1, 0.1}}, solid(1e12));
  Solver<double> s(std::move(m));
  s.settings().iterations = 2;
  s.settings().stall_ratio = 0.5;
  const auto r = s.step(1.0 / 60.0);
  std::printf("stiff beam, 2 sweeps: relative residual %.3g, stalled %d\n", r.relative_residual,
              int(r.stalled));
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.stalled);
  // a soft beam converges far enough at the defaults
  Solver<double> soft(fixtures::clamped_beam<double>(8, 2, 2, {{0.8, 0.1, 0.1}}, solid(1e5)));
  soft.settings().stall_ratio = 0.5;
  const auto r2 = soft.step(1.0 / 60.0);
  std::printf("soft beam, defaults: relative residual %.3g, stalled %d\n", r2.relative_residual,
              int(r2.stalled));
  EXPECT_FALSE(r2.stalled);
}

// A nearly incompressible body: the sweeps resolve its bending about λ/μ / 10 times slower
// than a compressible body's, and the residual does not show it (docs/method.md §15). A
// 1 x 0.1 x 0.1 m beam clamped at x = 0, damped, settles for 10 s at the defaults and is
// compared with its converged static sag (Newton, steps of 10 s from rest).
namespace {

Model<double> incompressible_beam(double nu, double damping = 0.01) {
  SolidMaterial mat = solid(1e7, damping, nu);
  return fixtures::clamped_beam<double>(10, 2, 2, {{1.0, 0.1, 0.1}}, mat);
}

double lowest_y(std::span<const Vec3d> x) {
  double y = 0;
  for (const auto& p : x) y = std::min(y, p[1]);
  return y;
}

double static_sag(double nu) {
  Solver<double> ref(incompressible_beam(nu, 0.0));  // the same equilibrium, no damping
  NewtonSettings ns;
  ns.max_iterations = 500;
  ns.tolerance = 1e-9;
  for (int k = 0; k < 3; ++k) {
    ref.begin_step(10.0);
    const auto nr = newton_minimize(ref, ns);
    ref.set_iterate(nr.x);
    ref.end_step();
    ref.set_velocities(std::vector<Vec3d>(ref.model().num_vertices(), Vec3d::zero()));
  }
  return -lowest_y(ref.positions());
}

struct Settled {
  double sag = 0;
  int flagged = 0, steps = 0;
};

Settled settle(double nu, int sweeps, bool coarse) {
  Solver<double> s(incompressible_beam(nu));
  s.settings().iterations = sweeps;
  s.settings().coarse_correction = coarse;
  Settled out;
  for (int k = 0; k < 600; ++k) {
    const auto r = s.step(1.0 / 60.0);
    EXPECT_TRUE(r.ok());
    out.flagged += r.near_incompressible;
    ++out.steps;
  }
  out.sag = -lowest_y(s.positions());
  return out;
}

}  // namespace

TEST(StepReport, NearIncompressibleBeyondTheSweepsIsFlagged) {
  struct Case {
    double nu;
    int sweeps;
    bool coarse;
    bool flagged;
  };
  // the sweeps alone: bound λ/μ <= 10 x sweeps; with the coarse correction: 250 x sweeps
  for (const Case c : {Case{0.495, 20, false, false}, Case{0.499, 20, false, true},
                       Case{0.499, 100, false, false}, Case{0.4999, 20, true, false}}) {
    const double converged = static_sag(c.nu);
    const Settled r = settle(c.nu, c.sweeps, c.coarse);
    std::printf("nu %g, %d sweeps, coarse correction %d: sag %.5f of %.5f, flagged %d/%d\n",
                c.nu, c.sweeps, int(c.coarse), r.sag, converged, r.flagged, r.steps);
    if (c.flagged) {
      EXPECT_LT(r.sag, 0.6 * converged);  // stiffer than the material ...
      EXPECT_EQ(r.flagged, r.steps);      // ... and said so on every step
    } else {
      EXPECT_NEAR(r.sag, converged, 0.03 * converged);
      EXPECT_EQ(r.flagged, 0);
    }
  }
  // the hostile case at the defaults: ν = 0.4999999 hardly sags while its residual looks
  // converged, and it is flagged
  Solver<double> s(incompressible_beam(0.4999999));
  StepReport r;
  for (int k = 0; k < 30; ++k) r = s.step(1.0 / 60.0);
  ASSERT_TRUE(r.ok());
  EXPECT_LT(-lowest_y(s.positions()), 0.05 * static_sag(0.4999999));
  EXPECT_LT(r.relative_residual, 0.1);
  EXPECT_FALSE(r.stalled);
  EXPECT_TRUE(r.near_incompressible);
  EXPECT_NEAR(s.max_lame_ratio(), 2 * 0.4999999 / (1 - 2 * 0.4999999), 1.0);  // 5e6
  // a compressible model is not flagged
  Solver<double> soft(incompressible_beam(0.3));
  EXPECT_FALSE(soft.step(1.0 / 60.0).near_incompressible);
}

// A body at rest has only rounding in its residual, and the ratio of two rounding errors is
// noise (above stall_ratio or below it by chance): the rounding floor keeps it from being
// called stalled, at every instruction set, in double and float. The floor sits far below the
// body's weight, so a body that does not fall under gravity is still flagged.
TEST(StepReport, RestingBodyIsNotStalled) {
  std::vector<SimdLevel> levels{SimdLevel::generic};
  if (supported_simd_level() != SimdLevel::generic) levels.push_back(supported_simd_level());
  for (const SimdLevel level : levels) {
    ScopedSimdLevel scope(level);
    Solver<double> s(cube<double>(solid(1e6)));
    s.settings().gravity = Vec3d::zero();
    Solver<float> sf(cube<float>(solid(1e6)));
    sf.settings().gravity = Vec3d::zero();
    for (int k = 0; k < 5; ++k) {
      const auto r = s.step(1.0 / 60.0);
      ASSERT_TRUE(r.ok());
      EXPECT_FALSE(r.stalled) << to_string(level) << " step " << k;
      EXPECT_LE(r.initial_residual, s.residual_rounding_floor());
      const auto rf = sf.step(1.0 / 60.0);
      ASSERT_TRUE(rf.ok());
      EXPECT_FALSE(rf.stalled) << to_string(level) << " float, step " << k;
    }
    // 8 kg under gravity: 78 N against a floor of about 5e-10 N (docs/method.md §15).
    EXPECT_LT(s.residual_rounding_floor(), 1e-6 * 8.0 * 9.81);
  }
}

TEST(SolverSettingsValidation, OutOfRangeSettingIsNamed) {
  auto expect_named = [](auto change, const char* key) {
    Solver<double> s(cube<double>(solid(1e6)));
    change(s.settings());
    try {
      s.step(1.0 / 60.0);
      ADD_FAILURE() << key << " accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expect_named([](SolverSettings& s) { s.chebyshev_rho = 1.5; }, "chebyshev_rho");
  expect_named([](SolverSettings& s) { s.singular_epsilon = std::nan(""); }, "singular_epsilon");
  expect_named([](SolverSettings& s) { s.iterations = -1; }, "iterations");
  expect_named([](SolverSettings& s) { s.gravity[1] = INFINITY; }, "gravity");
  expect_named([](SolverSettings& s) { s.residual_tolerance = std::nan(""); },
               "residual_tolerance");
  expect_named([](SolverSettings& s) { s.rigid_correction_iterations = -3; },
               "rigid_correction_iterations");
}

TEST(SolverObject, SolversLiveInAVector) {
  std::vector<Solver<double>> solvers;
  for (int k = 0; k < 3; ++k) solvers.emplace_back(cube<double>(solid(1e6)));
  solvers.reserve(16);  // moves them
  for (auto& s : solvers) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  for (std::size_t k = 1; k < solvers.size(); ++k)
    EXPECT_EQ(solvers[k].positions()[7][1], solvers[0].positions()[7][1]);
}

// A near-incompressible cube (ν = 0.4995, 2,197 vertices) dropped 0.3 m on a friction
// plane at the defaults: it falls as implicit Euler until it touches, lands, comes to rest on
// the ground and never inverts a tet (with the energy guard on, the default, and off).
TEST(DefaultSettings, NearIncompressibleCubeLandsUninverted) {
  for (bool guard : {true, false}) {
    Model<double> m;
    m.add_tet_mesh(make_tet_box(12, 12, 12, {{0.3, 0.3, 0.3}}, {{-0.15, 0.3, -0.15}}),
                   solid(1e6, 0.0, 0.4995));
    m.add_plane({{0, 0, 0}}, {{0, 1, 0}}, 1e6, 0.3);
    m.finalize();
    Solver<double> s(std::move(m));
    s.settings().initial_guess_energy_guard = guard;
    const auto& tets = s.model().block<StableNeoHookeanTet<double>>();
    const double h = 1.0 / 60.0, c0 = centre_of_mass(s)[1];
    double min_J = 1e300;
    for (int k = 1; k <= 90; ++k) {
      const auto r = s.step(h);
      ASSERT_TRUE(r.ok()) << r.message;
      for (const auto& e : tets.elements) {
        Mat3d Ds;
        for (int c = 0; c < 3; ++c) Ds.set_col(c, s.positions()[e.v[c + 1]] - s.positions()[e.v[0]]);
        min_J = std::min(min_J, determinant(Ds) * determinant(e.Dm_inv));
      }
      if (k == 14) {  // still in the air (0.286 m of 0.3 m fallen)
        const double exact = h * h * kG * 14 * 15 / 2.0;
        EXPECT_NEAR(c0 - centre_of_mass(s)[1], exact, 0.01 * exact);
      }
    }
    double lowest = 1e300, vmax = 0;
    for (Index i = 0; i < s.model().num_vertices(); ++i) {
      lowest = std::min(lowest, s.positions()[i][1]);
      vmax = std::max(vmax, norm(s.velocities()[i]));
    }
    std::printf("nu = 0.4995 drop (guard %d): lowest %.3g m, centre %.4f m, max speed %.3g m/s, "
                "min det F %.4f\n", int(guard), lowest, centre_of_mass(s)[1], vmax, min_J);
    EXPECT_GT(min_J, 0.5);
    EXPECT_NEAR(lowest, 0.0, 1e-3);  // on the ground (penalty: sunk by at most M g / k_c)
    EXPECT_NEAR(centre_of_mass(s)[1], 0.15, 2e-3);
    EXPECT_LT(vmax, 0.05);
  }
}
