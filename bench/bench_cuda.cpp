// The device backend (vbd::cuda::CudaSolver): ms per step and µs per vertex update on the
// paper's scene classes, device memory per vertex and per element, and the CPU solver on the
// same scene beside it.
//
//   bench_cuda [--scenes beams,ball,cloth] [--scale S] [--steps 5] [--warmup 2]
//              [--iterations N] [--reals float,double] [--cpu] [--csv PATH]
//
// Scenes (built in code; --scale multiplies every cell count, 1 = the sizes below):
//   beams  twisting-beams class: four 1 m Neo-Hookean beams (120×13×13 cells each, 94,864
//          vertices, 405,600 tets), ends turned opposite ways, no gravity, 100 sweeps
//          (paper, RTX 4090: 60 ms per step at 100 iterations, 97K vertices, 266K tets)
//   ball   squishy-ball class: a Neo-Hookean tet ball (250,047 vertices, 1.43M tets) dropped on a frictional
//          ground plane, 120 sweeps (paper, RTX 4090: 15 ms per step at 120 iterations; its
//          ball also has self-contact, which the device backend does not run yet)
//   cloth  a 256×256 StVK cloth with bending, pinned at two corners, 20 sweeps
//
// Built against vbd::cuda when the project was configured with -DVBD_WITH_CUDA=ON, else against
// vbd::cuda_omp (the same device code on the CPU cores through Thrust's OpenMP system: those
// figures are CPU figures and say so in the device_system column). The CUDA build on a machine
// without a GPU prints that and exits 0.
//
// µs per vertex update = the step's time / (sweeps × free vertices): the whole step (initial
// guess, guard, residuals, corrections), not the sweeps alone.
//
// CSV (stdout and --csv, default bench/results/cuda.csv):
//   scene,solver,device_system,real,vertices,elements,sweeps,steps,ms_per_step_median,
//   us_per_vertex_update,device_bytes_per_vertex,device_bytes_per_element,paper_ms_per_step
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "common.hpp"
#include "vbd/cuda/solver.hpp"
#include "vbd/vbd.hpp"

namespace {

using namespace vbd;

struct Options {
  std::vector<std::string> scenes{"beams", "ball", "cloth"};
  double scale = 1.0;
  int steps = 5;
  int warmup = 2;
  int iterations = 0;  // 0: the scene's
  std::vector<std::string> reals{"float"};
  bool cpu = false;
  std::string csv = "bench/results/cuda.csv";
};

Options parse(int argc, char** argv) {
  Options o;
  CLI::App app{"The device backend: ms per step and us per vertex update on the paper's scene "
               "classes, device memory per vertex and per element.",
               "bench_cuda"};
  app::set_help(app);
  app.add_option("--scenes", o.scenes, "scenes (default beams,ball,cloth)")
      ->delimiter(',')->check(CLI::IsMember({"beams", "ball", "cloth"}));
  app.add_option("--scale", o.scale,
                 "multiplies the scenes' cell counts (1: 94,864, 250,047, 66,049 vertices)")
      ->type_name("S")->check(app::positive_number());
  app.add_option("--steps", o.steps, "timed steps (default 5)")->check(app::at_least(1));
  app.add_option("--warmup", o.warmup, "untimed steps first (default 2)")->check(app::at_least(0));
  app.add_option("--iterations", o.iterations, "sweeps per step (default: the scene's)")
      ->check(app::at_least(1));
  app.add_option("--reals", o.reals, "precisions (default float)")
      ->delimiter(',')->check(CLI::IsMember({"float", "double"}));
  app.add_flag("--cpu", o.cpu, "also time vbd::Solver on the same scene")->disable_flag_override();
  app.add_option("--csv", o.csv, "the CSV file (default bench/results/cuda.csv)");
  bench::parse_or_exit(app, argc, argv);
  return o;
}

int scaled(int cells, double s) { return std::max(1, int(cells * s + 0.5)); }

template <typename Real>
struct SceneSpec {
  Model<Real> model;
  int iterations = 20;
  double h = 1.0 / 60;
  double paper_ms = -1.0;
};

template <typename Real>
SceneSpec<Real> make_scene(const std::string& name, double s) {
  SceneSpec<Real> spec;
  Model<Real>& m = spec.model;
  if (name == "beams") {
    SolidMaterial mat;
    mat.youngs_modulus = 1e6;
    mat.poisson_ratio = 0.4;
    mat.damping = 0.005;
    for (int b = 0; b < 4; ++b) {
      const Vec3d origin{{-0.5, 1.0, -0.3 + 0.2 * b}};
      const TetMesh mesh =
          make_tet_box(scaled(120, s), scaled(13, s), scaled(13, s), {{1.0, 0.1, 0.1}}, origin);
      const Index first = m.add_tet_mesh(mesh, mat, "beam").first_vertex;
      std::vector<Index> left, right;
      for (std::size_t i = 0; i < mesh.X.size(); ++i) {
        if (mesh.X[i][0] <= origin[0] + 1e-9) left.push_back(first + Index(i));
        if (mesh.X[i][0] >= origin[0] + 1.0 - 1e-9) right.push_back(first + Index(i));
      }
      RigidMotion turn;
      turn.pivot = {{0.0, 1.05, -0.25 + 0.2 * b}};
      turn.axis = {{1.0, 0.0, 0.0}};
      turn.angular_velocity = -1.5708;
      m.add_kinematic_group(left, turn);
      turn.angular_velocity = 1.5708;
      m.add_kinematic_group(right, turn);
    }
    spec.iterations = 100;
    spec.h = 1.0 / 60;
    spec.paper_ms = 60.0;
  } else if (name == "ball") {
    SolidMaterial mat;
    mat.youngs_modulus = 3e4;
    mat.poisson_ratio = 0.45;
    mat.density = 500;
    mat.damping = 0.005;
    m.add_tet_mesh(make_tet_ball(0.5, scaled(62, s), {{0.0, 0.6, 0.0}}), mat, "ball");
    m.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.3);
    spec.iterations = 120;
    spec.h = 1.0 / 60;
    spec.paper_ms = 15.0;
  } else {
    ClothMaterial c;
    c.damping = 0.01;
    const int n = scaled(256, s);
    m.add_cloth(make_cloth_grid(n, n, 1.0, 1.0), c, "cloth");
    m.fix_vertex(0);
    m.fix_vertex(n);
    spec.iterations = 20;
    spec.h = 1.0 / 60;
  }
  m.finalize();
  return spec;
}

template <typename SolverT>
double time_steps(SolverT& solver, double h, int warmup, int steps, bool& ok) {
  ok = true;
  for (int k = 0; k < warmup; ++k) ok = solver.step(h).ok() && ok;
  std::vector<double> ms;
  for (int k = 0; k < steps; ++k) {
    const auto t0 = bench::WallClock::now();
    ok = solver.step(h).ok() && ok;
    ms.push_back(bench::ms_since(t0));
  }
  return bench::median(ms);
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  if (!cuda::device_available()) {
    std::printf("bench_cuda: no device for the %s build (no GPU on this machine): nothing measured\n",
                cuda::device_system());
    return 0;
  }
  bench::CsvWriter csv = bench::open_csv_or_exit(o.csv);
  csv.header("bench_cuda: the device backend against the paper's scene classes",
             bench::command_line(argc, argv));
  csv.comment(std::string("device system: ") + cuda::device_system() +
              (std::strcmp(cuda::device_system(), "omp") == 0
                   ? " (Thrust's OpenMP system: the device code on the CPU cores, not a GPU)"
                   : ""));
  csv.line("scene,solver,device_system,real,vertices,elements,sweeps,steps,ms_per_step_median,"
           "us_per_vertex_update,device_bytes_per_vertex,device_bytes_per_element,paper_ms_per_step");
  bool all_ok = true;
  for (const std::string& name : o.scenes) {
    for (const std::string& real : o.reals) {
      auto run = [&]<typename Real>(Real) {
        SceneSpec<Real> spec = make_scene<Real>(name, o.scale);
        const auto model = std::make_shared<const Model<Real>>(std::move(spec.model));
        SolverSettings st;
        st.iterations = o.iterations > 0 ? o.iterations : spec.iterations;
        if (name == "beams") st.gravity = Vec3d::zero();
        Index free_vertices = 0;
        for (auto c : model->constraints()) free_vertices += c == VertexConstraint::fixed ? 0 : 1;
        const double nv = double(model->num_vertices()), ne = double(model->num_elements());
        auto row = [&](const char* solver, const char* system, double ms, double bytes) {
          char buf[512];
          std::snprintf(buf, sizeof buf, "%s,%s,%s,%s,%d,%zu,%d,%d,%.4f,%.5f,%s,%s,%s", name.c_str(),
                        solver, system, real.c_str(), model->num_vertices(),
                        model->num_elements(), st.iterations, o.steps, ms,
                        1e3 * ms / (double(st.iterations) * double(std::max<Index>(1, free_vertices))),
                        bytes > 0 ? std::to_string(bytes / nv).c_str() : "",
                        bytes > 0 ? std::to_string(bytes / ne).c_str() : "",
                        spec.paper_ms > 0 ? std::to_string(spec.paper_ms).c_str() : "");
          csv.line(buf);
        };
        {
          cuda::CudaSolver<Real> dev(model, st);
          bool ok = false;
          const double ms = time_steps(dev, spec.h, o.warmup, o.steps, ok);
          all_ok = all_ok && ok;
          row("cuda::CudaSolver", cuda::device_system(), ms, double(dev.device_bytes()));
        }
        if (o.cpu) {
          Solver<Real> cpu(model, st);
          bool ok = false;
          const double ms = time_steps(cpu, spec.h, o.warmup, o.steps, ok);
          all_ok = all_ok && ok;
          row("Solver", "cpu", ms, 0.0);
        }
      };
      if (real == "float") run(float{});
      else run(double{});
    }
  }
  if (!all_ok) {
    std::fprintf(stderr, "bench_cuda: a step failed (see the solver's report)\n");
    return 1;
  }
  return 0;
}
