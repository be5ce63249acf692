// An engine's fixed-step loop around vbd (docs/embedding.md), built and run as a test:
//   - a soft cube and a cloth pinned by two corners, a floor plane;
//   - a sphere collider moved along a circular path as a rigid body (its poses at t and
//     t + h each step), with CCD against its motion;
//   - the solver's parallel loops run in the engine's own thread pool (Executor::callback);
//   - every frame: energy and momentum per body, the contact list (with forces), and at
//     frames 40 and 80 a cloth corner is unpinned and pinned again where it is;
//   - rendering would interpolate between the last two states (alpha below).
// Exits 1 with a message when something an engine relies on does not hold (a non-finite or
// failed step, a pinned vertex that moved, a collider that never touched anything, a body
// sunk into the floor), so that the test can fail.
//
//   vbd_engine_loop [frames] [workers]
#include <array>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <mutex>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "vbd/vbd.hpp"

namespace {

// The engine's task system: a fixed set of worker threads; run() hands out `count` tasks
// and returns when they have all run (the calling thread works too). A batch's fields are
// written only when no worker is still inside the previous batch (m_active), so a task never
// runs twice or with another batch's context.
class ThreadPool {
 public:
  explicit ThreadPool(int workers) {
    for (int k = 1; k < workers; ++k) m_threads.emplace_back([this] { work(); });
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(m_mutex);
      m_stop = true;
    }
    m_wake.notify_all();
    for (auto& t : m_threads) t.join();
  }
  int workers() const { return int(m_threads.size()) + 1; }

  // The Executor::Run signature.
  static void run(void* self, std::size_t count, vbd::Executor::Task task, void* ctx) {
    static_cast<ThreadPool*>(self)->dispatch(count, task, ctx);
  }

 private:
  void dispatch(std::size_t count, vbd::Executor::Task task, void* ctx) {
    {
      std::unique_lock<std::mutex> lock(m_mutex);
      m_idle.wait(lock, [&] { return m_active == 0; });  // the last batch's workers are out
      m_task = task;
      m_ctx = ctx;
      m_count = count;
      m_next.store(0);
      m_done = 0;
      ++m_generation;
    }
    m_wake.notify_all();
    drain();
    std::unique_lock<std::mutex> lock(m_mutex);
    m_idle.wait(lock, [&] { return m_done == m_count && m_active == 0; });
  }
  void drain() {
    for (;;) {
      const std::size_t k = m_next.fetch_add(1);
      if (k >= m_count) return;
      m_task(m_ctx, k);
      std::lock_guard<std::mutex> lock(m_mutex);
      if (++m_done == m_count) m_idle.notify_all();
    }
  }
  void work() {
    std::size_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(m_mutex);
        m_wake.wait(lock, [&] { return m_stop || m_generation != seen; });
        if (m_stop) return;
        seen = m_generation;
        ++m_active;
      }
      drain();
      {
        std::lock_guard<std::mutex> lock(m_mutex);
        --m_active;
      }
      m_idle.notify_all();
    }
  }

  std::vector<std::thread> m_threads;
  std::mutex m_mutex;
  std::condition_variable m_wake, m_idle;
  vbd::Executor::Task m_task = nullptr;
  void* m_ctx = nullptr;
  std::size_t m_count = 0, m_done = 0, m_generation = 0;
  int m_active = 0;  // workers inside drain()
  std::atomic<std::size_t> m_next{0};
  bool m_stop = false;
};

int fail(const std::string& what) {
  std::fprintf(stderr, "engine_loop: %s\n", what.c_str());
  return 1;
}

// An icosahedron of radius r (a coarse sphere collider in its own frame).
void icosahedron(double r, std::vector<vbd::Vec3d>& X, std::vector<std::array<vbd::Index, 3>>& T) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  X = {{{-1, t, 0}}, {{1, t, 0}}, {{-1, -t, 0}}, {{1, -t, 0}}, {{0, -1, t}}, {{0, 1, t}},
       {{0, -1, -t}}, {{0, 1, -t}}, {{t, 0, -1}}, {{t, 0, 1}}, {{-t, 0, -1}}, {{-t, 0, 1}}};
  for (auto& x : X) x = (r / vbd::norm(x)) * x;
  T = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9},  {5, 11, 4},
       {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6},  {3, 6, 8},
       {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
}

}  // namespace

int main(int argc, char** argv) {
  using namespace vbd;
  const int frames = argc > 1 ? std::atoi(argv[1]) : 120;
  const int workers = argc > 2 ? std::atoi(argv[2]) : 2;
  if (frames < 1 || workers < 1) return fail("usage: vbd_engine_loop [frames >= 1] [workers >= 1]");

  // ---- the scene: built once ------------------------------------------------------------
  auto model = std::make_shared<Model<float>>();
  SolidMaterial rubber;
  rubber.youngs_modulus = 2e5;
  rubber.density = 500.0;
  rubber.damping = 0.005;
  const BodyHandle cube =
      model->add_tet_mesh(make_tet_box(4, 4, 4, {{0.3, 0.3, 0.3}}, {{-0.15, 0.0, -0.15}}), rubber, "cube");
  ClothMaterial cotton;
  cotton.youngs_modulus = 5e4;
  cotton.areal_density = 0.2;
  cotton.damping = 0.005;
  const int n = 16;
  const BodyHandle cloth =
      model->add_cloth(make_cloth_grid(n, n, 1.0, 1.0, {{-0.5, 1.0, -0.5}}), cotton, "cloth");
  // the far edge's corners (grid vertex (i, j) is j (n + 1) + i)
  const Index corner_a = cloth.vertex(n * (n + 1)), corner_b = cloth.vertex(n * (n + 1) + n);
  model->fix_vertex(corner_a);
  model->fix_vertex(corner_b);
  model->add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.4);
  model->finalize();

  SolverSettings settings;  // the defaults: 20 sweeps, adaptive guess
  settings.drag = 0.05;     // a little air
  ThreadPool pool(workers);  // before the solver: it outlives every loop the solver runs
  Solver<float> solver(model, settings);
  solver.set_executor(Executor::callback(&ThreadPool::run, &pool, pool.workers()));

  auto contacts = std::make_shared<ContactSet<float>>();
  {
    std::vector<std::array<Index, 3>> tris;
    std::vector<Index> body;
    collision_surface(*model, tris, body);
    contacts->set_surface(model->num_vertices(), tris, body);
    ContactParams p;
    p.k_c = 1e4;
    p.d_hat = 0.01;
    p.self_contact = false;
    contacts->set_params(p);
  }
  std::vector<Vec3d> ball_X;
  std::vector<std::array<Index, 3>> ball_T;
  icosahedron(0.15, ball_X, ball_T);
  const Index ball = contacts->add_collider(ball_X, ball_T);
  solver.set_contacts(contacts, 1);

  // ---- the loop: fixed steps of h, rendering at its own rate ------------------------------
  const double h = 1.0 / 120.0;        // the physics step (two per 60 Hz frame)
  const double frame_dt = 1.0 / 60.0;  // what the renderer asks for
  double accumulator = 0.0;
  std::vector<Vec3f> previous(solver.positions().begin(), solver.positions().end());
  std::vector<ContactInfo> list;
  int frames_with_ball_contacts = 0;
  Vec3f pinned_at{};
  // The ball circles through the hanging cloth: centre (0, 0.75, 0), radius 0.45, one turn
  // per 2 s.
  auto ball_pose = [&](double t) {
    const double w = std::numbers::pi;  // rad/s
    return Pose::translated({{0.45 * std::cos(w * t), 0.75, 0.45 * std::sin(w * t)}});
  };
  contacts->set_collider_transform(ball, ball_pose(0.0));

  for (int frame = 0; frame < frames; ++frame) {
    // pins at run time: unpin a corner at frame 40, pin it again where it is at frame 80
    if (frame == 40) solver.release_vertex(corner_a);
    if (frame == 80) {
      solver.fix_vertex(corner_a);
      pinned_at = solver.positions()[corner_a];
    }
    accumulator += frame_dt;
    while (accumulator >= h) {
      const double t = solver.time();
      // the poses on the path at t and t + h (CCD sweeps the chord between them)
      contacts->set_collider_transform(ball, ball_pose(t), ball_pose(t + h));
      previous.assign(solver.positions().begin(), solver.positions().end());
      const StepReport r = solver.step(h);
      if (!r.ok()) return fail("frame " + std::to_string(frame) + ": " + r.message);
      accumulator -= h;
    }
    // what a renderer would draw: previous + alpha (current - previous)
    const float alpha = float(accumulator / h);
    const Index c0 = cloth.first_vertex;
    const Vec3f drawn = previous[c0] + alpha * (solver.positions()[c0] - previous[c0]);
    if (!all_finite(drawn)) return fail("frame " + std::to_string(frame) + ": non-finite position");

    // game logic: contacts and energy
    solver.contact_list(list);
    int with_ball = 0;
    double ball_force = 0.0;
    for (const ContactInfo& c : list)
      if (c.owners[0] == -1 - ball || c.owners[1] == -1 - ball) {
        ++with_ball;
        ball_force += c.force;
      }
    if (with_ball > 0) ++frames_with_ball_contacts;
    const MechanicalEnergy e = solver.energy();
    const Momentum pc = solver.momentum(cube.body);
    if (frame >= 80 && frame < frames) {
      const Vec3f p = solver.positions()[corner_a];
      for (int k = 0; k < 3; ++k)
        if (p[k] != pinned_at[k]) return fail("frame " + std::to_string(frame) + ": the re-pinned corner moved");
    }
    if (frame % 20 == 0 || frame == frames - 1)
      std::printf("frame %3d  t %.3f s  E %.4f J (kinetic %.4f, elastic %.4f, contact %.2e)  "
                  "cube v_y %.3f m/s  contacts %zu (ball %d, %.3g N)  cloth box y [%.3f, %.3f]\n",
                  frame, solver.time(), e.total(), e.kinetic, e.elastic, e.contact,
                  pc.linear[1] / pc.mass, list.size(), with_ball, ball_force,
                  solver.bounds(cloth.body).lo[1], solver.bounds(cloth.body).hi[1]);
  }
  if (frames >= 60 && frames_with_ball_contacts == 0)
    return fail("the moving ball never touched the cloth");
  const BoundingBox cb = solver.bounds(cube.body);
  if (cb.lo[1] < -0.02) return fail("the cube sank into the floor: lowest y " + std::to_string(cb.lo[1]));
  std::printf("engine_loop: %d frames, %d workers, ball in contact in %d frames, ok\n", frames,
              pool.workers(), frames_with_ball_contacts);
  return 0;
}
