// Jacobi VBD and gradient descent (reference/ablations.hpp): they minimize the solver's G
// (converge to Newton's x*), gradient descent never raises G, both are deterministic.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "fixtures/scenes.hpp"
#include "vbd/reference/ablations.hpp"
#include "vbd/reference/error.hpp"
#include "vbd/reference/newton.hpp"

using namespace vbd;

namespace {

// A pinned chain swinging sideways: stiffness 500 N/m on 0.1 kg vertices at h = 1/60
// (m/h² = 360 N/m): a mildly conditioned G, which plain gradient descent can solve.
Model<double> chain(double k = 500.0, double k_d = 0.0) {
  Model<double> m;
  m.add_spring_mesh(make_spring_chain(8, 0.1), 0.1, k, k_d);
  m.fix_vertex(0);
  m.finalize();
  return m;
}

std::vector<Vec3d> copy(std::span<const Vec3d> x) { return {x.begin(), x.end()}; }

// A solver on `model` with a sideways velocity, its step begun.
std::unique_ptr<Solver<double>> begun(Model<double> model, double h = 1.0 / 60.0) {
  auto s = std::make_unique<Solver<double>>(std::move(model));
  std::vector<Vec3d> v(s->model().num_vertices(), Vec3d{{2.0, 0.0, 0.5}});
  s->set_velocities(v);
  s->begin_step(h);
  return s;
}

SolidMaterial soft() {
  SolidMaterial m;
  m.youngs_modulus = 1e5;
  m.poisson_ratio = 0.3;
  return m;
}

}  // namespace

TEST(JacobiVbd, ConvergesToNewtonMinimizerOnAChain) {
  auto sp = begun(chain());
  Solver<double>& s = *sp;
  const auto x_init = copy(s.positions());
  const auto ref = newton_minimize(s);
  ASSERT_TRUE(ref.converged);
  JacobiVbd<double> j;
  EXPECT_DOUBLE_EQ(j.settings().omega, 2.0 / 3.0);
  double err = 1.0;
  int it = 0;
  while (it < 2000 && err > 1e-8) {
    ASSERT_TRUE(j.iterate(s));
    ++it;
    err = relative_position_error(s.positions(), std::span<const Vec3d>(ref.x), x_init);
  }
  EXPECT_LE(err, 1e-8) << "after " << it << " Jacobi iterations";
  EXPECT_EQ(j.iterations(), it);
  EXPECT_EQ(j.skipped(), 0);
}

TEST(JacobiVbd, ConvergesToNewtonMinimizerOnATetBeam) {
  Solver<double> s(fixtures::clamped_beam<double>(4, 2, 2, {{0.4, 0.1, 0.1}}, soft()));
  s.begin_step(1.0 / 60.0);
  const auto x_init = copy(s.positions());
  const auto ref = newton_minimize(s);
  ASSERT_TRUE(ref.converged);
  const int done = run_jacobi_vbd(s, 3000);
  EXPECT_EQ(done, 3000);
  const StepError e = measure_step_error(s, copy(s.positions()), ref.x, x_init);
  EXPECT_LT(e.position, 1e-6);
  EXPECT_LT(e.residual, 1e-6);
}

// The ablation's point: the colored Gauss–Seidel sweep converges in fewer iterations than
// Jacobi on the same G.
TEST(JacobiVbd, NeedsMoreIterationsThanColoredSweeps) {
  auto iterations_to = [](bool jacobi) {
    auto sp = begun(chain(2000.0));
    Solver<double>& s = *sp;
    const auto x_init = copy(s.positions());
    const auto ref = newton_minimize(s);
    JacobiVbd<double> j;
    for (int it = 1; it <= 5000; ++it) {
      if (jacobi) EXPECT_TRUE(j.iterate(s));
      else EXPECT_TRUE(s.sweep());
      if (relative_position_error(s.positions(), std::span<const Vec3d>(ref.x), x_init) < 1e-6)
        return it;
    }
    return 5001;
  };
  const int gs = iterations_to(false), jac = iterations_to(true);
  EXPECT_LT(gs, jac);
  EXPECT_LE(jac, 5000);
}

TEST(JacobiVbd, SameBitsForAnyThreadCount) {
  auto run = [](int threads) {
    set_num_threads(threads);
    Solver<double> s(fixtures::clamped_beam<double>(6, 2, 2, {{0.6, 0.1, 0.1}}, soft()));
    s.begin_step(1.0 / 60.0);
    run_jacobi_vbd(s, 20);
    return copy(s.positions());
  };
  const int t0 = max_threads();
  const auto a = run(1), b = run(std::max(2, t0));
  set_num_threads(t0);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(a[i][c], b[i][c]) << "vertex " << i;
}

TEST(JacobiVbd, BadSettings) {
  EXPECT_THROW(JacobiVbd<double>(JacobiSettings{0.0}), InvalidInput);
  EXPECT_THROW(JacobiVbd<double>(JacobiSettings{1.5}), InvalidInput);
}

TEST(GradientDescent, NeverRaisesGAndConvergesToNewtonMinimizer) {
  auto sp = begun(chain());
  Solver<double>& s = *sp;
  const auto x_init = copy(s.positions());
  const auto ref = newton_minimize(s);
  ASSERT_TRUE(ref.converged);
  GradientDescent<double> gd;
  double G = double(s.objective());
  double err = 1.0;
  int it = 0;
  while (it < 3000 && err > 1e-6) {
    ASSERT_TRUE(gd.iterate(s)) << "stalled at iteration " << it;
    ++it;
    const double Gn = double(s.objective());
    ASSERT_LE(Gn, G) << "G rose at iteration " << it;
    EXPECT_EQ(Gn, gd.objective());
    G = Gn;
    err = relative_position_error(s.positions(), std::span<const Vec3d>(ref.x), x_init);
  }
  EXPECT_LE(err, 1e-6) << "after " << it << " gradient steps";
  EXPECT_GT(gd.step_length(), 0.0);
  EXPECT_EQ(gd.iterations(), it);
}

TEST(GradientDescent, RespectsLineConstraints) {
  Model<double> m;
  m.add_spring_mesh(make_spring_chain(3, 0.1), 0.1, 300.0);
  m.fix_vertex(0);
  m.constrain_to_line(3, {{0.0, 1.0, 0.0}});
  m.finalize();
  Solver<double> s(std::move(m));
  s.set_velocities(std::vector<Vec3d>(4, Vec3d{{1.0, 0.0, 0.0}}));
  s.begin_step(1.0 / 60.0);
  const double x3 = s.positions()[3][0];
  EXPECT_EQ(run_gradient_descent(s, 50), 50);
  EXPECT_EQ(s.positions()[3][0], x3);  // the line vertex moved along y only
}

TEST(GradientDescent, RejectsDampingAndFriction) {
  auto sp = begun(chain(500.0, 0.01));
  Solver<double>& s = *sp;
  GradientDescent<double> gd;
  EXPECT_THROW(gd.iterate(s), InvalidInput);
  Model<double> m;
  m.add_spring_mesh(make_spring_chain(2, 0.1), 0.1, 100.0);
  m.add_plane({{0.0, -1.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e4, 0.5);
  m.finalize();
  Solver<double> p(std::move(m));
  p.begin_step(0.01);
  EXPECT_THROW(run_gradient_descent(p, 1), InvalidInput);
  EXPECT_THROW(GradientDescent<double>(GradientDescentSettings{0.0}), InvalidInput);
}

// At the minimizer there is nothing left to do: iterate() reports it and leaves x alone.
TEST(GradientDescent, StopsAtTheMinimizer) {
  Model<double> m;
  const std::vector<Vec3d> X{{{0.0, 0.0, 0.0}}};
  const std::vector<double> M{1.0};
  m.add_vertices(X, M);
  m.finalize();
  SolverSettings st;
  st.initialization = Initialization::inertial_target;  // x_init = y = x*
  Solver<double> s(std::move(m), st);
  s.begin_step(0.01);
  const Vec3d x0 = s.positions()[0];
  GradientDescent<double> gd;
  EXPECT_FALSE(gd.iterate(s));
  EXPECT_EQ(s.positions()[0][1], x0[1]);
}

TEST(Ablations, FloatBuildsAndDescends) {
  Model<float> m;
  m.add_spring_mesh(make_spring_chain(4, 0.1), 0.1, 200.0);
  m.fix_vertex(0);
  m.finalize();
  Solver<float> s(std::move(m));
  s.set_velocities(std::vector<Vec3f>(5, Vec3f{{1.0f, 0.0f, 0.0f}}));
  s.begin_step(1.0 / 60.0);
  const std::vector<Vec3f> x_init(s.positions().begin(), s.positions().end());
  const double G0 = double(s.objective());
  EXPECT_GT(run_gradient_descent(s, 5), 0);
  EXPECT_LT(double(s.objective()), G0);
  EXPECT_EQ(run_jacobi_vbd(s, 5), 5);
  const std::vector<Vec3f> x(s.positions().begin(), s.positions().end());
  const StepError e = measure_step_error(s, x, x, x_init);
  EXPECT_EQ(e.position, 0.0);
  EXPECT_LT(e.residual, 1.0);
}
