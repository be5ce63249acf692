// The run-time instruction set of the hot loops (vbd/core/simd.hpp): level names, what this
// build and CPU support and what they refuse, and the solver at every supported level on a
// scene that takes every path of the sweep (tets and cloth records, damping, a half space with
// friction, mesh contacts): bit-identical with 1 and 2 threads at each level, and the levels
// agreeing to rounding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "vbd/contact/contact_set.hpp"
#include "vbd/core/simd.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/solver/solver.hpp"

using namespace vbd;

namespace {

std::vector<SimdLevel> levels() {
  std::vector<SimdLevel> l{SimdLevel::generic};
  if (supported_simd_level() != SimdLevel::generic) l.push_back(supported_simd_level());
  return l;
}

// A damped soft box resting on a ground with friction and a damped cloth with bending falling
// onto it, with mesh contacts between them when `contacts`; `steps` steps of 1/60 s at the
// default settings (20 sweeps). Returns the positions.
template <typename Real>
std::vector<Vec3T<Real>> run(int steps, bool contacts) {
  Model<Real> m;
  SolidMaterial s;
  s.youngs_modulus = 2e5;
  s.damping = 0.01;
  m.add_tet_mesh(make_tet_box(3, 3, 3, {{0.3, 0.3, 0.3}}, {{0.0, 0.0, 0.0}}), s, "box");
  ClothMaterial c;
  c.youngs_modulus = 1e5;
  c.damping = 0.01;
  c.bending_stiffness = 1e-4;
  m.add_cloth(make_cloth_grid(6, 6, 0.5, 0.5, {{-0.1, 0.33, -0.1}}), c, "cloth");
  m.add_plane({{0.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, 1e5, 0.4, 0.01);
  m.finalize();
  Solver<Real> solver(std::move(m));
  if (!contacts) {
    for (int k = 0; k < steps; ++k) solver.step(1.0 / 60.0);
    return {solver.positions().begin(), solver.positions().end()};
  }
  auto cs = std::make_shared<ContactSet<Real>>();
  std::vector<std::array<Index, 3>> tris;
  std::vector<Index> body;
  collision_surface(solver.model(), tris, body);
  cs->set_surface(solver.model().num_vertices(), tris, body);
  ContactParams p;
  p.mu_c = 0.3;
  cs->set_params(p);
  solver.set_contacts(cs);
  for (int k = 0; k < steps; ++k) solver.step(1.0 / 60.0);
  return {solver.positions().begin(), solver.positions().end()};
}

template <typename Real>
double max_abs_diff(const std::vector<Vec3T<Real>>& a, const std::vector<Vec3T<Real>>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(double(a[i][k]) - double(b[i][k])));
  return d;
}

}  // namespace

TEST(Simd, LevelNamesRoundTrip) {
  for (const SimdLevel l : {SimdLevel::generic, SimdLevel::avx2})
    EXPECT_EQ(parse_simd_level(to_string(l)), l);
  for (const char* bad : {"", "AVX2", "avx512", "sse2", "generic "})
    EXPECT_FALSE(parse_simd_level(bad).has_value()) << '"' << bad << '"';
}

// Every level up to the supported one can be selected and is then current; one above it is
// refused with a message that names it and what is available, and the level stays as it was.
TEST(Simd, SelectsWhatIsSupportedAndRefusesTheRest) {
  const SimdLevel before = simd_level();
  for (const SimdLevel l : levels()) {
    ScopedSimdLevel scope(l);
    EXPECT_EQ(simd_level(), l);
  }
  EXPECT_EQ(simd_level(), before);
  if (supported_simd_level() == SimdLevel::generic) {
    try {
      set_simd_level(SimdLevel::avx2);
      FAIL() << "avx2 accepted without support";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("avx2 is not available"), std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find("supported: generic"), std::string::npos) << e.what();
    }
    EXPECT_EQ(simd_level(), before);
  }
}

// At each level a run is the same bits with 1 and 2 threads, with and without mesh contacts.
// The levels differ only by rounding (fused multiply-adds, the order of the vector sums).
// Without mesh contacts 30 steps of damping and ground friction stay within 1e-12 m in double
// and 1e-5 m in float of each other (measured: 2e-16 and 9e-8; the cloth falls 0.3 m). With
// them the first 10 steps agree to 1e-9 m in double (measured 4e-14). Later, as the cloth
// settles on the box, contacts switch on and off at thresholds and the runs part by millimetres,
// as two generic runs do when one vertex starts one ulp away: that is the scene's sensitivity,
// not the instruction set's, so it is not compared.
TEST(Simd, EachLevelIsThreadCountInvariantAndTheLevelsAgree) {
  const int saved = max_threads();
  struct Runs {
    std::vector<Vec3d> d, contact_d, contact_d_early;
    std::vector<Vec3f> f;
  };
  std::vector<Runs> runs;
  for (const SimdLevel l : levels()) {
    ScopedSimdLevel scope(l);
    Runs one, two;
    for (const int threads : {1, 2}) {
      set_num_threads(threads);
      Runs& r = threads == 1 ? one : two;
      r.d = run<double>(30, false);
      r.f = run<float>(30, false);
      r.contact_d = run<double>(30, true);
      r.contact_d_early = run<double>(10, true);
    }
    set_num_threads(saved);
    const auto same = [](const auto& a, const auto& b) {
      return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
    };
    EXPECT_TRUE(same(one.d, two.d)) << to_string(l);
    EXPECT_TRUE(same(one.f, two.f)) << to_string(l);
    EXPECT_TRUE(same(one.contact_d, two.contact_d)) << to_string(l);
    for (const auto& x : one.contact_d)
      for (int k = 0; k < 3; ++k) ASSERT_TRUE(std::isfinite(x[k])) << to_string(l);
    runs.push_back(one);
  }
  // The runs moved: the cloth fell onto the box.
  EXPECT_GT(max_abs_diff(run<double>(0, false), runs[0].d), 0.05);
  EXPECT_GT(max_abs_diff(run<double>(0, true), runs[0].contact_d), 0.05);
  for (std::size_t k = 1; k < runs.size(); ++k) {
    const char* name = to_string(levels()[k]);
    EXPECT_LT(max_abs_diff(runs[0].d, runs[k].d), 1e-12) << name;
    // The copy did run: fused multiply-adds change the last bits somewhere.
    EXPECT_NE(std::memcmp(runs[0].d.data(), runs[k].d.data(), runs[0].d.size() * sizeof(Vec3d)), 0)
        << name << " gave the generic copy's bits";
    EXPECT_LT(max_abs_diff(runs[0].f, runs[k].f), 1e-5) << name;
    EXPECT_LT(max_abs_diff(runs[0].contact_d_early, runs[k].contact_d_early), 1e-9) << name;
  }
}
