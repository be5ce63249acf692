// An element type defined outside the library, as an engine would (docs/extending.md): a
// zero-rest-length tether of a vertex to a world anchor, E = ½ k ‖x − a‖². It goes into a
// Model/Solver through the element list and add_elements<E>(), and passes what the built-in
// types pass: finite-difference derivatives, the Newton reference's minimizer, statics against
// theory, the same bits for any thread count, and a clear error on bad elements. User types
// that state the traits of energy/traits.hpp take part in what they enable (collision_surface,
// tearing) as the built-in types do, and those that do not are left out of it.
#include <gtest/gtest.h>

#include <cmath>
#include <tuple>
#include <vector>

#include "fixtures/scenes.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/reference/newton.hpp"
#include "vbd/solver/solver.hpp"
#include "vbd/solver/surface.hpp"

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

// A built-in energy under a user type: the required interface forwarded, and no trait (a
// type deriving from it states its own).
template <typename Base>
struct Forward {
  using Real = typename Base::Real;
  using Vec3 = typename Base::Vec3;
  using Mat3 = typename Base::Mat3;
  using Element = typename Base::Element;
  static constexpr int VERTICES = Base::VERTICES;
  VBD_HD static Real energy(const Element& e, const Vec3* x) { return Base::energy(e, x); }
  VBD_HD static void gradient(const Element& e, const Vec3* x, Vec3* g) { Base::gradient(e, x, g); }
  VBD_HD static void hessian_block(const Element& e, const Vec3* x, int i, int j, Mat3& H) {
    Base::hessian_block(e, x, i, j, H);
  }
  template <bool PROJECT>
  VBD_HD static void accumulate(const Element& e, const Vec3* x, int i, Vec3& f, Mat3& H) {
    Base::template accumulate<PROJECT>(e, x, i, f, H);
  }
  VBD_HD static void damping(const Element& e, const Vec3* x, int i, const Vec3* d, Vec3& Kd,
                             Mat3& Kii) {
    Base::damping(e, x, i, d, Kd, Kii);
  }
};

// A user tet and a user triangle that bound bodies (SURFACE), a user tet ahead of the other
// tets (SURFACE_ORDER), and a user triangle that states no TEAR: never torn.
struct UserTet : Forward<vbd::StVKTet<double>> {
  static constexpr const char* NAME = "user_tet";
  static constexpr vbd::SurfaceKind SURFACE = vbd::SurfaceKind::tetrahedron;
};
struct UserEarlyTet : Forward<vbd::StableNeoHookeanTet<double>> {
  static constexpr const char* NAME = "user_early_tet";
  static constexpr vbd::SurfaceKind SURFACE = vbd::SurfaceKind::tetrahedron;
  static constexpr int SURFACE_ORDER = -1;
};
struct UserSheet : Forward<vbd::StVKMembrane<double>> {
  static constexpr const char* NAME = "user_sheet";
  static constexpr vbd::SurfaceKind SURFACE = vbd::SurfaceKind::triangle;
  static constexpr bool RIGID_INVARIANT = true;
};
static_assert(vbd::ForceElement<UserSheet> && vbd::ForceElement<UserTet>);
static_assert(vbd::tear_role<UserSheet>() == vbd::TearRole::none);
static_assert(vbd::tear_role<Tether<double>>() == vbd::TearRole::none &&
              vbd::surface_kind<Tether<double>>() == vbd::SurfaceKind::none &&
              vbd::surface_order<Tether<double>>() == 0);

// A user triangle type that tears (TEAR = triangle and its two hooks): the StVK membrane's
// energy and records (derived from it), under a type the library does not know.
struct TearableSheet : vbd::StVKMembrane<double> {
  static constexpr const char* NAME = "tearable_sheet";
  static constexpr vbd::SurfaceKind SURFACE = vbd::SurfaceKind::triangle;
  static constexpr vbd::TearRole TEAR = vbd::TearRole::triangle;
  static double max_stretch_squared(const Element& e, const Vec3* x) {
    return vbd::detail::membrane_max_stretch_squared(e.Dm_inv, x);
  }
  static double rest_area(const Element& e) { return e.area; }
};
static_assert(vbd::TearableTriangle<TearableSheet> && !vbd::TearableTriangle<UserSheet>);

// A model of the element list Types with the vertices, masses, pins and kinematic groups of
// `from` (one body), to which the caller adds the elements.
template <typename Types>
vbd::Model<double, Types> same_vertices(const vbd::Model<double>& from) {
  vbd::Model<double, Types> m;
  const std::vector<vbd::Vec3d> X(from.rest_positions().begin(), from.rest_positions().end());
  const std::vector<double> mass(from.masses().begin(), from.masses().end());
  m.add_vertices(X, mass);
  std::vector<char> grouped(X.size(), 0);
  for (const auto& g : from.kinematic_groups()) {
    m.add_kinematic_group(g.vertices, g.motion);
    for (Index v : g.vertices) grouped[std::size_t(v)] = 1;
  }
  for (Index v = 0; v < from.num_vertices(); ++v)
    if (from.constraints()[v] == vbd::VertexConstraint::fixed && !grouped[std::size_t(v)])
      m.fix_vertex(v);
  return m;
}

// A pulled cloth that tears (docs/method.md §8), as in test_tearing.cpp.
vbd::Model<double> tearing_cloth() {
  vbd::ClothMaterial mat;
  mat.youngs_modulus = 1e6;
  mat.thickness = 1e-3;
  mat.areal_density = 0.2;
  mat.tear_stretch = 1.3;
  return vbd::fixtures::pulled_cloth(12, mat);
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

// collision_surface reads SURFACE and SURFACE_ORDER, not type names: user tets and triangles
// (one of the tet types ordered first, as the stable Neo-Hookean tet is) give the built-in
// model's surface, face for face; the tether (no SURFACE) adds nothing.
TEST(ExternalElement, UserTypesBoundBodiesThroughTheirSurfaceTrait) {
  vbd::Model<double> builtin;
  vbd::SolidMaterial stvk, snh;
  stvk.model = vbd::SolidModel::stvk;
  snh.model = vbd::SolidModel::stable_neo_hookean;
  builtin.add_tet_mesh(vbd::make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{0.0, 0.0, 0.0}}), stvk);
  builtin.add_tet_mesh(vbd::make_tet_box(2, 1, 2, {{0.2, 0.1, 0.2}}, {{0.0, 0.5, 0.0}}), snh);
  builtin.add_cloth(vbd::make_cloth_grid(3, 3, 0.4, 0.4), vbd::ClothMaterial{});
  builtin.finalize();
  ASSERT_FALSE(builtin.block<vbd::StVKTet<double>>().empty());
  ASSERT_FALSE(builtin.block<vbd::StableNeoHookeanTet<double>>().empty());

  using Types = std::tuple<Tether<double>, UserTet, UserEarlyTet, UserSheet>;
  auto user = same_vertices<Types>(builtin);
  user.add_elements<UserTet>(builtin.block<vbd::StVKTet<double>>().elements);
  user.add_elements<UserEarlyTet>(builtin.block<vbd::StableNeoHookeanTet<double>>().elements);
  user.add_elements<UserSheet>(builtin.block<vbd::StVKMembrane<double>>().elements);
  const std::vector<Tether<double>::Element> tethers = {{{0}, {{0.0, 0.0, 0.0}}, 10.0, 0.0}};
  user.add_elements<Tether<double>>(tethers);
  user.finalize();

  std::vector<std::array<Index, 3>> expected, got;
  std::vector<Index> expected_bodies, got_bodies;
  vbd::collision_surface(builtin, expected, expected_bodies);
  vbd::collision_surface(user, got, got_bodies);
  ASSERT_FALSE(expected.empty());
  EXPECT_EQ(got, expected);
  EXPECT_EQ(got_bodies, expected_bodies);
  // The triangles come first, then the tets' faces, the early tets' leading: the first face
  // is on the second box.
  const std::size_t first_face = builtin.block<vbd::StVKMembrane<double>>().elements.size();
  ASSERT_LT(first_face, got.size());
  const auto& second = builtin.bodies()[1];
  EXPECT_GE(got[first_face][0], second.first_vertex);
  EXPECT_LT(got[first_face][0], second.first_vertex + second.num_vertices);
}

// Tearing reads TEAR and its hooks: a user triangle type that states them tears as the StVK
// membrane does, the same triangles at the same steps and the same bits.
TEST(ExternalElement, AUserTriangleTypeWithTheTearTraitTearsAsTheMembranes) {
  vbd::Model<double> builtin = tearing_cloth();
  using Types = std::tuple<TearableSheet, vbd::DihedralBending<double>>;
  static_assert(vbd::Model<double, Types>::can_tear);
  auto user = same_vertices<Types>(builtin);
  const auto& membranes = builtin.block<vbd::StVKMembrane<double>>();
  user.add_elements<TearableSheet>(membranes.elements);
  user.add_elements<vbd::DihedralBending<double>>(builtin.block<vbd::DihedralBending<double>>().elements);
  std::get<vbd::ElementBlock<TearableSheet>>(user.blocks()).tear_stretch = membranes.tear_stretch;
  user.finalize();
  ASSERT_TRUE(user.has_tearing());

  vbd::Solver<double> a(std::move(builtin));
  vbd::Solver<double, Types> b(std::move(user));
  a.settings().gravity = b.settings().gravity = vbd::Vec3d::zero();
  Index torn = 0;
  for (int step = 0; step < 90; ++step) {
    const auto ra = a.step(1.0 / 60.0), rb = b.step(1.0 / 60.0);
    ASSERT_TRUE(ra.ok() && rb.ok()) << ra.message << rb.message;
    ASSERT_EQ(rb.torn_elements, ra.torn_elements) << "step " << step;
    ASSERT_EQ(rb.split_vertices, ra.split_vertices) << "step " << step;
    torn += ra.torn_elements;
    ASSERT_EQ(b.positions().size(), a.positions().size());
    for (std::size_t i = 0; i < a.positions().size(); ++i)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(b.positions()[i][c], a.positions()[i][c]) << "step " << step << ", vertex " << i;
  }
  EXPECT_GT(torn, 0) << "the cloth did not tear";
  EXPECT_EQ(b.model().block<TearableSheet>().elements.size(),
            a.model().block<vbd::StVKMembrane<double>>().elements.size());
  EXPECT_EQ(b.model().block<vbd::DihedralBending<double>>().elements.size(),
            a.model().block<vbd::DihedralBending<double>>().elements.size());
}

// A triangle type without TEAR is never torn, thresholds or not, even in a list that holds a
// tearable type: it keeps its elements and its vertices under the same pull.
TEST(ExternalElement, ATypeWithoutTheTearTraitIsNotTorn) {
  vbd::Model<double> builtin = tearing_cloth();
  using Types = std::tuple<TearableSheet, UserSheet, vbd::DihedralBending<double>>;
  static_assert(vbd::Model<double, Types>::can_tear);
  auto user = same_vertices<Types>(builtin);
  const auto& membranes = builtin.block<vbd::StVKMembrane<double>>();
  user.add_elements<UserSheet>(membranes.elements);
  user.add_elements<vbd::DihedralBending<double>>(builtin.block<vbd::DihedralBending<double>>().elements);
  std::get<vbd::ElementBlock<UserSheet>>(user.blocks()).tear_stretch = membranes.tear_stretch;
  user.finalize();
  EXPECT_FALSE(user.has_tearing());
  const std::size_t triangles = membranes.elements.size();
  const Index vertices = user.num_vertices();

  vbd::Solver<double, Types> s(std::move(user));
  s.settings().gravity = vbd::Vec3d::zero();
  for (int step = 0; step < 90; ++step) {
    const auto r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(r.torn_elements, 0);
    EXPECT_EQ(r.split_vertices, 0);
  }
  EXPECT_EQ(s.model().block<UserSheet>().elements.size(), triangles);
  EXPECT_EQ(s.model().num_vertices(), vertices);
}
