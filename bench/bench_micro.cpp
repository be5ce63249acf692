// Google Benchmark micro-benchmarks of the solver's building blocks:
//
//   BM_Accumulate<E>      E::accumulate<false> per element on 256 random valid elements
//                         (positions pre-gathered: element math only), items = elements;
//                         E = Spring, StVKTet, StableNeoHookeanTet, StVKMembrane,
//                         NeoHookeanMembrane, DihedralBending (float and double)
//   BM_AccumulateProjected<E>  the same with accumulate<true> (the PSD-projected block the
//                         solver uses by default), double
//   BM_Coloring/V         color_graph (smallest-last + balancing) of the vertex graph of a tet
//                         box of ~V vertices, items = vertices
//   BM_SolveSymmetric3    the 3×3 block solve on random SPD matrices, items = solves
//   BM_ProjectPSD         3×3 PSD projection (Jacobi eigen) on random indefinite symmetric
//                         matrices, items = projections
//   BM_Sweep<Real>/V/T    one full Solver::sweep() on a clamped SNH tet box of ~V vertices
//                         (1K, 10K, 100K, 1M) with T threads, after two warm-up steps; items =
//                         vertex updates, so items_per_second = vertex updates / s (wall
//                         clock), and the counters ns_per_vertex (wall) and cpu_ns_per_vertex
//                         (process CPU time, all threads) per vertex update: flat across sizes
//                         when the sweep scales linearly
//
//   bench_micro [--benchmark_filter=REGEX] [--benchmark_out=micro.json
//                --benchmark_out_format=json] ...
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "fixtures/cloth_fixtures.hpp"
#include "vbd/vbd.hpp"

namespace {

using namespace vbd;

constexpr int BATCH = 256;

template <typename Real>
Vec3T<Real> random_vec(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return Vec3T<Real>{{Real(u(rng)), Real(u(rng)), Real(u(rng))}};
}

// A random well-shaped rest tet (positive volume, no sliver) and a random deformation of it
// with det F in a sane range: F = I + 0.3 * random, kept when 0.5 < det F < 1.5.
struct RandomTet {
  Mat3d Dm_inv;
  double volume;
  Vec3d x[4];
};

RandomTet random_tet(std::mt19937& rng) {
  for (;;) {
    Vec3d X[4];
    for (auto& p : X) p = random_vec<double>(rng, 0.0, 0.1);
    Mat3d Dm{};
    for (int k = 0; k < 3; ++k) Dm.set_col(k, X[k + 1] - X[0]);
    double det = determinant(Dm);
    if (det < 0) {
      std::swap(X[1], X[2]);
      for (int k = 0; k < 3; ++k) Dm.set_col(k, X[k + 1] - X[0]);
      det = -det;
    }
    // reject slivers: volume against the cube of the longest edge
    double lmax = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) lmax = std::max(lmax, norm(X[a] - X[b]));
    if (det / 6.0 < 0.01 * lmax * lmax * lmax) continue;
    Mat3d F = Mat3d::identity();
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) F.m[r][c] += u(rng);
    const double J = determinant(F);
    if (!(J > 0.5 && J < 1.5)) continue;
    RandomTet t;
    t.Dm_inv = inverse(Dm, det);
    t.volume = det / 6.0;
    const Vec3d shift = random_vec<double>(rng, -1.0, 1.0);
    for (int k = 0; k < 4; ++k) t.x[k] = F * X[k] + shift;
    return t;
  }
}

template <typename E>
struct Batch {
  using Real = typename E::Real;
  std::vector<typename E::Element> elements;
  std::vector<std::array<Vec3T<Real>, E::VERTICES>> x;
};

// 1 MPa, ν = 0.3 Lamé parameters.
constexpr double MU = 1e6 / (2 * 1.3), LAMBDA = 1e6 * 0.3 / (1.3 * 0.4);

template <typename Real>
void fill(Batch<StableNeoHookeanTet<Real>>& b, std::mt19937& rng) {
  for (int k = 0; k < BATCH; ++k) {
    const RandomTet t = random_tet(rng);
    typename StableNeoHookeanTet<Real>::Element e{};
    for (int q = 0; q < 4; ++q) e.v[q] = q;
    e.Dm_inv = cast<Real>(t.Dm_inv);
    e.volume = Real(t.volume);
    StableNeoHookeanTet<Real>::set_material(e, Real(MU), Real(LAMBDA));
    b.elements.push_back(e);
    b.x.push_back({cast<Real>(t.x[0]), cast<Real>(t.x[1]), cast<Real>(t.x[2]), cast<Real>(t.x[3])});
  }
}

template <typename Real>
void fill(Batch<StVKTet<Real>>& b, std::mt19937& rng) {
  for (int k = 0; k < BATCH; ++k) {
    const RandomTet t = random_tet(rng);
    typename StVKTet<Real>::Element e{};
    for (int q = 0; q < 4; ++q) e.v[q] = q;
    e.Dm_inv = cast<Real>(t.Dm_inv);
    e.volume = Real(t.volume);
    e.mu = Real(MU);
    e.lambda = Real(LAMBDA);
    b.elements.push_back(e);
    b.x.push_back({cast<Real>(t.x[0]), cast<Real>(t.x[1]), cast<Real>(t.x[2]), cast<Real>(t.x[3])});
  }
}

template <typename Real>
void fill(Batch<Spring<Real>>& b, std::mt19937& rng) {
  std::uniform_real_distribution<double> stretch(0.7, 1.3);
  for (int k = 0; k < BATCH; ++k) {
    const Vec3d a = random_vec<double>(rng, -1.0, 1.0);
    Vec3d d = random_vec<double>(rng, -1.0, 1.0);
    const double L = 0.05;
    d = (L * stretch(rng) / std::max(1e-3, norm(d))) * d;
    typename Spring<Real>::Element e{};
    e.v[0] = 0;
    e.v[1] = 1;
    e.rest_length = Real(L);
    e.k = Real(1e4);
    e.k_d = Real(0);
    b.elements.push_back(e);
    b.x.push_back({cast<Real>(a), cast<Real>(a + d)});
  }
}

// Membranes and hinges: the random valid rest elements and general deformations (stretches
// 0.6–1.6, noise 0.1) of the cloth energy tests.
template <typename E>
void fill_cloth(Batch<E>& b, std::mt19937& rng) {
  namespace tc = vbd::test::cloth;
  for (int k = 0; k < BATCH; ++k) {
    const tc::Sample<E> smp = tc::make_sample<E>(rng);
    const auto x = tc::deform(smp, tc::Mode::general, rng);
    typename E::Element e = smp.e;
    for (int q = 0; q < E::VERTICES; ++q) e.v[q] = q;
    b.elements.push_back(e);
    b.x.push_back(tc::cast_positions<typename E::Real>(x));
  }
}
template <typename Real>
void fill(Batch<StVKMembrane<Real>>& b, std::mt19937& rng) {
  fill_cloth(b, rng);
}
template <typename Real>
void fill(Batch<NeoHookeanMembrane<Real>>& b, std::mt19937& rng) {
  fill_cloth(b, rng);
}
template <typename Real>
void fill(Batch<DihedralBending<Real>>& b, std::mt19937& rng) {
  fill_cloth(b, rng);
}

template <typename E, bool PROJECT>
void accumulate_batch(benchmark::State& state) {
  using Real = typename E::Real;
  std::mt19937 rng(42);
  Batch<E> b;
  fill(b, rng);
  for (auto _ : state) {
    Vec3T<Real> f = Vec3T<Real>::zero();
    Mat3T<Real> H = Mat3T<Real>::zero();
    for (int k = 0; k < BATCH; ++k)
      E::template accumulate<PROJECT>(b.elements[k], b.x[k].data(), k % E::VERTICES, f, H);
    benchmark::DoNotOptimize(f);
    benchmark::DoNotOptimize(H);
  }
  state.SetItemsProcessed(state.iterations() * BATCH);
}

template <typename E>
void BM_Accumulate(benchmark::State& state) {
  accumulate_batch<E, false>(state);
}
template <typename E>
void BM_AccumulateProjected(benchmark::State& state) {
  accumulate_batch<E, true>(state);
}

// ---- coloring -----------------------------------------------------------------------------

void BM_Coloring(benchmark::State& state) {
  const int n = std::max(2, int(std::lround(std::cbrt(double(state.range(0))))));
  const TetMesh mesh = make_tet_box(n - 1, n - 1, n - 1, {{1.0, 1.0, 1.0}});
  GraphBuilder builder(Index(mesh.X.size()));
  std::vector<Index> flat;
  flat.reserve(4 * mesh.tets.size());
  for (const auto& t : mesh.tets) flat.insert(flat.end(), t.begin(), t.end());
  builder.add_elements(flat, 4);
  const Graph g = builder.build();
  int colors = 0;
  for (auto _ : state) {
    Coloring c = color_graph(g);
    colors = c.num_colors();
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations() * g.num_vertices());
  state.SetLabel(std::to_string(g.num_vertices()) + " vertices, " + std::to_string(colors) +
                 " colors");
}

template <typename Real>
void BM_SolveSymmetric3(benchmark::State& state) {
  std::mt19937 rng(7);
  std::vector<Mat3T<Real>> Hs(BATCH);
  std::vector<Vec3T<Real>> fs(BATCH);
  for (int k = 0; k < BATCH; ++k) {
    Mat3d B{};
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (auto& row : B.m)
      for (auto& v : row) v = u(rng);
    Mat3d H = B * transpose(B);
    add_diagonal(H, 0.1);
    Hs[k] = cast<Real>(H);
    fs[k] = random_vec<Real>(rng, -1.0, 1.0);
  }
  const Real eps = Real(1e-9);
  for (auto _ : state) {
    for (int k = 0; k < BATCH; ++k) {
      Vec3T<Real> dx;
      const bool ok = solve_symmetric3(Hs[k], fs[k], eps, dx);
      benchmark::DoNotOptimize(ok);
      benchmark::DoNotOptimize(dx);
    }
  }
  state.SetItemsProcessed(state.iterations() * BATCH);
}

template <typename Real>
void BM_ProjectPSD(benchmark::State& state) {
  std::mt19937 rng(11);
  std::vector<Mat3T<Real>> As(BATCH);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& A : As) {
    Mat3d S{};
    for (int r = 0; r < 3; ++r)
      for (int c = r; c < 3; ++c) S.m[r][c] = S.m[c][r] = u(rng);
    A = cast<Real>(S);  // indefinite for most draws
  }
  for (auto _ : state) {
    for (int k = 0; k < BATCH; ++k) {
      Mat3T<Real> P = project_psd(As[k]);
      benchmark::DoNotOptimize(P);
    }
  }
  state.SetItemsProcessed(state.iterations() * BATCH);
}

// ---- full sweep -------------------------------------------------------------------------

double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

template <typename Real>
struct SweepScene {
  std::shared_ptr<const Model<Real>> model;
  std::vector<Vec3T<Real>> x, v;  // state after the warm-up steps
  Index free_vertices = 0;
};

template <typename Real>
const SweepScene<Real>& sweep_scene(int target_vertices) {
  static std::map<int, SweepScene<Real>> cache;
  auto it = cache.find(target_vertices);
  if (it != cache.end()) return it->second;
  const int n = std::max(2, int(std::lround(std::cbrt(double(target_vertices)))));
  const TetMesh mesh = make_tet_box(n - 1, n - 1, n - 1, {{1.0, 1.0, 1.0}});
  SolidMaterial mat;
  mat.youngs_modulus = 1e5;
  auto m = std::make_shared<Model<Real>>();
  m->add_tet_mesh(mesh, mat, "box");
  for (Index i = 0; i < m->num_vertices(); ++i)
    if (mesh.X[i][0] <= 1e-12) m->fix_vertex(i);
  m->finalize();
  SweepScene<Real> s;
  s.model = m;
  for (auto c : m->constraints()) s.free_vertices += c != VertexConstraint::fixed;
  Solver<Real> solver(s.model);
  solver.settings().report_residual = false;
  solver.settings().iterations = 5;
  for (int k = 0; k < 2; ++k) solver.step(1.0 / 60.0);
  s.x.assign(solver.positions().begin(), solver.positions().end());
  s.v.assign(solver.velocities().begin(), solver.velocities().end());
  return cache.emplace(target_vertices, std::move(s)).first->second;
}

template <typename Real>
void BM_Sweep(benchmark::State& state) {
  const SweepScene<Real>& scene = sweep_scene<Real>(int(state.range(0)));
  const int saved = max_threads();
  set_num_threads(int(state.range(1)));
  Solver<Real> s(scene.model);
  s.settings().report_residual = false;
  s.set_positions(scene.x);
  s.set_velocities(scene.v);
  s.begin_step(1.0 / 60.0);
  const double wall0 = wall_seconds(), cpu0 = cpu_seconds();
  for (auto _ : state) {
    if (!s.sweep()) {
      state.SkipWithError("sweep failed");
      break;
    }
  }
  const double wall = wall_seconds() - wall0, cpu = cpu_seconds() - cpu0;
  if (s.report().ok()) s.end_step();
  set_num_threads(saved);
  state.SetItemsProcessed(state.iterations() * scene.free_vertices);
  // ns per vertex update, wall clock and process CPU time (all threads; with one thread the
  // steadier figure on a shared machine). The CSV reporter wants the same counters in every
  // run: use --benchmark_out_format=json.
  const double updates = double(state.iterations()) * double(scene.free_vertices);
  state.counters["ns_per_vertex"] = 1e9 * wall / updates;
  state.counters["cpu_ns_per_vertex"] = 1e9 * cpu / updates;
  state.SetLabel(std::to_string(scene.model->num_vertices()) + " vertices, " +
                 std::to_string(scene.model->coloring().num_colors()) + " colors");
}

}  // namespace

BENCHMARK(BM_Accumulate<vbd::Spring<float>>);
BENCHMARK(BM_Accumulate<vbd::Spring<double>>);
BENCHMARK(BM_Accumulate<vbd::StVKTet<float>>);
BENCHMARK(BM_Accumulate<vbd::StVKTet<double>>);
BENCHMARK(BM_Accumulate<vbd::StableNeoHookeanTet<float>>);
BENCHMARK(BM_Accumulate<vbd::StableNeoHookeanTet<double>>);
BENCHMARK(BM_Accumulate<vbd::StVKMembrane<float>>);
BENCHMARK(BM_Accumulate<vbd::StVKMembrane<double>>);
BENCHMARK(BM_Accumulate<vbd::NeoHookeanMembrane<float>>);
BENCHMARK(BM_Accumulate<vbd::NeoHookeanMembrane<double>>);
BENCHMARK(BM_Accumulate<vbd::DihedralBending<float>>);
BENCHMARK(BM_Accumulate<vbd::DihedralBending<double>>);
BENCHMARK(BM_AccumulateProjected<vbd::Spring<double>>);
BENCHMARK(BM_AccumulateProjected<vbd::StVKTet<double>>);
BENCHMARK(BM_AccumulateProjected<vbd::StableNeoHookeanTet<double>>);
BENCHMARK(BM_AccumulateProjected<vbd::StVKMembrane<double>>);
BENCHMARK(BM_AccumulateProjected<vbd::NeoHookeanMembrane<double>>);
BENCHMARK(BM_AccumulateProjected<vbd::DihedralBending<double>>);
BENCHMARK(BM_SolveSymmetric3<float>);
BENCHMARK(BM_SolveSymmetric3<double>);
BENCHMARK(BM_ProjectPSD<float>);
BENCHMARK(BM_ProjectPSD<double>);
BENCHMARK(BM_Coloring)->ArgName("vertices")->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sweep<float>)
    ->ArgNames({"vertices", "threads"})
    ->ArgsProduct({{1000, 10000, 100000, 1000000}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sweep<double>)
    ->ArgNames({"vertices", "threads"})
    ->ArgsProduct({{1000, 10000, 100000, 1000000}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
