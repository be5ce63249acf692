// The executor seam (core/parallel.hpp): the solver's parallel loops run on OpenMP, serially or
// on a host task system, with the same bits and the same step counters for every one of them.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <thread>
#include <vector>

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
// box's colors hold several chunks of the sweep (at least 256 vertices each); small: for the
// mesh contacts.
Model<double> scene(bool large) {
  Model<double> m;
  ClothMaterial c;
  c.youngs_modulus = 1e5;
  c.damping = 0.01;
  const int nc = large ? 30 : 12, nb = large ? 14 : 4;
  const Index first = m.add_cloth(make_cloth_grid(nc, nc, 1.0, 1.0, {{-0.5, 0.6, -0.5}}), c);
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

Outcome simulate(const Executor& ex, int threads, bool contacts) {
  set_num_threads(threads);
  SolverSettings set;
  set.chebyshev = true;
  set.iterations = 10;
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
    ASSERT_GE(largest, 512u) << "no color splits into several chunks: the test would prove little";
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

// The step counters come from per-chunk slots merged after each loop: a vertex whose system is
// singular is counted once per sweep whatever runs the chunks.
TEST(Executor, StepCountersAreTheSameForEveryExecutor) {
  for (const int which : {0, 1, 2}) {
    Model<double> m;
    m.add_cloth(make_cloth_grid(30, 30, 1.0, 1.0), ClothMaterial{});
    const std::vector<Vec3d> X = {{{5.0, 0.0, 0.0}}};
    const std::vector<double> mass = {0.0};
    const Index lone = m.add_vertices(X, mass);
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
