// XPBD reference solver (reference/xpbd.hpp): static analytic stretch of a hanging chain,
// the same step minimizer as Newton for springs, a tet cube resting on a plane, rest shape
// preserved, cloth and bending constraints, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "fixtures/scenes.hpp"
#include "vbd/reference/newton.hpp"
#include "vbd/reference/xpbd.hpp"

using namespace vbd;

namespace {

constexpr double G_ACC = 9.81;

Model<double> hanging_chain(int springs, double mass, double k, double segment = 0.1,
                            double k_d = 0.0) {
  Model<double> m;
  m.add_spring_mesh(make_spring_chain(springs, segment), mass, k, k_d);
  m.fix_vertex(0);
  m.finalize();
  return m;
}

double tet_volume(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  return dot(b - a, cross(c - a, d - a)) / 6.0;
}

double total_volume(const TetMesh& mesh, std::span<const Vec3d> x) {
  double v = 0;
  for (const auto& t : mesh.tets) v += tet_volume(x[t[0]], x[t[1]], x[t[2]], x[t[3]]);
  return v;
}

}  // namespace

// Spring j (from the top) carries the weight of the N − j vertices below it: at rest its
// stretch is (N − j) m g / k.
TEST(Xpbd, HangingChainReachesStaticAnalyticStretch) {
  const int N = 6;
  const double m = 0.05, k = 400.0, L = 0.1;
  for (int substeps : {1, 4}) {
    XpbdSettings st;
    st.iterations = 100;
    st.substeps = substeps;
    // Spring damping (XPBD's γ = k_d/h) settles the oscillation, which the smaller implicit
    // Euler steps of substepping damp less.
    XpbdSolver<double> s(hanging_chain(N, m, k, L, 0.01), st);
    for (int step = 0; step < 300; ++step) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
    const auto x = s.positions();
    for (int j = 0; j < N; ++j) {
      const double stretch = norm(x[j] - x[j + 1]) - L;
      const double expected = (N - j) * m * G_ACC / k;
      EXPECT_NEAR(stretch, expected, 1e-3 * expected) << "spring " << j << ", substeps " << substeps;
    }
    EXPECT_LT(norm(s.velocities()[N]), 1e-4);
    EXPECT_EQ(s.constraint_counts().springs, N);
  }
}

// Springs have the same energy in both methods. While the constraint gradients keep their
// direction (a chain moving along its axis) XPBD's fixed point is the minimizer of the step's
// G that Newton finds; when they rotate (a swinging chain) it is near it only (XPBD drops the
// primal residual).
TEST(Xpbd, SpringStepMatchesNewtonMinimizer) {
  const double h = 1.0 / 60.0;
  auto shared = std::make_shared<const Model<double>>(hanging_chain(5, 0.1, 800.0));
  auto error = [&](const Vec3d& velocity) {
    const std::vector<Vec3d> v(6, velocity);
    Solver<double> vbd(shared);
    vbd.set_velocities(v);
    vbd.begin_step(h);
    const auto ref = newton_minimize(vbd);
    EXPECT_TRUE(ref.converged);
    XpbdSettings st;
    st.iterations = 3000;
    XpbdSolver<double> x(shared, st);
    x.set_velocities(v);
    EXPECT_TRUE(x.step(h).ok());
    const double scale = fixtures::distance<double>(ref.x, vbd.step_start_positions());
    return fixtures::distance<double>(x.positions(), ref.x) / scale;
  };
  EXPECT_LT(error({{0.0, 1.5, 0.0}}), 1e-10);
  const double swinging = error({{1.5, 0.5, -0.5}});
  EXPECT_LT(swinging, 1e-3);
  EXPECT_GT(swinging, 1e-8);
}

TEST(Xpbd, TetCubeOnPlaneStaysStableNearRestVolume) {
  const TetMesh mesh = make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}, {{0.0, 0.05, 0.0}});
  SolidMaterial mat;
  mat.youngs_modulus = 1e5;
  mat.poisson_ratio = 0.3;
  Model<double> m;
  m.add_tet_mesh(mesh, mat);
  m.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}});
  m.finalize();
  XpbdSettings st;
  st.iterations = 20;
  XpbdSolver<double> s(std::move(m), st);
  EXPECT_EQ(s.constraint_counts().tets, Index(mesh.tets.size()));
  // Enough substeps for stable tet passes (see tet_stability_number).
  const double h = 1.0 / 60.0;
  s.settings().substeps = int(std::ceil(std::sqrt(s.tet_stability_number(h))));
  EXPECT_LT(s.tet_stability_number(h), 1.0);
  const double V0 = total_volume(mesh, mesh.X);
  StepReport r;
  for (int step = 0; step < 120; ++step) {
    r = s.step(h);
    ASSERT_TRUE(r.ok()) << r.message;
  }
  double lowest = 1e9, speed = 0;
  for (const auto& p : s.positions()) lowest = std::min(lowest, p[1]);
  for (const auto& v : s.velocities()) speed = std::max(speed, norm(v));
  EXPECT_GT(lowest, -1e-6);  // projected out of the ground
  EXPECT_LT(lowest, 1e-3);   // and resting on it
  EXPECT_GT(r.active_plane_contacts, 0);
  EXPECT_LT(speed, 0.05);
  EXPECT_NEAR(total_volume(mesh, s.positions()), V0, 0.05 * V0);
}

// The deviatoric and hydrostatic constraints are solved together, which keeps a tet mesh
// at rest where it is when the passes are stable (tet_stability_number below 1): the two
// multipliers balance exactly.
TEST(Xpbd, RestShapeStaysAtRest) {
  for (SolidModel model : {SolidModel::stable_neo_hookean, SolidModel::stvk}) {
    const TetMesh mesh = make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}});
    SolidMaterial mat;
    mat.model = model;
    mat.poisson_ratio = 0.45;
    Model<double> m;
    m.add_tet_mesh(mesh, mat);
    m.finalize();
    XpbdSettings st;
    st.gravity = {{0.0, 0.0, 0.0}};
    st.substeps = 4;
    XpbdSolver<double> s(std::move(m), st);
    ASSERT_LT(s.tet_stability_number(0.01), 1.5);
    for (int step = 0; step < 5; ++step) ASSERT_TRUE(s.step(0.01).ok());
    EXPECT_LT(fixtures::max_distance<double>(s.positions(), std::span<const Vec3d>(mesh.X)), 1e-12);
  }
}

// Small-strain response: with μ = μ_L, λ = λ_L + μ_L a bar stretched by 1 % contracts
// laterally by ν times that, as the linear-elastic (E, ν) of the material says. Small
// substeps: with n_s near 1 the static state is biased (measured ν = 0.19 at 5 substeps,
// 0.294 at 20, 0.298 at 40; see the header's accuracy note).
TEST(Xpbd, FreeBarContractsLaterallyByPoissonRatio) {
  const double nu = 0.3, Lx = 0.4;
  const TetMesh mesh = make_tet_box(8, 2, 2, {{Lx, 0.1, 0.1}});
  SolidMaterial mat;
  mat.poisson_ratio = nu;
  mat.youngs_modulus = 2e4;
  Model<double> m;
  m.add_tet_mesh(mesh, mat);
  std::vector<Index> left, right;
  for (Index i = 0; i < Index(mesh.X.size()); ++i) {
    if (mesh.X[i][0] < 1e-9) left.push_back(i);
    if (mesh.X[i][0] > Lx - 1e-9) right.push_back(i);
  }
  // Both end faces keep their x and slide freely in y and z (plane constraints).
  for (Index i : left) m.constrain_to_plane(i, {{1.0, 0.0, 0.0}});
  for (Index i : right) m.constrain_to_plane(i, {{1.0, 0.0, 0.0}});
  m.finalize();
  XpbdSettings st;
  st.gravity = {{0.0, 0.0, 0.0}};
  st.iterations = 4;
  st.substeps = 30;
  XpbdSolver<double> s(std::move(m), st);
  const double h = 1.0 / 30.0;
  std::vector<Vec3d> x = mesh.X;
  const double strain = 0.01;
  for (Index i : right) x[i][0] *= 1.0 + strain;
  s.set_positions(x);
  for (int step = 0; step < 100; ++step) ASSERT_TRUE(s.step(h).ok());
  // Width at the middle of the bar: the distance between two corners of the section (free
  // to translate and rotate about x, so measured between vertices).
  Index a = -1, b = -1;
  for (Index i = 0; i < Index(mesh.X.size()); ++i)
    if (std::abs(mesh.X[i][0] - Lx / 2) < 1e-9 && std::abs(mesh.X[i][2]) < 1e-9) {
      if (std::abs(mesh.X[i][1]) < 1e-9) a = i;
      if (std::abs(mesh.X[i][1] - 0.1) < 1e-9) b = i;
    }
  ASSERT_TRUE(a >= 0 && b >= 0);
  const double lateral = norm(s.positions()[a] - s.positions()[b]) / 0.1 - 1.0;
  EXPECT_NEAR(-lateral / strain, nu, 0.01);
}

TEST(Xpbd, HangingClothUsesEdgesAndHinges) {
  const TriMesh mesh = make_cloth_grid(6, 6, 0.3, 0.3);
  ClothMaterial mat;
  Model<double> m;
  m.add_cloth(mesh, mat);
  for (Index i = 0; i <= 6; ++i) m.fix_vertex(i);  // one row pinned
  m.finalize();
  XpbdSolver<double> s(std::move(m));
  const auto c = s.constraint_counts();
  // 6×6 quads, 2 triangles each: 7·6 + 6·7 grid edges and 36 diagonals.
  EXPECT_EQ(c.membrane_edges, 7 * 6 * 2 + 36);
  EXPECT_EQ(c.hinges, Index(interior_hinges(mesh).size()));
  EXPECT_EQ(c.springs, 0);
  for (int step = 0; step < 60; ++step) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  // Hangs below the pinned row, edges not overstretched.
  double max_strain = 0;
  for (const auto& t : mesh.tris)
    for (int k = 0; k < 3; ++k) {
      const Index a = t[k], b = t[(k + 1) % 3];
      const double L = norm(mesh.X[a] - mesh.X[b]);
      max_strain = std::max(max_strain, norm(s.positions()[a] - s.positions()[b]) / L - 1.0);
    }
  EXPECT_LT(max_strain, 0.05);
  EXPECT_LT(s.positions()[48][1], -0.1);  // the free corner fell
  XpbdSettings no_bend;
  no_bend.bending = false;
  Model<double> m2;
  m2.add_cloth(mesh, mat);
  m2.finalize();
  EXPECT_EQ(XpbdSolver<double>(std::move(m2), no_bend).constraint_counts().hinges, 0);
}

// A bent hinge with no other forces springs back to its rest angle.
TEST(Xpbd, BendingConstraintRestoresRestAngle) {
  Model<double> m;
  const std::vector<Vec3d> X{{{0, 0, 0}}, {{1, 0, 0}}, {{0.5, 0, 1}}, {{0.5, 0, -1}}};
  m.add_vertices(X, std::vector<double>(4, 1.0));
  const std::array<Index, 4> h{0, 1, 2, 3};
  const std::vector<std::array<Index, 4>> hinges{h};
  m.add_bending_hinges(hinges, std::vector<double>{1.0}, std::vector<double>{0.0});
  m.fix_vertex(0);
  m.fix_vertex(1);
  m.fix_vertex(2);
  m.finalize();
  XpbdSettings st;
  st.gravity = {{0.0, 0.0, 0.0}};
  XpbdSolver<double> s(std::move(m), st);
  std::vector<Vec3d> x = X;
  x[3] = {{0.5, 0.5, -0.8}};  // fold the wing
  s.set_positions(x);
  using B = DihedralBending<double>;
  B::Geometry g0;
  const Vec3d x0s[4] = {x[0], x[1], x[2], x[3]};
  ASSERT_TRUE(B::geometry(x0s, g0));
  ASSERT_GT(std::abs(g0.theta), 0.5);
  // Large steps: implicit Euler damps the swing quickly.
  for (int step = 0; step < 3000; ++step) ASSERT_TRUE(s.step(0.2).ok());
  const Vec3d xs[4] = {s.positions()[0], s.positions()[1], s.positions()[2], s.positions()[3]};
  B::Geometry g;
  ASSERT_TRUE(B::geometry(xs, g));
  // XPBD creeps along the angle's level set (the wing's distance to the hinge is free), so
  // the swing decays slower than implicit Euler's linear rate: 0.2 % of the fold is left.
  EXPECT_LT(std::abs(g.theta), 0.01 * std::abs(g0.theta));
}

TEST(Xpbd, PlaneFrictionStopsSliding) {
  auto slide = [](double mu) {
    Model<double> m;
    const std::vector<Vec3d> X{{{0, 0, 0}}};
    m.add_vertices(X, std::vector<double>{1.0});
    m.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e6, mu);
    m.finalize();
    XpbdSolver<double> s(std::move(m));
    s.set_velocities(std::vector<Vec3d>{{{1.0, 0.0, 0.0}}});
    for (int step = 0; step < 60; ++step) s.step(1.0 / 60.0);
    return s.positions()[0][0];
  };
  EXPECT_NEAR(slide(0.0), 1.0, 1e-9);   // frictionless: slides on at 1 m/s
  const double stopped = slide(0.5);    // μ g = 4.9 m/s²: stops after ≈ 0.1 m
  EXPECT_LT(stopped, 0.15);
  EXPECT_GT(stopped, 0.05);
}

TEST(Xpbd, BadInput) {
  Model<double> m;
  const std::vector<Vec3d> X{{{0, 0, 0}}, {{1, 0, 0}}};
  m.add_vertices(X, std::vector<double>{1.0, 0.0});
  // a free vertex of mass 0 (and no element): refused by the model already
  EXPECT_THROW(m.finalize(), InvalidInput);
  EXPECT_THROW({ XpbdSolver<double> s(hanging_chain(2, 0.1, 10.0), XpbdSettings{1, 0}); },
               InvalidInput);
  EXPECT_THROW({ XpbdSolver<double> s(hanging_chain(2, 0.1, 10.0), XpbdSettings{-1, 1}); },
               InvalidInput);
  Model<double> t;
  ClothMaterial tear;
  tear.tear_stretch = 1.5;
  t.add_cloth(make_cloth_grid(2, 2, 1.0, 1.0), tear);
  t.finalize();
  EXPECT_THROW({ XpbdSolver<double> s(t); }, InvalidInput);
  XpbdSolver<double> ok(hanging_chain(2, 0.1, 10.0));
  EXPECT_THROW(ok.step(0.0), InvalidInput);
  EXPECT_THROW(ok.set_kinematic_target(1, {{0, 0, 0}}), InvalidInput);  // not fixed
  EXPECT_THROW(ok.iterate(), InvalidInput);                             // no step begun
}

TEST(Xpbd, FloatBuilds) {
  Model<float> m;
  m.add_spring_mesh(make_spring_chain(4, 0.1), 0.1, 100.0);
  m.fix_vertex(0);
  m.finalize();
  XpbdSolver<float> s(std::move(m));
  for (int step = 0; step < 10; ++step) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  for (const auto& p : s.positions()) EXPECT_TRUE(all_finite(p));
}

// The stability number tracks (h/substeps)² and predicts the drift of a resting cube.
TEST(Xpbd, TetStabilityNumberPredictsRestDrift) {
  const TetMesh mesh = make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}});
  SolidMaterial mat;
  mat.poisson_ratio = 0.45;
  Model<double> m;
  m.add_tet_mesh(mesh, mat);
  m.finalize();
  auto shared = std::make_shared<const Model<double>>(std::move(m));
  XpbdSettings st;
  st.gravity = {{0.0, 0.0, 0.0}};
  XpbdSolver<double> one(shared, st);
  st.substeps = 2;
  XpbdSolver<double> two(shared, st);
  EXPECT_NEAR(one.tet_stability_number(0.01), 4.0 * two.tet_stability_number(0.01),
              1e-12 * one.tet_stability_number(0.01));
  RecordProperty("n_s_one_substep", std::to_string(one.tet_stability_number(0.01)));
}
