// What an engine uses between steps: drag, energy / momentum / bounds queries per body,
// moving planes, colliders moved as rigid bodies (with CCD against their motion), disabled
// colliders and the contact list. At the default settings (20 sweeps, adaptive guess).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "fixtures/contact_fixtures.hpp"
#include "fixtures/scenes.hpp"
#include "vbd/core/pose.hpp"
#include "vbd/reference/newton.hpp"

using namespace vbd;

namespace {

constexpr double kH = 1.0 / 60.0;

SolidMaterial solid(double E, double damping = 0.0) {
  SolidMaterial m;
  m.youngs_modulus = E;
  m.poisson_ratio = 0.3;
  m.density = 1000.0;
  m.damping = damping;
  return m;
}

std::shared_ptr<const Model<double>> falling_box(double E = 1e6) {
  auto m = std::make_shared<Model<double>>();
  m->add_tet_mesh(make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}, {{0.0, 1.0, 0.0}}), solid(E), "box");
  m->finalize();
  return m;
}

// A closed axis-aligned box surface (12 outward triangles) of half extents `half` centred at
// the origin: a collider in its local frame (make_box_surface, the library's builder).
void box_surface(const Vec3d& half, std::vector<Vec3d>& X, std::vector<std::array<Index, 3>>& T) {
  TriMesh m = make_box_surface(-half, half);
  X = std::move(m.X);
  T = std::move(m.tris);
}

std::shared_ptr<ContactSet<double>> contacts_for(Solver<double>& s, const ContactParams& p) {
  return fixtures::contact_set_for(s, p);
}

}  // namespace

// ---- drag ----------------------------------------------------------------------------------

// Implicit Euler with drag −c m v: a free body's momentum follows P ← (P + h M g)/(1 + c h)
// exactly (internal forces sum to zero), so its velocity tends to the terminal g / c. At the
// default 20 sweeps, over 10 s of fall.
TEST(Drag, FreeFallFollowsTheImplicitDragRecurrence) {
  const double c = 1.5;
  SolverSettings st;
  st.drag = c;
  Solver<double> s(falling_box(), st);
  const double M = s.momentum().mass;
  double v = 0.0;  // the recurrence for v_y
  double worst = 0.0;
  for (int k = 0; k < 600; ++k) {
    const auto r = s.step(kH);
    ASSERT_TRUE(r.ok()) << r.message;
    v = (v + kH * -9.81) / (1.0 + c * kH);
    const Momentum p = s.momentum();
    worst = std::max(worst, std::abs(p.linear[1] / M - v) / std::abs(v));
    ASSERT_LT(std::abs(p.linear[0]) + std::abs(p.linear[2]), 1e-9 * M * std::abs(v)) << "step " << k;
  }
  std::printf("drag c = %g: worst relative error of the fall speed %.3g; final %.6g m/s, "
              "terminal %.6g m/s\n", c, worst, v, -9.81 / c);
  EXPECT_LT(worst, 1e-6);
  EXPECT_NEAR(v, -9.81 / c, 1e-3);  // within 10 s the recurrence reaches the terminal speed
}

// Drag is exact in implicit Euler: the step is the minimizer of the drag-augmented incremental
// potential, so a converged solve matches the Newton reference with the folded inertia
// (y' = x^t + (y − x^t)/(1 + c h), weight (1 + c h)/h², i.e. h' = h / sqrt(1 + c h)). One step
// of a pinned, swinging spring chain from a moving state.
TEST(Drag, ConvergedStepMatchesNewtonOnTheFoldedInertia) {
  const double c = 4.0;
  Model<double> m;
  m.add_spring_mesh(make_spring_chain(8, 0.1, {{0.0, 1.0, 0.0}}), 0.05, 500.0);
  m.fix_vertex(0);
  m.finalize();
  SolverSettings st;
  st.drag = c;
  st.iterations = 5000;
  st.residual_tolerance = 1e-12;
  st.chebyshev = false;
  Solver<double> s(std::move(m), st);
  std::vector<Vec3d> v(s.positions().size());
  for (std::size_t i = 1; i < v.size(); ++i) v[i] = {{1.0 + 0.1 * double(i), 0.5, -0.2}};
  s.set_velocities(v);
  const std::vector<Vec3d> x0(s.positions().begin(), s.positions().end());
  std::vector<Vec3d> y(x0.size());
  const double s_drag = 1.0 + c * kH;
  for (std::size_t i = 0; i < y.size(); ++i)
    y[i] = x0[i] + (1.0 / s_drag) * (kH * v[i] + (kH * kH) * st.gravity);
  const auto r = s.step(kH);
  ASSERT_TRUE(r.ok()) << r.message;
  NewtonReference<double> newton(s.model(), y, kH / std::sqrt(s_drag));
  const auto ref = newton.solve(x0);
  ASSERT_TRUE(ref.converged);
  double err = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    err = std::max(err, norm(s.positions()[i] - ref.x[i]));
    scale = std::max(scale, norm(ref.x[i] - x0[i]));
  }
  EXPECT_LT(err, 1e-8 * scale) << "max deviation " << err << " m of a step of " << scale << " m";
}

TEST(Drag, RejectsNegativeOrNonFinite) {
  for (double bad : {-1.0, std::nan(""), 1e7}) {
    SolverSettings st;
    st.drag = bad;
    Solver<double> s(falling_box(), st);
    try {
      s.step(kH);
      FAIL() << "drag " << bad << " accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("drag"), std::string::npos) << e.what();
    }
  }
}

// ---- queries -------------------------------------------------------------------------------

// Implicit Euler free fall loses exactly ½ M h² ‖g‖² of kinetic + gravity energy per step
// (v ← v + h g, x ← x + h v: ΔK = M h g·v + ½ M h²g², ΔU = −M h g·v − M h² g²). The energy
// query sees it, at the default settings, with a stiff body that does not deform.
TEST(Queries, FreeFallEnergyLossIsImplicitEulers) {
  Solver<double> s(falling_box(1e7));
  const double M = s.momentum().mass;
  double e_prev = s.energy().total();
  const double expected = -0.5 * M * kH * kH * 9.81 * 9.81;
  for (int k = 0; k < 60; ++k) {
    ASSERT_TRUE(s.step(kH).ok());
    const MechanicalEnergy e = s.energy();
    EXPECT_NEAR(e.total() - e_prev, expected, 1e-6 * std::abs(expected)) << "step " << k;
    EXPECT_LT(e.elastic, 1e-9 * e.kinetic + 1e-12);
    EXPECT_EQ(e.planes, 0.0);
    EXPECT_EQ(e.contact, 0.0);
    e_prev = e.total();
  }
  EXPECT_NEAR(s.energy().kinetic, 0.5 * M * std::pow(60 * kH * 9.81, 2), 1e-6 * M);
}

// Two bodies: per-body queries partition the whole (no element spans two bodies), each
// body's box holds exactly its vertices, and an out-of-range body is refused.
TEST(Queries, PerBodyQueriesPartitionTheModel) {
  auto m = std::make_shared<Model<double>>();
  const BodyHandle left = m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{0.0, 1.0, 0.0}}),
                                          solid(1e5), "left");
  const Index a = left.first_vertex;
  EXPECT_EQ(left.body, 0);
  EXPECT_EQ(left.num_vertices, 27);
  ClothMaterial cm;
  cm.youngs_modulus = 1e4;
  const BodyHandle right = m->add_cloth(make_cloth_grid(4, 4, 0.4, 0.4, {{1.0, 1.0, 0.0}}), cm, "right");
  const Index b = right.first_vertex;
  EXPECT_EQ(right.body, 1);
  EXPECT_EQ(right.first_vertex, 27);
  EXPECT_EQ(right.num_vertices, 25);
  EXPECT_EQ(right.vertex(24), 27 + 24);
  m->fix_vertex(b);  // a pinned corner: the cloth swings, the box falls
  m->finalize();
  ASSERT_EQ(m->num_bodies(), 2);
  EXPECT_EQ(m->bodies()[0].name, "left");
  EXPECT_EQ(m->bodies()[1].name, "right");
  EXPECT_EQ(m->bodies()[0].first_vertex, a);
  EXPECT_EQ(m->bodies()[1].first_vertex, b);
  EXPECT_EQ(m->bodies()[0].num_vertices + m->bodies()[1].num_vertices, m->num_vertices());
  Solver<double> s(m);
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(s.step(kH).ok());
  const MechanicalEnergy all = s.energy(), e0 = s.energy(0), e1 = s.energy(1);
  EXPECT_NEAR(e0.kinetic + e1.kinetic, all.kinetic, 1e-12 * all.kinetic);
  EXPECT_NEAR(e0.elastic + e1.elastic, all.elastic, 1e-12 * all.elastic + 1e-15);
  EXPECT_NEAR(e0.gravity + e1.gravity, all.gravity, 1e-12 * std::abs(all.gravity));
  EXPECT_GT(e1.elastic, 0.0);  // the hanging cloth stretches
  const Momentum p = s.momentum(), p0 = s.momentum(0), p1 = s.momentum(1);
  EXPECT_NEAR(p0.mass + p1.mass, p.mass, 1e-12 * p.mass);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(p0.linear[c] + p1.linear[c], p.linear[c], 1e-12);
  // the angular momentum about the whole's center splits into the bodies' about that point
  const Vec3d L = p0.angular_about(p.center_of_mass) + p1.angular_about(p.center_of_mass);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(L[c], p.angular[c], 1e-10);
  for (Index body = 0; body < 2; ++body) {
    const BoundingBox box = s.bounds(body);
    ASSERT_FALSE(box.empty());
    const auto& r = m->bodies()[body];
    for (Index i = 0; i < m->num_vertices(); ++i) {
      const bool mine = i >= r.first_vertex && i < r.first_vertex + r.num_vertices;
      bool inside = true;
      for (int c = 0; c < 3; ++c)
        inside = inside && s.positions()[i][c] >= box.lo[c] && s.positions()[i][c] <= box.hi[c];
      if (mine) {
        EXPECT_TRUE(inside) << "vertex " << i << " outside its body's box";
      }
    }
  }
  EXPECT_LT(s.bounds(0).hi[0], s.bounds(1).lo[0]);  // apart
  EXPECT_THROW(s.energy(2), InvalidInput);
  EXPECT_THROW(s.momentum(-2), InvalidInput);
}

// A free spinning body without gravity: linear momentum stays zero, and the angular momentum
// about the center of mass follows implicit Euler's. (Implicit Euler does not conserve it:
// L_{n+1} − L_n = h Σ m v_{n+1} × v_n, about −ω²h² L per step for a rigid spin.) The
// reference is the same solver converged (residual 1e-10), without and with drag.
TEST(Queries, SpinFollowsImplicitEulersAngularMomentum) {
  auto run = [](bool converged, double drag, std::vector<double>& L) {
    SolverSettings st;
    st.gravity = Vec3d{};
    st.drag = drag;
    if (converged) {
      st.iterations = 3000;
      st.residual_tolerance = 1e-10;
    }
    Solver<double> s(falling_box(1e6), st);
    const Momentum p0 = s.momentum();
    std::vector<Vec3d> v(s.positions().size());
    const Vec3d w{{0.0, 2.0, 1.0}};
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = cross(w, s.positions()[i] - p0.center_of_mass);
    s.set_velocities(v);
    L.assign(1, norm(s.momentum().angular));
    for (int k = 0; k < 60; ++k) {
      const auto r = s.step(kH);
      ASSERT_TRUE(r.ok()) << r.message;
      const Momentum p = s.momentum();
      ASSERT_LT(norm(p.linear), 1e-9 * p.mass) << "step " << k;
      L.push_back(norm(p.angular));
    }
  };
  std::vector<double> def, ref, def_drag, ref_drag;
  run(false, 0.0, def);
  run(true, 0.0, ref);
  run(false, 2.0, def_drag);
  run(true, 2.0, ref_drag);
  double worst = 0.0, worst_drag = 0.0;
  for (std::size_t k = 0; k < def.size(); ++k) {
    worst = std::max(worst, std::abs(def[k] - ref[k]) / ref[k]);
    worst_drag = std::max(worst_drag, std::abs(def_drag[k] - ref_drag[k]) / ref_drag[k]);
  }
  const double drag_ratio = (ref_drag.back() / ref_drag.front()) / (ref.back() / ref.front());
  std::printf("spin: L after 60 steps %.4f of L0 (implicit Euler %.4f); with drag %.4f "
              "(%.4f); worst deviation from converged %.3g, with drag %.3g; drag ratio %.4f vs "
              "(1 + c h)^-60 = %.4f\n",
              def.back() / def.front(), ref.back() / ref.front(), def_drag.back() / def_drag.front(),
              ref_drag.back() / ref_drag.front(), worst, worst_drag, drag_ratio,
              std::pow(1.0 + 2.0 * kH, -60));
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(worst_drag, 1e-3);
  // The drag removes most of the spin (the rest of the decay is implicit Euler's, which is
  // smaller at the slower spin, so the ratio is not exactly (1 + c h)^-60).
  EXPECT_LT(ref_drag.back() / ref_drag.front(), 0.2);
}

// ---- moving planes -------------------------------------------------------------------------

// A box resting on a floor plane is carried up when the plane rises (a piston), and an
// invalid move is refused naming the plane.
TEST(MovingPlanes, RisingFloorLiftsTheBox) {
  auto m = std::make_shared<Model<double>>();
  m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{0.0, 0.0, 0.0}}), solid(1e5, 0.01));
  m->add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5);
  m->finalize();
  Solver<double> s(m);
  for (int k = 0; k < 30; ++k) ASSERT_TRUE(s.step(kH).ok());
  const double rest = s.bounds().lo[1];
  EXPECT_NEAR(rest, 0.0, 0.01);
  double floor = 0.0;
  for (int k = 0; k < 60; ++k) {
    floor += 0.005;  // 0.3 m/s upwards
    s.set_plane(0, {{0.0, floor, 0.0}}, {{0.0, 2.0, 0.0}});
    ASSERT_TRUE(s.step(kH).ok());
    EXPECT_GT(s.bounds().lo[1], floor - 0.02) << "step " << k << ": the box sank into the floor";
  }
  EXPECT_NEAR(s.bounds().lo[1], 0.3, 0.02);
  EXPECT_NEAR(s.planes()[0].normal[1], 1.0, 1e-15);
  // save / restore carries the plane
  const auto saved = s.save_state();
  s.set_plane(0, {{0.0, -5.0, 0.0}}, {{0.0, 1.0, 0.0}});
  s.restore_state(saved);
  EXPECT_EQ(s.planes()[0].point[1], floor);
  EXPECT_THROW(s.set_plane(1, {{0, 0, 0}}, {{0, 1, 0}}), InvalidInput);
  EXPECT_THROW(s.set_plane(0, {{0, 0, 0}}, {{0, 0, 0}}), InvalidInput);
  EXPECT_THROW(s.set_plane(0, {{std::nan(""), 0, 0}}, {{0, 1, 0}}), InvalidInput);
}

// Friction's lagged normal force is taken against the plane where it was at the step's
// start: a floor rising at a constant 0.3 m/s carries a sliding box without braking it
// harder than a floor at rest (against the moved plane, each resting vertex would see
// k_c times the rise per step, about 170 times its weight, and the box would stop dead).
TEST(MovingPlanes, RisingFrictionalFloorDoesNotBrakeASlidingBox) {
  auto slide = [](bool rising) {
    auto m = std::make_shared<Model<double>>();
    m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{0.0, 0.0, 0.0}}), solid(1e5, 0.01));
    m->add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.2);
    m->finalize();
    Solver<double> s(m);
    for (int k = 0; k < 20; ++k) EXPECT_TRUE(s.step(kH).ok());  // settle
    std::vector<Vec3d> v(s.velocities().begin(), s.velocities().end());
    for (auto& vi : v) vi[0] += 2.0;
    s.set_velocities(v);
    const double x0 = s.momentum().center_of_mass[0];
    double floor = 0.0;
    for (int k = 0; k < 30; ++k) {
      if (rising) {
        floor += 0.3 * kH;
        s.set_plane(0, {{0.0, floor, 0.0}}, {{0.0, 1.0, 0.0}});
      }
      EXPECT_TRUE(s.step(kH).ok());
    }
    return s.momentum().center_of_mass[0] - x0;
  };
  const double at_rest = slide(false), rising = slide(true);
  std::printf("sliding box: %.4f m on a floor at rest, %.4f m on a rising floor\n", at_rest, rising);
  EXPECT_GT(at_rest, 0.3);  // it slides, friction slows it (2 m/s for 0.5 s would be 1 m)
  EXPECT_LT(at_rest, 0.99);
  EXPECT_NEAR(rising, at_rest, 0.05 * at_rest);
}

// ---- colliders as rigid bodies -------------------------------------------------------------

TEST(ColliderMotion, PoseIsValidated) {
  Pose p = Pose::from_rotation_vector({{0.0, 0.0, 1.0}}, {{1.0, 2.0, 3.0}});
  const Vec3d x = p.apply({{1.0, 0.0, 0.0}});
  EXPECT_NEAR(x[0], 1.0 + std::cos(1.0), 1e-15);
  EXPECT_NEAR(x[1], 2.0 + std::sin(1.0), 1e-15);
  EXPECT_NEAR(x[2], 3.0, 1e-15);
  // a quarter turn at π/2 rad/s for 1 s
  const Pose q = Pose{}.advanced({{1.0, 0.0, 0.0}}, {{0.0, 0.0, M_PI / 2}}, 1.0);
  const Vec3d y = q.apply({{1.0, 0.0, 0.0}});
  EXPECT_NEAR(y[0], 1.0, 1e-12);
  EXPECT_NEAR(y[1], 1.0, 1e-12);
  // advanced() turns the current pose: R <- R(omega h) R, about the frame's origin
  const Pose r = p.advanced({{0.0, 0.0, 0.0}}, {{0.5, 0.0, 0.0}}, 2.0);
  const Vec3d X0{{0.3, -0.2, 0.7}};
  const Vec3d want = rotation_from_vector({{1.0, 0.0, 0.0}}) * (p.rotation * X0) + p.translation;
  const Vec3d got = r.apply(X0);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 1e-14);
  ContactSet<double> cs;
  std::vector<Vec3d> X;
  std::vector<std::array<Index, 3>> T;
  box_surface({{0.1, 0.1, 0.1}}, X, T);
  const Index id = cs.add_collider(X, T);
  Pose bad;
  bad.rotation(0, 0) = 2.0;
  EXPECT_THROW(cs.set_collider_transform(id, bad), InvalidInput);
  Pose mirror;
  mirror.rotation(2, 2) = -1.0;
  EXPECT_THROW(cs.set_collider_transform(id, mirror), InvalidInput);
  EXPECT_THROW(cs.set_collider_transform(id + 1, Pose{}), InvalidInput);
  cs.set_collider_transform(id, p);
  for (std::size_t k = 0; k < X.size(); ++k) {
    const Vec3d want = p.apply(X[k]);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(cs.collider_positions(id)[k][c], want[c], 1e-15);
  }
}

// A thin paddle moving at 12 m/s (0.2 m per step, as much as the cube is wide, eight times its
// own thickness) hits a soft cube floating at rest: CCD against the paddle's motion over each
// step keeps every cube vertex ahead of the paddle, and the cube is knocked along at about
// the paddle's speed. The contact list names the paddle and reports pushing forces.
TEST(ColliderMotion, FastPaddleDoesNotTunnelThroughASoftCube) {
  SolverSettings st;
  st.gravity = Vec3d{};
  auto m = std::make_shared<Model<double>>();
  m->add_tet_mesh(make_tet_box(3, 3, 3, {{0.2, 0.2, 0.2}}, {{-0.1, -0.1, -0.1}}), solid(1e5, 0.01),
                  "cube");
  m->finalize();
  Solver<double> s(m, st);
  ContactParams p;
  p.k_c = 1e5;
  p.d_hat = 0.005;
  p.self_contact = false;
  auto cs = contacts_for(s, p);
  std::vector<Vec3d> X;
  std::vector<std::array<Index, 3>> T;
  const double half_thick = 0.0125;
  box_surface({{half_thick, 0.3, 0.3}}, X, T);
  const Index paddle = cs->add_collider(X, T);
  const double speed = 12.0;
  Pose pose = Pose::translated({{-0.4, 0.0, 0.0}});
  cs->set_collider_transform(paddle, pose);
  s.set_contacts(cs, 1);
  std::vector<ContactInfo> list;
  int steps_in_contact = 0;
  double max_force = 0.0, max_contact_energy = 0.0;
  for (int k = 0; k < 20; ++k) {
    cs->set_collider_motion(paddle, pose, {{speed, 0.0, 0.0}}, Vec3d{}, kH);
    pose = pose.advanced({{speed, 0.0, 0.0}}, Vec3d{}, kH);
    const auto r = s.step(kH);
    ASSERT_TRUE(r.ok()) << r.message;
    const double front = pose.translation[0] + half_thick;
    for (const auto& x : s.positions())
      ASSERT_GT(x[0], front - 1e-9) << "step " << k << ": a cube vertex behind the paddle's face";
    s.contact_list(list);
    if (!list.empty()) ++steps_in_contact;
    max_contact_energy = std::max(max_contact_energy, s.energy().contact);
    for (const auto& c : list) {
      EXPECT_TRUE(c.owners[0] == -1 - paddle || c.owners[1] == -1 - paddle);
      EXPECT_TRUE(c.owners[0] == 0 || c.owners[1] == 0);
      EXPECT_GE(c.force, 0.0);
      max_force = std::max(max_force, c.force);
    }
  }
  EXPECT_GT(steps_in_contact, 0);
  EXPECT_GT(max_force, 0.0);
  EXPECT_GT(max_contact_energy, 0.0);
  const Momentum q = s.momentum();
  std::printf("paddle at %g m/s: cube at %.3g m/s after 20 steps, %d steps in contact\n", speed,
              q.linear[0] / q.mass, steps_in_contact);
  EXPECT_GT(q.linear[0] / q.mass, 0.8 * speed);
}

// A body with contacts disabled forms no pairs: of two boxes over a collider floor, the
// disabled one falls through it while the other rests on it. Disabled for its first steps
// only (still above the floor), it lands like the other.
TEST(ColliderMotion, DisabledBodyIsIgnored) {
  for (const int disabled_steps : {10, 80}) {
    auto m = std::make_shared<Model<double>>();
    m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{-0.5, 0.02, -0.1}}), solid(1e5, 0.01));
    m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{0.3, 0.5, -0.1}}), solid(1e5, 0.01));
    m->finalize();
    Solver<double> s(m);
    ContactParams p;
    p.k_c = 1e5;
    p.d_hat = 0.005;
    auto cs = contacts_for(s, p);
    std::vector<Vec3d> X;
    std::vector<std::array<Index, 3>> T;
    box_surface({{2.0, 0.05, 1.0}}, X, T);
    const Index floor = cs->add_collider(X, T);
    cs->set_collider_transform(floor, Pose::translated({{0.0, -0.05, 0.0}}));
    EXPECT_TRUE(cs->body_contacts(1));
    cs->set_body_contacts(1, false);
    EXPECT_FALSE(cs->body_contacts(1));
    EXPECT_TRUE(cs->body_contacts(0));
    EXPECT_THROW(cs->set_body_contacts(-1, false), InvalidInput);
    EXPECT_THROW(cs->set_body_contacts(1 << 30, false), InvalidInput);  // no such surface body
    s.set_contacts(cs, 1);
    std::vector<ContactInfo> list;
    for (int k = 0; k < 80; ++k) {
      if (k == disabled_steps) cs->set_body_contacts(1, true);
      ASSERT_TRUE(s.step(kH).ok()) << "step " << k;
      s.contact_list(list);
      if (k < disabled_steps) {
        for (const auto& c : list) {
          ASSERT_TRUE(c.owners[0] != 1 && c.owners[1] != 1) << "step " << k;
        }
      }
    }
    EXPECT_GT(s.bounds(0).lo[1], -0.01);  // resting on the floor
    if (disabled_steps < 80) {
      EXPECT_GT(s.bounds(1).lo[1], -0.01) << "enabled after " << disabled_steps << " steps";
    } else {
      EXPECT_LT(s.bounds(1).lo[1], -0.5);  // fell through it
    }
  }
}

// A disabled collider forms no contacts: the box falls through a collider floor while it is
// disabled and rests on it while enabled.
TEST(ColliderMotion, DisabledColliderIsIgnored) {
  for (bool enabled : {true, false}) {
    auto m = std::make_shared<Model<double>>();
    m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{-0.1, 0.02, -0.1}}), solid(1e5, 0.01));
    m->finalize();
    Solver<double> s(m);
    ContactParams p;
    p.k_c = 1e5;
    p.d_hat = 0.005;
    p.self_contact = false;
    auto cs = contacts_for(s, p);
    std::vector<Vec3d> X;
    std::vector<std::array<Index, 3>> T;
    box_surface({{1.0, 0.05, 1.0}}, X, T);
    const Index floor = cs->add_collider(X, T);
    cs->set_collider_transform(floor, Pose::translated({{0.0, -0.05, 0.0}}));
    cs->set_collider_enabled(floor, enabled);
    EXPECT_EQ(cs->collider_enabled(floor), enabled);
    s.set_contacts(cs, 1);
    for (int k = 0; k < 40; ++k) ASSERT_TRUE(s.step(kH).ok());
    if (enabled) {
      EXPECT_GT(s.bounds().lo[1], -0.01);
    } else {
      EXPECT_LT(s.bounds().lo[1], -0.5);
    }
  }
}
