// The vertex kernel (vbd/solver/vertex_kernel.hpp) as free functions over the solver's view:
// its forces are the gradient of its own line-search objective, its blocks the derivative of
// its forces, and a loop written outside the solver over kernel::update_vertex reproduces the
// solver's sweep bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "vbd/mesh/builders.hpp"
#include "vbd/solver/solver.hpp"

using namespace vbd;

namespace {

// Every element type in one model: a StVK cloth and a Neo-Hookean cloth (membranes and
// bending), a stable Neo-Hookean and a StVK tet box, a spring chain; a ground the boxes rest
// in, with friction coefficient mu (smoothed over 0.5 m/s, so that central differences of
// its potential resolve the smoothing). `damping` on every material.
Model<double> mixed_model(double damping, double mu = 0.5) {
  Model<double> m;
  ClothMaterial c;
  c.youngs_modulus = 2e5;
  c.damping = damping;
  c.bending_stiffness = 1e-3;
  m.add_cloth(make_cloth_grid(4, 4, 0.4, 0.4, {{0.0, 0.5, 0.0}}), c, "stvk cloth");
  c.model = MembraneModel::neo_hookean;
  m.add_cloth(make_cloth_grid(3, 3, 0.3, 0.3, {{1.0, 0.5, 0.0}}), c, "nh cloth");
  SolidMaterial s;
  s.youngs_modulus = 1e5;
  s.damping = damping;
  m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{0.0, -0.01, 1.0}}), s, "snh box");
  s.model = SolidModel::stvk;
  m.add_tet_mesh(make_tet_box(2, 2, 2, {{0.2, 0.2, 0.2}}, {{1.0, -0.01, 1.0}}), s, "stvk box");
  m.add_spring_mesh(make_spring_chain(4, 0.1, {{2.0, 1.0, 0.0}}), 0.05, 200.0, damping);
  m.fix_vertex(0);
  m.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e4, mu, 0.5);
  m.finalize();
  return m;
}

// A model mid-step: begun, two sweeps done (the iterate away from x^t and y).
Solver<double> mid_step(Model<double> m, SolverSettings s) {
  Solver<double> solver(std::move(m), s);
  solver.step(1.0 / 60.0);
  solver.begin_step(1.0 / 60.0);
  solver.sweep();
  solver.sweep();
  return solver;
}

}  // namespace

// f_i = −∂G_i/∂x_i and H_i = −∂f_i/∂x_i (central differences of the kernel's own
// local_objective and forces), on every vertex of a model that holds every element type and
// penetrating half-space contacts, through the records and the incidence alike. The exact
// blocks are checked without friction: its block leaves out the derivative through the
// sliding speed by design (docs/method.md §5), while its force is exact and checked with it.
TEST(VertexKernel, ForcesAndBlocksAreTheDerivativesOfTheLocalObjective) {
  for (const double mu : {0.0, 0.5}) {
    SolverSettings set;
    set.psd_projection = false;  // the exact blocks
    auto solver = mid_step(mixed_model(0.0, mu), set);
    auto view = solver.kernel_view();
    std::vector<Vec3d> x(solver.positions().begin(), solver.positions().end());
    view.x = x.data();  // differences move one vertex of this copy
    const double eps = 1e-6;
    int touching = 0;
    for (Index i = 0; i < Index(x.size()); ++i) {
      const Vec3d xi = x[i];
      Vec3d f;
      Mat3d H;
      touching += kernel::accumulate_vertex<false>(view, i, f, H) ? 1 : 0;
      double scale_f = 1.0, scale_h = 1.0;
      for (int r = 0; r < 3; ++r) {
        scale_f = std::max(scale_f, std::abs(f[r]));
        for (int c = 0; c < 3; ++c) scale_h = std::max(scale_h, std::abs(H(r, c)));
      }
      for (int k = 0; k < 3; ++k) {
        Vec3d xp = xi, xm = xi;
        xp[k] += eps;
        xm[k] -= eps;
        const double dg =
            (kernel::local_objective(view, i, xp) - kernel::local_objective(view, i, xm)) /
            (2 * eps);
        EXPECT_NEAR(-dg, f[k], 1e-6 * scale_f) << "vertex " << i << ", component " << k;
        if (mu > 0.0) continue;
        Vec3d fp, fm;
        Mat3d Hp, Hm;
        x[i] = xp;
        kernel::accumulate_vertex<false>(view, i, fp, Hp);
        x[i] = xm;
        kernel::accumulate_vertex<false>(view, i, fm, Hm);
        x[i] = xi;
        for (int r = 0; r < 3; ++r)
          EXPECT_NEAR(-(fp[r] - fm[r]) / (2 * eps), H(r, k), 1e-6 * scale_h)
              << "vertex " << i << ", entry (" << r << ", " << k << ")";
      }
    }
    EXPECT_GT(touching, 0) << "no vertex in the half space: the contact terms went untested";
  }
}

// The solver's sweep is the kernel's update in color order and nothing else: a loop written
// against the public view alone, at the default settings (PSD projection, damping, planes with
// friction, a pinned vertex), gives the same bits, with and without the line search, at each
// instruction set the machine has (the loop run through the same dispatch, vbd/core/simd.hpp).
TEST(VertexKernel, ALoopOverTheKernelReproducesTheSweep) {
  std::vector<SimdLevel> levels{SimdLevel::generic};
  if (supported_simd_level() != SimdLevel::generic) levels.push_back(supported_simd_level());
  for (std::size_t run = 0; run < 2 * levels.size(); ++run) {
    const SimdLevel level = levels[run / 2];
    const bool line_search = run % 2 == 1;
    ScopedSimdLevel scope(level);
    SolverSettings set;
    set.line_search = line_search;
    set.rigid_correction = false;  // a step stage, not part of the sweep
    auto a = mid_step(mixed_model(0.01), set);
    auto b = mid_step(mixed_model(0.01), set);
    a.sweep();

    const auto view = b.kernel_view();
    const auto params = b.update_params();
    const auto& col = b.model().coloring();
    kernel::NoExtra none;
    int moved = 0;
    for (int c = 0; c < col.num_colors(); ++c)
      detail::run_simd(level, [&] {
        for (const Index v : col.group(c)) {
          if (view.constraint[v] == VertexConstraint::fixed) continue;
          bool touching = false;
          moved += kernel::update_vertex<true>(view, v, params, none, touching) ==
                   kernel::UpdateOutcome::moved;
        }
      });
    EXPECT_GT(moved, 0);
    const auto& xa = a.positions();
    const auto& xb = b.positions();
    ASSERT_EQ(xa.size(), xb.size());
    for (std::size_t i = 0; i < xa.size(); ++i)
      for (int k = 0; k < 3; ++k)
        ASSERT_EQ(xa[i][k], xb[i][k]) << "vertex " << i << " (line search " << line_search
                                      << ", " << to_string(level) << ")";
  }
}

// The update reports what it did: a vertex whose system is singular (no mass, no element, no
// contact; fixed by the model, released at run time) is skipped and stays put; a fixed vertex
// is left alone; a NaN in the state is reported, never written.
TEST(VertexKernel, UpdateOutcomesAreReportedAndLeaveTheVertexAlone) {
  Model<double> m;
  const std::vector<Vec3d> X = {{{0.0, 0.0, 0.0}}, {{1.0, 0.0, 0.0}}};
  const std::vector<double> mass = {0.0, 1.0};
  m.add_vertices(X, mass);
  m.fix_vertex(0);
  m.finalize();
  Solver<double> solver(std::move(m));
  solver.release_vertex(0);
  solver.begin_step(0.01);
  auto view = solver.kernel_view();
  const auto params = solver.update_params();
  kernel::NoExtra none;
  bool touching = true;
  EXPECT_EQ(kernel::update_vertex<true>(view, 0, params, none, touching),
            kernel::UpdateOutcome::singular);
  EXPECT_FALSE(touching);
  EXPECT_EQ(solver.positions()[0][0], 0.0);
  EXPECT_EQ(kernel::update_vertex<true>(view, 1, params, none, touching),
            kernel::UpdateOutcome::moved);  // falls towards y
  {
    // a fixed vertex handed to the kernel stays where it is
    std::vector<VertexConstraint> cons(view.constraint, view.constraint + 2);
    cons[1] = VertexConstraint::fixed;
    auto fixed_view = view;
    fixed_view.constraint = cons.data();
    const Vec3d at = solver.positions()[1];
    EXPECT_EQ(kernel::update_vertex<true>(fixed_view, 1, params, none, touching),
              kernel::UpdateOutcome::rejected);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(solver.positions()[1][k], at[k]);
  }
  std::vector<Vec3d> y(view.y, view.y + 2);
  y[1][1] = std::nan("");
  view.y = y.data();
  const Vec3d before = solver.positions()[1];
  EXPECT_EQ(kernel::update_vertex<true>(view, 1, params, none, touching),
            kernel::UpdateOutcome::non_finite);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(solver.positions()[1][k], before[k]);
}
