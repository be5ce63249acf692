// NewtonPcg (reference/newton_pcg.hpp): inexact Newton, CG on the element-by-element PSD
// Hessian with a block Jacobi or a VBD (colored symmetric block Gauss–Seidel) preconditioner.
// Each variant must reach NewtonReference's minimizer, step after step, on a tet beam and on a
// cloth; and the VBD preconditioner must need fewer CG iterations than block Jacobi.
#include <gtest/gtest.h>

#include <string>

#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "vbd/mesh/builders.hpp"
#include "fixtures/scenes.hpp"
#include "vbd/reference/newton.hpp"
#include "vbd/reference/newton_pcg.hpp"

using namespace vbd;

namespace {

// A stiff stable Neo-Hookean beam, 10×2×2 cells, clamped at x = 0, one vertex of its free end
// on a line and one on a plane.
Model<double> beam() {
  Model<double> m;
  SolidMaterial mat;
  mat.youngs_modulus = 1e6;
  mat.poisson_ratio = 0.3;
  const TetMesh mesh = make_tet_box(10, 2, 2, {{1.0, 0.2, 0.2}}, {{0.0, -0.1, -0.1}});
  m.add_tet_mesh(mesh, mat);
  for (std::size_t v = 0; v < mesh.X.size(); ++v)
    if (mesh.X[v][0] <= 1e-12) m.fix_vertex(Index(v));
  m.constrain_to_line(Index(mesh.X.size() - 1), {{0.0, 1.0, 0.0}});
  m.constrain_to_plane(Index(mesh.X.size() - 2), {{0.0, 0.0, 1.0}});
  m.finalize();
  return m;
}

// A 12×12 StVK cloth with dihedral bending, pinned at two corners, over a ground plane.
Model<double> cloth() {
  Model<double> m;
  ClothMaterial c;
  c.youngs_modulus = 1e6;
  c.thickness = 1e-3;
  c.bending_stiffness = 1e-3;
  const int n = 12;
  m.add_cloth(make_cloth_grid(n, n, 1.0, 1.0, {{-0.5, 0.3, 0.5}}, {{1.0, 0.0, 0.0}}, {{0.0, 0.0, -1.0}}), c);
  m.fix_vertex(0);
  m.fix_vertex(n);
  m.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e4);
  m.finalize();
  return m;
}

// Steps of the scene, each minimized by the reference and by both Newton–PCG variants from the
// same start; returns the CG iterations of {block Jacobi, VBD} over all steps.
std::array<int, 2> check_scene(Model<double> model, const char* name, int steps) {
  SolverSettings set;
  set.initialization = Initialization::inertia;
  Solver<double> s(std::move(model), set);
  NewtonPcgSettings pj, pv;
  pj.preconditioner = PcgPreconditioner::block_jacobi;
  pv.preconditioner = PcgPreconditioner::vbd;
  NewtonPcg<double> jacobi(s.model(), pj), vbdp(s.model(), pv);
  const double h = 1.0 / 60.0;
  NewtonSettings ns;
  ns.tolerance = 1e-10;
  ns.max_iterations = 200;
  std::array<int, 2> cg{0, 0};
  for (int step = 0; step < steps; ++step) {
    s.begin_step(h);
    const std::vector<Vec3d> y(s.inertial_target().begin(), s.inertial_target().end());
    const std::vector<Vec3d> x0(s.positions().begin(), s.positions().end());
    const auto ref = newton_minimize(s, ns);
    EXPECT_TRUE(ref.converged) << name << " step " << step;
    NewtonReference<double> nr(s.model(), y, h);
    const double scale = nr.gradient(y).norm();
    const double moved = fixtures::distance<double>(ref.x, x0);
    EXPECT_GT(moved, 1e-4) << name << ": the step moves nothing, the test would prove little";
    NewtonPcg<double>* solvers[2] = {&jacobi, &vbdp};
    const char* names[2] = {"block Jacobi", "VBD"};
    for (int v = 0; v < 2; ++v) {
      const auto r = solvers[v]->solve(y, h, x0, ns, scale);
      EXPECT_TRUE(r.converged) << name << " " << names[v] << " step " << step;
      const double d = fixtures::distance<double>(r.x, ref.x);
      std::printf("%s step %d, %s: reference %d iterations, Newton-PCG %d (%d CG), "
                  "|x - x_ref| / |x_ref - x0| = %.2e\n",
                  name, step, names[v], ref.iterations, r.iterations, r.cg_iterations, d / moved);
      EXPECT_LT(d, 1e-8 * moved) << name << " " << names[v] << " step " << step;
      EXPECT_NEAR(r.objective, ref.objective, 1e-9 * std::abs(ref.objective))
          << name << " " << names[v] << " step " << step;
      cg[v] += r.cg_iterations;
    }
    s.set_iterate(ref.x);
    s.end_step();
  }
  return cg;
}

}  // namespace

TEST(NewtonPcg, SameMinimizerAsTheReferenceOnABeam) {
  const auto cg = check_scene(beam(), "beam", 3);
  std::printf("beam: CG iterations, block Jacobi %d, VBD %d\n", cg[0], cg[1]);
  EXPECT_LT(cg[1], cg[0]) << "the VBD preconditioner should need fewer CG iterations";
}

TEST(NewtonPcg, SameMinimizerAsTheReferenceOnACloth) {
  const auto cg = check_scene(cloth(), "cloth", 3);
  std::printf("cloth: CG iterations, block Jacobi %d, VBD %d\n", cg[0], cg[1]);
  EXPECT_LT(cg[1], cg[0]) << "the VBD preconditioner should need fewer CG iterations";
}

// Fixed vertices stay put, a lone free vertex falls to its target in one Newton step, and a
// fixed forcing works as Eisenstat–Walker does.
TEST(NewtonPcg, FixedVerticesAndFixedForcing) {
  Model<double> m;
  const std::vector<Vec3d> X = {{{0.0, 0.0, 0.0}}, {{1.0, 0.0, 0.0}}, {{3.0, 0.0, 0.0}}};
  const std::vector<double> mass = {1.0, 1.0, 2.0};
  const Index v = m.add_vertices(X, mass).first_vertex;
  const std::vector<std::array<Index, 2>> springs = {{v, v + 1}};
  m.add_springs(springs, 100.0);
  m.fix_vertex(v);
  m.finalize();
  NewtonPcgSettings ps;
  ps.eisenstat_walker = false;
  ps.forcing = 1e-8;
  NewtonPcg<double> t(m, ps);
  EXPECT_EQ(t.num_dofs(), 6);
  const std::vector<Vec3d> y = {X[0], {{1.0, -0.1, 0.0}}, {{3.0, -0.2, 0.1}}};
  const auto r = t.solve(y, 0.01, X);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.x[2][1], -0.2, 1e-12);
  EXPECT_NEAR(r.x[2][2], 0.1, 1e-12);
  EXPECT_EQ(r.x[0][0], 0.0);
  EXPECT_EQ(r.x[0][1], 0.0);
}

TEST(NewtonPcg, RefusesWhatIsNotAGradient) {
  Model<double> m;
  SolidMaterial s;
  s.damping = 0.01;
  m.add_tet_mesh(make_tet_box(1, 1, 1, {{0.1, 0.1, 0.1}}), s);
  m.finalize();
  EXPECT_THROW(NewtonPcg<double>{m}, InvalidInput);
}

// The preconditioner reads the incidence and the coloring: an unfinalized model is refused by
// name, not read out of range.
TEST(NewtonPcg, RefusesAnUnfinalizedModel) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(1, 1, 1, {{0.1, 0.1, 0.1}}), SolidMaterial{});
  try {
    NewtonPcg<double> pcg(m);
    ADD_FAILURE() << "accepted an unfinalized model";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("finalize"), std::string::npos) << e.what();
  }
}
