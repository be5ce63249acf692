// Solver behaviour: convergence to the reference minimizer, descent, determinism,
// constraints, contact with planes, damping, non-finite reporting.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "fixtures/scenes.hpp"
#include "vbd/reference/newton.hpp"

using namespace vbd;

namespace {

SolidMaterial soft(double E = 1e5, double nu = 0.3) {
  SolidMaterial m;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  return m;
}

template <typename Real>
std::uint64_t hash_positions(std::span<const Vec3T<Real>> x) {
  std::uint64_t h = 1469598103934665603ull;
  const auto* p = reinterpret_cast<const unsigned char*>(x.data());
  for (std::size_t k = 0; k < x.size() * sizeof(Vec3T<Real>); ++k) h = (h ^ p[k]) * 1099511628211ull;
  return h;
}

double relative_error(const Solver<double>& s, const NewtonResult<double>& ref,
                      const std::vector<Vec3d>& x_init) {
  return fixtures::distance<double>(s.positions(), ref.x) /
         fixtures::distance<double>(ref.x, x_init);
}

}  // namespace

// docs/method.md §11 / issue: enough sweeps reach the Newton minimizer of G to 1e-6 (double).
TEST(SolverConvergence, ReachesNewtonMinimizerOfTheStep) {
  for (SolidModel model : {SolidModel::stable_neo_hookean, SolidModel::stvk}) {
    SolidMaterial mat = soft();
    mat.model = model;
    Solver<double> s(fixtures::clamped_beam<double>(8, 3, 3, {{1.0, 0.25, 0.25}}, mat));
    ASSERT_GT(s.model().num_vertices(), 100);
    s.begin_step(1.0 / 60.0);
    const std::vector<Vec3d> x_init(s.positions().begin(), s.positions().end());
    const auto ref = newton_minimize(s);
    ASSERT_TRUE(ref.converged) << "reference Newton did not converge";
    int sweeps = 0;
    double err = 1.0;
    while (sweeps < 2000 && err > 1e-6) {
      ASSERT_TRUE(s.sweep());
      ++sweeps;
      err = relative_error(s, ref, x_init);
    }
    EXPECT_LE(err, 1e-6) << "after " << sweeps << " sweeps";
    RecordProperty("sweeps_to_1e-6", sweeps);
  }
}

TEST(SolverConvergence, ChebyshevReachesTheSameMinimizerFaster) {
  auto run = [](bool cheb) {
    Solver<double> s(fixtures::clamped_beam<double>(8, 3, 3, {{1.0, 0.25, 0.25}}, soft()));
    s.settings().chebyshev = cheb;
    s.settings().chebyshev_rho = 0.9;
    s.begin_step(1.0 / 60.0);
    const std::vector<Vec3d> x_init(s.positions().begin(), s.positions().end());
    const auto ref = newton_minimize(s);
    int sweeps = 0;
    double err = 1.0;
    while (sweeps < 2000 && err > 1e-6) {
      EXPECT_TRUE(s.sweep());
      ++sweeps;
      err = relative_error(s, ref, x_init);
    }
    EXPECT_LE(err, 1e-6);
    return sweeps;
  };
  const int plain = run(false), cheb = run(true);
  EXPECT_LT(cheb, plain) << "Chebyshev " << cheb << " sweeps vs plain " << plain;
}

TEST(SolverConvergence, FloatTracksDouble) {
  Solver<double> d(fixtures::clamped_beam<double>(6, 2, 2, {{1.0, 0.2, 0.2}}, soft()));
  Solver<float> f(fixtures::clamped_beam<float>(6, 2, 2, {{1.0, 0.2, 0.2}}, soft()));
  for (int step = 0; step < 30; ++step) {
    ASSERT_TRUE(d.step(1.0 / 60.0).ok());
    ASSERT_TRUE(f.step(1.0 / 60.0).ok());
  }
  double worst = 0;
  for (Index i = 0; i < d.model().num_vertices(); ++i)
    worst = std::max(worst, double(norm(cast<double>(f.positions()[i]) - d.positions()[i])));
  // 30 steps of a 1 m beam sagging ~ 0.1 m: float rounding (1e-7 relative) amplified by the
  // iteration stays far below a millimetre.
  EXPECT_LT(worst, 1e-4);
}

// With line search on, G never rises: per vertex update and per sweep.
TEST(SolverDescent, LineSearchNeverRaisesG) {
  SolidMaterial mat = soft();
  mat.model = SolidModel::stvk;  // indefinite blocks under compression: line search matters
  Solver<double> s(fixtures::clamped_beam<double>(5, 2, 2, {{1.0, 0.25, 0.25}}, mat));
  s.settings().line_search = true;
  s.begin_step(1.0 / 60.0);
  // A rough start: every free vertex displaced at random by up to 5 cm.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::vector<Vec3d> x(s.positions().begin(), s.positions().end());
  for (Index i = 0; i < Index(x.size()); ++i)
    if (s.model().constraints()[i] != VertexConstraint::fixed) x[i] += Vec3d{{u(rng), u(rng), u(rng)}};
  s.set_positions(x);
  double G = s.objective();
  const auto& col = s.model().coloring();
  for (int sweep = 0; sweep < 10; ++sweep) {
    const double G_sweep_start = G;
    for (int c = 0; c < col.num_colors(); ++c)
      for (Index v : col.group(c)) {
        s.update_vertex(v);
        const double Gn = s.objective();
        ASSERT_LE(Gn, G + 1e-12 * std::abs(G)) << "vertex " << v << " raised G";
        G = Gn;
      }
    EXPECT_LT(G, G_sweep_start);
  }
  // And through the parallel sweep too.
  for (int sweep = 0; sweep < 10; ++sweep) {
    ASSERT_TRUE(s.sweep());
    const double Gn = s.objective();
    EXPECT_LE(Gn, G + 1e-12 * std::abs(G));
    G = Gn;
  }
}

TEST(SolverDeterminism, SameBitsWithOneAndTwoThreads) {
  auto run = [](int threads) {
    set_num_threads(threads);
    Model<double> m;
    m.add_tet_mesh(make_tet_box(10, 4, 4, {{1.0, 0.4, 0.4}}, {{0.0, 0.3, 0.0}}), soft(), "box");
    m.add_plane({{0, 0, 0}}, {{0, 1, 0}}, 1e5, 0.5);
    m.finalize();
    Solver<double> s(std::move(m));
    s.settings().chebyshev = true;
    s.settings().residual_tolerance = 1e-3;
    for (int k = 0; k < 20; ++k) EXPECT_TRUE(s.step(1.0 / 60.0).ok());
    return hash_positions<double>(s.positions());
  };
  const int saved = max_threads();
  const auto h1 = run(1), h2 = run(2);
  set_num_threads(saved);
  EXPECT_EQ(h1, h2);
}

// A chain of N springs hanging from a pinned top vertex: spring j (from the top) carries the
// weight of the N − j masses below it, so it stretches by (N − j) m g / k.
TEST(SolverStatics, HangingSpringChainMatchesAnalyticEquilibrium) {
  const int N = 10;
  const double m = 0.1, k = 200.0, L = 0.1, g = 9.81;
  Model<double> model;
  model.add_spring_mesh(make_spring_chain(N, L), m, k, 0.0, "chain");
  model.fix_vertex(0);
  model.finalize();
  Solver<double> s(std::move(model));
  s.settings().iterations = 50;
  // Quasi-static: large steps damp the motion (implicit Euler is dissipative).
  for (int step = 0; step < 400; ++step) ASSERT_TRUE(s.step(0.05).ok());
  double y = 0;
  double worst = 0;
  for (int j = 1; j <= N; ++j) {
    y -= L + (N - j + 1) * m * g / k;
    worst = std::max(worst, std::abs(s.positions()[j][1] - y));
    EXPECT_NEAR(s.positions()[j][0], 0.0, 1e-12);
  }
  EXPECT_LT(worst, 1e-6) << "max deviation from the analytic equilibrium";
}

TEST(SolverConstraints, PinsLinesAndPlanesHoldExactly) {
  Model<double> m;
  const TetMesh mesh = make_tet_box(4, 2, 2, {{1.0, 0.25, 0.25}});
  m.add_tet_mesh(mesh, soft());
  m.fix_vertex(0);
  const Vec3d line_dir{{1.0, 1.0, 0.0}};
  const Vec3d plane_n{{0.0, 0.0, 1.0}};
  m.constrain_to_line(1, line_dir);
  m.constrain_to_plane(2, plane_n);
  m.finalize();
  Solver<double> s(std::move(m));
  const Vec3d x0 = s.positions()[0], x1 = s.positions()[1], x2 = s.positions()[2];
  for (int step = 0; step < 50; ++step) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  EXPECT_EQ(std::memcmp(&s.positions()[0], &x0, sizeof(Vec3d)), 0);
  const Vec3d d1 = s.positions()[1] - x1;
  const Vec3d u = (1.0 / norm(line_dir)) * line_dir;
  EXPECT_LT(norm(d1 - dot(d1, u) * u), 1e-14);
  EXPECT_GT(norm(d1), 1e-3);  // it did move along the line
  EXPECT_LT(std::abs(s.positions()[2][2] - x2[2]), 1e-15);
}

TEST(SolverConstraints, KinematicVerticesFollowTheirTargetsExactly) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(4, 2, 2, {{1.0, 0.25, 0.25}}), soft());
  for (Index v = 0; v < m.num_vertices(); ++v)
    if (m.rest_positions()[v][0] == 0.0) m.fix_vertex(v);
  m.finalize();
  Solver<double> s(std::move(m));
  const double h = 1.0 / 60.0;
  std::vector<Vec3d> X(s.positions().begin(), s.positions().end());
  for (int step = 1; step <= 30; ++step) {
    const double lift = 0.01 * step;
    for (Index v = 0; v < s.model().num_vertices(); ++v)
      if (s.model().constraints()[v] == VertexConstraint::fixed)
        s.set_kinematic_target(v, X[v] + Vec3d{{0.0, lift, 0.0}});
    ASSERT_TRUE(s.step(h).ok());
    for (Index v = 0; v < s.model().num_vertices(); ++v)
      if (s.model().constraints()[v] == VertexConstraint::fixed) {
        EXPECT_EQ(s.positions()[v][1], X[v][1] + lift);
        EXPECT_NEAR(s.velocities()[v][1], 0.01 / h, 1e-9);
      }
  }
}

// A tet cube resting on a penalty ground plane: the penetration stays below the bound k_c
// implies (the whole weight on one vertex: M g / k_c) and the cube does not drift.
TEST(SolverContact, CubeRestsOnGroundPlane) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}, {{0.0, 0.05, 0.0}}), soft(), "cube");
  const double k_c = 1e5;
  // ε_v = 1e-2: the soft cube's bottom spreads under its weight and, with smoothed friction,
  // settles within the 5 s waited here; at the default 1e-3 it settles ten times slower.
  m.add_plane({{0, 0, 0}}, {{0, 1, 0}}, k_c, 0.5, 1e-2);
  m.finalize();
  double M = 0;
  for (double mi : m.masses()) M += mi;
  Solver<double> s(std::move(m));
  s.settings().iterations = 20;
  const double bound = M * 9.81 / k_c;
  double x_settled = 0;
  for (int step = 0; step < 600; ++step) {
    const auto r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok()) << r.message;
    if (step == 299) x_settled = s.positions()[0][0];
    if (step >= 120) {
      for (const auto& p : s.positions()) EXPECT_GT(p[1], -bound);
      EXPECT_GT(r.active_plane_contacts, 0);
    }
  }
  EXPECT_NEAR(s.positions()[0][0], x_settled, 1e-5) << "drift along the ground";
  double vmax = 0;
  for (const auto& v : s.velocities()) vmax = std::max(vmax, norm(v));
  EXPECT_LT(vmax, 1e-3);
}

// Rayleigh damping acts on deformation only: a rigid free fall is the same with and without.
TEST(SolverDamping, DoesNotSlowRigidFreeFall) {
  auto fall = [](double k_d) {
    SolidMaterial mat = soft();
    mat.damping = k_d;
    Model<double> m;
    m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}), mat);
    m.finalize();
    Solver<double> s(std::move(m));
    // Converge each step: the damped system is stiffer ((1 + k_d/h) K), so with few sweeps
    // the first step (initial guess x^t + h v^t) would differ by iteration error alone.
    s.settings().iterations = 500;
    s.settings().residual_tolerance = 1e-12;
    for (int step = 0; step < 60; ++step) EXPECT_TRUE(s.step(1.0 / 60.0).ok());
    Vec3d com = Vec3d::zero();
    double M = 0;
    for (Index i = 0; i < s.model().num_vertices(); ++i) {
      com += s.model().masses()[i] * s.positions()[i];
      M += s.model().masses()[i];
    }
    return (1.0 / M) * com;
  };
  const Vec3d a = fall(0.0), b = fall(0.05);
  EXPECT_LT(norm(a - b), 1e-9);
  EXPECT_LT(a[1], -4.0);  // it did fall (≈ −½ g t² = −4.9 m)
}

TEST(SolverErrors, NonFiniteIsReportedWithTheVertexAndStateRestored) {
  Solver<double> s(fixtures::clamped_beam<double>(4, 2, 2, {{1.0, 0.25, 0.25}}, soft()));
  std::vector<Vec3d> v(s.model().num_vertices(), Vec3d::zero());
  const Index bad = s.model().num_vertices() - 1;
  v[bad] = Vec3d{{1e308, 0.0, 0.0}};
  s.set_velocities(v);
  const std::vector<Vec3d> x0(s.positions().begin(), s.positions().end());
  const auto r = s.step(1.0 / 60.0);
  EXPECT_EQ(r.status, StepStatus::non_finite);
  EXPECT_NE(r.message.find("vertex"), std::string::npos) << r.message;
  EXPECT_EQ(hash_positions<double>(s.positions()), hash_positions<double>(x0));
  EXPECT_EQ(s.velocities()[bad][0], 1e308);
}

TEST(SolverErrors, BadInputIsRejectedWithAMessage) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(2, 1, 1, {{1.0, 0.5, 0.5}}), soft());
  EXPECT_THROW(Solver<double>{m}, InvalidInput);  // not finalized
  m.finalize();
  Solver<double> s(m);
  EXPECT_THROW(s.step(-1.0), InvalidInput);
  EXPECT_THROW(s.step(std::nan("")), InvalidInput);
  try {
    s.set_kinematic_target(0, Vec3d::zero());
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("not fixed"), std::string::npos) << e.what();
  }
  EXPECT_THROW(s.set_kinematic_target(1000, Vec3d::zero()), InvalidInput);
  std::vector<Vec3d> x(s.positions().begin(), s.positions().end());
  x[3][1] = std::nan("");
  try {
    s.set_positions(x);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 3"), std::string::npos) << e.what();
  }
  SolidMaterial bad = soft();
  bad.poisson_ratio = 0.5;
  Model<double> m2;
  try {
    m2.add_tet_mesh(make_tet_box(1, 1, 1, {{1, 1, 1}}), bad, "jelly");
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("poisson_ratio"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("jelly"), std::string::npos) << e.what();
  }
  EXPECT_THROW(m2.add_plane({{0, 0, 0}}, {{0, 0, 0}}), InvalidInput);
  EXPECT_THROW(m2.add_plane({{0, 0, 0}}, {{0, 1, 0}}, std::nan("")), InvalidInput);
  std::vector<std::array<Index, 2>> e{{0, 99}};
  EXPECT_THROW(m2.add_springs(e, 10.0), InvalidInput);
}

TEST(SolverColoring, BuilderScenesAreValidlyColored) {
  for (int which = 0; which < 4; ++which) {
    Model<double> m;
    if (which == 0) m.add_tet_mesh(make_tet_box(6, 5, 4, {{1, 1, 1}}), soft());
    if (which == 1) m.add_tet_mesh(make_tet_ball(0.5, 6), soft());
    if (which == 2) m.add_spring_mesh(make_spring_chain(20, 0.1), 0.1, 100.0);
    if (which == 3) {
      const TriMesh cloth = make_cloth_grid(8, 8, 1.0, 1.0);
      SpringMesh sm;
      sm.X = cloth.X;
      for (const auto& t : cloth.tris)
        for (int k = 0; k < 3; ++k) sm.edges.push_back({t[k], t[(k + 1) % 3]});
      // duplicate edges are fine for the graph; springs are added once per triangle side
      m.add_spring_mesh(sm, 0.01, 100.0);
    }
    m.finalize();
    std::string why;
    EXPECT_TRUE(is_valid_coloring(m.vertex_graph(), m.coloring(), &why)) << which << ": " << why;
    if (which == 0 || which == 1) {
      EXPECT_GE(m.coloring().num_colors(), 4);
      EXPECT_LE(m.coloring().num_colors(), 12);
    }
    if (which == 2) {
      EXPECT_EQ(m.coloring().num_colors(), 2);
    }
  }
}

// Two end groups of a beam rotated in opposite directions about the beam axis: every driven
// vertex is exactly where its transform puts it.
TEST(SolverConstraints, KinematicGroupsFollowTheirRigidMotion) {
  Model<double> m;
  const TetMesh mesh = make_tet_box(8, 2, 2, {{1.0, 0.2, 0.2}});
  m.add_tet_mesh(mesh, soft());
  std::vector<Index> left, right;
  for (Index v = 0; v < m.num_vertices(); ++v) {
    if (mesh.X[v][0] == 0.0) left.push_back(v);
    if (mesh.X[v][0] == 1.0) right.push_back(v);
  }
  RigidMotion twist_l, twist_r;
  twist_l.pivot = twist_r.pivot = Vec3d{{0.5, 0.1, 0.1}};
  twist_l.axis = twist_r.axis = Vec3d{{1.0, 0.0, 0.0}};
  twist_l.angular_velocity = 1.0;
  twist_r.angular_velocity = -1.0;
  twist_r.linear_velocity = Vec3d{{0.05, 0.0, 0.0}};
  m.add_kinematic_group(left, twist_l);
  m.add_kinematic_group(right, twist_r);
  m.finalize();
  Solver<double> s(std::move(m));
  s.settings().gravity = Vec3d::zero();
  const double h = 1.0 / 60.0;
  for (int step = 1; step <= 60; ++step) {
    ASSERT_TRUE(s.step(h).ok());
    for (Index v : left) EXPECT_EQ(norm(s.positions()[v] - twist_l.at(mesh.X[v], s.time())), 0.0);
    for (Index v : right) EXPECT_EQ(norm(s.positions()[v] - twist_r.at(mesh.X[v], s.time())), 0.0);
  }
  EXPECT_NEAR(s.time(), 1.0, 1e-12);
  // The middle of the beam lags behind the ends: it is twisted, not rotated rigidly.
  double mid_y = 0;
  for (Index v = 0; v < s.model().num_vertices(); ++v)
    if (std::abs(mesh.X[v][0] - 0.5) < 1e-9) mid_y = std::max(mid_y, std::abs(s.positions()[v][1] - mesh.X[v][1]));
  EXPECT_LT(mid_y, 0.1);
  EXPECT_THROW(Model<double>().add_kinematic_group(left, twist_l), InvalidInput);
}

// A cube thrown at the walls of a world box stays inside it (up to the penalty depth).
TEST(SolverContact, WorldBoxKeepsABodyInside) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{0.4, 0.4, 0.4}}), soft(), "cube");
  const double k_c = 1e5;
  m.add_world_box({{0, 0, 0}}, {{1, 1, 1}}, k_c);
  m.finalize();
  double M = 0;
  for (double mi : m.masses()) M += mi;
  Solver<double> s(std::move(m));
  std::vector<Vec3d> v(s.model().num_vertices(), Vec3d{{4.0, 3.0, -5.0}});
  s.set_velocities(v);
  // Kinetic energy ½ M v² bounds the penalty energy ½ k_c d², so d <= v sqrt(M / k_c).
  const double bound = norm(v[0]) * std::sqrt(M / k_c);
  double worst = 0;
  for (int step = 0; step < 300; ++step) {
    ASSERT_TRUE(s.step(1.0 / 120.0).ok());
    for (const auto& p : s.positions())
      for (int a = 0; a < 3; ++a) worst = std::max({worst, -p[a], p[a] - 1.0});
  }
  EXPECT_LT(worst, bound);
  EXPECT_GT(worst, 0.0);  // it did hit a wall
}

// With damped elements the line search judges a step by the damping's frozen-K⁺ quadratic
// too (docs/method.md §2, §3): the damped update's Newton step of G_i plus that quadratic is
// accepted, so a line-searched run reaches the same damped implicit Euler step as a plain one.
// Judged by G_i alone it would refuse the steps where the damping pulls against the elastic
// descent and stall away from it.
TEST(SolverDescent, LineSearchSeesTheDamping) {
  auto run = [](bool line_search) {
    SolidMaterial mat = soft(1e5);
    mat.damping = 0.2;  // strong: k_d/h = 12 times the stiffness
    SolverSettings st;
    st.iterations = 400;
    st.line_search = line_search;
    st.initialization = Initialization::inertial_target;
    Solver<double> s(fixtures::clamped_beam<double>(6, 2, 2, {{1.0, 0.2, 0.2}}, mat), st);
    std::vector<Vec3d> v(s.positions().size(), Vec3d{{0.0, -2.0, 0.5}});  // a fast start
    s.set_velocities(v);
    const auto r = s.step(1.0 / 60.0);
    EXPECT_TRUE(r.ok()) << r.message;
    return std::vector<Vec3d>(s.positions().begin(), s.positions().end());
  };
  const auto plain = run(false), searched = run(true);
  double worst = 0.0;
  for (std::size_t i = 0; i < plain.size(); ++i)
    worst = std::max(worst, norm(plain[i] - searched[i]));
  std::printf("damped step, line search against none: %.3g m apart\n", worst);
  EXPECT_LT(worst, 1e-9);
}
