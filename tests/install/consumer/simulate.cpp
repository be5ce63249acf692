// A program that only simulates, linking vbd::vbd alone: a soft tet box on a floor plane and
// a cloth pinned by two corners, stepped with the default settings. Exits non-zero when a
// step fails, a position is not finite, or a free vertex did not fall.
#include <cstdio>
#include <memory>

#include <vbd/vbd.hpp>

// The core's interface carries no Eigen: its include directory must not reach the compiler
// (VBD_CONSUMER_CHECK_NO_EIGEN: set where the compiler does not find Eigen by itself).
#if defined(VBD_CONSUMER_CHECK_NO_EIGEN) && __has_include(<Eigen/Core>)
#error "vbd::vbd put Eigen on the include path"
#endif

int main() {
  using namespace vbd;
  auto model = std::make_shared<Model<double>>();
  SolidMaterial rubber;
  rubber.youngs_modulus = 1e5;
  rubber.density = 500.0;
  const BodyHandle box =
      model->add_tet_mesh(make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}, {{-0.15, 0.2, -0.15}}), rubber, "box");
  ClothMaterial cotton;
  cotton.youngs_modulus = 5e4;
  cotton.areal_density = 0.2;
  const int n = 6;
  const BodyHandle cloth =
      model->add_cloth(make_cloth_grid(n, n, 0.5, 0.5, {{-0.25, 1.0, -0.25}}), cotton, "cloth");
  const Index pin_a = cloth.vertex(n * (n + 1)), pin_b = cloth.vertex(n * (n + 1) + n);
  model->fix_vertex(pin_a);
  model->fix_vertex(pin_b);
  model->add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.0);
  model->finalize();

  Solver<double> solver(model);
  const Index box_v = box.first_vertex;
  const Index cloth_v = cloth.first_vertex;  // the grid's corner (0, 0): free
  const Vec3d box_start = solver.positions()[box_v], cloth_start = solver.positions()[cloth_v];
  const Vec3d pin_start = solver.positions()[pin_a];
  const int steps = 10;
  for (int k = 0; k < steps; ++k) {
    const StepReport r = solver.step(1.0 / 120.0);
    if (!r.ok()) {
      std::fprintf(stderr, "step %d: %s\n", k, r.message.c_str());
      return 1;
    }
  }
  for (const Vec3d& x : solver.positions())
    if (!all_finite(x)) {
      std::fprintf(stderr, "a position is not finite\n");
      return 2;
    }
  const Vec3d box_end = solver.positions()[box_v], cloth_end = solver.positions()[cloth_v];
  const Vec3d pin_end = solver.positions()[pin_a];
  std::printf("%d steps of %d vertices: box vertex y %.4f -> %.4f, cloth vertex y %.4f -> %.4f\n",
              steps, int(model->num_vertices()), box_start[1], box_end[1], cloth_start[1],
              cloth_end[1]);
  // Gravity pulls both bodies down; the pinned corner stays where it was.
  if (!(box_end[1] < box_start[1] - 1e-4)) return 3;
  if (!(cloth_end[1] < cloth_start[1] - 1e-4)) return 4;
  if (!(pin_end[0] == pin_start[0] && pin_end[1] == pin_start[1] && pin_end[2] == pin_start[2]))
    return 5;
  return 0;
}
