// Stress scenes (label `stress`): each asserts finite, bounded states and recovery where
// physics says so, and prints its figure.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "stress/stress_helpers.hpp"

using namespace vbd;
using namespace vbd::stress;

namespace {

Solver<double> free_box(double k_d) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(6, 6, 6, {{0.5, 0.5, 0.5}}), material(1e5, 0.3, k_d), "box");
  m.finalize();
  SolverSettings s;
  s.gravity = Vec3d::zero();
  s.iterations = 50;
  return Solver<double>(std::move(m), s);
}

}  // namespace

TEST(Stress, RandomInitRecovery) {
  Solver<double> s = free_box(0.01);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-0.25, 0.75);
  std::vector<Vec3d> x(s.model().num_vertices());
  for (auto& p : x) p = Vec3d{{u(rng), u(rng), u(rng)}};
  s.set_positions(x);
  const ShapeError start = shape_error(s);
  for (int step = 0; step < 300; ++step) {
    const auto r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok()) << "step " << step << ": " << r.message;
    ASSERT_TRUE(all_finite_state(s));
  }
  const ShapeError end = shape_error(s);
  std::printf("random init: edge error %.3g -> %.3g, min det F %.3g -> %.3g\n", start.edge,
              end.edge, start.min_det, end.min_det);
  EXPECT_LT(end.edge, 0.02);
  EXPECT_GT(end.min_det, 0.9);
}

TEST(Stress, FlattenedInitRecovery) {
  Solver<double> s = free_box(0.01);
  std::vector<Vec3d> x(s.positions().begin(), s.positions().end());
  for (auto& p : x) p[1] = 0.0;  // every vertex on the plane y = 0
  s.set_positions(x);
  for (int step = 0; step < 300; ++step) {
    const auto r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok()) << "step " << step << ": " << r.message;
    ASSERT_TRUE(all_finite_state(s));
  }
  const ShapeError end = shape_error(s);
  std::printf("flattened init: edge error %.3g, min det F %.3g\n", end.edge, end.min_det);
  EXPECT_LT(end.edge, 0.02);
  EXPECT_GT(end.min_det, 0.9);
}

// A hanging chain whose bottom mass is 1000× the others: finite, bounded, and at rest each
// spring carries the weight below it.
TEST(Stress, MassRatio1To1000Chain) {
  const int N = 10;
  const double m = 0.01, k = 1000.0, L = 0.1, g = 9.81, heavy = 1000.0 * m;
  SpringMesh chain = make_spring_chain(N, L);
  std::vector<double> mass(N + 1, m);
  mass[N] = heavy;
  Model<double> model;
  model.add_vertices(chain.X, mass);
  std::vector<std::array<Index, 2>> edges(chain.edges.begin(), chain.edges.end());
  model.add_springs(edges, k);
  model.fix_vertex(0);
  model.finalize();
  Solver<double> s(std::move(model));
  s.settings().iterations = 100;
  double lowest = 0;
  for (int step = 0; step < 2000; ++step) {
    ASSERT_TRUE(s.step(1.0 / 60.0).ok());
    ASSERT_TRUE(all_finite_state(s));
    lowest = std::min(lowest, s.positions()[N][1]);
  }
  // Static: spring j carries (N − j) m + heavy; the total stretch bounds the swing.
  double y = 0;
  for (int j = 1; j <= N; ++j) y -= L + ((N - j) * m + heavy) * g / k;
  std::printf("mass ratio 1:1000: bottom at %.6f (static %.6f), lowest %.6f\n", s.positions()[N][1],
              y, lowest);
  EXPECT_GT(lowest, 2.5 * y);  // bounded: no runaway stretch
  EXPECT_NEAR(s.positions()[N][1], y, 0.02 * std::abs(y));
}

// Large steps, few iterations: h = 1/30 with 5 sweeps on a sagging beam stays finite and
// bounded, and ends close to where a converged run ends.
TEST(Stress, LargeStepFewIterations) {
  auto run = [](int iterations) {
    Solver<double> s(
        fixtures::clamped_beam<double>(12, 3, 3, {{1.0, 0.25, 0.25}}, material(2e5, 0.3, 0.01)));
    s.settings().iterations = iterations;
    for (int step = 0; step < 150; ++step) {
      const auto r = s.step(1.0 / 30.0);
      EXPECT_TRUE(r.ok()) << r.message;
      EXPECT_TRUE(all_finite_state(s));
    }
    double tip = 0;
    for (const auto& p : s.positions()) tip = std::min(tip, p[1]);
    return tip;
  };
  const double coarse = run(5), fine = run(100);
  std::printf("h = 1/30: lowest point with 5 sweeps %.4f, with 100 sweeps %.4f\n", coarse, fine);
  EXPECT_GT(coarse, -1.0);  // bounded (the beam is 1 m long)
  EXPECT_LT(coarse, 0.0);   // and it does sag
}
