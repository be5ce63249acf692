// Memory of a simulation per vertex and per element: the heap the library holds, measured by
// the C library's allocator (glibc mallinfo2: bytes in use, small and mmapped blocks), at four
// stages of building and running a scene:
//   mesh    the input mesh (TetMesh / TriMesh), as the user builds it
//   model   Model after add_* and finalize (rest data, element blocks, coloring, adjacency)
//   solver  Solver constructed on the model (state, vertex-local records, scratch)
//   stepped after `--steps` steps (what the first steps allocate: buffers sized on demand)
// Each row reports the stage's own bytes and the library's total (model + solver + stepped,
// the mesh excluded: a user may drop it after add_*) per vertex and per element.
//
//   bench_memory [--scene box,cloth] [--sizes 46,256] [--reals float,double] [--steps 2]
//                [--csv PATH]
//
// Sizes: vertices per side of the box (n³ vertices, tets over (n−1)³ cubes: make_tet_box), quads per side of
// the cloth (StVK membrane and dihedral bending, pinned at two corners).
//
// CSV (stdout and --csv, default bench/results/memory.csv; '#' lines are comments):
//   scene,vertices,elements,real,stage,bytes,bytes_per_vertex,bytes_per_element
// with stage = mesh | model | solver | stepped | library (model + solver + stepped), and the
// model's parts: model:elements, model:incidence, model:records, model:record_damping (the
// element blocks' vector capacities) and model:other (the rest: vertices, coloring, bodies).
#include <cstdio>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "common.hpp"
#include "vbd/vbd.hpp"

namespace {

using namespace vbd;

struct Options {
  std::vector<std::string> scenes{"box", "cloth"};
  std::vector<long> sizes{};  // default: 46 for the box, 256 for the cloth
  std::vector<std::string> reals{"float", "double"};
  int steps = 2;
  std::string csv = "bench/results/memory.csv";
};

Options parse(int argc, char** argv) {
  Options o;
  CLI::App app{"Heap bytes per vertex and per element of a model and its solver, by stage.",
               "bench_memory"};
  app::set_help(app);
  app.add_option("--scene", o.scenes, "box (SNH tets) and/or cloth (StVK + bending) (default box,cloth)")
      ->delimiter(',')->check(CLI::IsMember({"box", "cloth"}));
  app.add_option("--sizes", o.sizes,
                 "vertices per side of the box / quads per side of the cloth (default 46 / 256)")
      ->delimiter(',')->check(app::at_least(2));
  app.add_option("--reals", o.reals, "precisions (default float,double)")
      ->delimiter(',')->check(CLI::IsMember({"float", "double"}));
  app.add_option("--steps", o.steps, "steps before the last measure (default 2)")->check(app::at_least(0));
  app.add_option("--csv", o.csv, "the CSV file (default bench/results/memory.csv)");
  bench::parse_or_exit(app, argc, argv);
  return o;
}

long long heap_in_use() { return app::heap_bytes_in_use(); }

template <typename V>
long long bytes_of(const V& v) {
  return static_cast<long long>(v.capacity() * sizeof(typename V::value_type));
}

template <typename Real>
void run(const std::string& scene, long size, const std::string& real, const Options& o,
         bench::CsvWriter& out) {
  const long long h0 = heap_in_use();
  TetMesh tets;
  TriMesh cloth;
  if (scene == "box") tets = make_tet_box(int(size) - 1, int(size) - 1, int(size) - 1, {{1.0, 1.0, 1.0}});
  else cloth = make_cloth_grid(int(size), int(size), 1.0, 1.0, {{0.0, 1.0, 0.0}});
  const long long h_mesh = heap_in_use();
  auto model = std::make_unique<Model<Real>>();
  if (scene == "box") {
    SolidMaterial mat;
    mat.youngs_modulus = 1e5;
    mat.damping = 0.01;  // as every scene file: damped
    model->add_tet_mesh(tets, mat, "box");
    for (Index i = 0; i < model->num_vertices(); ++i)
      if (tets.X[std::size_t(i)][0] <= 1e-12) model->fix_vertex(i);
  } else {
    ClothMaterial mat;
    mat.areal_density = 0.2;
    mat.damping = 0.01;
    model->add_cloth(cloth, mat, "cloth");
    model->fix_vertex(0);
    model->fix_vertex(Index(size));
  }
  model->finalize();
  const long long h_model = heap_in_use();
  const double nv = double(model->num_vertices()), ne = double(model->num_elements());
  // What the element blocks hold (capacities): the elements (rest data), the vertex →
  // element incidence, the vertex-local records (a copy of the rest data per incidence, in
  // sweep order) and their damping coefficients.
  long long b_elements = 0, b_incidence = 0, b_records = 0, b_record_kd = 0;
  std::apply(
      [&](const auto&... blk) {
        auto add = [&](const auto& b) {
          b_elements += bytes_of(b.elements) + bytes_of(b.tear_stretch);
          b_incidence += bytes_of(b.entries) + bytes_of(b.first) + bytes_of(b.last);
          b_records += bytes_of(b.local) + bytes_of(b.local_range);
          b_record_kd += bytes_of(b.local_k_d);
        };
        (add(blk), ...);
      },
      std::as_const(*model).blocks());
  {
    Solver<Real> s(std::move(*model));
    const long long h_solver = heap_in_use();
    for (int k = 0; k < o.steps; ++k) {
      const StepReport r = s.step(1.0 / 60.0);
      if (!r.ok()) throw std::runtime_error("step failed: " + r.message);
    }
    const long long h_stepped = heap_in_use();
    // The model moved into the solver: what the moved-from shell still holds is counted with
    // the model (it is freed with it below).
    const std::string name = scene == "box" ? "snh_box_clamped" : "stvk_cloth_bending_pinned";
    auto row = [&](const char* stage, long long bytes) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "%s,%.0f,%.0f,%s,%s,%lld,%.1f,%.1f", name.c_str(), nv, ne,
                    real.c_str(), stage, bytes, double(bytes) / nv, double(bytes) / ne);
      out.line(buf);
    };
    row("mesh", h_mesh - h0);
    row("model", h_model - h_mesh);
    row("model:elements", b_elements);
    row("model:incidence", b_incidence);
    row("model:records", b_records);
    row("model:record_damping", b_record_kd);
    row("model:other", (h_model - h_mesh) - b_elements - b_incidence - b_records - b_record_kd);
    row("solver", h_solver - h_model);
    row("stepped", h_stepped - h_solver);
    row("library", h_stepped - h_mesh);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  if (heap_in_use() < 0) {
    std::fprintf(stderr, "bench_memory: this C library does not report heap use (glibc >= 2.33 "
                         "needed); nothing measured\n");
    return 0;
  }
  bench::CsvWriter out = bench::open_csv_or_exit(o.csv);
  out.header("bench_memory: heap bytes in use (glibc mallinfo2) by stage; library = model + "
             "solver + stepped (" + std::to_string(o.steps) + " steps of 1/60 s, 20 sweeps)",
             bench::command_line(argc, argv));
  out.line("scene,vertices,elements,real,stage,bytes,bytes_per_vertex,bytes_per_element");
  try {
    for (const auto& scene : o.scenes) {
      std::vector<long> sizes = o.sizes;
      if (sizes.empty()) sizes = {scene == "box" ? 46L : 256L};
      for (long n : sizes)
        for (const auto& r : o.reals) {
          if (r == "float") run<float>(scene, n, r, o, out);
          else run<double>(scene, n, r, o, out);
        }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
