// Two-level (coarse) correction (docs/method.md §16), otherwise at the default settings: a clamped
// beam's bending against the Newton reference trajectory (exact implicit Euler), the same bits
// with 1 and 2 threads, the coarse space itself, and the settings' validation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "fixtures/scenes.hpp"
#include "vbd/reference/newton.hpp"

using namespace vbd;

namespace {

Model<double> soft_beam(double E = 1e6) {
  SolidMaterial mat;
  mat.youngs_modulus = E;
  mat.poisson_ratio = 0.3;
  mat.density = 1000.0;
  return fixtures::clamped_beam<double>(10, 2, 2, {{1.0, 0.1, 0.1}}, mat);
}

Index tip_vertex(const Model<double>& m) {
  Index tip = 0;
  for (Index i = 0; i < m.num_vertices(); ++i) {
    const auto& X = m.rest_positions()[i];
    if (X[0] > 0.999 && std::abs(X[1]) < 1e-9 && std::abs(X[2]) < 1e-9) tip = i;
  }
  return tip;
}

// Max over one second (60 steps of 1/60 s) of the tip's distance to the Newton trajectory.
double tip_error(bool coarse, double E) {
  const Model<double> m = soft_beam(E);
  Solver<double> s(m), ref(m);
  s.settings().coarse_correction = coarse;
  const Index tip = tip_vertex(m);
  double err = 0;
  for (int k = 0; k < 60; ++k) {
    ref.begin_step(1.0 / 60.0);
    const auto nr = newton_minimize(ref);
    EXPECT_TRUE(nr.converged) << "step " << k;
    ref.set_iterate(nr.x);
    ref.end_step();
    EXPECT_TRUE(s.step(1.0 / 60.0).ok());
    err = std::max(err, norm(s.positions()[tip] - ref.positions()[tip]));
  }
  return err;
}

}  // namespace

// The 1 m beam sags by up to 0.73 m and swings back in the second: plain sweeps fall at a
// fifth of the speed at first and end 0.32 m off, the corrected run stays within 1 mm.
TEST(CoarseCorrection, ClampedBeamFollowsImplicitEulerAt20Sweeps) {
  for (double E : {1e6, 1e7}) {
    const double plain = tip_error(false, E), corrected = tip_error(true, E);
    std::printf("E = %.0e: tip error over 1 s, plain sweeps %.4f m, with the coarse correction "
                "%.4f m\n",
                E, plain, corrected);
    EXPECT_LT(corrected, 1e-3);
    EXPECT_GT(plain, 20 * corrected);  // the correction is what makes it right
  }
}

TEST(CoarseCorrection, SameBitsWithOneAndTwoThreads) {
  const int saved = max_threads();
  set_num_threads(2);
  const bool two = max_threads() >= 2;
  set_num_threads(saved);
  if (!two) GTEST_SKIP() << "no second thread in this build";
  auto run = [](int threads) {
    set_num_threads(threads);
    SolidMaterial mat;
    mat.damping = 0.01;
    Solver<double> s(fixtures::clamped_beam<double>(24, 4, 4, {{1.0, 0.1, 0.1}}, mat));
    s.settings().coarse_correction = true;
    for (int k = 0; k < 10; ++k) EXPECT_TRUE(s.step(1.0 / 60.0).ok());
    return std::vector<Vec3d>(s.positions().begin(), s.positions().end());
  };
  const auto a = run(1), b = run(2);
  set_num_threads(saved);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(a[i][c], b[i][c]) << "vertex " << i;
}

// It lowers the step's residual, damped or not, and leaves fixed vertices where they are.
TEST(CoarseCorrection, LowersTheResidualAndKeepsPins) {
  for (double kd : {0.0, 0.05}) {
    double r[2];
    for (int on = 0; on < 2; ++on) {
      SolidMaterial mat;
      mat.damping = kd;
      const Model<double> m = fixtures::clamped_beam<double>(10, 2, 2, {{1.0, 0.1, 0.1}}, mat);
      Solver<double> s(m);
      s.settings().coarse_correction = on == 1;
      StepReport rep;
      for (int k = 0; k < 5; ++k) rep = s.step(1.0 / 60.0);
      r[on] = rep.final_residual;
      for (Index i = 0; i < m.num_vertices(); ++i) {
        if (m.constraints()[i] == VertexConstraint::fixed) {
          ASSERT_EQ(norm(s.positions()[i] - m.rest_positions()[i]), 0.0);
        }
      }
    }
    std::printf("k_d = %.2f: residual after 5 steps, plain %.3g N, corrected %.3g N\n", kd, r[0],
                r[1]);
    EXPECT_LT(r[1], 0.5 * r[0]);
  }
}

TEST(CoarseSpace, TrilinearWeightsReproduceLinearFields) {
  const Model<double> m = soft_beam();
  std::vector<unsigned char> in(m.num_vertices(), 1);
  for (Index i = 0; i < m.num_vertices(); ++i)
    in[i] = m.constraints()[i] == VertexConstraint::free;
  const CoarseSpace c = make_coarse_space(m, in, 4);
  EXPECT_EQ(c.cells[0], 4);
  EXPECT_EQ(c.cells[1], 1);
  EXPECT_EQ(c.cells[2], 1);
  EXPECT_GT(c.num_nodes, 0);
  // weights sum to 1 and interpolate x exactly (the free vertices span x in [0.1, 1])
  for (Index i = 0; i < m.num_vertices(); ++i) {
    if (!in[i]) {
      EXPECT_EQ(c.cell[i], -1);
      continue;
    }
    int node[8];
    double phi[8], sum = 0, x = 0;
    c.corners(i, node, phi);
    for (int a = 0; a < 8; ++a) {
      sum += phi[a];
      const double node_x = 0.1 + 0.9 * 0.25 * double(a & 1) +
                            0.9 * 0.25 * double(c.cell[i] % c.cells[0]);
      x += phi[a] * node_x;
      if (phi[a] > 0) {
        EXPECT_GE(node[a], 0);
      }
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
    EXPECT_NEAR(x, m.rest_positions()[i][0], 1e-12);
  }
}

TEST(CoarseCorrection, SettingsAreValidated) {
  SolverSettings s;
  s.coarse_cells = 0;
  try {
    validate(s);
    FAIL() << "coarse_cells = 0 accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("coarse_cells"), std::string::npos) << e.what();
  }
  s = SolverSettings{};
  s.coarse_correction_interval = -1;
  EXPECT_THROW(validate(s), InvalidInput);
}

// With the other options: Chebyshev (whose history moves along), the line search, float, a
// run-time pin (the coarse space follows it) and a change of step size.
TEST(CoarseCorrection, CombinesWithTheOtherOptions) {
  SolidMaterial mat;
  mat.damping = 0.01;
  Solver<double> s(fixtures::clamped_beam<double>(10, 2, 2, {{1.0, 0.1, 0.1}}, mat));
  s.settings().coarse_correction = true;
  s.settings().chebyshev = true;
  s.settings().line_search = true;
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok()) << "step " << k;
  const Index tip = tip_vertex(s.model());
  s.fix_vertex(tip);
  const Vec3d pinned = s.positions()[tip];
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(s.step(k < 5 ? 1.0 / 60.0 : 1.0 / 120.0).ok());
  EXPECT_EQ(norm(s.positions()[tip] - pinned), 0.0);

  Solver<float> f(fixtures::clamped_beam<float>(10, 2, 2, {{1.0, 0.1, 0.1}}, mat));
  f.settings().coarse_correction = true;
  StepReport r;
  for (int k = 0; k < 30; ++k) {
    r = f.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok());
  }
  EXPECT_LT(f.positions()[tip_vertex(soft_beam())][1], -0.05f);  // it sags
}
