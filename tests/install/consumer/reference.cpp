// A user of vbd::reference: one implicit Euler step of a clamped tet box solved by the Newton
// reference (newton_minimize, Eigen), compared with the VBD iterate. Exits non-zero when Newton
// does not converge or its minimizer is not finite.
#include <cmath>
#include <cstdio>

#include <vbd/mesh/builders.hpp>
#include <vbd/reference/newton.hpp>
#include <vbd/solver/solver.hpp>

int main() {
  using namespace vbd;
  Model<double> model;
  SolidMaterial mat;
  mat.youngs_modulus = 1e5;
  const BodyHandle beam = model.add_tet_mesh(make_tet_box(4, 2, 2, {{0.4, 0.1, 0.1}}), mat, "beam");
  for (Index v = 0; v < beam.num_vertices; ++v)
    if (model.rest_positions()[beam.vertex(v)][0] == 0.0) model.fix_vertex(beam.vertex(v));
  model.finalize();

  Solver<double> solver(std::move(model));
  solver.begin_step(1.0 / 60.0);
  const NewtonResult<double> ref = newton_minimize(solver);
  if (!ref.converged) {
    std::fprintf(stderr, "Newton did not converge: |g| %g of %g\n", ref.gradient, ref.initial_gradient);
    return 1;
  }
  double dist = 0.0;
  for (std::size_t i = 0; i < ref.x.size(); ++i) {
    if (!all_finite(ref.x[i])) return 2;
    for (int c = 0; c < 3; ++c) dist += std::abs(ref.x[i][c] - solver.positions()[i][c]);
  }
  for (int k = 0; k < 20; ++k)
    if (!solver.sweep()) return 3;
  double dist_after = 0.0;
  for (std::size_t i = 0; i < ref.x.size(); ++i)
    for (int c = 0; c < 3; ++c) dist_after += std::abs(ref.x[i][c] - solver.positions()[i][c]);
  solver.end_step();
  std::printf("reference: Newton in %d iterations; VBD distance to it %.3g -> %.3g after 20 sweeps\n",
              ref.iterations, dist, dist_after);
  // The sweeps approach the step's minimizer.
  if (!(dist_after < dist)) return 4;
  return 0;
}
