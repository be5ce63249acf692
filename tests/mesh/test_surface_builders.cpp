// The closed-surface builders (box, icosphere, UV sphere, cylinder, capsule): closed and
// outward (every edge in exactly two triangles, once in each direction), the enclosed volume
// of the shape within its discretization error, vertices on the shape, bad arguments refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <string>

#include "vbd/core/error.hpp"
#include "vbd/mesh/builders.hpp"

using namespace vbd;

namespace {

// Closed, consistently oriented: each directed edge once and its reverse once.
void expect_closed_outward(const TriMesh& m, const char* what) {
  std::map<std::pair<Index, Index>, int> directed;
  for (const auto& t : m.tris) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(t[k], 0);
      ASSERT_LT(t[k], Index(m.X.size()));
    }
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  }
  for (const auto& [e, n] : directed) {
    EXPECT_EQ(n, 1) << what << ": edge " << e.first << "-" << e.second << " used " << n << " times";
    const auto it = directed.find({e.second, e.first});
    EXPECT_TRUE(it != directed.end() && it->second == 1) << what << ": edge without its twin";
  }
}

// Σ (a · (b × c)) / 6 about `c0`: the enclosed volume, positive for outward triangles.
double volume(const TriMesh& m, const Vec3d& c0) {
  double v = 0.0;
  for (const auto& t : m.tris)
    v += dot(m.X[t[0]] - c0, cross(m.X[t[1]] - c0, m.X[t[2]] - c0)) / 6.0;
  return v;
}

}  // namespace

TEST(SurfaceBuilders, BoxIsClosedWithItsVolume) {
  const TriMesh m = make_box_surface({{-1.0, 0.0, 2.0}}, {{1.0, 0.5, 3.0}});
  EXPECT_EQ(m.X.size(), 8u);
  EXPECT_EQ(m.tris.size(), 12u);
  expect_closed_outward(m, "box");
  EXPECT_NEAR(volume(m, {{0, 0, 0}}), 2.0 * 0.5 * 1.0, 1e-14);
}

TEST(SurfaceBuilders, SpheresAreClosedOnTheSphereWithConvergingVolume) {
  const Vec3d c{{0.3, -1.0, 2.0}};
  const double r = 0.7, exact = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  double last_err = 1e300;
  for (int s = 0; s <= 4; ++s) {
    const TriMesh m = make_icosphere(r, s, c);
    EXPECT_EQ(m.X.size(), std::size_t(10 * (1 << (2 * s)) + 2));
    EXPECT_EQ(m.tris.size(), std::size_t(20 * (1 << (2 * s))));
    expect_closed_outward(m, "icosphere");
    for (const auto& x : m.X) EXPECT_NEAR(norm(x - c), r, 1e-14);
    const double err = exact - volume(m, c);
    EXPECT_GT(err, 0.0);  // inscribed
    // second order: the error falls towards a quarter per level (0.32 at the first)
    EXPECT_LT(err, (s >= 3 ? 0.27 : 0.35) * last_err) << "level " << s;
    last_err = err;
  }
  const TriMesh uv = make_uv_sphere(r, 32, 64, c);
  EXPECT_EQ(uv.X.size(), std::size_t(2 + 31 * 64));
  expect_closed_outward(uv, "uv sphere");
  for (const auto& x : uv.X) EXPECT_NEAR(norm(x - c), r, 1e-14);
  EXPECT_NEAR(volume(uv, c), exact, 0.01 * exact);
}

TEST(SurfaceBuilders, CylinderAndCapsuleAreClosedWithTheirVolume) {
  const Vec3d c{{1.0, 2.0, 3.0}};
  const double r = 0.2, h = 1.0, pi = std::numbers::pi;
  const TriMesh cyl = make_cylinder_surface(r, h, 128, 3, c);
  expect_closed_outward(cyl, "cylinder");
  EXPECT_NEAR(volume(cyl, c), pi * r * r * h, 1e-3 * pi * r * r * h);
  double ylo = 1e300, yhi = -1e300;
  for (const auto& x : cyl.X) {
    ylo = std::min(ylo, x[1]);
    yhi = std::max(yhi, x[1]);
  }
  EXPECT_NEAR(ylo, c[1] - 0.5 * h, 1e-15);
  EXPECT_NEAR(yhi, c[1] + 0.5 * h, 1e-15);
  for (const double height : {0.0, 0.6}) {
    const TriMesh cap = make_capsule_surface(r, height, 96, 24, c);
    expect_closed_outward(cap, "capsule");
    const double exact = pi * r * r * height + 4.0 / 3.0 * pi * r * r * r;
    EXPECT_NEAR(volume(cap, c), exact, 2e-3 * exact) << "height " << height;
    // every vertex at distance r from the segment between the hemispheres' centres
    for (const auto& x : cap.X) {
      const double y = std::clamp(x[1] - c[1], -0.5 * height, 0.5 * height);
      EXPECT_NEAR(norm(x - (c + Vec3d{{0.0, y, 0.0}})), r, 1e-14);
    }
  }
}

TEST(SurfaceBuilders, RejectBadArguments) {
  auto expect_error = [](auto&& f, const std::string& needle) {
    try {
      f();
      ADD_FAILURE() << "accepted; expected an error naming " << needle;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error([] { make_box_surface({{0, 0, 0}}, {{1, 0, 1}}); }, "make_box_surface");
  expect_error([] { make_icosphere(-1.0, 2); }, "radius");
  expect_error([] { make_icosphere(1.0, 8); }, "subdivisions");
  expect_error([] { make_uv_sphere(1.0, 1, 8); }, "rings");
  expect_error([] { make_uv_sphere(1.0, 8, 2); }, "segments");
  expect_error([] { make_uv_sphere(std::nan(""), 8, 8); }, "radius");
  expect_error([] { make_cylinder_surface(1.0, 0.0, 8); }, "height");
  expect_error([] { make_capsule_surface(1.0, -1.0, 8, 4); }, "height");
  expect_error([] { make_capsule_surface(1.0, 1.0, 8, 0); }, "cap_rings");
  expect_error([] { make_icosphere(1.0, 2, {{std::nan(""), 0, 0}}); }, "center");
}
