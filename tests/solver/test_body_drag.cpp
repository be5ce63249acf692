// Per-body drag (Solver::set_body_drag, docs/method.md §1 "Drag per body") against its exact
// implicit-Euler recurrences, at the default settings; and what a body tells about itself
// (Model::Body's material, body_surface, surface_vertex_areas).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "fixtures/scenes.hpp"
#include "vbd/io/scene.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/solver/solver.hpp"

using namespace vbd;

namespace {

constexpr double kH = 1.0 / 60.0;
constexpr double kG = 9.81;

SolidMaterial stiff_solid(double E = 1e7) {
  SolidMaterial m;
  m.youngs_modulus = E;
  m.poisson_ratio = 0.3;
  m.density = 1000.0;
  return m;
}

// Two free tet cubes of edges a and b, far apart (they never touch: no contacts here).
std::shared_ptr<const Model<double>> two_cubes(double a, double b) {
  auto m = std::make_shared<Model<double>>();
  m->add_tet_mesh(make_tet_box(3, 3, 3, {{a, a, a}}, {{0.0, 10.0, 0.0}}), stiff_solid(), "small");
  m->add_tet_mesh(make_tet_box(3, 3, 3, {{b, b, b}}, {{5.0, 10.0, 0.0}}), stiff_solid(), "large");
  m->finalize();
  return m;
}

std::string error_of(auto&& f) {
  try {
    f();
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// A body with a mass-proportional drag falls as v ← (v + h g)/(1 + (c + c_b) h), whatever the
// other body does: each body's own recurrence, the global drag added to the body's.
TEST(BodyDrag, EachBodyFollowsItsOwnDragRecurrence) {
  const double c = 0.5, c0 = 1.5;
  SolverSettings st;
  st.drag = c;
  Solver<double> s(two_cubes(0.3, 0.3), st);
  s.set_body_drag(0, {c0, 0.0});
  EXPECT_EQ(s.body_drag(0), (BodyDrag{c0, 0.0}));
  EXPECT_EQ(s.body_drag(1), BodyDrag{});
  const double M0 = s.momentum(0).mass, M1 = s.momentum(1).mass;
  double v0 = 0.0, v1 = 0.0, worst = 0.0;
  for (int k = 0; k < 600; ++k) {
    const auto r = s.step(kH);
    ASSERT_TRUE(r.ok()) << r.message;
    v0 = (v0 - kH * kG) / (1.0 + (c + c0) * kH);
    v1 = (v1 - kH * kG) / (1.0 + c * kH);
    worst = std::max(worst, std::abs(s.momentum(0).linear[1] / M0 - v0) / std::abs(v0));
    worst = std::max(worst, std::abs(s.momentum(1).linear[1] / M1 - v1) / std::abs(v1));
  }
  std::printf("worst relative error of the two fall speeds: %.3g (final %.6g, %.6g m/s)\n", worst,
              v0, v1);
  EXPECT_LT(worst, 1e-6);
  // The recurrence itself: v_n = v_∞ (1 − (1 + c h)^−n), v_∞ = −g/c.
  EXPECT_NEAR(v0, -kG / (c + c0) * (1.0 - std::pow(1.0 + (c + c0) * kH, -600.0)), 1e-12);
  EXPECT_NEAR(v1, -kG / c * (1.0 - std::pow(1.0 + c * kH, -600.0)), 1e-12);
}

// The body rate on a one-body model is the global drag: the same motion up to rounding (the
// two fold the drag into the inertia in a different order).
TEST(BodyDrag, RateOfTheOnlyBodyIsTheGlobalDrag) {
  auto model = std::make_shared<Model<double>>();
  model->add_tet_mesh(make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}, {{0.0, 1.0, 0.0}}), stiff_solid(1e5),
                      "box");
  model->add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.4);
  model->finalize();
  SolverSettings global;
  global.drag = 2.0;
  Solver<double> a(model, global), b(model);
  b.set_body_drag(0, {2.0, 0.0});
  std::vector<Vec3d> v(std::size_t(model->num_vertices()), {{1.5, -1.0, 0.3}});
  a.set_velocities(v);
  b.set_velocities(v);
  double diff = 0.0;
  for (int k = 0; k < 90; ++k) {  // falls, hits the floor, slides to rest
    ASSERT_TRUE(a.step(kH).ok());
    ASSERT_TRUE(b.step(kH).ok());
    for (std::size_t i = 0; i < v.size(); ++i) diff = std::max(diff, norm(a.positions()[i] - b.positions()[i]));
  }
  EXPECT_LT(diff, 1e-9) << "largest position difference, m";
}

// A flat sheet of uniform areal density ρ_A: every vertex has m_i = ρ_A A_i, so an area drag γ
// is the mass-proportional rate γ/ρ_A on every vertex. The sheet stays flat and falls by that
// recurrence.
TEST(BodyDrag, AreaDragOnAUniformSheetIsARateOfGammaOverDensity) {
  Model<double> m;
  ClothMaterial c;
  c.areal_density = 0.2;
  m.add_cloth(make_cloth_grid(8, 8, 1.0, 1.0, {{0.0, 5.0, 0.0}}), c, "sheet");
  m.finalize();
  Solver<double> s(std::move(m));
  const double gamma = 0.6, rate = gamma / c.areal_density;
  s.set_body_drag(0, {0.0, gamma});
  const double M = s.momentum().mass;
  double v = 0.0, worst = 0.0, bend = 0.0;
  for (int k = 0; k < 240; ++k) {
    ASSERT_TRUE(s.step(kH).ok());
    v = (v - kH * kG) / (1.0 + rate * kH);
    worst = std::max(worst, std::abs(s.momentum().linear[1] / M - v) / std::abs(v));
    const double y0 = s.positions()[0][1];
    for (const auto& x : s.positions()) bend = std::max(bend, std::abs(x[1] - y0));
  }
  std::printf("sheet: worst relative speed error %.3g, largest height difference %.3g m\n", worst,
              bend);
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(bend, 1e-9);
  EXPECT_NEAR(v, -kG / rate, 1e-3);
}

// An area drag acts on the skin only. At the terminal speed the drag balances the weight,
// M g = γ A v with A = 6 a², so v = ρ a g / (6 γ): a cube twice as large falls twice as fast.
TEST(BodyDrag, AreaDragTerminalSpeedGrowsWithTheBodysSize) {
  const double a = 0.2, b = 0.4, gamma = 50.0;
  Solver<double> s(two_cubes(a, b));
  s.set_body_drag(0, {0.0, gamma});
  s.set_body_drag(1, {0.0, gamma});
  for (int k = 0; k < 600; ++k) ASSERT_TRUE(s.step(kH).ok());
  const double va = s.momentum(0).linear[1] / s.momentum(0).mass;
  const double vb = s.momentum(1).linear[1] / s.momentum(1).mass;
  const double ta = 1000.0 * a * kG / (6.0 * gamma), tb = 1000.0 * b * kG / (6.0 * gamma);
  std::printf("terminal speeds: %.6g m/s (theory %.6g), %.6g m/s (theory %.6g)\n", -va, ta, -vb, tb);
  // 10 s is 15 and 7.5 time constants ρa/(6γ): the larger cube is within 6e-4 of its speed.
  EXPECT_NEAR(-va / ta, 1.0, 1e-4);
  EXPECT_NEAR(-vb / tb, 1.0, 1e-3);
  // Its interior moves with its skin (a stiff body at the default 20 sweeps).
  double spread = 0.0;
  const auto& body = s.model().bodies()[1];
  for (Index i = body.first_vertex; i < body.first_vertex + body.num_vertices; ++i)
    spread = std::max(spread, std::abs(s.velocities()[std::size_t(i)][1] - vb));
  EXPECT_LT(spread, 1e-3 * tb);
}

// The step with body drag is the minimizer of the drag-augmented potential whatever the thread
// count: the same bits with one thread and with the default executor.
TEST(BodyDrag, SameBitsWithOneOrManyThreads) {
  auto model = two_cubes(0.2, 0.3);
  Solver<double> a(model), b(model);
  b.set_executor(Executor::serial());
  for (Solver<double>* s : {&a, &b}) {
    s->set_body_drag(0, {0.7, 3.0});
    s->set_body_drag(1, {0.0, 8.0});
  }
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(a.step(kH).ok());
    ASSERT_TRUE(b.step(kH).ok());
  }
  EXPECT_EQ(std::memcmp(a.positions().data(), b.positions().data(),
                        a.positions().size() * sizeof(Vec3d)),
            0);
}

TEST(BodyDrag, RefusesBadValuesBodiesAndCallsDuringAStep) {
  Solver<double> s(two_cubes(0.2, 0.3));
  EXPECT_NE(error_of([&] { s.set_body_drag(2, {1.0, 0.0}); }).find("body 2 out of range"),
            std::string::npos);
  EXPECT_NE(error_of([&] { s.set_body_drag(-1, {1.0, 0.0}); }).find("out of range"), std::string::npos);
  EXPECT_NE(error_of([&] { (void)s.body_drag(7); }).find("body 7"), std::string::npos);
  for (const BodyDrag bad : {BodyDrag{-1.0, 0.0}, BodyDrag{std::nan(""), 0.0}, BodyDrag{1e7, 0.0}}) {
    const std::string e = error_of([&] { s.set_body_drag(1, bad); });
    EXPECT_NE(e.find("body 1 (large): drag rate"), std::string::npos) << e;
  }
  for (const BodyDrag bad : {BodyDrag{0.0, -2.0}, BodyDrag{0.0, INFINITY}, BodyDrag{0.0, 1e10}}) {
    const std::string e = error_of([&] { s.set_body_drag(0, bad); });
    EXPECT_NE(e.find("body 0 (small): area drag"), std::string::npos) << e;
  }
  EXPECT_EQ(s.body_drag(0), BodyDrag{});  // nothing refused was kept
  s.begin_step(kH);
  EXPECT_NE(error_of([&] { s.set_body_drag(0, {1.0, 0.0}); }).find("not during a step"),
            std::string::npos);
  ASSERT_TRUE(s.sweep());
  (void)s.end_step();
}

// The scene key `drag` of an object reaches its body; bad values name the key.
TEST(BodyDrag, SceneKeyPerObject) {
  const std::string scene = R"({"objects": [
      {"name": "a", "shape": {"type": "tet_box", "cells": [2, 2, 2], "size": [0.2, 0.2, 0.2]},
       "drag": {"rate": 0.5, "area": 4}},
      {"name": "b", "shape": {"type": "tet_box", "cells": [2, 2, 2], "size": [0.2, 0.2, 0.2]},
       "transform": {"translation": [1, 0, 0]}}]})";
  const BuiltScene<double> built = build_scene<double>(parse_scene(scene, "drag.json"));
  ASSERT_EQ(built.body_drag.size(), 2u);
  EXPECT_EQ(built.body_drag[0], (BodyDrag{0.5, 4.0}));
  EXPECT_EQ(built.body_drag[1], BodyDrag{});
  Solver<double> s(built.model);
  apply_body_drag(built, s);
  EXPECT_EQ(s.body_drag(0), (BodyDrag{0.5, 4.0}));
  for (const char* bad : {R"("drag": {"rate": -1})", R"("drag": {"area": 1e12})", R"("drag": {"ratee": 1})",
                          R"("drag": 3)"}) {
    const std::string text = std::string(R"({"objects": [{"shape": {"type": "tet_box", "cells": [1, 1, 1]}, )") +
                             bad + "}]}";
    const std::string e = error_of([&] { (void)build_scene<double>(parse_scene(text, "bad.json")); });
    EXPECT_NE(e.find("bad.json:1:"), std::string::npos) << e;
    EXPECT_NE(e.find("objects[0].drag"), std::string::npos) << e;
  }
}

// ---- what a body tells about itself ---------------------------------------------------------

TEST(BodyQueries, MaterialSurfaceAndAreas) {
  Model<double> m;
  const double L = 0.3;
  SolidMaterial solid = stiff_solid(3e6);
  solid.damping = 0.02;
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{L, L, L}}), solid, "box");
  ClothMaterial cloth;
  cloth.areal_density = 0.3;
  cloth.model = MembraneModel::neo_hookean;
  m.add_cloth(make_cloth_grid(4, 2, 1.0, 0.5, {{2.0, 0.0, 0.0}}), cloth, "cloth");
  m.add_spring_mesh(make_spring_chain(3, 0.1, {{-2.0, 0.0, 0.0}}), 0.05, 200.0, 0.01, "chain");
  const std::vector<Vec3d> X{{{4.0, 0.0, 0.0}}};
  const std::vector<double> mass{1.0};
  m.add_vertices(X, mass, "point");
  m.finalize();
  const auto& bodies = m.bodies();
  ASSERT_EQ(bodies.size(), 4u);
  ASSERT_NE(bodies[0].solid(), nullptr);
  EXPECT_EQ(bodies[0].solid()->youngs_modulus, 3e6);
  EXPECT_EQ(bodies[0].solid()->damping, 0.02);
  EXPECT_EQ(bodies[0].cloth(), nullptr);
  ASSERT_NE(bodies[1].cloth(), nullptr);
  EXPECT_EQ(bodies[1].cloth()->areal_density, 0.3);
  EXPECT_EQ(bodies[1].cloth()->model, MembraneModel::neo_hookean);
  ASSERT_NE(bodies[2].spring_mesh(), nullptr);
  EXPECT_EQ(bodies[2].spring_mesh()->stiffness, 200.0);
  EXPECT_EQ(bodies[2].spring_mesh()->vertex_mass, 0.05);
  EXPECT_EQ(bodies[2].spring_mesh()->damping, 0.01);
  EXPECT_TRUE(std::holds_alternative<std::monostate>(bodies[3].material));

  // The cube's skin: 6 faces × 9 quads × 2 triangles; the cloth's 16 triangles; no others.
  const auto box = body_surface(m, 0), sheet = body_surface(m, 1);
  EXPECT_EQ(box.size(), 108u);
  EXPECT_EQ(sheet.size(), 16u);
  EXPECT_TRUE(body_surface(m, 2).empty());
  EXPECT_TRUE(body_surface(m, 3).empty());
  EXPECT_EQ(body_surface(m).size(), 124u);
  for (const auto& t : box)
    for (Index v : t) EXPECT_EQ(m.body_of_vertex()[std::size_t(v)], 0);
  for (const auto& t : sheet)
    for (Index v : t) EXPECT_EQ(m.body_of_vertex()[std::size_t(v)], 1);

  const auto area = surface_vertex_areas(m, std::span<const Vec3d>(m.rest_positions()));
  double box_area = 0.0, sheet_area = 0.0, rest = 0.0;
  for (std::size_t i = 0; i < area.size(); ++i) {
    if (m.body_of_vertex()[i] == 0) box_area += area[i];
    else if (m.body_of_vertex()[i] == 1) sheet_area += area[i];
    else rest += area[i];
  }
  EXPECT_NEAR(box_area, 6.0 * L * L, 1e-14);
  EXPECT_NEAR(sheet_area, 0.5, 1e-14);
  EXPECT_EQ(rest, 0.0);
  // the cube's centre vertices are inside: no area
  int interior = 0;
  for (Index i = 0; i < bodies[0].num_vertices; ++i) interior += area[std::size_t(i)] == 0.0;
  EXPECT_EQ(interior, 8);

  EXPECT_NE(error_of([&] { (void)body_surface(m, 4); }).find("body_surface: body 4 out of range"),
            std::string::npos);
  const std::vector<Vec3d> short_x(3);
  EXPECT_NE(error_of([&] { (void)surface_vertex_areas(m, std::span<const Vec3d>(short_x)); })
                .find("surface_vertex_areas"),
            std::string::npos);
}

// ---- drag weights and the rest of the solver ------------------------------------------------

// The queries between steps read the G of the last step: switching the drag on or off changes
// nothing until the next step, and a fresh solver with drag set reads its masses.
TEST(BodyDrag, QueriesBetweenStepsReadTheLastStep) {
  Solver<double> s(two_cubes(0.2, 0.3));
  s.set_body_drag(0, {1.0, 5.0});
  const double g0 = s.objective(), r0 = s.residual_norm();  // before any step: no weights yet
  EXPECT_TRUE(std::isfinite(g0));
  EXPECT_TRUE(std::isfinite(r0));
  ASSERT_TRUE(s.step(kH).ok());
  const double g1 = s.objective(), r1 = s.residual_norm(), f1 = s.residual_rounding_floor();
  s.set_body_drag(0, {});  // off: the last step keeps its weights until the next one
  EXPECT_EQ(s.objective(), g1);
  EXPECT_EQ(s.residual_norm(), r1);
  EXPECT_EQ(s.residual_rounding_floor(), f1);
  s.set_body_drag(1, {0.0, 2.0});
  EXPECT_EQ(s.residual_norm(), r1);
  ASSERT_TRUE(s.step(kH).ok());
  EXPECT_TRUE(std::isfinite(s.residual_norm()));
}

// With the coarse correction on, the body rate of a one-body model is still the global drag
// (the coarse matrix is assembled from the same weights), also when the global drag changes
// between steps while the body's stays.
TEST(BodyDrag, CoarseCorrectionUsesTheWeights) {
  const auto model = std::make_shared<const Model<double>>(
      fixtures::clamped_beam<double>(8, 2, 2, {{1.0, 0.25, 0.25}}, stiff_solid(2e5)));
  const Index beam = 0;
  SolverSettings st;
  st.coarse_correction = true;
  Solver<double> a(model, st), b(model, st);
  double diff = 0.0;
  for (int k = 0; k < 60; ++k) {
    const double c = k < 30 ? 1.0 : 3.0;  // a changes its global drag, b its body rate
    a.settings().drag = c;
    b.settings().drag = c - 1.0;
    b.set_body_drag(beam, {1.0, 0.0});
    ASSERT_TRUE(a.step(kH).ok());
    ASSERT_TRUE(b.step(kH).ok());
    for (std::size_t i = 0; i < a.positions().size(); ++i)
      diff = std::max(diff, norm(a.positions()[i] - b.positions()[i]));
  }
  EXPECT_LT(diff, 1e-9) << "largest position difference, m";
}

// Tearing splits vertices; their drag weights follow. A uniform cloth's area drag γ is the
// rate γ/ρ_A until the first tear, so the run with area drag follows the one with that rate
// as a global drag until then. A torn triangle's area leaves the surface while its mass stays
// on its vertices, so after it the two differ; the split vertices get weights of their own
// (the queries read them between steps) and the run goes on.
TEST(BodyDrag, TornClothKeepsItsWeights) {
  ClothMaterial mat;
  mat.areal_density = 0.2;
  mat.tear_stretch = 1.3;
  const auto model = std::make_shared<const Model<double>>(fixtures::pulled_cloth(12, mat));
  const double rate = 4.0;
  SolverSettings global;
  global.drag = rate;
  Solver<double> a(model, global), b(model);
  b.set_body_drag(0, {0.0, rate * mat.areal_density});
  Index split = 0, torn = 0;
  double diff = 0.0;
  int steps_before_tear = 0;
  for (int k = 0; k < 90; ++k) {
    const auto rb = b.step(kH);
    ASSERT_TRUE(rb.ok()) << "step " << k << ": " << rb.message;
    if (torn == 0) {
      ASSERT_TRUE(a.step(kH).ok());
      for (std::size_t i = 0; i < a.positions().size(); ++i)
        diff = std::max(diff, norm(a.positions()[i] - b.positions()[i]));
      ++steps_before_tear;
    }
    torn += rb.torn_elements;
    split += rb.split_vertices;
    // read the split vertices' weights between steps
    ASSERT_TRUE(std::isfinite(b.residual_norm())) << "step " << k;
    ASSERT_TRUE(std::isfinite(double(b.objective()))) << "step " << k;
    for (const auto& x : b.positions()) ASSERT_TRUE(all_finite(x));
  }
  std::printf("torn cloth: %d steps before the first tear (largest difference %.3g m), then %d "
              "triangles torn, %d vertices split\n",
              steps_before_tear, diff, int(torn), int(split));
  EXPECT_GT(steps_before_tear, 5);
  EXPECT_GT(split, 0);
  EXPECT_LT(diff, 1e-9);
}
