// More stress scenes (label `stress`): extreme stretch, mass and stiffness ratios, near
// incompressibility, one sweep per large step, and a long soak. Each asserts a finite state
// every step, energy that never rises above its start value (implicit Euler dissipates,
// docs/method.md §1; a small relative slack covers an unconverged iterate) and recovery to rest where
// physics says so, and prints its figure.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "stress/stress_helpers.hpp"

using namespace vbd;
using namespace vbd::stress;

namespace {

constexpr double H = 1.0 / 60.0;

// Relative slack on "energy never rises": VBD stops after a fixed number of sweeps, so a step
// is not an exact minimizer of G and may return a little energy.
constexpr double ENERGY_SLACK = 0.01;

}  // namespace

// The right half of a free bar (1 × 0.2 × 0.2 m) is pulled to 5× its length along the bar
// and released: finite throughout, the energy only decays, and the bar returns to its rest
// shape.
TEST(Stress, ExtremeStretchRelease) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(10, 2, 2, {{1.0, 0.2, 0.2}}), material(1e5, 0.3, 0.01), "bar");
  m.finalize();
  Solver<double> s(std::move(m));
  s.settings().gravity = Vec3d::zero();
  s.settings().iterations = 50;
  s.settings().report_residual = false;
  std::vector<Vec3d> x(s.positions().begin(), s.positions().end());
  for (auto& p : x)
    if (p[0] > 0.5) p[0] = 0.5 + 5.0 * (p[0] - 0.5);
  s.set_positions(x);
  const ShapeError start = shape_error(s);
  const double e0 = mechanical_energy(s);
  double e_max = e0;
  for (int step = 0; step < 300; ++step) {
    const auto r = s.step(H);
    ASSERT_TRUE(r.ok()) << "step " << step << ": " << r.message;
    ASSERT_TRUE(all_finite_state(s)) << "step " << step;
    e_max = std::max(e_max, mechanical_energy(s));
  }
  const ShapeError end = shape_error(s);
  std::printf(
      "5x stretch: edge error %.3g -> %.3g, det F in [%.3g, %.3g], energy %.4g J -> %.3g J "
      "(max %.4g J), speed %.3g m/s\n",
      start.edge, end.edge, end.min_det, end.max_det, e0, mechanical_energy(s), e_max,
      max_speed(s));
  EXPECT_GT(start.edge, 3.9);  // the pulled cells really are 5x long
  EXPECT_LE(e_max, (1 + ENERGY_SLACK) * e0);
  EXPECT_LT(mechanical_energy(s), 1e-3 * e0);
  EXPECT_LT(end.edge, 0.02);
  EXPECT_GT(end.min_det, 0.95);
  EXPECT_LT(end.max_det, 1.05);
}

// A hanging chain of 10 springs whose vertices alternate between 5 g and 10 kg (1:2000):
// finite, bounded, and at rest each spring carries the weight below it.
TEST(Stress, MassRatio1To2000AlternatingChain) {
  const int N = 10;
  const double light = 0.005, heavy = 2000 * light, k = 1e5, L = 0.1, g = 9.81;
  SpringMesh chain = make_spring_chain(N, L);
  std::vector<double> mass(N + 1);
  for (int i = 0; i <= N; ++i) mass[i] = i % 2 ? heavy : light;
  Model<double> model;
  model.add_vertices(chain.X, mass);
  std::vector<std::array<Index, 2>> edges(chain.edges.begin(), chain.edges.end());
  model.add_springs(edges, k);
  model.fix_vertex(0);
  model.finalize();
  Solver<double> s(std::move(model));
  s.settings().iterations = 50;
  s.settings().report_residual = false;
  double e_max = 0;  // starts at rest: zero energy
  for (int step = 0; step < 1000; ++step) {
    ASSERT_TRUE(s.step(H).ok());
    ASSERT_TRUE(all_finite_state(s));
    e_max = std::max(e_max, mechanical_energy(s));
  }
  // Static: spring j (vertex j−1 to j) carries the masses of vertices j..N.
  double worst = 0, y = 0, stretch = 0;
  for (int j = 1; j <= N; ++j) {
    double below = 0;
    for (int i = j; i <= N; ++i) below += mass[i];
    y -= L + below * g / k;
    stretch += below * g / k;
    worst = std::max(worst, std::abs(s.positions()[j][1] - y));
  }
  std::printf(
      "mass ratio 1:2000: bottom at %.6f (static %.6f), worst vertex error %.3g m of a "
      "total stretch %.3g m, max energy %.3g J, speed %.3g m/s\n",
      s.positions()[N][1], y, worst, stretch, e_max, max_speed(s));
  EXPECT_LE(e_max, 0.0 + 1e-9);  // released from rest: potential turns into stretch and heat
  EXPECT_LT(worst, 0.01 * stretch);
  EXPECT_LT(max_speed(s), 1e-3);
}

// A clamped beam whose far half is 10,000× stiffer than its near half (1e4 Pa vs 1e8 Pa).
// Report only: Gauss–Seidel converges slowly across such a contrast (docs/method.md §2), so the test
// prints the residual reduction and asserts only a finite, bounded state.
TEST(Stress, StiffnessRatio1To10000ReportOnly) {
  Model<double> m;
  const TetMesh mesh = make_tet_box(12, 3, 3, {{1.0, 0.25, 0.25}});
  m.add_tet_mesh(mesh, material(1e4, 0.3, 0.0), "beam");
  const Lame stiff = lame_from_young_poisson(1e8, 0.3);
  using E = StableNeoHookeanTet<double>;
  auto& tets = std::get<ElementBlock<E>>(m.blocks()).elements;
  Index n_stiff = 0;
  for (auto& e : tets) {
    double cx = 0;
    for (int k = 0; k < 4; ++k) cx += 0.25 * mesh.X[e.v[k]][0];
    if (cx > 0.5) {
      E::set_material(e, stiff.mu, stiff.lambda);
      ++n_stiff;
    }
  }
  const std::size_t n_tets = tets.size();
  for (Index i = 0; i < m.num_vertices(); ++i)
    if (mesh.X[i][0] <= 1e-12) m.fix_vertex(i);
  m.finalize();
  Solver<double> s(std::move(m));
  s.settings().iterations = 20;
  double log_sum = 0, worst = 0, e_max = 0;
  const int steps = 60;
  for (int step = 0; step < steps; ++step) {
    const auto r = s.step(H);
    ASSERT_TRUE(r.ok()) << "step " << step << ": " << r.message;
    ASSERT_TRUE(all_finite_state(s));
    log_sum += std::log(std::max(r.relative_residual, 1e-300));
    worst = std::max(worst, r.relative_residual);
    e_max = std::max(e_max, mechanical_energy(s));
  }
  double lowest = 0;
  for (const auto& p : s.positions()) lowest = std::min(lowest, p[1]);
  std::printf(
      "stiffness ratio 1:10000 (%d of %zu tets stiff), 20 sweeps/step: relative residual "
      "geometric mean %.3g, worst %.3g; lowest point %.4f m, max energy %.3g J\n",
      int(n_stiff), n_tets, std::exp(log_sum / steps), worst, lowest, e_max);
  RecordProperty("relative_residual_geomean", std::to_string(std::exp(log_sum / steps)));
  EXPECT_GT(lowest, -2.0);  // bounded: the beam is 1 m long
}

// ν = 0.49 (λ/μ = 49): a free box squashed to 70 % of its height and released recovers its
// rest shape and volume.
TEST(Stress, NearIncompressibleSquashRelease) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(4, 4, 4, {{0.4, 0.4, 0.4}}), material(1e5, 0.49, 0.01), "box");
  m.finalize();
  Solver<double> s(std::move(m));
  s.settings().gravity = Vec3d::zero();
  s.settings().iterations = 50;
  s.settings().report_residual = false;
  std::vector<Vec3d> x(s.positions().begin(), s.positions().end());
  for (auto& p : x) p[1] *= 0.7;
  s.set_positions(x);
  const ShapeError start = shape_error(s);
  const double e0 = mechanical_energy(s);
  double e_max = e0;
  for (int step = 0; step < 300; ++step) {
    const auto r = s.step(H);
    ASSERT_TRUE(r.ok()) << "step " << step << ": " << r.message;
    ASSERT_TRUE(all_finite_state(s));
    e_max = std::max(e_max, mechanical_energy(s));
  }
  const ShapeError end = shape_error(s);
  std::printf(
      "nu = 0.49 squash 0.7: det F %.3g -> [%.4g, %.4g], edge error %.3g, energy %.4g J -> "
      "%.3g J (max %.4g J)\n",
      start.min_det, end.min_det, end.max_det, end.edge, e0, mechanical_energy(s), e_max);
  EXPECT_LE(e_max, (1 + ENERGY_SLACK) * e0);
  EXPECT_LT(end.edge, 0.02);
  EXPECT_GT(end.min_det, 0.98);
  EXPECT_LT(end.max_det, 1.02);
}

// ν = 0.49 under load: a clamped beam sagging under gravity keeps its volume (det F ≈ 1 in
// every tet) while it bends.
TEST(Stress, NearIncompressibleSag) {
  Solver<double> s(
      fixtures::clamped_beam<double>(12, 3, 3, {{1.0, 0.25, 0.25}}, material(2e5, 0.49, 0.01)));
  s.settings().iterations = 50;
  s.settings().report_residual = false;
  double e_max = 0;
  for (int step = 0; step < 120; ++step) {
    const auto r = s.step(H);
    ASSERT_TRUE(r.ok()) << "step " << step << ": " << r.message;
    ASSERT_TRUE(all_finite_state(s));
    e_max = std::max(e_max, mechanical_energy(s));
  }
  const ShapeError end = shape_error(s);
  double lowest = 0;
  for (const auto& p : s.positions()) lowest = std::min(lowest, p[1]);
  std::printf("nu = 0.49 sag: lowest point %.4f m, det F in [%.4g, %.4g], max energy %.3g J\n",
              lowest, end.min_det, end.max_det, e_max);
  EXPECT_LE(e_max, 1e-9);
  EXPECT_LT(lowest, -0.01);  // it does bend
  EXPECT_GT(lowest, -1.0);   // bounded
  EXPECT_GT(end.min_det, 0.9);
  EXPECT_LT(end.max_det, 1.1);
}

// h = 1/30 with ONE sweep per step on a clamped beam sagging under gravity, from rest.
// Returns the largest mechanical energy over 600 steps (20 s); every state must be finite.
namespace {

struct OneSweepRun {
  double e_max = 0, lowest = 0, speed = 0;
};

OneSweepRun one_sweep_beam(Initialization init) {
  Solver<double> s(
      fixtures::clamped_beam<double>(12, 3, 3, {{1.0, 0.25, 0.25}}, material(2e5, 0.3, 0.01)));
  s.settings().iterations = 1;
  s.settings().report_residual = false;
  s.settings().initialization = init;
  OneSweepRun out;
  for (int step = 0; step < 600; ++step) {
    const auto r = s.step(1.0 / 30.0);
    EXPECT_TRUE(r.ok()) << "step " << step << ": " << r.message;
    EXPECT_TRUE(all_finite_state(s)) << "step " << step;
    if (!r.ok() || !all_finite_state(s)) break;
    out.e_max = std::max(out.e_max, mechanical_energy(s));
  }
  for (const auto& p : s.positions()) out.lowest = std::min(out.lowest, p[1]);
  out.speed = max_speed(s);
  return out;
}

}  // namespace

// Starting each step at x^t, every descent sweep keeps G(x) <= G(x^t), so the energy can only
// decay (the implicit Euler argument holds for any number of sweeps): finite, never above
// its start (zero, at rest), bounded, and it does sag.
TEST(Stress, LargeStepOneIteration) {
  const OneSweepRun r = one_sweep_beam(Initialization::previous_position);
  std::printf(
      "h = 1/30, 1 sweep, x_init = x^t: lowest point %.4f m after 20 s, speed %.3g m/s, "
      "max energy %.3g J\n",
      r.lowest, r.speed, r.e_max);
  EXPECT_LE(r.e_max, 1e-9);
  EXPECT_LT(r.lowest, 0.0);   // it does sag
  EXPECT_GT(r.lowest, -1.0);  // bounded (the beam is 1 m long)
}

// The same with the other initial guesses (docs/method.md §6): finite every step (asserted in
// one_sweep_beam); the energy is only reported. y starts a step above G(x^t), and one sweep
// does not get back below it; the adaptive guess is bounded by its energy guard (next test).
TEST(Stress, LargeStepOneIterationOtherInitializations) {
  const std::pair<Initialization, const char*> inits[] = {{Initialization::inertia, "x^t + h v^t"},
                                                          {Initialization::inertial_target, "y"},
                                                          {Initialization::adaptive, "adaptive"}};
  for (const auto& [init, name] : inits) {
    const OneSweepRun r = one_sweep_beam(init);
    std::printf(
        "h = 1/30, 1 sweep, x_init = %s: lowest point %.4f m after 20 s, speed %.3g m/s, "
        "max energy %.3g J\n",
        name, r.lowest, r.speed, r.e_max);
  }
}

// The default initial guess (adaptive, with its energy guard): without the guard one sweep
// per step at h = 1/30 pumps energy into the sagging beam (measured: 0 J at rest -> 8e3 J);
// with it the energy never rises above its start and the beam stays bounded.
TEST(Stress, LargeStepOneIterationDefaultInitEnergyBounded) {
  const OneSweepRun r = one_sweep_beam(SolverSettings{}.initialization);
  EXPECT_LE(r.e_max, 1e-9);
  EXPECT_GT(r.lowest, -1.0);
}

// 10,000 steps (167 s) of a small box thrown sideways onto a frictional ground plane: every
// state finite, the energy only decays, and it ends at rest on the plane in its rest shape.
TEST(Stress, Soak10000Steps) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{0.0, 0.05, 0.0}}),
                 material(1e5, 0.3, 0.01), "box");
  m.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e6, 0.5);
  m.finalize();
  Solver<double> s(std::move(m));
  s.settings().iterations = 5;
  s.settings().report_residual = false;
  std::vector<Vec3d> v(s.positions().size(), Vec3d{{1.0, 0.0, 0.0}});
  s.set_velocities(v);
  const double e0 = mechanical_energy(s);
  double e_max = e0, lowest = 0;
  for (int step = 0; step < 10000; ++step) {
    const auto r = s.step(H);
    ASSERT_TRUE(r.ok()) << "step " << step << ": " << r.message;
    ASSERT_TRUE(all_finite_state(s)) << "step " << step;
    e_max = std::max(e_max, mechanical_energy(s));
    for (const auto& p : s.positions()) lowest = std::min(lowest, p[1]);
  }
  const ShapeError end = shape_error(s);
  double x_min = 1e300;
  for (const auto& p : s.positions()) x_min = std::min(x_min, p[0]);
  std::printf(
      "10000-step soak: slid %.4f m, lowest point %.3g m, speed %.3g m/s, edge error "
      "%.3g, energy %.4g J -> %.4g J (max %.4g J)\n",
      x_min, lowest, max_speed(s), end.edge, e0, mechanical_energy(s), e_max);
  EXPECT_LE(e_max, (1 + ENERGY_SLACK) * e0);
  EXPECT_GT(x_min, 0.0);     // friction stopped it after sliding forward
  EXPECT_LT(x_min, 1.0);     // ½ v²/(μ g) ≈ 0.1 m, with margin
  EXPECT_GT(lowest, -1e-3);  // penetration bounded by m g / k_c
  EXPECT_LT(max_speed(s), 1e-3);
  EXPECT_LT(end.edge, 0.05);  // the weight compresses it by ~ρ g h / E = 2 %
}
