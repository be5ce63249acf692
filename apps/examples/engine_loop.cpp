// An engine's fixed-step loop around vbd (docs/embedding.md), built and run as a test:
//   - a soft cube and a cloth pinned by two corners, a floor plane;
//   - a sphere collider (make_icosphere) moved along a circular path as a kinematic rigid
//     body: each step its pose at t and its linear and angular velocity
//     (ContactSet::set_collider_motion), with CCD against its motion;
//   - the solver's parallel loops run in the engine's own thread pool (Executor::callback);
//   - every frame: energy and momentum per body, the contact list (with forces), and at
//     frames 40 and 80 a cloth corner is unpinned and pinned again where it is;
//   - rendering would interpolate between the last two states (alpha below).
// Exits 1 with a message when something an engine relies on does not hold (a non-finite or
// failed step, a non-finite energy or contact, a pinned vertex that moved, an unpinned one
// that did not, a collider that never touched anything, a thread pool that never ran a task,
// a body sunk into the floor), so that the test can fail.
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
  // Tasks run so far, by any thread of the pool (the calling thread included).
  std::size_t tasks_run() const { return m_tasks_run.load(); }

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
      m_tasks_run.fetch_add(1);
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
  std::atomic<std::size_t> m_tasks_run{0};
  bool m_stop = false;
};

// Bit for bit: a pinned vertex is not integrated at all.
bool same(const vbd::Vec3f& a, const vbd::Vec3f& b) { return a[0] == b[0] && a[1] == b[1] && a[2] == b[2]; }

int fail(const std::string& what) {
  std::fprintf(stderr, "engine_loop: %s\n", what.c_str());
  return 1;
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
  const double ball_radius = 0.15;
  const TriMesh ball_mesh = make_icosphere(ball_radius, 1);  // in its own frame
  const Index ball = contacts->add_collider(ball_mesh.X, ball_mesh.tris);
  solver.set_contacts(contacts, 1);

  // ---- the loop: fixed steps of h, rendering at its own rate ------------------------------
  const double h = 1.0 / 120.0;        // the physics step (two per 60 Hz frame)
  const double frame_dt = 1.0 / 60.0;  // what the renderer asks for
  double accumulator = 0.0;
  std::vector<Vec3f> previous(solver.positions().begin(), solver.positions().end());
  std::vector<ContactInfo> list;
  int frames_with_ball_contacts = 0;
  const Vec3f corner_rest = solver.positions()[corner_a];  // pinned here until frame 40
  Vec3f released_at{}, pinned_at{};
  // The ball circles through the hanging cloth: centre (0, 0.75, 0), radius 0.45, one turn
  // per 2 s, turning about y with its heading (as an engine's kinematic body would). The
  // path gives the pose at t and the velocities; ContactSet::set_collider_motion advances the
  // pose over the step from them.
  const double w = std::numbers::pi;  // rad/s
  auto ball_pose = [&](double t) {
    return Pose::from_rotation_vector({{0.0, -w * t, 0.0}},
                                      {{0.45 * std::cos(w * t), 0.75, 0.45 * std::sin(w * t)}});
  };
  auto ball_velocity = [&](double t) -> Vec3d {
    return {{-0.45 * w * std::sin(w * t), 0.0, 0.45 * w * std::cos(w * t)}};
  };
  const Vec3d ball_spin{{0.0, -w, 0.0}};
  contacts->set_collider_transform(ball, ball_pose(0.0));
  const double d_hat = contacts->params().d_hat;
  const double cell_diagonal = std::sqrt(2.0) / n;  // of the cloth grid, m
  auto at = [](int frame) { return "frame " + std::to_string(frame) + ": "; };

  for (int frame = 0; frame < frames; ++frame) {
    // pins at run time: unpin a corner at frame 40, pin it again where it is at frame 80
    if (frame == 40) {
      solver.release_vertex(corner_a);
      released_at = solver.positions()[corner_a];
    }
    if (frame == 80) {
      solver.fix_vertex(corner_a);
      pinned_at = solver.positions()[corner_a];
    }
    accumulator += frame_dt;
    while (accumulator >= h) {
      const double t = solver.time();
      // the pose on the path at t and the body's velocities over the step (CCD sweeps each
      // collider vertex from its place at t to its place at t + h)
      contacts->set_collider_motion(ball, ball_pose(t), ball_velocity(t), ball_spin, h);
      previous.assign(solver.positions().begin(), solver.positions().end());
      const StepReport r = solver.step(h);
      if (!r.ok()) return fail(at(frame) + r.message);
      accumulator -= h;
    }
    // what a renderer would draw: previous + alpha (current - previous)
    const float alpha = float(accumulator / h);
    const Index c0 = cloth.first_vertex;
    const Vec3f drawn = previous[c0] + alpha * (solver.positions()[c0] - previous[c0]);
    if (!all_finite(drawn)) return fail(at(frame) + "non-finite position");

    // game logic: contacts and energy
    solver.contact_list(list);
    const auto x = solver.positions();
    Vec3d centre{};  // the ball's centre at the end of the last step
    const auto ball_x = contacts->collider_positions(ball);
    for (const Vec3f& v : ball_x) centre = centre + (1.0 / double(ball_x.size())) * cast<double>(v);
    int with_ball = 0;
    double ball_force = 0.0;
    for (const ContactInfo& c : list) {
      if (!std::isfinite(c.distance) || !std::isfinite(c.force) || c.force < 0.0 ||
          !(std::abs(norm(c.normal) - 1.0) < 1e-3))
        return fail(at(frame) + "a contact with a non-finite or negative force or a bad normal");
      if (c.owners[0] != -1 - ball && c.owners[1] != -1 - ball) continue;
      ++with_ball;
      ball_force += c.force;
      // a contact with the ball is where the ball is: its model vertices (a cloth vertex, or
      // the corners of a cloth triangle or edge the ball touches) within the contact distance
      // plus a cloth cell's diagonal of the ball's surface (the icosphere lies inside its sphere)
      for (const Index v : c.vertices)
        if (v >= 0 && v < model->num_vertices() &&
            norm(cast<double>(x[v]) - centre) > ball_radius + d_hat + cell_diagonal)
          return fail(at(frame) + "a contact with the ball at vertex " + std::to_string(v) +
                      ", " + std::to_string(norm(cast<double>(x[v]) - centre)) +
                      " m from its centre");
    }
    if (with_ball > 0) ++frames_with_ball_contacts;
    const MechanicalEnergy e = solver.energy();
    for (const double term : {e.kinetic, e.elastic, e.gravity, e.planes, e.contact})
      if (!std::isfinite(term)) return fail(at(frame) + "non-finite energy");
    if (e.kinetic < 0.0 || e.elastic < 0.0 || e.contact < 0.0)
      return fail(at(frame) + "negative kinetic, elastic or contact energy");
    const Momentum pc = solver.momentum(cube.body);
    // the corner: at rest while pinned, free between frames 40 and 80, then where it was
    // pinned again; the other corner never moves
    if (!same(x[corner_b], model->rest_positions()[corner_b]))
      return fail(at(frame) + "the pinned corner moved");
    if (frame < 40 && !same(x[corner_a], corner_rest))
      return fail(at(frame) + "the corner moved before it was unpinned");
    if (frame == 79 && norm(cast<double>(x[corner_a] - released_at)) < 0.05)
      return fail(at(frame) + "the unpinned corner did not move: " +
                  std::to_string(norm(cast<double>(x[corner_a] - released_at))) + " m");
    if (frame >= 80 && !same(x[corner_a], pinned_at))
      return fail(at(frame) + "the re-pinned corner moved");
    if (frame % 20 == 0 || frame == frames - 1)
      std::printf("frame %3d  t %.3f s  E %.4f J (kinetic %.4f, elastic %.4f, contact %.2e)  "
                  "cube v_y %.3f m/s  contacts %zu (ball %d, %.3g N)  cloth box y [%.3f, %.3f]\n",
                  frame, solver.time(), e.total(), e.kinetic, e.elastic, e.contact,
                  pc.linear[1] / pc.mass, list.size(), with_ball, ball_force,
                  solver.bounds(cloth.body).lo[1], solver.bounds(cloth.body).hi[1]);
  }
  if (frames >= 60 && frames_with_ball_contacts == 0)
    return fail("the moving ball never touched the cloth");
  if (pool.tasks_run() == 0) return fail("the engine's thread pool ran no task of the solver");
  const BoundingBox cb = solver.bounds(cube.body);
  if (cb.lo[1] < -0.02) return fail("the cube sank into the floor: lowest y " + std::to_string(cb.lo[1]));
  std::printf("engine_loop: %d frames, %d workers, %zu pool tasks, ball in contact in %d frames, ok\n",
              frames, pool.workers(), pool.tasks_run(), frames_with_ball_contacts);
  return 0;
}
