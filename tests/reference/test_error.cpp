// The error measures of docs/method.md §11 (reference/error.hpp): hand values, the fixed points
// (0 at x*, 1 at x_init) and the zero-denominator rule.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "fixtures/scenes.hpp"
#include "vbd/reference/error.hpp"
#include "vbd/reference/newton.hpp"

using namespace vbd;

namespace {

// One free vertex of mass m, no elements: G(x) = m/(2h²) ‖x − y‖², ∇G = m/h² (x − y).
Solver<double> lone_vertex(double mass) {
  Model<double> m;
  const std::vector<Vec3d> X{{{0.0, 1.0, 0.0}}};
  const std::vector<double> M{mass};
  m.add_vertices(X, M);
  m.finalize();
  SolverSettings s;
  s.initialization = Initialization::previous_position;
  s.gravity = {{0.0, -10.0, 0.0}};
  return Solver<double>(std::move(m), s);
}

Model<double> hanging_chain(int springs, double k) {
  Model<double> m;
  m.add_spring_mesh(make_spring_chain(springs, 0.1), 0.05, k);
  m.fix_vertex(0);
  m.finalize();
  return m;
}

}  // namespace

TEST(ErrorMeasures, SafeRatioRule) {
  EXPECT_EQ(safe_ratio(3.0, 4.0), 0.75);
  EXPECT_EQ(safe_ratio(0.0, 0.0), 0.0);
  EXPECT_EQ(safe_ratio(-1e-20, 0.0), 0.0);
  EXPECT_EQ(safe_ratio(1e-300, 0.0), std::numeric_limits<double>::infinity());
  EXPECT_EQ(safe_ratio(1.0, -1.0), std::numeric_limits<double>::infinity());
  EXPECT_EQ(relative_energy_gap(5.0, 1.0, 9.0), 0.5);
  EXPECT_EQ(relative_energy_gap(1.0, 1.0, 1.0), 0.0);
  EXPECT_EQ(relative_residual(2.0, 8.0), 0.25);
}

TEST(ErrorMeasures, PositionErrorHandValues) {
  const std::vector<Vec3d> x_init{{{0, 0, 0}}, {{1, 0, 0}}};
  const std::vector<Vec3d> x_star{{{3, 0, 0}}, {{1, 4, 0}}};  // ‖x* − x_init‖ = 5
  const std::vector<Vec3d> x{{{3, 0, 0}}, {{1, 1, 0}}};       // ‖x − x*‖ = 3
  EXPECT_DOUBLE_EQ(relative_position_error(x, x_star, x_init), 0.6);
  EXPECT_EQ(relative_position_error(x_star, x_star, x_init), 0.0);
  EXPECT_EQ(relative_position_error(x_init, x_star, x_init), 1.0);
  // x* = x_init: 0 when x is there too, +inf when it moved away; never NaN.
  EXPECT_EQ(relative_position_error(x_init, x_init, x_init), 0.0);
  EXPECT_EQ(relative_position_error(x, x_init, x_init), std::numeric_limits<double>::infinity());
  const std::vector<Vec3d> short_x{{{0, 0, 0}}};
  EXPECT_THROW(relative_position_error(short_x, x_star, x_init), InvalidInput);
  const std::vector<Vec3f> xf{{{0.f, 0.f, 0.f}}, {{1.f, 2.f, 0.f}}};
  const std::vector<Vec3f> sf{{{0.f, 0.f, 0.f}}, {{1.f, 4.f, 0.f}}};
  const std::vector<Vec3f> if_{{{0.f, 0.f, 0.f}}, {{1.f, 0.f, 0.f}}};
  EXPECT_DOUBLE_EQ(relative_position_error(xf, sf, if_), 0.5);
}

// G = m/(2h²)‖x − y‖² with x_init = x^t and x* = y: at the midpoint the residual and the
// position error are ½ and the energy gap ¼, exactly.
TEST(ErrorMeasures, HandValuesOnALoneVertex) {
  Solver<double> s = lone_vertex(2.0);
  // x_init = x^t, the plain guess (the rigid-mode correction would solve this step outright)
  s.settings().rigid_correction = false;
  const double h = 0.1;
  s.begin_step(h);
  const std::vector<Vec3d> x_init(s.positions().begin(), s.positions().end());
  const std::vector<Vec3d> x_star(s.inertial_target().begin(), s.inertial_target().end());
  ASSERT_NEAR(x_star[0][1], 1.0 - 10.0 * h * h, 1e-15);
  const std::vector<Vec3d> mid{0.5 * (x_init[0] + x_star[0])};
  const StepError e = measure_step_error(s, mid, x_star, x_init);
  EXPECT_NEAR(e.residual, 0.5, 1e-12);
  EXPECT_NEAR(e.position, 0.5, 1e-12);
  EXPECT_NEAR(e.energy_gap, 0.25, 1e-12);
  // G(x_init) = m/(2h²) (10 h²)² = 1 for m = 2, h = 0.1; ‖∇G(x_init)‖ = m/h² · 10h² = 20.
  EXPECT_NEAR(e.G_init, 1.0, 1e-12);
  EXPECT_NEAR(e.G_star, 0.0, 1e-15);
  EXPECT_NEAR(e.initial_gradient_norm, 20.0, 1e-12);
  // The solver's iterate is restored.
  EXPECT_EQ(s.positions()[0][1], x_init[0][1]);
  // Zero denominators: a step that starts at its solution.
  const StepError z = measure_step_error(s, x_star, x_star, x_star);
  EXPECT_EQ(z.residual, 0.0);
  EXPECT_EQ(z.position, 0.0);
  EXPECT_EQ(z.energy_gap, 0.0);
  const StepError away = measure_step_error(s, x_init, x_star, x_star);
  EXPECT_TRUE(std::isinf(away.residual) && std::isinf(away.position) && std::isinf(away.energy_gap));
}

// On a real step: 0 at x*, 1 at x_init (all three), in between for a few sweeps.
TEST(ErrorMeasures, FixedPointsOnASpringChain) {
  Solver<double> s(hanging_chain(6, 2000.0));
  s.set_velocities(std::vector<Vec3d>(7, Vec3d{{0.3, 0.0, 0.1}}));
  s.begin_step(1.0 / 60.0);
  const std::vector<Vec3d> x_init(s.positions().begin(), s.positions().end());
  const auto ref = newton_minimize(s);
  ASSERT_TRUE(ref.converged);
  const StepError at_star = measure_step_error(s, ref.x, ref.x, x_init);
  EXPECT_LT(at_star.residual, 1e-9);
  EXPECT_EQ(at_star.position, 0.0);
  EXPECT_EQ(at_star.energy_gap, 0.0);
  const StepError at_init = measure_step_error(s, x_init, ref.x, x_init);
  EXPECT_EQ(at_init.residual, 1.0);
  EXPECT_EQ(at_init.position, 1.0);
  EXPECT_EQ(at_init.energy_gap, 1.0);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(s.sweep());
  const std::vector<Vec3d> x(s.positions().begin(), s.positions().end());
  const StepError e = measure_step_error(s, x, ref.x, x_init);
  EXPECT_GT(e.position, 0.0);
  EXPECT_LT(e.position, 1.0);
  EXPECT_GT(e.energy_gap, 0.0);
  EXPECT_LT(e.energy_gap, 1.0);
  EXPECT_LT(e.residual, 1.0);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_EQ(s.positions()[i][1], x[i][1]);
}

TEST(ErrorMeasures, BadInput) {
  Solver<double> s(hanging_chain(3, 100.0));
  const std::vector<Vec3d> x(s.positions().begin(), s.positions().end());
  EXPECT_THROW(measure_step_error(s, x, x, x), InvalidInput);  // no step begun
  s.begin_step(0.01);
  const std::vector<Vec3d> short_x(2);
  EXPECT_THROW(measure_step_error(s, short_x, x, x), InvalidInput);
}

// newton_minimize reads the model's planes and the masses: a solver whose plane was moved, or
// that has drag, is refused by name instead of being measured against another G.
TEST(ErrorMeasures, NewtonRefusesMovedPlanesAndDrag) {
  auto make = [] {
    Model<double> m;
    m.add_spring_mesh(make_spring_chain(3, 0.1), 0.05, 100.0);
    m.add_plane({{0.0, -1.0, 0.0}}, {{0.0, 1.0, 0.0}});
    m.finalize();
    return std::make_shared<const Model<double>>(std::move(m));
  };
  auto expect_refused = [](Solver<double>& s, const char* word) {
    s.begin_step(0.01);
    try {
      (void)newton_minimize(s);
      ADD_FAILURE() << "accepted (" << word << ")";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  {
    Solver<double> s(make());
    s.begin_step(0.01);
    EXPECT_NO_THROW((void)newton_minimize(s));
  }
  {
    Solver<double> s(make());
    s.set_plane(0, {{0.0, -0.5, 0.0}}, {{0.0, 1.0, 0.0}});
    expect_refused(s, "set_plane");
  }
  {
    SolverSettings st;
    st.drag = 0.5;
    Solver<double> s(make(), st);
    expect_refused(s, "drag");
  }
  {
    Solver<double> s(make());
    s.set_body_drag(0, {0.0, 0.3});
    expect_refused(s, "drag");
  }
}
