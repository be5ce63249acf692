// The device backend (vbd::cuda::CudaSolver) against the CPU solver. Built against vbd::cuda_omp
// (Thrust's OpenMP device system) in every CI run, and against vbd::cuda on a GPU machine
// (scripts/gpu_check.sh). On the OpenMP system the two run the same functions in the same
// order (the CPU solver in its generic instruction set), so they must agree bit for bit; on a
// GPU the device's rounding differs (fused multiply-adds), so there the bound is a relative
// 1e-12 in double over the few steps compared.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "fixtures/scenes.hpp"
#include "vbd/cuda/solver.hpp"
#include "vbd/io/scene.hpp"
#include "vbd/vbd.hpp"

namespace {

using namespace vbd;

bool on_gpu() { return std::strcmp(cuda::device_system(), "cuda") == 0; }

// The device backend's functions run as compiled, so the CPU solver they are held to runs its
// generic copy too: the AVX2 copy (vbd/core/simd.hpp) rounds differently.
struct GenericSimd : ::testing::Environment {
  void SetUp() override { set_simd_level(SimdLevel::generic); }
};

// Largest |a − b| over max(1, |a|) component-wise, relative to the motion's scale.
template <typename Real>
double max_rel_diff(const std::vector<Vec3T<Real>>& a, const std::vector<Vec3T<Real>>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const double s = std::max(1.0, std::abs(double(a[i][c])));
      d = std::max(d, std::abs(double(a[i][c]) - double(b[i][c])) / s);
    }
  return d;
}

template <typename Real>
bool same_bits(const std::vector<Vec3T<Real>>& a, std::span<const Vec3T<Real>> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
}

// Steps the CPU solver and the device solver side by side and compares positions, velocities
// and the reports after every step.
template <typename Real>
void expect_same_run(std::shared_ptr<const Model<Real>> model, const SolverSettings& settings,
                     double h, int steps, const std::string& what,
                     const std::vector<Vec3T<Real>>* x0 = nullptr,
                     const std::vector<Vec3T<Real>>* v0 = nullptr) {
  Solver<Real> cpu(model, settings);
  cuda::CudaSolver<Real> dev(model, settings);
  if (x0) {
    cpu.set_positions(*x0);
    dev.set_positions(*x0);
  }
  if (v0) {
    cpu.set_velocities(*v0);
    dev.set_velocities(*v0);
  }
  const double bound = std::is_same_v<Real, double> ? 1e-12 : 1e-5;
  for (int s = 0; s < steps; ++s) {
    const StepReport rc = cpu.step(h);
    const StepReport rd = dev.step(h);
    ASSERT_EQ(int(rc.status), int(rd.status)) << what << " step " << s << ": " << rd.message;
    // The discrete outcomes hang on comparisons that rounding can flip on a GPU (a guard, an
    // early stop): compared exactly where the arithmetic is the CPU's.
    if (!on_gpu()) {
      EXPECT_EQ(rc.iterations, rd.iterations) << what << " step " << s;
      EXPECT_EQ(rc.skipped_vertex_updates, rd.skipped_vertex_updates) << what << " step " << s;
      EXPECT_EQ(rc.active_plane_contacts, rd.active_plane_contacts) << what << " step " << s;
      EXPECT_EQ(rc.initial_guess_reset, rd.initial_guess_reset) << what << " step " << s;
      EXPECT_EQ(rc.chebyshev_restarts, rd.chebyshev_restarts) << what << " step " << s;
      EXPECT_EQ(rc.stalled, rd.stalled) << what << " step " << s;
      EXPECT_EQ(rc.near_incompressible, rd.near_incompressible) << what << " step " << s;
    }
    const std::vector<Vec3T<Real>> xc(cpu.positions().begin(), cpu.positions().end());
    const std::vector<Vec3T<Real>> xd = dev.positions();
    const std::vector<Vec3T<Real>> vc(cpu.velocities().begin(), cpu.velocities().end());
    const std::vector<Vec3T<Real>> vd = dev.velocities();
    if (!on_gpu()) {
      ASSERT_TRUE(same_bits(xd, cpu.positions())) << what << " step " << s << ": positions differ by "
                                                  << max_rel_diff(xc, xd);
      ASSERT_TRUE(same_bits(vd, cpu.velocities())) << what << " step " << s;
      EXPECT_EQ(rc.final_residual, rd.final_residual) << what << " step " << s;
      EXPECT_EQ(rc.initial_residual, rd.initial_residual) << what << " step " << s;
      // the queries too (G of the last step's objective at the current state, ‖∇G‖)
      EXPECT_EQ(double(cpu.objective()), dev.objective()) << what << " step " << s;
      EXPECT_EQ(cpu.residual_norm(), dev.residual_norm()) << what << " step " << s;
    } else {
      ASSERT_LE(max_rel_diff(xc, xd), bound) << what << " step " << s;
      ASSERT_LE(max_rel_diff(vc, vd), bound * 1e3) << what << " step " << s;
    }
  }
  EXPECT_EQ(cpu.time(), dev.time());
}

SolidMaterial soft() {
  SolidMaterial m;
  m.youngs_modulus = 2e5;
  m.poisson_ratio = 0.3;
  m.density = 1000;
  m.damping = 0.01;
  return m;
}

std::shared_ptr<const Model<double>> beam(bool damped, bool stvk = false) {
  SolidMaterial m = soft();
  if (!damped) m.damping = 0.0;
  if (stvk) m.model = SolidModel::stvk;
  return std::make_shared<const Model<double>>(
      fixtures::clamped_beam<double>(8, 2, 2, {{1.0, 0.25, 0.25}}, m));
}

// A free tet box above a frictional floor: the rigid-mode correction, planes and friction.
template <typename Real>
std::shared_ptr<const Model<Real>> box_on_floor(double mu) {
  Model<Real> m;
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}, {{-0.15, 0.01, -0.15}}), soft(), "box");
  m.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, mu);
  m.finalize();
  return std::make_shared<const Model<Real>>(std::move(m));
}

// A pinned cloth (StVK or Neo-Hookean membranes, bending) swinging.
std::shared_ptr<const Model<double>> cloth(bool neo_hookean) {
  Model<double> m;
  const TriMesh mesh = make_cloth_grid(8, 8, 0.5, 0.5);
  ClothMaterial c;
  c.model = neo_hookean ? MembraneModel::neo_hookean : MembraneModel::stvk;
  c.damping = 0.01;
  m.add_cloth(mesh, c, "cloth");
  m.fix_vertex(0);
  m.fix_vertex(8);
  m.finalize();
  return std::make_shared<const Model<double>>(std::move(m));
}

TEST(CudaSolver, MatchesTheCpuSolverOnAClampedBeamAtTheDefaults) {
  expect_same_run<double>(beam(true), SolverSettings{}, 1.0 / 60, 6, "damped beam");
  expect_same_run<double>(beam(false), SolverSettings{}, 1.0 / 60, 3, "undamped beam");
  expect_same_run<double>(beam(true, true), SolverSettings{}, 1.0 / 60, 4, "damped StVK beam");
}

TEST(CudaSolver, MatchesTheCpuSolverOnAFreeBoxSlidingOnAFrictionalFloor) {
  std::vector<Vec3d> v0(std::size_t(box_on_floor<double>(0.5)->num_vertices()), {{2.0, -0.5, 0.0}});
  expect_same_run<double>(box_on_floor<double>(0.5), SolverSettings{}, 1.0 / 60, 8, "box", nullptr,
                          &v0);
  expect_same_run<double>(box_on_floor<double>(0.0), SolverSettings{}, 1.0 / 60, 4, "box mu=0");
}

// Drag (SolverSettings::drag) folds into the inertia term on both backends alike; and a
// plane moved between steps (set_plane) is the same plane for both.
TEST(CudaSolver, MatchesTheCpuSolverWithDragAndAMovingPlane) {
  SolverSettings st;
  st.drag = 3.0;
  std::vector<Vec3d> v0(std::size_t(box_on_floor<double>(0.5)->num_vertices()), {{2.0, -0.5, 0.0}});
  expect_same_run<double>(box_on_floor<double>(0.5), st, 1.0 / 60, 8, "box with drag", nullptr, &v0);
  st.initialization = Initialization::inertia;
  expect_same_run<double>(beam(true), st, 1.0 / 60, 4, "beam with drag, inertia guess");
  const auto model = box_on_floor<double>(0.3);
  Solver<double> cpu(model);
  cuda::CudaSolver<double> dev(model);
  for (int s = 0; s < 12; ++s) {
    const Vec3d p{{0.0, 0.004 * s, 0.0}}, n{{0.05 * s, 1.0, 0.0}};
    cpu.set_plane(0, p, n);
    dev.set_plane(0, p, n);
    ASSERT_TRUE(cpu.step(1.0 / 60).ok());
    ASSERT_TRUE(dev.step(1.0 / 60).ok());
    const std::vector<Vec3d> xd = dev.positions();
    if (!on_gpu())
      ASSERT_TRUE(same_bits(xd, cpu.positions())) << "moving plane, step " << s;
    else
      ASSERT_LE(max_rel_diff(std::vector<Vec3d>(cpu.positions().begin(), cpu.positions().end()), xd),
                1e-12);
  }
  EXPECT_THROW(dev.set_plane(1, {{0, 0, 0}}, {{0, 1, 0}}), InvalidInput);
  EXPECT_THROW(dev.set_plane(0, {{0, 0, 0}}, {{0, 0, 0}}), InvalidInput);
}

// Drag per body (set_body_drag: mass-proportional and per unit area) folds into per-vertex
// inertia weights on both backends alike; and the engine queries (energy, momentum, bounds)
// read the same state.
TEST(CudaSolver, MatchesTheCpuSolverWithBodyDragAndQueries) {
  auto m = std::make_shared<Model<double>>();
  m->add_tet_mesh(make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}, {{-0.15, 0.01, -0.15}}), soft(), "box");
  m->add_cloth(make_cloth_grid(6, 6, 0.5, 0.5, {{1.0, 0.5, 0.0}}), ClothMaterial{}, "sheet");
  m->add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.4);
  m->finalize();
  const std::shared_ptr<const Model<double>> model = m;
  SolverSettings st;
  st.drag = 0.2;
  Solver<double> cpu(model, st);
  cuda::CudaSolver<double> dev(model, st);
  std::vector<Vec3d> v0(std::size_t(model->num_vertices()), {{1.0, -0.5, 0.2}});
  cpu.set_velocities(v0);
  dev.set_velocities(v0);
  for (int s = 0; s < 10; ++s) {
    const BodyDrag d0{0.5 * s, 0.0}, d1{0.0, 0.3 + 0.1 * s};  // changed between steps
    cpu.set_body_drag(0, d0);
    dev.set_body_drag(0, d0);
    cpu.set_body_drag(1, d1);
    dev.set_body_drag(1, d1);
    EXPECT_EQ(dev.body_drag(1), d1);
    ASSERT_TRUE(cpu.step(1.0 / 60).ok());
    ASSERT_TRUE(dev.step(1.0 / 60).ok());
    const std::vector<Vec3d> xd = dev.positions();
    if (!on_gpu()) {
      ASSERT_TRUE(same_bits(xd, cpu.positions())) << "body drag, step " << s;
      EXPECT_EQ(double(cpu.objective()), dev.objective()) << "step " << s;
    } else {
      ASSERT_LE(max_rel_diff(std::vector<Vec3d>(cpu.positions().begin(), cpu.positions().end()), xd),
                1e-12);
    }
  }
  const double tol = on_gpu() ? 1e-9 : 0.0;
  for (Index b : {all_bodies, Index(0), Index(1)}) {
    const MechanicalEnergy ec = cpu.energy(b), ed = dev.energy(b);
    EXPECT_NEAR(ec.total(), ed.total(), tol * std::abs(ec.total())) << "body " << b;
    const Momentum pc = cpu.momentum(b), pd = dev.momentum(b);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(pc.linear[k], pd.linear[k], tol * pc.mass) << "body " << b;
      EXPECT_NEAR(pc.angular[k], pd.angular[k], tol * pc.mass) << "body " << b;
    }
    const BoundingBox bc = cpu.bounds(b), bd = dev.bounds(b);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(bc.lo[k], bd.lo[k], tol) << "body " << b;
      EXPECT_NEAR(bc.hi[k], bd.hi[k], tol) << "body " << b;
    }
  }
  EXPECT_THROW(dev.set_body_drag(2, {1.0, 0.0}), InvalidInput);
  EXPECT_THROW(dev.set_body_drag(0, {-1.0, 0.0}), InvalidInput);
  EXPECT_THROW((void)dev.energy(5), InvalidInput);
}

TEST(CudaSolver, MatchesTheCpuSolverOnALargeFreeBody) {
  // Above 4096 vertices the device corrects a body's rigid modes by parallel reductions instead
  // of one thread: the same chunked sums, so the same bits.
  Model<double> m;
  m.add_tet_mesh(make_tet_box(17, 17, 17, {{0.4, 0.4, 0.4}}, {{-0.2, 0.005, -0.2}}), soft(), "box");
  m.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.4);
  m.finalize();
  ASSERT_GT(m.num_vertices(), 4096);
  auto model = std::make_shared<const Model<double>>(std::move(m));
  std::vector<Vec3d> v0(std::size_t(model->num_vertices()), {{1.0, -1.0, 0.5}});
  SolverSettings s;
  s.iterations = 10;
  expect_same_run<double>(model, s, 1.0 / 60, 2, "large box", nullptr, &v0);
  s.chebyshev = true;
  expect_same_run<double>(model, s, 1.0 / 60, 2, "large box, chebyshev", nullptr, &v0);
  // the large-body path allocates nothing per step either
  cuda::CudaSolver<double> dev(model, s);
  dev.set_velocities(v0);
  dev.step(1.0 / 60);
  const long long before = cuda::device_allocations();
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(dev.step(1.0 / 60).ok());
  EXPECT_EQ(cuda::device_allocations(), before);
}

TEST(CudaSolver, MatchesTheCpuSolverInFloat) {
  std::vector<Vec3f> v0(std::size_t(box_on_floor<float>(0.5)->num_vertices()), {{2.0f, -0.5f, 0.0f}});
  expect_same_run<float>(box_on_floor<float>(0.5), SolverSettings{}, 1.0 / 60, 5, "float box", nullptr,
                         &v0);
}

TEST(CudaSolver, MatchesTheCpuSolverOnClothWithEveryMembraneAndBending) {
  expect_same_run<double>(cloth(false), SolverSettings{}, 1.0 / 60, 5, "StVK cloth");
  expect_same_run<double>(cloth(true), SolverSettings{}, 1.0 / 60, 5, "Neo-Hookean cloth");
}

TEST(CudaSolver, MatchesTheCpuSolverWithSpringsAndEverySolverOption) {
  Model<double> m;
  m.add_spring_mesh(make_spring_chain(12, 0.05), 0.002, 1e3, 0.01, "chain");
  m.fix_vertex(0);
  m.finalize();
  auto model = std::make_shared<const Model<double>>(std::move(m));
  for (const Initialization init : {Initialization::previous_position, Initialization::inertia,
                                    Initialization::inertial_target, Initialization::adaptive}) {
    SolverSettings s;
    s.initialization = init;
    expect_same_run<double>(model, s, 1.0 / 60, 4, "chain init " + std::to_string(int(init)));
  }
  SolverSettings s;
  s.chebyshev = true;
  s.line_search = true;
  expect_same_run<double>(beam(true), s, 1.0 / 60, 4, "beam chebyshev + line search");
  // the guard's G over several element blocks (membranes and hinges)
  expect_same_run<double>(cloth(true), s, 1.0 / 60, 4, "cloth chebyshev + guard + line search");
  s.chebyshev_guard = false;
  s.line_search = false;
  s.psd_projection = false;
  s.residual_tolerance = 1e-3;
  expect_same_run<double>(cloth(false), s, 1.0 / 60, 4, "cloth, unguarded chebyshev, tolerance");
  s = SolverSettings{};
  s.rigid_correction = false;
  s.initial_guess_energy_guard = false;
  s.report_residual = false;
  s.iterations = 7;
  expect_same_run<double>(box_on_floor<double>(0.3), s, 1.0 / 30, 4, "box, lean settings");
}

TEST(CudaSolver, MatchesTheCpuSolverOnTheSceneFilesItSupports) {
  int compared = 0;
  for (const auto& entry : std::filesystem::directory_iterator(VBD_SCENES_DIR)) {
    if (entry.path().extension() != ".json") continue;
    const SceneDescription desc = read_scene(entry.path());
    BuiltScene<double> built = build_scene<double>(desc);
    const std::string name = entry.path().filename().string();
    auto model = std::make_shared<const Model<double>>(std::move(built.model));
    if (built.contacts || model->has_tearing() || built.settings.coarse_correction) {
      // Mesh contacts, tearing and the coarse correction are not on the device yet: tearing
      // and the coarse correction are refused by name.
      if (model->has_tearing()) {
        EXPECT_THROW(cuda::CudaSolver<double>(model, built.settings), InvalidInput) << name;
      } else if (!built.contacts && built.settings.coarse_correction) {
        cuda::CudaSolver<double> dev(model, built.settings);
        EXPECT_THROW(dev.step(1.0 / 60), InvalidInput) << name;
      }
      continue;
    }
    const auto x0 = fixtures::to_real<double>(built.initial_positions);
    const auto v0 = fixtures::to_real<double>(built.initial_velocities);
    const double h = 1.0 / (built.fps * built.substeps);
    // A few steps each: the larger scenes are tens of thousands of vertices.
    const int steps = model->num_vertices() > 5000 ? 1 : 3;
    expect_same_run<double>(model, built.settings, h, steps, name, &x0, &v0);
    std::printf("compared: %s (%d vertices, %d steps)\n", name.c_str(), model->num_vertices(), steps);
    ++compared;
  }
  EXPECT_GE(compared, 5);
}

// The stress scenes of tests/stress, on the device against the CPU over many steps: a 1:2000
// mass chain, a ν = 0.49 box squashed to 70 % and released, one sweep per step at h = 1/30 with
// the default guess (the energy guard at work), a 5× stretch released.
TEST(CudaSolver, MatchesTheCpuSolverOnTheStressScenes) {
  {
    const int N = 10;
    SpringMesh chain = make_spring_chain(N, 0.1);
    std::vector<double> mass(N + 1);
    for (int i = 0; i <= N; ++i) mass[i] = i % 2 ? 10.0 : 0.005;
    Model<double> m;
    m.add_vertices(chain.X, mass);
    std::vector<std::array<Index, 2>> edges(chain.edges.begin(), chain.edges.end());
    m.add_springs(edges, 1e5);
    m.fix_vertex(0);
    m.finalize();
    SolverSettings s;
    s.iterations = 50;
    expect_same_run<double>(std::make_shared<const Model<double>>(std::move(m)), s, 1.0 / 60, 60,
                            "1:2000 mass chain");
  }
  {
    Model<double> m;
    SolidMaterial mat = soft();
    mat.poisson_ratio = 0.49;
    m.add_tet_mesh(make_tet_box(4, 4, 4, {{0.4, 0.4, 0.4}}), mat, "box");
    m.finalize();
    auto model = std::make_shared<const Model<double>>(std::move(m));
    std::vector<Vec3d> x0 = model->rest_positions();
    for (auto& p : x0) p[1] *= 0.7;
    SolverSettings s;
    s.gravity = Vec3d::zero();
    expect_same_run<double>(model, s, 1.0 / 60, 30, "nu = 0.49 squash released", &x0);
  }
  {
    SolverSettings s;
    s.iterations = 1;
    expect_same_run<double>(beam(true), s, 1.0 / 30, 60, "h = 1/30, one sweep, default guess");
  }
  {
    auto model = beam(true);
    std::vector<Vec3d> x0 = model->rest_positions();
    for (auto& p : x0) p[0] *= 5.0;
    expect_same_run<double>(model, SolverSettings{}, 1.0 / 60, 20, "5x stretch released", &x0);
  }
}

TEST(CudaSolver, RunTimePinsKinematicGroupsAndTargets) {
  Model<double> m;
  const TetMesh mesh = make_tet_box(6, 2, 2, {{1.0, 0.2, 0.2}});
  m.add_tet_mesh(mesh, soft(), "beam");
  std::vector<Index> left;
  for (Index i = 0; i < m.num_vertices(); ++i)
    if (mesh.X[i][0] <= 1e-12) left.push_back(i);
  RigidMotion spin;
  spin.pivot = {{0.0, 0.1, 0.1}};
  spin.axis = {{1.0, 0.0, 0.0}};
  spin.angular_velocity = 2.0;
  m.add_kinematic_group(left, spin);
  m.finalize();
  auto model = std::make_shared<const Model<double>>(std::move(m));
  Solver<double> cpu(model);
  cuda::CudaSolver<double> dev(model);
  const Index tip = model->num_vertices() - 1;
  auto both = [&](auto&& f) {
    f(cpu);
    f(dev);
  };
  auto compare = [&](const char* what) {
    ASSERT_TRUE(same_bits(dev.positions(), cpu.positions()) || on_gpu()) << what;
    ASSERT_LE(max_rel_diff(std::vector<Vec3d>(cpu.positions().begin(), cpu.positions().end()),
                           dev.positions()),
              1e-12)
        << what;
  };
  for (int s = 0; s < 3; ++s) both([](auto& x) { x.step(1.0 / 60); });
  compare("kinematic group");
  both([&](auto& x) { x.fix_vertex(tip); });
  both([&](auto& x) { x.step(1.0 / 60); });
  compare("pinned at run time");
  const Vec3d pinned = dev.positions()[std::size_t(tip)];
  both([&](auto& x) { x.set_kinematic_target(tip, pinned + Vec3d{{0.0, 0.05, 0.0}}); });
  both([&](auto& x) { x.step(1.0 / 60); });
  compare("moved target");
  EXPECT_EQ(dev.positions()[std::size_t(tip)][1], pinned[1] + 0.05);
  both([&](auto& x) { x.release_vertex(tip); });
  both([&](auto& x) { x.constrain_to_line(tip - 1, {{0.0, 1.0, 0.0}}); });
  both([&](auto& x) { x.constrain_to_plane(tip - 2, {{0.0, 0.0, 1.0}}); });
  for (int s = 0; s < 3; ++s) both([](auto& x) { x.step(1.0 / 60); });
  compare("released, line and plane constraints");
  // Every pin released: the beam becomes a free body (the rigid correction's bodies rebuilt).
  both([&](auto& x) {
    for (Index v : left) x.release_vertex(v);
    x.release_vertex(tip - 1);
    x.release_vertex(tip - 2);
  });
  for (int s = 0; s < 3; ++s) both([](auto& x) { x.step(1.0 / 60); });
  compare("all released: a free body");
  EXPECT_TRUE(same_bits(dev.velocities(), cpu.velocities()) || on_gpu());
  EXPECT_EQ(cpu.time(), dev.time());
}

TEST(CudaSolver, AVertexInTwoKinematicGroupsFollowsTheLastAsOnTheCpu) {
  Model<double> m;
  m.add_tet_mesh(make_tet_box(4, 1, 1, {{1.0, 0.25, 0.25}}), soft(), "beam");
  RigidMotion up, side;
  up.linear_velocity = {{0.0, 0.5, 0.0}};
  side.linear_velocity = {{0.0, 0.0, 0.7}};
  const std::vector<Index> a{0, 1, 2}, b{2, 3, 2};
  m.add_kinematic_group(a, up);
  m.add_kinematic_group(b, side);
  m.finalize();
  expect_same_run<double>(std::make_shared<const Model<double>>(std::move(m)), SolverSettings{},
                          1.0 / 60, 4, "overlapping kinematic groups");
}

TEST(CudaSolver, DeterministicRunToRunAndNoAllocationPerStep) {
  auto model = box_on_floor<double>(0.5);
  cuda::CudaSolver<double> a(model), b(model);
  a.step(1.0 / 60);
  b.step(1.0 / 60);
  const long long before = cuda::device_allocations();
  for (int s = 0; s < 10; ++s) {
    a.step(1.0 / 60);
    b.step(1.0 / 60);
  }
  EXPECT_EQ(cuda::device_allocations(), before) << "a step allocated device memory";
  const auto xa = a.positions();
  EXPECT_TRUE(same_bits(xa, std::span<const Vec3d>(b.positions())));
  EXPECT_GT(a.device_bytes(), std::size_t(0));
  // Chebyshev buffers come with the setting, at the first step that uses it, not per step.
  a.settings().chebyshev = true;
  a.step(1.0 / 60);
  const long long with_cheb = cuda::device_allocations();
  for (int s = 0; s < 5; ++s) a.step(1.0 / 60);
  EXPECT_EQ(cuda::device_allocations(), with_cheb);
}

TEST(CudaSolver, RefusesBadInputByName) {
  auto model = beam(true);
  cuda::CudaSolver<double> dev(model);
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { dev.step(std::nan("")); }).find("time step h"), std::string::npos);
  EXPECT_NE(message([&] { dev.step(-1.0); }).find("time step h"), std::string::npos);
  EXPECT_NE(message([&] { dev.fix_vertex(model->num_vertices()); }).find("out of range"),
            std::string::npos);
  EXPECT_NE(message([&] { dev.set_kinematic_target(model->num_vertices() - 1, {}); })
                .find("is not fixed"),
            std::string::npos);
  EXPECT_NE(message([&] { dev.constrain_to_line(1, {}); }).find("non-zero"), std::string::npos);
  std::vector<Vec3d> bad(std::size_t(model->num_vertices()), Vec3d::zero());
  bad[3][1] = std::nan("");
  EXPECT_NE(message([&] { dev.set_positions(bad); }).find("vertex 3"), std::string::npos);
  EXPECT_NE(message([&] { dev.set_positions(std::vector<Vec3d>(2)); }).find("2 positions"),
            std::string::npos);
  std::vector<Vec3d> out(3);
  EXPECT_NE(message([&] { dev.download_positions(out); }).find("room for 3"), std::string::npos);
  dev.settings().iterations = -1;
  EXPECT_NE(message([&] { dev.step(0.01); }).find("iterations"), std::string::npos);
  dev.settings() = SolverSettings{};
  dev.settings().coarse_correction = true;
  EXPECT_NE(message([&] { dev.step(0.01); }).find("coarse_correction"), std::string::npos);
  dev.settings() = SolverSettings{};
  EXPECT_TRUE(dev.step(0.01).ok());  // still usable after the refusals
  EXPECT_THROW(cuda::CudaSolver<double>(std::shared_ptr<const Model<double>>()), InvalidInput);
}

TEST(CudaSolver, ANonFiniteStepIsReportedAndUndoneAsOnTheCpu) {
  // An overflowing stiffness: the update of some vertex is non-finite.
  SolidMaterial m = soft();
  m.youngs_modulus = 1e308;
  auto model = std::make_shared<const Model<double>>(
      fixtures::clamped_beam<double>(4, 1, 1, {{1.0, 0.25, 0.25}}, m));
  std::vector<Vec3d> x0 = model->rest_positions();
  x0.back()[1] += 0.3;
  Solver<double> cpu(model);
  cuda::CudaSolver<double> dev(model);
  cpu.set_positions(x0);
  dev.set_positions(x0);
  const StepReport rc = cpu.step(1.0 / 60), rd = dev.step(1.0 / 60);
  // the sweep's path: a vertex update met the overflow, named with its elements
  EXPECT_EQ(int(rd.status), int(StepStatus::non_finite)) << rd.message;
  EXPECT_EQ(int(rc.status), int(rd.status));
  EXPECT_EQ(rc.message, rd.message);
  EXPECT_NE(rd.message.find("non-finite value at vertex"), std::string::npos) << rd.message;
  EXPECT_TRUE(same_bits(dev.positions(), cpu.positions()) || on_gpu());
  // the step was undone: positions, velocities and time as before it
  EXPECT_TRUE(same_bits(dev.positions(), std::span<const Vec3d>(x0)));
  EXPECT_TRUE(same_bits(dev.velocities(), cpu.velocities()));
  EXPECT_EQ(dev.time(), 0.0);
}

}  // namespace

// Without a device (the CUDA build on a machine without a GPU) every test is skipped: exit 77.
int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (!vbd::cuda::device_available()) {
    std::printf("no device for the %s build: skipped\n", vbd::cuda::device_system());
    return 77;
  }
  ::testing::AddGlobalTestEnvironment(new GenericSimd);
  return RUN_ALL_TESTS();
}
