// TunedNewton (reference/newton_tuned.hpp) solves NewtonReference's problem with the pattern and
// the symbolic factorization built once: it must reach the same minimizer, from the same start,
// in about as many iterations, step after step, on every kind of vertex and element.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "vbd/mesh/builders.hpp"
#include "fixtures/scenes.hpp"
#include "vbd/reference/newton.hpp"
#include "vbd/reference/newton_tuned.hpp"

using namespace vbd;

namespace {

// A stiff Neo-Hookean and a StVK box side by side, each held by its first 9 vertices (the
// first row of its bottom face and two of the next), one vertex on a line and one on a plane, over a ground plane they are pushed into; a cloth with bending
// pinned at two corners; a spring chain.
Model<double> mixed_scene() {
  Model<double> m;
  SolidMaterial nh;
  nh.youngs_modulus = 1e6;
  nh.poisson_ratio = 0.45;
  const Index a = m.add_tet_mesh(make_tet_box(6, 2, 2, {{0.6, 0.2, 0.2}}, {{0.0, 0.05, 0.0}}), nh).first_vertex;
  SolidMaterial sv = nh;
  sv.model = SolidModel::stvk;
  const Index b = m.add_tet_mesh(make_tet_box(4, 2, 2, {{0.4, 0.2, 0.2}}, {{0.0, 0.05, 0.5}}), sv).first_vertex;
  for (Index v = a; v < a + 9; ++v) m.fix_vertex(v);
  for (Index v = b; v < b + 9; ++v) m.fix_vertex(v);
  m.constrain_to_line(a + 20, {{0.0, 1.0, 0.0}});
  m.constrain_to_plane(b + 20, {{1.0, 0.0, 1.0}});
  ClothMaterial c;
  c.youngs_modulus = 1e5;
  c.bending_stiffness = 1e-3;
  const Index cl = m.add_cloth(make_cloth_grid(8, 8, 0.5, 0.5, {{0.8, 0.4, 0.0}}), c).first_vertex;
  m.fix_vertex(cl);
  m.fix_vertex(cl + 8);
  const std::vector<Vec3d> X = {{{-0.5, 0.5, 0.0}}, {{-0.5, 0.4, 0.0}}, {{-0.5, 0.3, 0.0}}};
  const std::vector<double> mass = {0.1, 0.1, 0.1};
  const Index ch = m.add_vertices(X, mass).first_vertex;
  m.fix_vertex(ch);
  const std::vector<std::array<Index, 2>> springs = {{ch, ch + 1}, {ch + 1, ch + 2}};
  m.add_springs(springs, 500.0);
  m.add_plane({{0.0, 0.1, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.0, 0.01);
  m.finalize();
  return m;
}

}  // namespace

TEST(TunedNewton, SameMinimizerAsTheReferenceStepAfterStep) {
  Model<double> model = mixed_scene();
  SolverSettings set;
  set.initialization = Initialization::inertia;
  Solver<double> s(std::move(model), set);
  TunedNewton<double> tuned(s.model());
  EXPECT_GT(tuned.num_dofs(), 0);
  const double h = 1.0 / 60.0;
  NewtonSettings ns;
  ns.tolerance = 1e-10;
  for (int step = 0; step < 4; ++step) {
    s.begin_step(h);
    const std::vector<Vec3d> y(s.inertial_target().begin(), s.inertial_target().end());
    const std::vector<Vec3d> x0(s.positions().begin(), s.positions().end());
    const auto ref = newton_minimize(s, ns);
    NewtonReference<double> nr(s.model(), y, h);
    const auto fast = tuned.solve(y, h, x0, ns, nr.gradient(y).norm());
    ASSERT_TRUE(ref.converged) << "step " << step;
    ASSERT_TRUE(fast.converged) << "step " << step;
    const double moved = fixtures::distance<double>(ref.x, x0);
    ASSERT_GT(moved, 1e-4) << "the step moves nothing: the test would prove little";
    const double d = fixtures::distance<double>(fast.x, ref.x);
    std::printf("step %d: reference %d iterations, tuned %d, |x_tuned - x_ref| / |x_ref - x0| = %.2e\n",
                step, ref.iterations, fast.iterations, d / moved);
    EXPECT_LT(d, 1e-8 * moved) << "step " << step;
    EXPECT_LE(std::abs(fast.iterations - ref.iterations), 1) << "step " << step;
    EXPECT_NEAR(fast.objective, ref.objective, 1e-9 * std::abs(ref.objective)) << "step " << step;
    s.set_iterate(ref.x);
    s.end_step();
  }
}

// The pattern holds exactly the coupled free directions: a lone free vertex gives a 3×3
// diagonal block (6 stored entries), a vertex on a line 1 and one on a plane 3, a scene whose
// vertices are all fixed nothing at all.
TEST(TunedNewton, PatternOfFixedAndLoneVertices) {
  Model<double> m;
  const std::vector<Vec3d> X = {{{0.0, 0.0, 0.0}}, {{1.0, 0.0, 0.0}}, {{3.0, 0.0, 0.0}}};
  const std::vector<double> mass = {1.0, 1.0, 2.0};
  const Index v = m.add_vertices(X, mass).first_vertex;
  const std::vector<std::array<Index, 2>> springs = {{v, v + 1}};
  m.add_springs(springs, 100.0);
  m.fix_vertex(v);
  m.finalize();
  TunedNewton<double> t(m);
  EXPECT_EQ(t.num_dofs(), 6);
  // Vertex 1: 6 lower entries of its 3×3 block; vertex 2: 6 more; no coupling between them.
  EXPECT_EQ(t.nonzeros(), 12u);
  // Free fall of the lone vertex: one Newton step gives y exactly.
  const std::vector<Vec3d> y = {X[0], {{1.0, -0.1, 0.0}}, {{3.0, -0.2, 0.1}}};
  const auto r = t.solve(y, 0.01, X);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.x[2][1], -0.2, 1e-14);
  EXPECT_NEAR(r.x[2][2], 0.1, 1e-14);
  EXPECT_EQ(r.x[0][1], 0.0);
}

TEST(TunedNewton, RefusesWhatIsNotAGradient) {
  Model<double> m;
  SolidMaterial s;
  s.damping = 0.01;
  m.add_tet_mesh(make_tet_box(1, 1, 1, {{0.1, 0.1, 0.1}}), s);
  m.finalize();
  EXPECT_THROW(TunedNewton<double>{m}, InvalidInput);
  Model<double> p;
  p.add_tet_mesh(make_tet_box(1, 1, 1, {{0.1, 0.1, 0.1}}), SolidMaterial{});
  p.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.3, 0.01);
  p.finalize();
  EXPECT_THROW(TunedNewton<double>{p}, InvalidInput);
}

TEST(TunedNewton, PatternOfConstrainedVertices) {
  const std::vector<Vec3d> X = {{{0.0, 0.0, 0.0}}, {{1.0, 0.0, 0.0}}};
  const std::vector<double> mass = {1.0, 1.0};
  {
    Model<double> m;
    m.add_vertices(X, mass);
    m.constrain_to_line(0, {{0.0, 1.0, 0.0}});
    m.constrain_to_plane(1, {{0.0, 1.0, 0.0}});
    m.finalize();
    TunedNewton<double> t(m);
    EXPECT_EQ(t.num_dofs(), 3);
    EXPECT_EQ(t.nonzeros(), 1u + 3u);
    // Each moves to the projection of its target on its line / plane in one step.
    const std::vector<Vec3d> y = {{{0.3, -0.2, 0.1}}, {{1.4, -0.5, 0.2}}};
    const auto r = t.solve(y, 0.01, X);
    EXPECT_TRUE(r.converged);
    EXPECT_NEAR(r.x[0][0], 0.0, 1e-15);
    EXPECT_NEAR(r.x[0][1], -0.2, 1e-14);
    EXPECT_NEAR(r.x[1][0], 1.4, 1e-14);
    EXPECT_NEAR(r.x[1][1], 0.0, 1e-15);
    EXPECT_NEAR(r.x[1][2], 0.2, 1e-14);
  }
  {
    Model<double> m;
    m.add_vertices(X, mass);
    m.fix_vertex(0);
    m.fix_vertex(1);
    m.finalize();
    TunedNewton<double> t(m);
    EXPECT_EQ(t.num_dofs(), 0);
    EXPECT_EQ(t.nonzeros(), 0u);
    const std::vector<Vec3d> y = {{{0.0, -1.0, 0.0}}, {{1.0, -1.0, 0.0}}};
    const auto r = t.solve(y, 0.01, X);
    EXPECT_TRUE(r.converged);
    EXPECT_EQ(r.iterations, 0);
    EXPECT_EQ(r.x[0][1], 0.0);
    EXPECT_EQ(r.x[1][1], 0.0);
  }
}

// The CHOLMOD supernodal factorization (where the build has it) reaches the same minimizer on
// the mixed scene, step after step. LLᵀ refuses an indefinite exact Hessian, where LDLᵀ may
// still find a descent direction in it, so the iteration counts may differ a little.
TEST(TunedNewton, CholmodSupernodalSameMinimizer) {
  if (!cholmod_available()) {
    EXPECT_THROW((TunedNewton<double>{mixed_scene(), NewtonFactorization::cholmod_supernodal}),
                 InvalidInput);
    GTEST_SKIP() << "this build has no CHOLMOD (VBD_HAVE_CHOLMOD = 0)";
  }
  Model<double> model = mixed_scene();
  SolverSettings set;
  set.initialization = Initialization::inertia;
  Solver<double> s(std::move(model), set);
  TunedNewton<double> chol(s.model(), NewtonFactorization::cholmod_supernodal);
  EXPECT_EQ(chol.factorization(), NewtonFactorization::cholmod_supernodal);
  const double h = 1.0 / 60.0;
  NewtonSettings ns;
  ns.tolerance = 1e-10;
  for (int step = 0; step < 4; ++step) {
    s.begin_step(h);
    const std::vector<Vec3d> y(s.inertial_target().begin(), s.inertial_target().end());
    const std::vector<Vec3d> x0(s.positions().begin(), s.positions().end());
    const auto ref = newton_minimize(s, ns);
    NewtonReference<double> nr(s.model(), y, h);
    const auto fast = chol.solve(y, h, x0, ns, nr.gradient(y).norm());
    ASSERT_TRUE(ref.converged) << "step " << step;
    ASSERT_TRUE(fast.converged) << "step " << step;
    const double moved = fixtures::distance<double>(ref.x, x0);
    const double d = fixtures::distance<double>(fast.x, ref.x);
    std::printf("step %d: reference %d iterations, CHOLMOD %d, |x_chol - x_ref| / |x_ref - x0| = %.2e\n",
                step, ref.iterations, fast.iterations, d / moved);
    EXPECT_LT(d, 1e-8 * moved) << "step " << step;
    EXPECT_LE(std::abs(fast.iterations - ref.iterations), 3) << "step " << step;
    EXPECT_NEAR(fast.objective, ref.objective, 1e-9 * std::abs(ref.objective)) << "step " << step;
    s.set_iterate(ref.x);
    s.end_step();
  }
}
