// The adaptive initial guess and its energy guard (SolverSettings::initial_guess_energy_guard):
// a step starts from x^t exactly when the last step ended with more mechanical energy than it
// started with; converged runs keep the adaptive guess bit for bit; a new state set by the
// caller and the work of moving fixed vertices do not trigger it.
#include <gtest/gtest.h>

#include <cstdio>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "fixtures/scenes.hpp"

using namespace vbd;

namespace {

SolidMaterial material(double E, double nu, double k_d) {
  SolidMaterial m;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  m.damping = k_d;
  return m;
}

// Kinetic + gravity (relative to the rest shape) of the free vertices + elastic energy.
template <typename Real>
double energy(const Solver<Real>& s) {
  const auto& m = s.model();
  const auto x = s.positions();
  const auto v = s.velocities();
  const Vec3d g = s.settings().gravity;
  double e = double(m.elastic_energy(x));
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (m.constraints()[i] == VertexConstraint::fixed) continue;
    const double mass = double(m.masses()[i]);
    e += 0.5 * mass * double(squared_norm(v[i])) -
         mass * dot(g, cast<double>(x[i]) - cast<double>(m.rest_positions()[i]));
  }
  return e;
}

template <typename Real>
bool free_vertices_at_step_start(const Solver<Real>& s) {
  const auto& cons = s.model().constraints();
  for (std::size_t i = 0; i < s.positions().size(); ++i) {
    if (cons[i] == VertexConstraint::fixed) continue;
    for (int c = 0; c < 3; ++c)
      if (s.positions()[i][c] != s.step_start_positions()[i][c]) return false;
  }
  return true;
}

// The clamped beam of the stress suite: 1 sweep per step at h = 1/30 leaves every step far
// from its minimizer.
Model<double> beam() {
  return fixtures::clamped_beam<double>(12, 3, 3, {{1.0, 0.25, 0.25}}, material(2e5, 0.3, 0.01));
}

std::uint64_t hash_positions(std::span<const Vec3d> x) {
  std::uint64_t h = 1469598103934665603ull;
  const auto* p = reinterpret_cast<const unsigned char*>(x.data());
  for (std::size_t k = 0; k < x.size() * sizeof(Vec3d); ++k) h = (h ^ p[k]) * 1099511628211ull;
  return h;
}

}  // namespace

// The failure the guard exists for: without it the one-sweep beam gains energy from rest.
// The guard's tests run without the coarse correction (SolverSettings::coarse_correction),
// which resolves the beam's bending and so removes the gain itself (checked below); the guard
// stays for the scenes the correction skips (contacts, tearing) and for users who turn it off.
TEST(InitialGuessGuard, WithoutItOneSweepStepsGainEnergy) {
  for (const bool coarse : {false, true}) {
    Solver<double> s(beam());
    s.settings().iterations = 1;
    s.settings().report_residual = false;
    s.settings().initial_guess_energy_guard = false;
    s.settings().coarse_correction = coarse;
    double e_max = 0;
    for (int k = 0; k < 100; ++k) {
      ASSERT_TRUE(s.step(1.0 / 30.0).ok());
      e_max = std::max(e_max, energy(s));
    }
    std::printf("coarse correction %d: max energy %.3g J\n", int(coarse), e_max);
    if (coarse)
      EXPECT_LE(e_max, 1e-9);  // measured: never above its start (0 J at rest)
    else
      EXPECT_GT(e_max, 1.0);  // measured: 0 J at rest -> above 5 J by step 30
  }
}

// With it: a step starts from x^t exactly when the previous step ended with more energy than
// it started with, and the energy never rises above its start (0 J at rest).
TEST(InitialGuessGuard, StartsFromPreviousPositionExactlyAfterAnEnergyGain) {
  Solver<double> s(beam());
  s.settings().coarse_correction = false;
  s.settings().iterations = 1;
  s.settings().report_residual = false;
  ASSERT_TRUE(s.settings().initial_guess_energy_guard);  // the default
  double e_before = energy(s), e_prev_start = e_before, e_max = e_before;
  int resets = 0, checked = 0;
  for (int k = 0; k < 150; ++k) {
    s.begin_step(1.0 / 30.0);
    const bool reset = s.report().initial_guess_reset;
    resets += reset;
    if (reset) {
      EXPECT_TRUE(free_vertices_at_step_start(s)) << "step " << k;
    }
    if (k > 0) {
      // Decided on the energy change of the last step; skip changes within rounding.
      const double rise = e_before - e_prev_start;
      if (std::abs(rise) > 1e-9 * (1.0 + std::abs(e_before))) {
        EXPECT_EQ(reset, rise > 0) << "step " << k << ": last step's energy change " << rise;
        ++checked;
      }
    } else {
      EXPECT_FALSE(reset);  // no history on the first step
    }
    ASSERT_TRUE(s.sweep());
    s.end_step();
    e_prev_start = e_before;
    e_before = energy(s);
    e_max = std::max(e_max, e_before);
  }
  EXPECT_GT(resets, 0);
  EXPECT_GT(checked, 100);
  EXPECT_LE(e_max, 1e-9);
}

// Converged steps do not gain energy: the guard never fires and the run is bit-identical to
// one without it.
TEST(InitialGuessGuard, ConvergedRunKeepsTheAdaptiveGuess) {
  auto run = [](bool guard, int& resets) {
    Solver<double> s(
        fixtures::clamped_beam<double>(6, 2, 2, {{0.6, 0.2, 0.2}}, material(1e5, 0.3, 0.0)));
    s.settings().initial_guess_energy_guard = guard;
    s.settings().iterations = 400;
    s.settings().residual_tolerance = 1e-6;
    s.settings().report_residual = false;
    resets = 0;
    for (int k = 0; k < 60; ++k) {
      const StepReport r = s.step(1.0 / 60.0);
      EXPECT_TRUE(r.ok());
      resets += r.initial_guess_reset;
    }
    return hash_positions(s.positions());
  };
  int resets_on = 0, resets_off = 0;
  const auto h_on = run(true, resets_on), h_off = run(false, resets_off);
  EXPECT_EQ(resets_on, 0);
  (void)resets_off;  // the guard off never resets
  EXPECT_EQ(h_on, h_off);
}

// set_velocities / set_positions start a new history: a jump of the energy they cause is no
// gain of the last step.
TEST(InitialGuessGuard, NewStateSetByTheCallerIsNoGain) {
  Solver<double> s(beam());
  s.settings().iterations = 30;
  s.settings().report_residual = false;
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  std::vector<Vec3d> v(s.positions().size(), Vec3d{{0.0, 5.0, 0.0}});
  s.set_velocities(v);
  s.begin_step(1.0 / 60.0);
  EXPECT_FALSE(s.report().initial_guess_reset);
  EXPECT_FALSE(free_vertices_at_step_start(s));  // the guess moved along v
  s.end_step();
  std::vector<Vec3d> x(s.positions().begin(), s.positions().end());
  for (auto& p : x) p[1] += 2.0 * p[0];  // bent upward: more elastic and gravity energy
  s.set_positions(x);
  s.begin_step(1.0 / 60.0);
  EXPECT_FALSE(s.report().initial_guess_reset);
  s.end_step();
}

// Lifting the clamp does work on the beam; converged steps with the fixed vertices moving keep
// the adaptive guess (the start energy is measured with the fixed vertices at their targets).
TEST(InitialGuessGuard, WorkOfMovingFixedVerticesIsNoGain) {
  Solver<double> s(
      fixtures::clamped_beam<double>(6, 2, 2, {{0.6, 0.2, 0.2}}, material(1e5, 0.3, 0.0)));
  s.settings().iterations = 400;
  s.settings().residual_tolerance = 1e-6;
  s.settings().report_residual = false;
  std::vector<Index> clamp;
  for (Index i = 0; i < s.model().num_vertices(); ++i)
    if (s.model().constraints()[i] == VertexConstraint::fixed) clamp.push_back(i);
  const double e0 = energy(s);
  for (int k = 0; k < 40; ++k) {
    for (Index i : clamp) {
      Vec3d p = s.model().rest_positions()[i];
      p[1] += 0.01 * (k + 1);  // 0.6 m/s upward
      s.set_kinematic_target(i, p);
    }
    const StepReport r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok());
    EXPECT_FALSE(r.initial_guess_reset) << "step " << k;
  }
  EXPECT_GT(energy(s), e0 + 1.0);  // the lift did raise the beam's energy
}

// The guard's sums are chunked in a fixed order: the same bits with 1 and 2 threads.
TEST(InitialGuessGuard, SameBitsWithOneAndTwoThreads) {
  auto run = [](int threads) {
    set_num_threads(threads);
    Solver<double> s(beam());
    s.settings().coarse_correction = false;
    s.settings().iterations = 1;
    s.settings().report_residual = false;
    int resets = 0;
    for (int k = 0; k < 60; ++k) {
      const StepReport r = s.step(1.0 / 30.0);
      EXPECT_TRUE(r.ok());
      resets += r.initial_guess_reset;
    }
    EXPECT_GT(resets, 0);
    return hash_positions(s.positions());
  };
  const int saved = max_threads();
  set_num_threads(2);
  const bool two = max_threads() >= 2;  // a build without OpenMP runs one thread only
  set_num_threads(saved);
  if (!two) GTEST_SKIP() << "no second thread in this build";
  const auto h1 = run(1), h2 = run(2);
  set_num_threads(saved);
  EXPECT_EQ(h1, h2);
}

// Single precision: the same one-sweep beam stays bounded (its energy at most rounding above
// the start).
TEST(InitialGuessGuard, FloatOneSweepBeamStaysBounded) {
  Solver<float> s(
      fixtures::clamped_beam<float>(12, 3, 3, {{1.0, 0.25, 0.25}}, material(2e5, 0.3, 0.01)));
  s.settings().iterations = 1;
  s.settings().report_residual = false;
  double e_max = 0, e_min = 0;
  for (int k = 0; k < 300; ++k) {
    ASSERT_TRUE(s.step(1.0 / 30.0).ok());
    const double e = energy(s);
    e_max = std::max(e_max, e);
    e_min = std::min(e_min, e);
  }
  EXPECT_LT(e_min, -1.0);                     // it does sag
  EXPECT_LE(e_max, 1e-4 * std::abs(e_min));  // never meaningfully above the start
}
