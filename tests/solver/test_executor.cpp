// The executor seam (core/parallel.hpp): the solver's parallel loops run on OpenMP, serially or
// on a host task system, with the same bits and the same step counters for every one of them.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "fixtures/scenes.hpp"
#include "vbd/contact/contact_set.hpp"
#include "vbd/core/parallel.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/solver/solver.hpp"

using namespace vbd;

namespace {

// A stand-in for an engine's task system: `workers` threads take the chunks from the last to
// the first, so the order and the threads differ from OpenMP's.
struct ThreadPool {
  int workers = 3;
  std::atomic<long long> chunks_run{0};
  static void run(void* user, std::size_t count, Executor::Task task, void* ctx) {
    auto& pool = *static_cast<ThreadPool*>(user);
    std::atomic<std::size_t> next{0};
    auto work = [&] {
      for (std::size_t k; (k = next.fetch_add(1)) < count;) {
        task(ctx, count - 1 - k);
        pool.chunks_run.fetch_add(1);
      }
    };
    std::vector<std::thread> threads;
    for (int t = 1; t < pool.workers; ++t) threads.emplace_back(work);
    work();
    for (auto& t : threads) t.join();
  }
};

// Damped cloth over a damped tet box on a frictional ground, with Chebyshev: every loop the
// sweep runs (colors, extrapolation, residuals, rigid correction of the free box). Large: the
// box's colors hold many chunks of the sweep; small: for the mesh contacts.
Model<double> scene(bool large) {
  Model<double> m;
  ClothMaterial c;
  c.youngs_modulus = 1e5;
  c.damping = 0.01;
  const int nc = large ? 30 : 12, nb = large ? 14 : 4;
  const Index first = m.add_cloth(make_cloth_grid(nc, nc, 1.0, 1.0, {{-0.5, 0.6, -0.5}}), c).first_vertex;
  m.fix_vertex(first);
  m.fix_vertex(first + nc);
  SolidMaterial s;
  s.youngs_modulus = 1e5;
  s.damping = 0.01;
  m.add_tet_mesh(make_tet_box(nb, nb, nb, {{0.3, 0.3, 0.3}}, {{-0.15, 0.05, -0.15}}), s);
  m.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.4, 0.01);
  m.finalize();
  return m;
}

struct Outcome {
  std::vector<Vec3d> x;
  long long skipped = 0;
  int chebyshev_restarts = 0;
  Index plane_contacts = 0;
  std::vector<double> residuals;
};

Outcome simulate(const Executor& ex, int threads, bool contacts, int min_chunk = 16) {
  set_num_threads(threads);
  SolverSettings set;
  set.chebyshev = true;
  set.iterations = 10;
  set.min_chunk_vertices = min_chunk;
  Solver<double> solver(scene(!contacts), set);
  solver.set_executor(ex);
  if (contacts) {
    auto cs = std::make_shared<ContactSet<double>>();
    std::vector<std::array<Index, 3>> tris;
    std::vector<Index> body;
    collision_surface(solver.model(), tris, body);
    cs->set_surface(solver.model().num_vertices(), tris, body);
    ContactParams p;
    p.k_c = 1e4;
    p.mu_c = 0.2;
    p.d_hat = 0.01;
    cs->set_params(p);
    solver.set_contacts(cs);
  }
  Outcome r;
  for (int k = 0; k < 8; ++k) {
    const StepReport rep = solver.step(1.0 / 60.0);
    EXPECT_TRUE(rep.ok()) << rep.message;
    r.skipped += rep.skipped_vertex_updates;
    r.chebyshev_restarts += rep.chebyshev_restarts;
    r.plane_contacts += rep.active_plane_contacts;
    r.residuals.push_back(rep.relative_residual);
  }
  r.x.assign(solver.positions().begin(), solver.positions().end());
  set_num_threads(2);
  return r;
}

void expect_same(const Outcome& a, const Outcome& b, const char* what) {
  ASSERT_EQ(a.x.size(), b.x.size());
  for (std::size_t i = 0; i < a.x.size(); ++i)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(a.x[i][k], b.x[i][k]) << what << ", vertex " << i;
  EXPECT_EQ(a.skipped, b.skipped) << what;
  EXPECT_EQ(a.chebyshev_restarts, b.chebyshev_restarts) << what;
  EXPECT_EQ(a.plane_contacts, b.plane_contacts) << what;
  EXPECT_EQ(a.residuals, b.residuals) << what;
}

}  // namespace

TEST(Executor, SerialOpenMPAndATaskSystemGiveTheSameBits) {
  {
    const Model<double> m = scene(true);
    std::size_t largest = 0;
    for (int c = 0; c < m.coloring().num_colors(); ++c)
      largest = std::max(largest, m.coloring().group(c).size());
    ASSERT_LE(detail::sweep_grain(largest, 2, 16) * 4, largest)
        << "no color splits into several chunks: the test would prove little";
  }
  for (const bool contacts : {false, true}) {
    const Outcome serial = simulate(Executor::serial(), 1, contacts);
    EXPECT_GT(serial.plane_contacts, 0);
    expect_same(serial, simulate(Executor::openmp(), 1, contacts), "OpenMP, 1 thread");
    expect_same(serial, simulate(Executor::openmp(), 2, contacts), "OpenMP, 2 threads");
    ThreadPool pool;
    const Executor tasks = Executor::callback(&ThreadPool::run, &pool, pool.workers);
    expect_same(serial, simulate(tasks, 1, contacts), "task system, 3 workers");
    EXPECT_GT(pool.chunks_run.load(), 0) << "the task system was never handed a loop";
  }
}

namespace {

// A run of `steps` steps of `model` on executor ex with `threads` OpenMP threads: positions,
// counters, residuals, and what tearing did.
struct RunOutcome : Outcome {
  Index torn = 0, split = 0;
};

RunOutcome run_scene(Model<double> model, const SolverSettings& set, const Executor& ex,
                     int threads, int steps) {
  set_num_threads(threads);
  Solver<double> solver(std::move(model), set);
  solver.set_executor(ex);
  RunOutcome r;
  for (int k = 0; k < steps; ++k) {
    const StepReport rep = solver.step(1.0 / 60.0);
    EXPECT_TRUE(rep.ok()) << rep.message;
    r.skipped += rep.skipped_vertex_updates;
    r.chebyshev_restarts += rep.chebyshev_restarts;
    r.plane_contacts += rep.active_plane_contacts;
    r.residuals.push_back(rep.relative_residual);
    r.torn += rep.torn_elements;
    r.split += rep.split_vertices;
  }
  r.x.assign(solver.positions().begin(), solver.positions().end());
  set_num_threads(2);
  return r;
}

// Serial, then OpenMP and a task system with 1 and 2 OpenMP threads, all the same bits.
template <typename MakeModel>
RunOutcome expect_same_for_every_executor(MakeModel make, const SolverSettings& set, int steps,
                                          const char* scene) {
  const RunOutcome serial = run_scene(make(), set, Executor::serial(), 1, steps);
  for (const int threads : {1, 2}) {
    const std::string t = std::string(scene) + ", " + std::to_string(threads) + " thread(s)";
    const RunOutcome omp = run_scene(make(), set, Executor::openmp(), threads, steps);
    expect_same(serial, omp, (t + ", OpenMP").c_str());
    EXPECT_EQ(serial.torn, omp.torn) << t << ", OpenMP";
    EXPECT_EQ(serial.split, omp.split) << t << ", OpenMP";
    ThreadPool pool;
    const Executor tasks = Executor::callback(&ThreadPool::run, &pool, pool.workers);
    const RunOutcome cb = run_scene(make(), set, tasks, threads, steps);
    expect_same(serial, cb, (t + ", task system").c_str());
    EXPECT_EQ(serial.torn, cb.torn) << t << ", task system";
    EXPECT_EQ(serial.split, cb.split) << t << ", task system";
    EXPECT_GT(pool.chunks_run.load(), 0) << "the task system was never handed a loop";
  }
  return serial;
}

}  // namespace

// The coarse correction (SolverSettings::coarse_correction, docs/method.md §16) on a damped,
// clamped beam with Chebyshev: its assembly, solve and prolongation on every executor.
TEST(Executor, CoarseCorrectionGivesTheSameBitsOnEveryExecutor) {
  auto make = [] {
    SolidMaterial mat;
    mat.damping = 0.01;
    return fixtures::clamped_beam<double>(24, 4, 4, {{1.0, 0.1, 0.1}}, mat);
  };
  SolverSettings set;
  set.chebyshev = true;
  set.iterations = 12;
  set.min_chunk_vertices = 16;
  set.coarse_correction = true;
  set.coarse_correction_interval = 4;
  const RunOutcome on = expect_same_for_every_executor(make, set, 6, "coarse correction");
  set.coarse_correction = false;
  const RunOutcome off = run_scene(make(), set, Executor::serial(), 1, 6);
  ASSERT_EQ(on.x.size(), off.x.size());
  bool differ = false;
  for (std::size_t i = 0; i < on.x.size(); ++i)
    for (int k = 0; k < 3; ++k) differ = differ || on.x[i][k] != off.x[i][k];
  EXPECT_TRUE(differ) << "the coarse correction changed nothing: the test would prove little";
}

// A tearing cloth (tests/fixtures pulled_cloth): the tears and vertex splits at the ends of the
// steps, and the sweeps over the grown model, on every executor.
TEST(Executor, TearingGivesTheSameBitsOnEveryExecutor) {
  auto make = [] {
    ClothMaterial mat;
    mat.youngs_modulus = 1e6;
    mat.thickness = 1e-3;
    mat.areal_density = 0.2;
    mat.tear_stretch = 1.3;
    return fixtures::pulled_cloth(20, mat);
  };
  SolverSettings set;
  set.gravity = Vec3d::zero();
  set.min_chunk_vertices = 16;
  const RunOutcome r = expect_same_for_every_executor(make, set, 60, "tearing");
  EXPECT_GT(r.torn, 0) << "nothing tore: the test would prove little";
  EXPECT_GT(r.split, 0);
}

// The step counters come from per-chunk slots merged after each loop: a vertex whose system is
// singular is counted once per sweep whatever runs the chunks.
TEST(Executor, StepCountersAreTheSameForEveryExecutor) {
  for (const int which : {0, 1, 2}) {
    Model<double> m;
    m.add_cloth(make_cloth_grid(30, 30, 1.0, 1.0), ClothMaterial{});
    const std::vector<Vec3d> X = {{{5.0, 0.0, 0.0}}};
    const std::vector<double> mass = {0.0};
    const Index lone = m.add_vertices(X, mass).first_vertex;
    m.fix_vertex(lone);
    m.finalize();
    SolverSettings set;
    set.iterations = 7;
    Solver<double> solver(std::move(m), set);
    ThreadPool pool;
    solver.set_executor(which == 0   ? Executor::serial()
                        : which == 1 ? Executor::openmp()
                                     : Executor::callback(&ThreadPool::run, &pool, 4));
    solver.release_vertex(lone);  // massless and unconnected: singular every sweep
    const StepReport r = solver.step(0.01);
    EXPECT_EQ(r.skipped_vertex_updates, 7) << "executor " << which;
  }
}

TEST(Executor, BadCallbacksAreRefused) {
  ThreadPool pool;
  EXPECT_THROW(Executor::callback(nullptr, &pool, 2), InvalidInput);
  EXPECT_THROW(Executor::callback(&ThreadPool::run, &pool, 0), InvalidInput);
  EXPECT_EQ(Executor::serial().concurrency(), 1);
  EXPECT_EQ(Executor::callback(&ThreadPool::run, &pool, 5).concurrency(), 5);
}

// SolverSettings::min_chunk_vertices only splits each color's sweep into more or fewer tasks:
// from one vertex a chunk to a whole color a chunk, on OpenMP and on a task system, the bits and
// counters are those of the serial sweep (the default, 16, is the test above).
TEST(Executor, ChunkSizeNeverChangesAResult) {
  for (const bool contacts : {false, true}) {
    const Outcome serial = simulate(Executor::serial(), 1, contacts);
    for (const int min_chunk : {1, 5, 1 << 30}) {
      const std::string what = "min_chunk_vertices " + std::to_string(min_chunk);
      expect_same(serial, simulate(Executor::openmp(), 2, contacts, min_chunk),
                  (what + ", OpenMP, 2 threads").c_str());
    }
    ThreadPool pool;
    const Executor tasks = Executor::callback(&ThreadPool::run, &pool, pool.workers);
    expect_same(serial, simulate(tasks, 1, contacts, 1),
                "min_chunk_vertices 1, task system, 3 workers");
  }
}

// The split of one color (detail::sweep_grain): one chunk for one worker; otherwise chunks of at
// least min_chunk vertices (when the color has that many), at most 8 per worker, at least one
// per worker when the color is large enough, none empty.
TEST(Executor, ColorSplit) {
  EXPECT_EQ(detail::sweep_grain(1000, 1, 32), 1000u);
  EXPECT_EQ(detail::sweep_grain(0, 2, 32), 1u);
  for (const std::size_t workers : {2u, 3u, 4u, 16u})
    for (const std::size_t min_chunk : {1u, 7u, 32u, 256u})
      for (std::size_t n = 1; n < 3000; n += 1 + n / 7) {
        const std::size_t g = detail::sweep_grain(n, workers, min_chunk);
        ASSERT_GE(g, 1u);
        const std::size_t chunks = (n + g - 1) / g;
        const std::string at = "n " + std::to_string(n) + ", workers " + std::to_string(workers) +
                               ", min " + std::to_string(min_chunk);
        EXPECT_LE(chunks, 8 * workers) << at;
        if (n >= min_chunk) {
          EXPECT_GE(g, min_chunk) << at;
        } else {
          EXPECT_EQ(chunks, 1u) << at;
        }
        if (n >= 2 * min_chunk * workers) {
          EXPECT_GE(chunks, workers) << at;
        }
      }
}

TEST(Executor, ChunkSettingIsChecked) {
  Model<double> m;
  m.add_cloth(make_cloth_grid(4, 4, 1.0, 1.0), ClothMaterial{});
  m.finalize();
  Solver<double> solver(std::move(m));
  solver.settings().min_chunk_vertices = 0;
  try {
    solver.step(0.01);
    FAIL() << "min_chunk_vertices = 0 was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("min_chunk_vertices = 0, expected an integer >= 1"),
              std::string::npos)
        << e.what();
  }
}

// The chunks of a sum (reduction_grain): one below 256 terms, at most 16 of at least 64 terms
// up to 16,384, 1024 terms each from there on; a function of n alone.
TEST(Executor, SumChunks) {
  EXPECT_EQ(reduction_grain(0), 1u);
  for (std::size_t n = 1; n < 200000; n += 1 + n / 5) {
    const std::size_t g = reduction_grain(n);
    const std::size_t chunks = (n + g - 1) / g;
    const std::string at = "n " + std::to_string(n);
    if (n < 256) {
      EXPECT_EQ(chunks, 1u) << at;
    } else if (n < 16384) {
      EXPECT_LE(chunks, 16u) << at;
      EXPECT_GE(g, 64u) << at;
    } else {
      EXPECT_EQ(g, 1024u) << at;
    }
  }
}
