// An element type defined outside the library, as an engine would (docs/extending.md): a
// zero-rest-length tether of a vertex to a world anchor, E = ½ k ‖x − a‖². It goes into a
// Model/Solver through the element list and add_elements<E>(), and passes what the built-in
// types pass: finite-difference derivatives, the Newton reference's minimizer, statics against
// theory, the same bits for any thread count, and a clear error on bad elements.
#include <gtest/gtest.h>

#include <cmath>
#include <tuple>
#include <vector>

#include "vbd/mesh/builders.hpp"
#include "vbd/reference/newton.hpp"
#include "vbd/solver/solver.hpp"

namespace {

using vbd::Index;

template <typename RealT>
struct Tether {
  using Real = RealT;
  using Vec3 = vbd::Vec3T<Real>;
  using Mat3 = vbd::Mat3T<Real>;
  static constexpr int VERTICES = 1;
  static constexpr const char* NAME = "tether";
  struct Element {
    Index v[1];
    Vec3 anchor;
    Real k;    // N/m
    Real k_d;  // Rayleigh damping (s): a damper to the world
  };
  // Model::add_elements asks this of every element.
  static const char* check(const Element& e) {
    if (!(e.k >= Real(0)) || !std::isfinite(double(e.k))) return "stiffness k must be finite and >= 0";
    if (!all_finite(e.anchor)) return "anchor must be finite";
    if (!(e.k_d >= Real(0))) return "damping k_d must be >= 0";
    return nullptr;
  }
  VBD_HD static Real energy(const Element& e, const Vec3* x) {
    return Real(0.5) * e.k * vbd::squared_norm(x[0] - e.anchor);
  }
  VBD_HD static void gradient(const Element& e, const Vec3* x, Vec3* g) {
    g[0] = e.k * (x[0] - e.anchor);
  }
  VBD_HD static void hessian_block(const Element& e, const Vec3*, int, int, Mat3& H) {
    H = Mat3::zero();
    vbd::add_diagonal(H, e.k);
  }
  template <bool PROJECT>
  VBD_HD static void accumulate(const Element& e, const Vec3* x, int, Vec3& f, Mat3& H) {
    f -= e.k * (x[0] - e.anchor);
    vbd::add_diagonal(H, e.k);  // PSD already
  }
  // K⁺ = k I: the tether is anchored to the world, so a translation is real motion here.
  VBD_HD static void damping(const Element& e, const Vec3*, int, const Vec3* d, Vec3& Kd, Mat3& Kii) {
    Kd = e.k * d[0];
    Kii = Mat3::zero();
    vbd::add_diagonal(Kii, e.k);
  }
};
static_assert(vbd::ForceElement<Tether<double>>);

// The built-in six and the tether; and a list that drops every built-in type but springs.
using WithTether = decltype(std::tuple_cat(vbd::ElementTypes<double>{},
                                           std::tuple<Tether<double>>{}));
using SpringsAndTethers = std::tuple<vbd::Spring<double>, Tether<double>>;

// A soft tet box held up by tethers of its top vertices to where they rest.
vbd::Model<double, WithTether> tethered_box(double k_d) {
  vbd::Model<double, WithTether> m;
  vbd::SolidMaterial s;
  s.youngs_modulus = 2e5;
  s.damping = k_d;
  const auto mesh = vbd::make_tet_box(4, 2, 2, {{0.4, 0.2, 0.2}}, {{0.0, 1.0, 0.0}});
  m.add_tet_mesh(mesh, s);
  std::vector<Tether<double>::Element> tethers;
  for (Index v = 0; v < Index(mesh.X.size()); ++v)
    if (mesh.X[v][1] > 1.19) tethers.push_back({{v}, mesh.X[v], 2e3, k_d});
  m.add_elements<Tether<double>>(tethers);
  m.finalize();
  return m;
}

}  // namespace

TEST(ExternalElement, DerivativesMatchFiniteDifferences) {
  using E = Tether<double>;
  const E::Element e{{0}, {{0.1, -0.2, 0.3}}, 750.0, 0.0};
  const vbd::Vec3d x0{{0.4, 0.25, -0.6}};
  vbd::Vec3d g[1];
  E::gradient(e, &x0, g);
  vbd::Mat3d H;
  E::hessian_block(e, &x0, 0, 0, H);
  vbd::Vec3d f = vbd::Vec3d::zero();
  vbd::Mat3d Ha = vbd::Mat3d::zero();
  E::accumulate<false>(e, &x0, 0, f, Ha);
  const double eps = 1e-6;
  for (int k = 0; k < 3; ++k) {
    vbd::Vec3d xp = x0, xm = x0;
    xp[k] += eps;
    xm[k] -= eps;
    EXPECT_NEAR((E::energy(e, &xp) - E::energy(e, &xm)) / (2 * eps), g[0][k], 1e-6);
    EXPECT_EQ(f[k], -g[0][k]);
    vbd::Vec3d gp[1], gm[1];
    E::gradient(e, &xp, gp);
    E::gradient(e, &xm, gm);
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR((gp[0][r] - gm[0][r]) / (2 * eps), H(r, k), 1e-6);
      EXPECT_EQ(Ha(r, k), H(r, k));
    }
  }
}

// One step of the tethered box, converged by VBD sweeps, is the Newton reference's minimizer
// of the same G (tether energy included): the solver treats the new type as its own.
TEST(ExternalElement, VertexBlockDescentConvergesToTheNewtonMinimizer) {
  vbd::SolverSettings set;
  set.iterations = 400;
  set.residual_tolerance = 0.0;
  vbd::Solver<double, WithTether> solver(tethered_box(0.0), set);
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(solver.step(1.0 / 60.0).ok());
  solver.begin_step(1.0 / 60.0);
  const auto newton = vbd::newton_minimize(solver);
  ASSERT_TRUE(newton.converged);
  for (int k = 0; k < set.iterations; ++k) ASSERT_TRUE(solver.sweep());
  double worst = 0.0;
  for (std::size_t i = 0; i < newton.x.size(); ++i)
    worst = std::max(worst, vbd::norm(solver.positions()[i] - newton.x[i]));
  EXPECT_LT(worst, 1e-8) << "VBD and Newton disagree on the tethered box's step";
  EXPECT_TRUE(solver.end_step().ok());
}

// A tethered point mass under gravity settles where the tether carries its weight,
// x = a + m g / k, at the default settings, with the tether's own damping; the sole other
// type of its element list is springs (none here).
TEST(ExternalElement, ATetheredMassSettlesWhereTheTetherCarriesItsWeight) {
  vbd::Model<double, SpringsAndTethers> m;
  const std::vector<vbd::Vec3d> X = {{{0.0, 0.0, 0.0}}};
  const std::vector<double> mass = {0.5};
  m.add_vertices(X, mass);
  const std::vector<Tether<double>::Element> t = {{{0}, {{0.0, 0.0, 0.0}}, 100.0, 0.05}};
  m.add_elements<Tether<double>>(t);
  m.finalize();
  vbd::Solver<double, SpringsAndTethers> solver(std::move(m));
  for (int k = 0; k < 600; ++k) ASSERT_TRUE(solver.step(1.0 / 60.0).ok());
  const double expected = -0.5 * 9.81 / 100.0;  // default gravity (0, −9.81, 0)
  EXPECT_NEAR(solver.positions()[0][1], expected, 1e-6 * std::abs(expected));
  EXPECT_NEAR(solver.velocities()[0][1], 0.0, 1e-6);
}

TEST(ExternalElement, SameBitsForAnyThreadCount) {
  std::vector<vbd::Vec3d> x[2];
  for (const int threads : {1, 2}) {
    vbd::set_num_threads(threads);
    vbd::Solver<double, WithTether> solver(tethered_box(0.02));
    for (int k = 0; k < 20; ++k) ASSERT_TRUE(solver.step(1.0 / 60.0).ok());
    x[threads - 1].assign(solver.positions().begin(), solver.positions().end());
  }
  vbd::set_num_threads(2);
  for (std::size_t i = 0; i < x[0].size(); ++i)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(x[0][i][c], x[1][i][c]) << "vertex " << i;
}

TEST(ExternalElement, BadElementsAreRefusedWithTheirIndex) {
  vbd::Model<double, SpringsAndTethers> m;
  const std::vector<vbd::Vec3d> X = {{{0.0, 0.0, 0.0}}, {{1.0, 0.0, 0.0}}};
  const std::vector<double> mass = {1.0, 1.0};
  m.add_vertices(X, mass);
  auto refused = [&](const Tether<double>::Element& bad, const char* expected) {
    const std::vector<Tether<double>::Element> els = {{{0}, {{0.0, 0.0, 0.0}}, 1.0, 0.0}, bad};
    try {
      m.add_elements<Tether<double>>(els);
      ADD_FAILURE() << "accepted: " << expected;
    } catch (const vbd::InvalidInput& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("tether element 1"), std::string::npos) << msg;
      EXPECT_NE(msg.find(expected), std::string::npos) << msg;
    }
  };
  refused({{7}, {{0.0, 0.0, 0.0}}, 1.0, 0.0}, "out of range");
  refused({{1}, {{0.0, 0.0, 0.0}}, -3.0, 0.0}, "stiffness");
  refused({{1}, {{0.0, std::nan(""), 0.0}}, 1.0, 0.0}, "anchor");
  EXPECT_TRUE(m.block<Tether<double>>().empty()) << "a refused call must add nothing";
}
