// Run-time state of a Solver: pins and constraints changed between steps, save and restore.
#include <gtest/gtest.h>

#include <vector>

#include "fixtures/scenes.hpp"

using namespace vbd;

namespace {

SolidMaterial solid(double E) {
  SolidMaterial m;
  m.youngs_modulus = E;
  m.density = 1000.0;
  return m;
}

Model<double> box(bool pin_in_model) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}, {{0.0, 1.0, 0.0}}), solid(1e6));
  if (pin_in_model)
    for (Index v = 0; v < 4; ++v) m.fix_vertex(v);
  m.finalize();
  return m;
}

bool same_bits(std::span<const Vec3d> a, std::span<const Vec3d> b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c)
      if (a[i][c] != b[i][c]) return false;
  return true;
}

}  // namespace

// Pinned between steps, a vertex of a falling box stays exactly where it was pinned, and the
// steps report no skipped updates for it.
TEST(RuntimeState, VertexPinnedAtRunTimeStaysPut) {
  Solver<double> s(box(false));
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  const Vec3d p = s.positions()[5];
  s.fix_vertex(5);
  EXPECT_EQ(s.constraints()[5], VertexConstraint::fixed);
  for (int k = 0; k < 30; ++k) {
    const auto r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(r.skipped_vertex_updates, 0);
  }
  for (int c = 0; c < 3; ++c) EXPECT_EQ(s.positions()[5][c], p[c]);
  EXPECT_LT(s.positions()[20][1], p[1] + 0.5);  // the rest hangs from it, nothing flew off
}

// A model pinned from the start and one pinned at run time before the first step give the
// same bits.
TEST(RuntimeState, PinnedAtRunTimeEqualsPinnedInTheModel) {
  Solver<double> a(box(true));
  Solver<double> b(box(false));
  for (Index v = 0; v < 4; ++v) b.fix_vertex(v);
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(a.step(1.0 / 60.0).ok());
    ASSERT_TRUE(b.step(1.0 / 60.0).ok());
  }
  EXPECT_TRUE(same_bits(a.positions(), b.positions()));
}

// Released, a pinned box falls freely again (as implicit Euler: the rigid-mode correction
// sees a free body once more).
TEST(RuntimeState, ReleasedVertexResumesDynamics) {
  Solver<double> s(box(true));
  for (int k = 0; k < 30; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  for (Index v = 0; v < 4; ++v) s.release_vertex(v);
  // from the state it was left in (velocity of the last step) fall N more steps
  double M = 0, c0 = 0, vy = 0;
  for (Index i = 0; i < s.model().num_vertices(); ++i) {
    M += s.model().masses()[i];
    c0 += s.model().masses()[i] * s.positions()[i][1];
    vy += s.model().masses()[i] * s.velocities()[i][1];
  }
  c0 /= M;
  vy /= M;
  const int N = 30;
  const double h = 1.0 / 60.0;
  for (int k = 0; k < N; ++k) ASSERT_TRUE(s.step(h).ok());
  double c1 = 0;
  for (Index i = 0; i < s.model().num_vertices(); ++i)
    c1 += s.model().masses()[i] * s.positions()[i][1];
  c1 /= M;
  const double exact = -(N * h * vy) + h * h * 9.81 * N * (N + 1) / 2.0;
  std::printf("released box: fell %.6f m, implicit Euler %.6f m\n", c0 - c1, exact);
  EXPECT_NEAR(c0 - c1, exact, 0.01 * exact);
}

// Constraints set on the Model after finalize() are refused (they would be ignored).
TEST(RuntimeState, ModelConstraintsAfterFinalizeAreRefused) {
  Model<double> m = box(false);
  EXPECT_THROW(m.fix_vertex(0), InvalidInput);
  EXPECT_THROW(m.constrain_to_line(0, {{1, 0, 0}}), InvalidInput);
  EXPECT_THROW(m.constrain_to_plane(0, {{0, 1, 0}}), InvalidInput);
}

TEST(RuntimeState, ChangesDuringAStepAndBadIndicesAreRefused) {
  Solver<double> s(box(false));
  EXPECT_THROW(s.fix_vertex(-1), InvalidInput);
  EXPECT_THROW(s.release_vertex(1000000), InvalidInput);
  EXPECT_THROW(s.constrain_to_line(0, {{0, 0, 0}}), InvalidInput);
  s.begin_step(1.0 / 60.0);
  EXPECT_THROW(s.fix_vertex(0), InvalidInput);
  EXPECT_THROW(s.save_state(), InvalidInput);
  ASSERT_TRUE(s.sweep());
  s.end_step();
}

// A vertex constrained to a line at run time moves along it only.
TEST(RuntimeState, ConstrainedToALineAtRunTime) {
  Solver<double> s(box(true));
  const Vec3d p0 = s.positions()[10];
  s.constrain_to_line(10, {{0, 1, 0}});
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  EXPECT_EQ(s.positions()[10][0], p0[0]);
  EXPECT_EQ(s.positions()[10][2], p0[2]);
}

// Saved, stepped, restored and stepped again: the same bits (adaptive guess history, energy
// guard, pins and friction included).
TEST(RuntimeState, RestoreThenStepGivesTheSameBits) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}, {{0.0, 0.01, 0.0}}), solid(1e6));
  m.add_plane({{0, 0, 0}}, {{0.2, 1, 0}}, 1e5, 0.3);
  m.finalize();
  Solver<double> s(std::move(m));
  for (int k = 0; k < 8; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  s.fix_vertex(3);
  const auto saved = s.save_state();
  for (int k = 0; k < 12; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  const std::vector<Vec3d> first(s.positions().begin(), s.positions().end());
  s.release_vertex(3);
  s.restore_state(saved);
  EXPECT_EQ(s.constraints()[3], VertexConstraint::fixed);
  for (int k = 0; k < 12; ++k) ASSERT_TRUE(s.step(1.0 / 60.0).ok());
  EXPECT_TRUE(same_bits(first, s.positions()));
  // a state of another size is refused
  Model<double> small;
  small.add_tet_mesh(make_tet_box(2, 2, 2, {{0.3, 0.3, 0.3}}), solid(1e6));
  small.finalize();
  Solver<double> other(std::move(small));
  EXPECT_THROW(other.restore_state(saved), InvalidInput);
}

namespace {

// Steps `k` steps, saves, steps `n` more (the reference), lets `disturb` change the solver, restores
// and steps `n` again: whether both runs end on the same bits.
template <typename Disturb>
bool restored_run_repeats(Solver<double>& s, int k, int n, Disturb&& disturb) {
  for (int i = 0; i < k; ++i)
    if (!s.step(1.0 / 60.0).ok()) return false;
  const auto saved = s.save_state();
  for (int i = 0; i < n; ++i)
    if (!s.step(1.0 / 60.0).ok()) return false;
  const std::vector<Vec3d> first(s.positions().begin(), s.positions().end());
  disturb();
  s.restore_state(saved);
  for (int i = 0; i < n; ++i)
    if (!s.step(1.0 / 60.0).ok()) return false;
  return same_bits(first, s.positions());
}

}  // namespace

// The drag per body is part of the state: changed after the save, it is restored with it.
TEST(RuntimeState, RestoreKeepsTheDragPerBody) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.3, 0.3, 0.3}}, {{0.0, 1.0, 0.0}}), solid(1e6), "a");
  m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.3, 0.3, 0.3}}, {{1.0, 1.0, 0.0}}), solid(1e6), "b");
  m.finalize();
  ASSERT_EQ(m.num_bodies(), 2);
  Solver<double> s(std::move(m));
  s.set_body_drag(1, {2.0, 5.0});
  EXPECT_TRUE(restored_run_repeats(s, 5, 10, [&] {
    s.set_body_drag(1, {0.0, 0.0});
    s.set_body_drag(0, {1.0, 0.0});
  }));
  EXPECT_EQ(s.body_drag(1), (BodyDrag{2.0, 5.0}));
  EXPECT_EQ(s.body_drag(0), BodyDrag{});
}

// With the coarse correction on and its matrix reused for several steps, a restored run reuses
// the matrix the saved state had, at the same age (docs/method.md §16).
TEST(RuntimeState, RestoreKeepsTheCoarseMatrixAndItsAge) {
  for (const int interval : {1, 3, 4}) {
    SolverSettings st;
    st.coarse_correction = true;
    st.coarse_reassembly_interval = interval;
    st.iterations = 5;
    Solver<double> s(box(true), st);
    EXPECT_TRUE(restored_run_repeats(s, 5, 7, [] {})) << "interval " << interval;
  }
}

// A body falling onto a collider of a ContactSet (static: the colliders are the caller's to
// set again): the restored run repeats the contacts and their friction bit for bit.
TEST(RuntimeState, RestoreRepeatsAContactScene) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{0.0, 0.02, 0.0}}), solid(1e5));
  m.finalize();
  Solver<double> s(std::move(m));
  auto cs = std::make_shared<ContactSet<double>>();
  std::vector<std::array<Index, 3>> tris;
  std::vector<Index> body;
  collision_surface(s.model(), tris, body);
  cs->set_surface(s.model().num_vertices(), tris, body);
  ContactParams p;
  p.k_c = 1e4;
  p.d_hat = 0.01;
  p.mu_c = 0.3;
  cs->set_params(p);
  const std::vector<Vec3d> X{{{-1, 0, -1}}, {{2, 0, -1}}, {{2, 0, 2}}, {{-1, 0, 2}}};
  const Index id = cs->add_collider(X, {{0, 2, 1}, {0, 3, 2}});
  cs->set_collider_pose(id, X);
  s.set_contacts(cs, 1);
  EXPECT_TRUE(restored_run_repeats(s, 10, 15, [] {}));
  EXPECT_GT(s.report().contacts, 0);  // it rests on the collider
}
