// Colliders and contact switches an engine changes between steps: colliders added to and
// removed from a running scene, contacts turned off per Model body, the world box moved, the
// contact list's half-space contacts and friction forces, and CCD against a spinning paddle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "fixtures/contact_fixtures.hpp"
#include "vbd/core/pose.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/solver/solver.hpp"

using namespace vbd;

namespace {

constexpr double kH = 1.0 / 60.0;

SolidMaterial rubber(double E = 1e5) {
  SolidMaterial m;
  m.youngs_modulus = E;
  m.poisson_ratio = 0.3;
  m.density = 1000.0;
  m.damping = 0.01;
  return m;
}

std::shared_ptr<ContactSet<double>> attach(Solver<double>& s, int ccd_interval = 1,
                                           double mu = 0.0) {
  ContactParams p;
  p.k_c = 1e5;
  p.d_hat = 0.005;
  p.mu_c = mu;
  p.self_contact = false;
  return fixtures::attach_contact_set(s, p, {}, ccd_interval);
}

double lowest(const Solver<double>& s, Index body) { return s.bounds(body).lo[1]; }

// A floor slab whose top face is y = top.
TriMesh floor_slab(double x0, double x1, double top) {
  return make_box_surface({{x0, top - 0.1, -1.0}}, {{x1, top, 1.0}});
}

}  // namespace

// A cube falls with nothing to hit (one body, no self contact: the ContactSet is empty and
// costs nothing). A floor collider added to the running scene catches it from the next step
// on; without it the cube falls on.
TEST(ColliderLifecycle, ColliderAddedBetweenStepsCatchesAFallingCube) {
  for (const bool add : {false, true}) {
    auto m = std::make_shared<Model<double>>();
    m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{-0.1, 0.3, -0.1}}), rubber(), "cube");
    m->finalize();
    Solver<double> s(m);
    auto cs = attach(s);
    ASSERT_TRUE(cs->empty());
    for (int k = 0; k < 10; ++k) ASSERT_TRUE(s.step(kH).ok());
    EXPECT_EQ(s.report().contacts, 0);
    EXPECT_GT(lowest(s, 0), 0.0);  // still above the floor to come
    if (add) {
      EXPECT_EQ(cs->add_collider(floor_slab(-1.0, 1.0, 0.0)), 0);
      EXPECT_FALSE(cs->empty());
    }
    int in_contact = 0;
    for (int k = 0; k < 80; ++k) {
      const auto r = s.step(kH);
      ASSERT_TRUE(r.ok()) << r.message;
      in_contact += r.contacts > 0;
    }
    if (add) {
      EXPECT_GT(in_contact, 0);
      EXPECT_GT(lowest(s, 0), -0.005) << "the cube went into the floor added at run time";
      EXPECT_LT(lowest(s, 0), 0.01);  // and rests on it
    } else {
      EXPECT_EQ(in_contact, 0);
      EXPECT_LT(lowest(s, 0), -0.5);
    }
  }
}

// Two cubes rest on floors 0 and 1. Removing floor 0 drops its cube; floor 1, whose vertices
// move down in the collider numbering, still holds the other. A removed id is refused
// everywhere and never reused.
TEST(ColliderLifecycle, RemovedColliderLetsItsCubeFallAndKeepsTheOthers) {
  auto m = std::make_shared<Model<double>>();
  const BodyHandle a =
      m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{-0.6, 0.002, -0.1}}), rubber(), "a");
  const BodyHandle b =
      m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{0.4, 0.002, -0.1}}), rubber(), "b");
  m->finalize();
  Solver<double> s(m);
  auto cs = attach(s);
  const Index f0 = cs->add_collider(floor_slab(-1.0, -0.2, 0.0));
  const Index f1 = cs->add_collider(floor_slab(0.2, 1.0, 0.0));
  const TriMesh slab1 = floor_slab(0.2, 1.0, 0.0);
  for (int k = 0; k < 30; ++k) ASSERT_TRUE(s.step(kH).ok());
  EXPECT_GT(lowest(s, a.body), -0.005);
  EXPECT_GT(lowest(s, b.body), -0.005);
  const Index off1 = cs->collider_vertex_offset(f1);
  cs->remove_collider(f0);
  EXPECT_TRUE(cs->collider_removed(f0));
  EXPECT_FALSE(cs->collider_removed(f1));
  EXPECT_EQ(cs->num_colliders(), 2);
  EXPECT_EQ(cs->collider_vertex_offset(f1), off1 - Index(floor_slab(-1.0, -0.2, 0.0).X.size()));
  EXPECT_THROW(cs->remove_collider(f0), InvalidInput);
  EXPECT_THROW(cs->set_collider_transform(f0, Pose{}), InvalidInput);
  EXPECT_THROW(cs->set_collider_enabled(f0, true), InvalidInput);
  EXPECT_THROW(cs->collider_positions(f0), InvalidInput);
  EXPECT_THROW((void)cs->collider_removed(2), InvalidInput);
  // Floor 1 stays where it was, read through its new numbering.
  const auto p1 = cs->collider_positions(f1);
  ASSERT_EQ(p1.size(), slab1.X.size());
  for (std::size_t k = 0; k < p1.size(); ++k)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(p1[k][c], slab1.X[k][c]);
  for (int k = 0; k < 40; ++k) {
    const auto r = s.step(kH);
    ASSERT_TRUE(r.ok()) << r.message;
    std::vector<ContactInfo> list;
    s.contact_list(list);
    for (const auto& c : list) {
      EXPECT_NE(c.owners[1], -1 - f0);
      EXPECT_NE(c.owners[0], a.body);  // nothing holds cube a any more
    }
  }
  EXPECT_LT(lowest(s, a.body), -0.3);
  EXPECT_GT(lowest(s, b.body), -0.005);
  EXPECT_EQ(cs->add_collider(floor_slab(-1.0, -0.2, -2.0)), 2);  // a new id, not f0
}

// Contacts switched off for a Model body (through its handle) make it a ghost that falls
// through the floor; the other body keeps resting on it. The switch covers every connected
// piece of the body, and is refused without a contact set, for a bad body, or mid-step.
TEST(ColliderLifecycle, BodyContactsOffByModelBody) {
  auto m = std::make_shared<Model<double>>();
  // Body "a" is two separate cubes (two surface pieces) added as one tet mesh.
  TetMesh two = make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{-0.9, 0.002, -0.1}});
  const TetMesh other = make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{-0.5, 0.002, -0.1}});
  const Index base = Index(two.X.size());
  two.X.insert(two.X.end(), other.X.begin(), other.X.end());
  for (auto t : other.tets) {
    for (Index& v : t) v += base;
    two.tets.push_back(t);
  }
  const BodyHandle a = m->add_tet_mesh(two, rubber(), "a");
  const BodyHandle b =
      m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{0.4, 0.002, -0.1}}), rubber(), "b");
  m->finalize();
  Solver<double> s(m);
  EXPECT_THROW(s.set_body_contacts(a, false), InvalidInput);  // no contact set yet
  auto cs = attach(s);
  cs->add_collider(floor_slab(-1.0, 1.0, 0.0));
  EXPECT_THROW(s.set_body_contacts(7, false), InvalidInput);
  EXPECT_THROW(s.set_body_contacts(-1, false), InvalidInput);
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(s.step(kH).ok());
  s.set_body_contacts(a, false);
  EXPECT_FALSE(cs->body_contacts(cs->surface_body(a.vertex(0))));
  EXPECT_FALSE(cs->body_contacts(cs->surface_body(a.first_vertex + base)));
  EXPECT_TRUE(cs->body_contacts(cs->surface_body(b.vertex(0))));
  s.begin_step(kH);
  EXPECT_THROW(s.set_body_contacts(a, true), InvalidInput);
  s.sweep();
  s.end_step();
  for (int k = 0; k < 40; ++k) ASSERT_TRUE(s.step(kH).ok());
  EXPECT_LT(lowest(s, a.body), -0.3);
  EXPECT_GT(lowest(s, b.body), -0.005);
}

// A cube resting on a frictional ground plane while sliding: the contact list holds one
// plane contact per vertex below the plane, naming the vertex's body and the plane, whose
// normal forces carry the weight (within the penalty's dynamics) and whose friction forces
// point against the sliding.
TEST(ColliderLifecycle, ContactListHasHalfSpaceContactsWithFriction) {
  auto m = std::make_shared<Model<double>>();
  const BodyHandle cube =
      m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{-0.1, 0.0, -0.1}}), rubber(1e6));
  const Index ground = m->add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.3);
  m->finalize();
  Solver<double> s(m);
  // Settle, then give it a sideways velocity.
  for (int k = 0; k < 60; ++k) ASSERT_TRUE(s.step(kH).ok());
  std::vector<Vec3d> v(s.velocities().begin(), s.velocities().end());
  for (auto& vi : v) vi[0] += 1.0;
  s.set_velocities(v);
  ASSERT_TRUE(s.step(kH).ok());
  std::vector<ContactInfo> list;
  s.contact_list(list);
  ASSERT_FALSE(list.empty());
  double normal = 0.0, friction_x = 0.0, lagged_normal = 0.0;
  for (const auto& c : list) {
    ASSERT_EQ(c.kind, ContactKind::plane);
    EXPECT_EQ(c.owners[0], cube.body);
    EXPECT_EQ(c.owners[1], ground);
    EXPECT_GE(c.vertices[0], 0);
    EXPECT_EQ(c.vertices[1], -1);
    EXPECT_LT(s.positions()[c.vertices[0]][1], 0.0);
    EXPECT_NEAR(c.penetration, -s.positions()[c.vertices[0]][1], 1e-12);
    EXPECT_NEAR(c.force, 1e5 * c.penetration, 1e-9);
    EXPECT_EQ(c.normal[1], 1.0);
    EXPECT_EQ(c.friction[1], 0.0);
    normal += c.force;
    friction_x += c.friction[0];
    // the friction bound is μ times the lagged normal force, k_c d at the step's start
    lagged_normal += 1e5 * std::max(0.0, -s.step_start_positions()[c.vertices[0]][1]);
  }
  const double weight = s.momentum().mass * 9.81;
  EXPECT_GT(normal, 0.5 * weight);
  EXPECT_LT(normal, 2.0 * weight);
  EXPECT_LT(friction_x, 0.0);  // against the sliding, +x
  EXPECT_LE(-friction_x, 0.3 * lagged_normal * (1 + 1e-12));  // at most μ λ
}

// The world box moves as one: set_world_box shrinks the box around a cube, whose walls then
// push it in. Bad indices, a non-box and an inverted box are refused.
TEST(ColliderLifecycle, WorldBoxMovesAsABox) {
  auto m = std::make_shared<Model<double>>();
  m->add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{-0.1, 0.0, -0.1}}), rubber(1e6));
  const Index ground = m->add_plane({{0.0, -5.0, 0.0}}, {{0.0, 1.0, 0.0}});
  const Index box = m->add_world_box({{-1.0, 0.0, -1.0}}, {{1.0, 2.0, 1.0}});
  m->add_plane({{0.0, 3.0, 0.0}}, {{0.0, -1.0, 0.0}});  // a ceiling after the box: plane 7
  m->finalize();
  EXPECT_EQ(ground, 0);
  EXPECT_EQ(box, 1);
  Solver<double> s(m);
  try {  // planes 2..7 are in range but not a box's six faces in add_world_box's order
    s.set_world_box(2, {{-1, 0, -1}}, {{1, 2, 1}});
    ADD_FAILURE() << "planes 2..7 taken for a box";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("is not face"), std::string::npos) << e.what();
  }
  EXPECT_THROW(s.set_world_box(3, {{-1, 0, -1}}, {{1, 2, 1}}), InvalidInput);  // out of range
  EXPECT_THROW(s.set_world_box(box, {{-1, 0, -1}}, {{std::numeric_limits<double>::infinity(), 2, 1}}),
               InvalidInput);
  EXPECT_THROW(s.set_world_box(0, {{-1, 0, -1}}, {{1, 2, 1}}), InvalidInput);
  EXPECT_THROW(s.set_world_box(-1, {{-1, 0, -1}}, {{1, 2, 1}}), InvalidInput);
  EXPECT_THROW(s.set_world_box(box, {{1, 0, -1}}, {{-1, 2, 1}}), InvalidInput);
  // Squeeze x from [-1, 1] to [-0.08, 0.08] over 60 steps: the 0.2 m cube is squeezed.
  for (int k = 1; k <= 90; ++k) {
    const double w = std::max(0.08, 1.0 - k * (0.92 / 60.0));
    s.set_world_box(box, {{-w, 0.0, -1.0}}, {{w, 2.0, 1.0}});
    const auto r = s.step(kH);
    ASSERT_TRUE(r.ok()) << r.message;
  }
  const BoundingBox bb = s.bounds();
  EXPECT_LT(bb.hi[0] - bb.lo[0], 0.19);  // narrower than at rest
  EXPECT_LT(bb.hi[0], 0.1);
  EXPECT_GT(bb.lo[0], -0.1);
  EXPECT_EQ(s.planes()[std::size_t(box) + 1].point[0], 0.08);
}

namespace {

// A blade about the z axis: local x in [0, 0.6], y in ±half, z in ±0.3, pivot at the origin.
struct SpinRun {
  double worst = 1e300;  // the smallest (local y − half) of a cube vertex inside the blade's reach
  double cube_speed = 0.0;
};

SpinRun spin(int ccd_interval) {
  SolverSettings st;
  st.gravity = Vec3d{};
  auto m = std::make_shared<Model<double>>();
  m->add_tet_mesh(make_tet_box(3, 3, 3, {{0.2, 0.2, 0.2}}, {{0.25, -0.1, -0.1}}), rubber(), "cube");
  m->finalize();
  Solver<double> s(m, st);
  auto cs = attach(s, ccd_interval);
  const double half = 0.0125;
  const Index paddle = cs->add_collider(make_box_surface({{0.0, -half, -0.3}}, {{0.6, half, 0.3}}));
  // 6 degrees per step: the tip moves 6.3 cm per step, five times the blade's thickness.
  const double omega = 6.0 * M_PI / 180.0 / kH;
  Pose pose = Pose::from_rotation_vector({{0.0, 0.0, -30.0 * M_PI / 180.0}});
  SpinRun out;
  for (int k = 0; k < 12; ++k) {
    cs->set_collider_motion(paddle, pose, Vec3d{}, {{0.0, 0.0, omega}}, kH);
    pose = pose.advanced(Vec3d{}, {{0.0, 0.0, omega}}, kH);
    const auto r = s.step(kH);
    if (!r.ok()) break;
    // Every cube vertex within the blade's reach must be in front of its leading face.
    for (const auto& x : s.positions()) {
      const Vec3d d = x - pose.translation;
      const Mat3d& R = pose.rotation;
      const Vec3d local{{R(0, 0) * d[0] + R(1, 0) * d[1] + R(2, 0) * d[2],
                         R(0, 1) * d[0] + R(1, 1) * d[1] + R(2, 1) * d[2],
                         R(0, 2) * d[0] + R(1, 2) * d[1] + R(2, 2) * d[2]}};
      if (local[0] < 0.0 || local[0] > 0.6 || std::abs(local[2]) > 0.3) continue;
      if (local[1] > -0.3)  // ignore what is far behind (flung past the blade's back)
        out.worst = std::min(out.worst, local[1] - half);
    }
  }
  const Momentum q = s.momentum();
  out.cube_speed = std::sqrt(dot(q.linear, q.linear)) / q.mass;
  return out;
}

}  // namespace

// A blade spinning at 6° per step (tip 3.8 m/s) sweeps into a soft cube. CCD against the
// blade's motion (each vertex along the chord of its arc, 0.7 mm from the arc at the tip)
// keeps every cube vertex in front of the leading face and throws the cube; with DCD only the
// blade passes into the cube.
TEST(ColliderLifecycle, SpinningPaddleDoesNotTunnelWithCcd) {
  const SpinRun ccd = spin(1);
  const SpinRun dcd = spin(0);
  std::printf("spinning blade: worst gap to the leading face %.3g m with CCD, %.3g m DCD only; "
              "cube speed %.3g m/s\n",
              ccd.worst, dcd.worst, ccd.cube_speed);
  EXPECT_GT(ccd.worst, -1e-6);
  EXPECT_LT(dcd.worst, -0.005);  // the control: without CCD the blade goes in
  EXPECT_GT(ccd.cube_speed, 0.5);
}
