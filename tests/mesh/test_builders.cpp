// Procedural meshes: counts, indexing, orientation, volume, closed boundaries, argument checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "vbd/core/error.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/mesh/mesh.hpp"

namespace vbd {
namespace {

using Tri = std::array<Index, 3>;
using Tet = std::array<Index, 4>;

const Vec3d& at(const std::vector<Vec3d>& X, Index i) { return X[static_cast<std::size_t>(i)]; }

// 6 × signed volume: det[x1 − x0, x2 − x0, x3 − x0].
double det6(const TetMesh& m, const Tet& t) {
  const Vec3d& x0 = at(m.X, t[0]);
  return dot(at(m.X, t[1]) - x0, cross(at(m.X, t[2]) - x0, at(m.X, t[3]) - x0));
}

double tet_volume(const TetMesh& m) {
  double v = 0.0;
  for (const Tet& t : m.tets) v += det6(m, t) / 6.0;
  return v;
}

// Normalized quality 6√2 V / l_rms³: 1 for a regular tet, → 0 for a sliver.
double tet_quality(const TetMesh& m, const Tet& t) {
  double s = 0.0;
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b) s += squared_norm(at(m.X, t[b]) - at(m.X, t[a]));
  const double l_rms = std::sqrt(s / 6.0);
  return std::sqrt(2.0) * det6(m, t) / (l_rms * l_rms * l_rms);
}

// Area-weighted normal of a triangle: ½ (x1 − x0) × (x2 − x0).
Vec3d area_normal(const std::vector<Vec3d>& X, const Tri& f) {
  return 0.5 * cross(at(X, f[1]) - at(X, f[0]), at(X, f[2]) - at(X, f[0]));
}

// Checks that `tris` is a closed, consistently oriented surface: each directed edge appears
// exactly once and its reverse exactly once (so every edge is shared by exactly two triangles,
// with opposite orientation), the area-weighted normals sum to zero, and the volume the
// divergence theorem gives from the surface equals `volume`.
void expect_closed_oriented_surface(const std::vector<Vec3d>& X, const std::vector<Tri>& tris,
                                    double volume) {
  ASSERT_FALSE(tris.empty());
  std::map<std::pair<Index, Index>, int> directed;
  for (const Tri& f : tris)
    for (int e = 0; e < 3; ++e) ++directed[{f[e], f[(e + 1) % 3]}];
  for (const auto& [edge, count] : directed) {
    ASSERT_EQ(count, 1) << "directed edge " << edge.first << "->" << edge.second;
    const auto reverse = directed.find({edge.second, edge.first});
    ASSERT_NE(reverse, directed.end())
        << "edge " << edge.first << "-" << edge.second << " is on one triangle only";
    ASSERT_EQ(reverse->second, 1);
  }

  Vec3d normal_sum = Vec3d::zero();
  double area = 0.0, divergence_volume = 0.0;
  for (const Tri& f : tris) {
    const Vec3d n = area_normal(X, f);
    normal_sum += n;
    area += norm(n);
    // ∫ x·n dA / 3 over a flat triangle: x̄·n_area / 3 = x0·(x1 × x2) / 6
    divergence_volume += dot(at(X, f[0]), cross(at(X, f[1]), at(X, f[2]))) / 6.0;
  }
  EXPECT_LT(norm(normal_sum), 1e-12 * area);
  EXPECT_NEAR(divergence_volume, volume, 1e-12 * std::abs(volume));
}

bool same_point(const Vec3d& a, const Vec3d& b, double tol) { return norm(a - b) <= tol; }

// ---- make_tet_box -------------------------------------------------------------------------

TEST(TetBoxBuilder, CountsAndVertexIndexing) {
  const int nx = 3, ny = 2, nz = 4;
  const Vec3d size{{1.5, 0.7, 2.0}}, origin{{-1.0, 2.0, 0.25}};
  const TetMesh m = make_tet_box(nx, ny, nz, size, origin);
  ASSERT_EQ(m.X.size(), static_cast<std::size_t>((nx + 1) * (ny + 1) * (nz + 1)));
  ASSERT_EQ(m.tets.size(), static_cast<std::size_t>(5 * nx * ny * nz));
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        const Vec3d expected{{origin[0] + size[0] * i / nx, origin[1] + size[1] * j / ny,
                              origin[2] + size[2] * k / nz}};
        const Vec3d& x = m.X[static_cast<std::size_t>(i + (nx + 1) * (j + (ny + 1) * k))];
        EXPECT_TRUE(same_point(x, expected, 1e-14)) << i << " " << j << " " << k;
      }
  // the corners land exactly on origin and origin + size
  const Vec3d& last = m.X.back();
  EXPECT_EQ(m.X.front()[0], origin[0]);
  EXPECT_EQ(m.X.front()[1], origin[1]);
  EXPECT_EQ(m.X.front()[2], origin[2]);
  EXPECT_EQ(last[0], origin[0] + size[0]);
  EXPECT_EQ(last[1], origin[1] + size[1]);
  EXPECT_EQ(last[2], origin[2] + size[2]);
}

TEST(TetBoxBuilder, EveryTetPositivelyOrientedAndValid) {
  for (const auto& [nx, ny, nz] : {std::array<int, 3>{1, 1, 1}, {2, 1, 1}, {2, 3, 4}, {5, 5, 5}}) {
    const TetMesh m = make_tet_box(nx, ny, nz, {{0.3, 2.0, 1.1}}, {{5.0, -3.0, 1.0}});
    EXPECT_NO_THROW(validate(m));
    for (std::size_t t = 0; t < m.tets.size(); ++t) {
      EXPECT_GT(det6(m, m.tets[t]), 0.0) << "tet " << t;
      for (const Index v : m.tets[t]) {
        EXPECT_GE(v, 0);
        EXPECT_LT(v, static_cast<Index>(m.X.size()));
      }
    }
  }
}

TEST(TetBoxBuilder, TotalVolumeEqualsBoxVolumeExactly) {
  // Dyadic sizes and origin: every coordinate, difference and product is exact in double, so
  // the sum of 6 × volume is exact and must equal 6 × the box volume bit for bit.
  {
    const TetMesh m = make_tet_box(4, 2, 8, {{2.0, 1.0, 0.5}}, {{-1.0, 0.25, 3.0}});
    double sum = 0.0;
    for (const Tet& t : m.tets) sum += det6(m, t);
    EXPECT_EQ(sum, 6.0 * (2.0 * 1.0 * 0.5));
  }
  // General sizes: equal up to rounding
  {
    const Vec3d size{{0.3, 1.7, 0.9}};
    const TetMesh m = make_tet_box(3, 7, 5, size, {{0.1, 0.2, 0.3}});
    EXPECT_NEAR(tet_volume(m), size[0] * size[1] * size[2], 1e-13);
  }
}

TEST(TetBoxBuilder, FacesConformAcrossCubes) {
  // Each face is shared by at most two tets; those used once all lie on the box surface.
  const int nx = 3, ny = 4, nz = 2;
  const TetMesh m = make_tet_box(nx, ny, nz, {{1.0, 1.0, 1.0}});
  std::map<Tri, int> uses;
  for (const Tet& t : m.tets)
    for (int skip = 0; skip < 4; ++skip) {
      Tri f{};
      for (int a = 0, b = 0; a < 4; ++a)
        if (a != skip) f[static_cast<std::size_t>(b++)] = t[static_cast<std::size_t>(a)];
      std::sort(f.begin(), f.end());
      ++uses[f];
    }
  std::size_t once = 0;
  for (const auto& [f, count] : uses) {
    ASSERT_LE(count, 2);
    if (count == 1) ++once;
  }
  EXPECT_EQ(once, static_cast<std::size_t>(4 * (nx * ny + ny * nz + nz * nx)));
}

TEST(TetBoxBuilder, BoundaryIsClosedOutwardSurface) {
  const int nx = 3, ny = 2, nz = 4;
  const Vec3d size{{1.5, 0.7, 2.0}}, origin{{-1.0, 2.0, 0.25}};
  const TetMesh m = make_tet_box(nx, ny, nz, size, origin);
  const auto tris = boundary_triangles(m);
  ASSERT_EQ(tris.size(), static_cast<std::size_t>(4 * (nx * ny + ny * nz + nz * nx)));
  expect_closed_oriented_surface(m.X, tris, tet_volume(m));
  EXPECT_NEAR(tet_volume(m), size[0] * size[1] * size[2], 1e-13);

  // each triangle lies on one box face, with that face's outward normal
  for (const Tri& f : tris) {
    const Vec3d n = area_normal(m.X, f);
    int axis = 0;
    for (int d = 1; d < 3; ++d)
      if (std::abs(n[d]) > std::abs(n[axis])) axis = d;
    const double side = n[axis] > 0.0 ? origin[axis] + size[axis] : origin[axis];
    for (const Index v : f) EXPECT_NEAR(at(m.X, v)[axis], side, 1e-14);
    EXPECT_NEAR(std::abs(n[axis]), norm(n), 1e-14);
  }
}

TEST(TetBoxBuilder, BoundaryIsDeterministic) {
  const TetMesh m = make_tet_box(3, 3, 3, {{1.0, 1.0, 1.0}});
  EXPECT_EQ(boundary_triangles(m), boundary_triangles(m));
  EXPECT_EQ(boundary_triangles(m), boundary_triangles(make_tet_box(3, 3, 3, {{1.0, 1.0, 1.0}})));
}

TEST(TetBoxBuilder, BoundaryOfSingleTetIsItsFourFacesOutward) {
  TetMesh m;
  m.X = {{{0.0, 0.0, 0.0}}, {{1.0, 0.0, 0.0}}, {{0.0, 1.0, 0.0}}, {{0.0, 0.0, 1.0}}};
  m.tets = {{0, 1, 2, 3}};
  const auto tris = boundary_triangles(m);
  ASSERT_EQ(tris.size(), 4u);
  expect_closed_oriented_surface(m.X, tris, 1.0 / 6.0);
  const Vec3d centroid{{0.25, 0.25, 0.25}};
  for (const Tri& f : tris) EXPECT_GT(dot(area_normal(m.X, f), at(m.X, f[0]) - centroid), 0.0);
  EXPECT_TRUE(boundary_triangles(TetMesh{}).empty());
}

TEST(TetBoxBuilder, RejectsBadArguments) {
  const Vec3d one{{1.0, 1.0, 1.0}};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto message = [](const std::function<void()>& f) -> std::string {
    try {
      f();
    } catch (const InvalidInput& e) {
      return e.what();
    }
    return "(no InvalidInput thrown)";
  };
  std::string msg = message([&] { make_tet_box(0, 1, 1, one); });
  EXPECT_NE(msg.find("make_tet_box: nx must be >= 1 (got 0)"), std::string::npos) << msg;
  msg = message([&] { make_tet_box(1, -2, 1, one); });
  EXPECT_NE(msg.find("ny must be >= 1 (got -2)"), std::string::npos) << msg;
  msg = message([&] { make_tet_box(1, 1, 0, one); });
  EXPECT_NE(msg.find("nz must be >= 1"), std::string::npos) << msg;
  msg = message([&] { make_tet_box(1, 1, 1, {{1.0, 0.0, 1.0}}); });
  EXPECT_NE(msg.find("size[1] must be finite and > 0 (got 0)"), std::string::npos) << msg;
  msg = message([&] { make_tet_box(1, 1, 1, {{1.0, 1.0, -2.0}}); });
  EXPECT_NE(msg.find("size[2] must be finite and > 0 (got -2)"), std::string::npos) << msg;
  msg = message([&] { make_tet_box(1, 1, 1, {{nan, 1.0, 1.0}}); });
  EXPECT_NE(msg.find("size[0] must be finite"), std::string::npos) << msg;
  msg = message([&] { make_tet_box(1, 1, 1, one, {{0.0, inf, 0.0}}); });
  EXPECT_NE(msg.find("origin must be finite (got (0, inf, 0))"), std::string::npos) << msg;
  msg = message([&] { make_tet_box(2000, 2000, 2000, one); });
  EXPECT_NE(msg.find("more than an Index can address"), std::string::npos) << msg;
}

// ---- make_tet_ball ------------------------------------------------------------------------

TEST(TetBallBuilder, CountsAndBoundaryOnSphere) {
  const int n = 8;
  const double r = 0.75;
  const Vec3d c{{1.0, -2.0, 0.5}};
  const TetMesh m = make_tet_ball(r, n, c);
  ASSERT_EQ(m.X.size(), static_cast<std::size_t>((n + 1) * (n + 1) * (n + 1)));
  ASSERT_EQ(m.tets.size(), static_cast<std::size_t>(6 * n * n * n));  // 6 tets per cell

  // grid vertices on the cube's surface land on the sphere, the others strictly inside
  std::size_t on_sphere = 0;
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const double dist =
            norm(m.X[static_cast<std::size_t>(i + (n + 1) * (j + (n + 1) * k))] - c);
        const bool surface = i == 0 || i == n || j == 0 || j == n || k == 0 || k == n;
        if (surface) {
          ++on_sphere;
          EXPECT_NEAR(dist, r, 1e-14);
        } else {
          EXPECT_LT(dist, r * (1.0 - 0.5 / n));
        }
      }
  EXPECT_EQ(on_sphere, static_cast<std::size_t>(6 * n * n + 2));
  // the grid centre (n even) stays at the centre
  EXPECT_TRUE(same_point(m.X[static_cast<std::size_t>(n / 2 * (1 + (n + 1) * (1 + (n + 1))))], c,
                         0.0));
}

TEST(TetBallBuilder, PositivelyOrientedAndWellShapedForManyResolutions) {
  // The warp is not affine, so check orientation for a range of n, odd and even. Quality: every
  // tet keeps 6√2 V / l_rms³ above 0.3 (measured minimum ≈ 0.36 at n = 32; a 5-tet split would
  // fall like 0.4 / n, see ball_tets in src/builders.cpp).
  for (int n = 1; n <= 16; ++n) {
    const TetMesh m = make_tet_ball(2.5, n, {{0.0, 1.0, 0.0}});
    EXPECT_NO_THROW(validate(m, "ball")) << "n = " << n;
    double q_min = 1.0;
    for (const Tet& t : m.tets) q_min = std::min(q_min, tet_quality(m, t));
    EXPECT_GT(q_min, 0.3) << "n = " << n;
  }
}

TEST(TetBallBuilder, BoundaryIsClosedSurfaceOnTheSphere) {
  for (const int n : {1, 2, 5, 8}) {
    const TetMesh m = make_tet_ball(1.3, n, {{0.5, 0.5, -0.5}});
    const auto tris = boundary_triangles(m);
    ASSERT_EQ(tris.size(), static_cast<std::size_t>(12 * n * n)) << "n = " << n;
    // centre off the origin, so the divergence-theorem volume is not a symmetric special case
    expect_closed_oriented_surface(m.X, tris, tet_volume(m));
  }
}

TEST(TetBallBuilder, VolumeCloseToSphereVolume) {
  // The mesh is the polyhedron inscribed in the sphere through its boundary vertices, so its
  // volume is below 4/3 π r³ by the caps cut off by the boundary triangles: a relative error of
  // O(h²), about 3 × (mean cap height) / r. For n = 8 the cube face of 8 × 8 cells spans 90°,
  // edges are ≈ 0.2 r on the sphere and cap heights up to ≈ 0.015 r, so the error is a few
  // percent (measured 1.8 %). We check it in three ways:
  //  * upper bound: every boundary triangle lies inside the (convex) ball, so V < V_ball;
  //  * rigorous lower bound: seen from the centre every boundary triangle faces outwards, so
  //    the mesh is the union of the cones from the centre over its triangles, and each cone
  //    contains the ball sector of radius d (the distance of the triangle's plane): the mesh
  //    contains the ball of radius d_min, V ≥ 4/3 π d_min³;
  //  * the error is under 3 % at n = 8 and falls like h²: halving h divides it by about 4.
  const double r = 2.0;
  const Vec3d c{{0.1, 0.2, 0.3}};
  auto relative_error = [&](int n) {
    const TetMesh m = make_tet_ball(r, n, c);
    const double ball = 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const double v = tet_volume(m);
    EXPECT_LT(v, ball);
    double d_min = r;
    for (const Tri& f : boundary_triangles(m)) {
      const Vec3d nrm = area_normal(m.X, f);
      const double d = dot(nrm, at(m.X, f[0]) - c) / norm(nrm);
      EXPECT_GT(d, 0.0);
      d_min = std::min(d_min, d);
    }
    EXPECT_GE(v, 4.0 / 3.0 * std::numbers::pi * d_min * d_min * d_min);
    return (ball - v) / ball;
  };
  const double e8 = relative_error(8), e16 = relative_error(16);
  EXPECT_GT(e8, 0.0);
  EXPECT_LT(e8, 0.03);
  EXPECT_GT(e16 / e8, 0.2);
  EXPECT_LT(e16 / e8, 0.3);
}

TEST(TetBallBuilder, RejectsBadArguments) {
  EXPECT_THROW(make_tet_ball(1.0, 0), InvalidInput);
  EXPECT_THROW(make_tet_ball(0.0, 4), InvalidInput);
  EXPECT_THROW(make_tet_ball(-1.0, 4), InvalidInput);
  EXPECT_THROW(make_tet_ball(std::numeric_limits<double>::infinity(), 4), InvalidInput);
  EXPECT_THROW(make_tet_ball(1.0, 4, {{std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0}}),
               InvalidInput);
  try {
    make_tet_ball(-1.0, 4);
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("make_tet_ball: radius must be finite and > 0 (got -1)"),
              std::string::npos)
        << e.what();
  }
}

// ---- make_tet_capsule ---------------------------------------------------------------------

// Distance from x to the capsule's axis segment (y from c_y - h/2 to c_y + h/2).
double distance_to_axis(const Vec3d& x, const Vec3d& c, double height) {
  const Vec3d d = x - c;
  const double y = std::clamp(d[1], -0.5 * height, 0.5 * height);
  return norm(Vec3d{{d[0], d[1] - y, d[2]}});
}

TEST(TetCapsuleBuilder, CountsAndBoundaryOnTheCapsule) {
  const double r = 0.2, h = 0.6;
  const Vec3d c{{0.3, 1.0, -0.4}};
  const int n = 6;
  const TetMesh m = make_tet_capsule(r, h, n, c);
  const int ny = n + 9;  // n/2 per cap, round(6 · 0.6 / 0.4) = 9 along the cylinder
  EXPECT_EQ(tet_capsule_axis_cells(r, h, n), ny);
  EXPECT_EQ(tet_capsule_axis_cells(r, 0.0, n), n);
  EXPECT_EQ(tet_capsule_axis_cells(r, 1e-9, n), n + 1);  // a cylinder has at least one layer
  EXPECT_EQ(tet_capsule_axis_cells(r, h, 5), -1);
  EXPECT_EQ(tet_capsule_axis_cells(0.0, h, n), -1);
  ASSERT_EQ(m.X.size(), static_cast<std::size_t>((n + 1) * (ny + 1) * (n + 1)));
  ASSERT_EQ(m.tets.size(), static_cast<std::size_t>(6 * n * ny * n));
  EXPECT_NO_THROW(validate(m, "capsule"));
  const auto tris = boundary_triangles(m);
  ASSERT_EQ(tris.size(), static_cast<std::size_t>(4 * n * n + 8 * n * ny));
  expect_closed_oriented_surface(m.X, tris, tet_volume(m));
  // every boundary vertex on the capsule, every other one strictly inside
  std::set<Index> on_boundary;
  for (const Tri& f : tris) on_boundary.insert(f.begin(), f.end());
  double y_lo = 1e9, y_hi = -1e9;
  for (std::size_t i = 0; i < m.X.size(); ++i) {
    const double d = distance_to_axis(m.X[i], c, h);
    if (on_boundary.count(static_cast<Index>(i)))
      EXPECT_NEAR(d, r, 1e-14) << "vertex " << i;
    else
      EXPECT_LT(d, r * (1.0 - 0.5 / n)) << "vertex " << i;
    y_lo = std::min(y_lo, m.X[i][1]);
    y_hi = std::max(y_hi, m.X[i][1]);
  }
  EXPECT_NEAR(y_lo, c[1] - 0.5 * h - r, 1e-14);
  EXPECT_NEAR(y_hi, c[1] + 0.5 * h + r, 1e-14);
}

TEST(TetCapsuleBuilder, PositivelyOrientedAndWellShapedForManyShapes) {
  // Orientation for many resolutions and aspect ratios (height 0 is the ball, warped cap by
  // cap); quality bounded as the ball's (the capsule's cylinder cells are warped squares).
  for (const int n : {2, 4, 6, 8, 12, 16})
    for (const double h : {0.0, 0.05, 0.5, 1.0, 3.0}) {
      const TetMesh m = make_tet_capsule(0.5, h, n);
      EXPECT_NO_THROW(validate(m, "capsule")) << "n = " << n << ", h = " << h;
      double q_min = 1.0;
      for (const Tet& t : m.tets) q_min = std::min(q_min, tet_quality(m, t));
      // A cylinder thinner than a cell (h = 0.05 at n >= 4) is one flat layer of cells.
      if (h == 0.0 || h >= 0.5) EXPECT_GT(q_min, 0.3) << "n = " << n << ", h = " << h;
      else EXPECT_GT(q_min, 0.0) << "n = " << n << ", h = " << h;
    }
}

TEST(TetCapsuleBuilder, VolumeConvergesToTheCapsulesAtSecondOrder) {
  // Inscribed in the convex capsule through its boundary vertices: below π r² h + 4/3 π r³,
  // by O(cell²).
  const double r = 1.0, h = 2.0;
  const double exact = std::numbers::pi * r * r * h + 4.0 / 3.0 * std::numbers::pi * r * r * r;
  auto relative_error = [&](int n) {
    const double v = tet_volume(make_tet_capsule(r, h, n, {{0.1, 0.2, 0.3}}));
    EXPECT_LT(v, exact);
    return (exact - v) / exact;
  };
  const double e8 = relative_error(8), e16 = relative_error(16);
  EXPECT_GT(e8, 0.0);
  EXPECT_LT(e8, 0.03);
  EXPECT_GT(e16 / e8, 0.2);
  EXPECT_LT(e16 / e8, 0.3);
}

TEST(TetCapsuleBuilder, ZeroHeightIsTheBall) {
  const TetMesh capsule = make_tet_capsule(0.7, 0.0, 6, {{1.0, 2.0, 3.0}});
  const TetMesh ball = make_tet_ball(0.7, 6, {{1.0, 2.0, 3.0}});
  ASSERT_EQ(capsule.X.size(), ball.X.size());
  ASSERT_EQ(capsule.tets, ball.tets);
  for (std::size_t i = 0; i < ball.X.size(); ++i)
    EXPECT_TRUE(same_point(capsule.X[i], ball.X[i], 1e-14)) << "vertex " << i;
}

TEST(TetCapsuleBuilder, RejectsBadArguments) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(make_tet_capsule(0.0, 1.0, 4), InvalidInput);
  EXPECT_THROW(make_tet_capsule(1.0, -1.0, 4), InvalidInput);
  EXPECT_THROW(make_tet_capsule(1.0, inf, 4), InvalidInput);
  EXPECT_THROW(make_tet_capsule(1.0, std::numeric_limits<double>::quiet_NaN(), 4), InvalidInput);
  EXPECT_THROW(make_tet_capsule(1.0, 1.0, 3), InvalidInput);
  EXPECT_THROW(make_tet_capsule(1.0, 1.0, 0), InvalidInput);
  EXPECT_THROW(make_tet_capsule(1.0, 1e12, 4), InvalidInput);
  EXPECT_THROW(make_tet_capsule(1.0, 1.0, 4, {{inf, 0.0, 0.0}}), InvalidInput);
  try {
    make_tet_capsule(1.0, 1.0, 5);
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("make_tet_capsule: n (cells across) must be even"),
              std::string::npos)
        << e.what();
  }
}

// ---- make_spring_chain --------------------------------------------------------------------

TEST(SpringChainBuilder, CountsLengthsAndDirection) {
  const int n = 7;
  const double segment = 0.3;
  const Vec3d top{{1.0, 2.0, 3.0}};
  const SpringMesh m = make_spring_chain(n, segment, top, {{0.0, 0.0, -4.0}});  // not unit
  ASSERT_EQ(m.X.size(), static_cast<std::size_t>(n + 1));
  ASSERT_EQ(m.edges.size(), static_cast<std::size_t>(n));
  EXPECT_TRUE(same_point(m.X[0], top, 0.0));
  for (int s = 0; s < n; ++s) {
    const auto& e = m.edges[static_cast<std::size_t>(s)];
    EXPECT_EQ(e[0], s);
    EXPECT_EQ(e[1], s + 1);
    const Vec3d d = at(m.X, e[1]) - at(m.X, e[0]);
    EXPECT_NEAR(norm(d), segment, 1e-14);
    EXPECT_NEAR(d[2], -segment, 1e-14);  // along the normalized direction
  }
  EXPECT_NO_THROW(validate(m));

  // default: hanging down along −y
  const SpringMesh down = make_spring_chain(2, 1.0);
  EXPECT_TRUE(same_point(down.X[2], {{0.0, -2.0, 0.0}}, 1e-15));
}

TEST(SpringChainBuilder, RejectsBadArguments) {
  EXPECT_THROW(make_spring_chain(0, 1.0), InvalidInput);
  EXPECT_THROW(make_spring_chain(3, 0.0), InvalidInput);
  EXPECT_THROW(make_spring_chain(3, std::numeric_limits<double>::quiet_NaN()), InvalidInput);
  EXPECT_THROW(make_spring_chain(3, 1.0, {{0.0, std::numeric_limits<double>::infinity(), 0.0}}),
               InvalidInput);
  try {
    make_spring_chain(3, 1.0, {}, {{0.0, 0.0, 0.0}});
    ADD_FAILURE() << "zero direction accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("direction must be a non-zero vector"),
              std::string::npos)
        << e.what();
  }
}

// ---- make_cloth_grid ----------------------------------------------------------------------

TEST(ClothGridBuilder, CountsPositionsAndOrientation) {
  const int nx = 4, ny = 3;
  const double su = 2.0, sv = 1.5;
  const Vec3d origin{{0.5, 1.0, -0.5}};
  // axes not unit length: they are normalized; u × v = (0, 2, 0) × (0, 0, 3) ∝ +x
  const Vec3d u{{0.0, 2.0, 0.0}}, v{{0.0, 0.0, 3.0}};
  const TriMesh m = make_cloth_grid(nx, ny, su, sv, origin, u, v);
  ASSERT_EQ(m.X.size(), static_cast<std::size_t>((nx + 1) * (ny + 1)));
  ASSERT_EQ(m.tris.size(), static_cast<std::size_t>(2 * nx * ny));
  EXPECT_NO_THROW(validate(m));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const Vec3d expected{{origin[0], origin[1] + su * i / nx, origin[2] + sv * j / ny}};
      EXPECT_TRUE(same_point(m.X[static_cast<std::size_t>(i + (nx + 1) * j)], expected, 1e-14));
    }
  // counter-clockwise seen from +x (= u × v); all the same area; total area su × sv
  double area = 0.0;
  for (const Tri& f : m.tris) {
    const Vec3d n = area_normal(m.X, f);
    EXPECT_GT(n[0], 0.0);
    EXPECT_NEAR(n[0], norm(n), 1e-14);
    EXPECT_NEAR(n[0], 0.5 * su * sv / (nx * ny), 1e-14);
    area += n[0];
  }
  EXPECT_NEAR(area, su * sv, 1e-13);
}

TEST(ClothGridBuilder, ConsistentDiagonalAndManifoldEdges) {
  const int nx = 5, ny = 4;
  const TriMesh m = make_cloth_grid(nx, ny, 1.0, 1.0);  // default: u = x, v = z, normal −y
  for (const Tri& f : m.tris) EXPECT_LT(area_normal(m.X, f)[1], 0.0);
  // every quad is cut along the diagonal (i, j)–(i+1, j+1)
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const Index a = i + (nx + 1) * j, c = a + 1 + (nx + 1);
      const std::size_t q = 2 * static_cast<std::size_t>(i + nx * j);
      for (const std::size_t t : {q, q + 1}) {
        const Tri& f = m.tris[t];
        EXPECT_NE(std::find(f.begin(), f.end(), a), f.end());
        EXPECT_NE(std::find(f.begin(), f.end(), c), f.end());
      }
    }
  // interior edges: on two triangles with opposite orientation; boundary edges: on one
  std::map<std::pair<Index, Index>, int> directed;
  for (const Tri& f : m.tris)
    for (int e = 0; e < 3; ++e) ++directed[{f[e], f[(e + 1) % 3]}];
  std::size_t boundary = 0;
  for (const auto& [edge, count] : directed) {
    ASSERT_EQ(count, 1);
    if (!directed.count({edge.second, edge.first})) ++boundary;
  }
  EXPECT_EQ(boundary, static_cast<std::size_t>(2 * (nx + ny)));
  // triangular lattice: interior vertices have 6 neighbours
  std::vector<std::set<Index>> neighbours(m.X.size());
  for (const Tri& f : m.tris)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        if (a != b) neighbours[static_cast<std::size_t>(f[a])].insert(f[b]);
  for (int j = 1; j < ny; ++j)
    for (int i = 1; i < nx; ++i)
      EXPECT_EQ(neighbours[static_cast<std::size_t>(i + (nx + 1) * j)].size(), 6u);
}

TEST(ClothGridBuilder, RejectsBadArguments) {
  EXPECT_THROW(make_cloth_grid(0, 1, 1.0, 1.0), InvalidInput);
  EXPECT_THROW(make_cloth_grid(1, 0, 1.0, 1.0), InvalidInput);
  EXPECT_THROW(make_cloth_grid(1, 1, 0.0, 1.0), InvalidInput);
  EXPECT_THROW(make_cloth_grid(1, 1, 1.0, -1.0), InvalidInput);
  EXPECT_THROW(make_cloth_grid(1, 1, 1.0, 1.0, {{std::numeric_limits<double>::quiet_NaN(), 0, 0}}),
               InvalidInput);
  EXPECT_THROW(make_cloth_grid(1, 1, 1.0, 1.0, {}, {{0.0, 0.0, 0.0}}), InvalidInput);
  try {
    make_cloth_grid(1, 1, 1.0, 1.0, {}, {{1.0, 0.0, 0.0}}, {{-2.0, 0.0, 0.0}});
    ADD_FAILURE() << "parallel axes accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("must not be parallel"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vbd
