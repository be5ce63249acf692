// Procedural meshes: tet box, tet ball, spring chain, cloth grid.
#include "vbd/mesh/builders.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "vbd/core/error.hpp"

namespace vbd {
namespace {

std::string format_vec(const Vec3d& x) {
  std::ostringstream s;
  s << '(' << x[0] << ", " << x[1] << ", " << x[2] << ')';
  return s.str();
}

std::string format_double(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void require_count(const char* fn, const char* arg, int n) {
  if (n < 1)
    throw InvalidInput(std::string(fn) + ": " + arg + " must be >= 1 (got " + std::to_string(n) +
                       ")");
}

void require_positive(const char* fn, const char* arg, double v) {
  if (!(std::isfinite(v) && v > 0.0))
    throw InvalidInput(std::string(fn) + ": " + arg + " must be finite and > 0 (got " +
                       format_double(v) + ")");
}

void require_finite(const char* fn, const char* arg, const Vec3d& v) {
  if (!all_finite(v))
    throw InvalidInput(std::string(fn) + ": " + arg + " must be finite (got " + format_vec(v) +
                       ")");
}

// Unit vector along v; v must be finite and non-zero.
Vec3d require_direction(const char* fn, const char* arg, const Vec3d& v) {
  require_finite(fn, arg, v);
  const double len = norm(v);
  if (!(len > 0.0) || !std::isfinite(len))
    throw InvalidInput(std::string(fn) + ": " + arg + " must be a non-zero vector (got " +
                       format_vec(v) + ")");
  return (1.0 / len) * v;
}

// A grid of cells[0] × cells[1] × ... cells has ∏ (cells[d] + 1) vertices; they must all be
// addressable by an Index. Counted in double, which cannot overflow.
void require_addressable(const char* fn, std::initializer_list<int> cells) {
  double num_vertices = 1.0;
  for (const int n : cells) num_vertices *= static_cast<double>(n) + 1.0;
  if (num_vertices > static_cast<double>(std::numeric_limits<Index>::max()))
    throw InvalidInput(std::string(fn) + ": " + format_double(num_vertices) +
                       " vertices, more than an Index can address");
}

// Corner c = a + 2b + 4c' of a cube cell has offset (a, b, c') ∈ {0,1}³.
std::array<int, 3> corner_offset(int c) { return {c & 1, (c >> 1) & 1, (c >> 2) & 1}; }

// The tet on local corners t, reordered to be positively oriented. Exact integer arithmetic on
// the corner offsets; scaling by positive cell sizes keeps the orientation.
std::array<int, 4> oriented(std::array<int, 4> t) {
  const auto p0 = corner_offset(t[0]), p1 = corner_offset(t[1]), p2 = corner_offset(t[2]),
             p3 = corner_offset(t[3]);
  int e[3][3];
  for (std::size_t d = 0; d < 3; ++d) {
    e[0][d] = p1[d] - p0[d];
    e[1][d] = p2[d] - p0[d];
    e[2][d] = p3[d] - p0[d];
  }
  const int det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                  e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                  e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
  if (det < 0) std::swap(t[2], t[3]);
  return t;
}

// The 5-tet split of a cube cell for parity s, as local corners, positively oriented.
//
// The central tet uses the four corners with (a + b + c' + s) even, the four corner tets the
// other four corners, each with its three axis neighbours. Cube (i, j, k) takes
// s = (i + j + k) mod 2, so the central tet's corners are always the grid vertices with an
// even coordinate sum. Every face diagonal therefore joins two even grid vertices, and the two
// cubes sharing a face split it the same way: the mesh is conforming.
using FiveTetSplit = std::array<std::array<int, 4>, 5>;

FiveTetSplit make_five_tet_split(int s) {
  FiveTetSplit split{};
  std::array<int, 4> central{};
  std::size_t n_central = 0, n_tets = 1;
  for (int c = 0; c < 8; ++c) {
    const auto o = corner_offset(c);
    if (((o[0] + o[1] + o[2] + s) & 1) == 0)
      central[n_central++] = c;
    else  // corner c and its neighbours across each axis (flip one offset bit)
      split[n_tets++] = oriented({c, c ^ 1, c ^ 2, c ^ 4});
  }
  split[0] = oriented(central);
  return split;
}

// Global index of local corner c of cell (i, j, k) in a grid with sx × sy vertices per layer.
Index cell_corner(int i, int j, int k, int c, std::int64_t sx, std::int64_t sy) {
  return static_cast<Index>((i + (c & 1)) + sx * ((j + ((c >> 1) & 1)) + sy * (k + (c >> 2))));
}

// 5-tet split of an nx × ny × nz cube grid whose vertex (i, j, k) is i + (nx+1)(j + (ny+1) k).
std::vector<std::array<Index, 4>> box_tets(int nx, int ny, int nz) {
  const FiveTetSplit splits[2] = {make_five_tet_split(0), make_five_tet_split(1)};
  const std::int64_t sx = std::int64_t{nx} + 1, sy = std::int64_t{ny} + 1;
  std::vector<std::array<Index, 4>> tets;
  tets.reserve(5 * static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) *
               static_cast<std::size_t>(nz));
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (const auto& t : splits[(i + j + k) & 1])
          tets.push_back({cell_corner(i, j, k, t[0], sx, sy), cell_corner(i, j, k, t[1], sx, sy),
                          cell_corner(i, j, k, t[2], sx, sy), cell_corner(i, j, k, t[3], sx, sy)});
  return tets;
}

// 6-tet (Kuhn) split of an n × n × n cube grid, mirrored per octant: every cell is cut into the
// 6 tets around its diagonal from the corner nearest the grid centre to the farthest one.
//
// Why not the 5-tet split of the box: after the radial warp every cube shell of the grid lies
// on a sphere, and the 5-tet split has tets with all 4 vertices on one shell along the shells'
// edges and corners; those flatten into slivers whose quality falls like 1/n (about 0.4/n,
// measured). Every Kuhn tet holds the cell's inner corner, which lies on a smaller shell than
// the outer corner, so no tet lies on one sphere and the quality stays bounded (min ≈ 0.36 for
// n = 32 in the normalized 6√2 V / l_rms³ measure, 1 for a regular tet).
// Conforming: within an octant all cells share one diagonal direction (the Freudenthal
// triangulation), and across an octant's boundary plane the two splits are mirror images,
// which agree on the plane itself.
// The same split serves any nx × ny × nz grid warped about its centre (the capsule's).
std::vector<std::array<Index, 4>> ball_tets(int nx, int ny, int nz) {
  static constexpr int AXIS_ORDERS[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                            {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  const std::int64_t sx = std::int64_t{nx} + 1, sy = std::int64_t{ny} + 1;
  const int counts[3] = {nx, ny, nz};
  std::vector<std::array<Index, 4>> tets;
  tets.reserve(6 * static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) *
               static_cast<std::size_t>(nz));
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        // inner corner: offset 1 along each axis where the cell lies on the negative side
        const int cell[3] = {i, j, k};
        int inner = 0;
        for (int d = 0; d < 3; ++d)
          if (2 * cell[d] + 1 < counts[d]) inner |= 1 << d;
        for (const auto& order : AXIS_ORDERS) {
          const int c1 = inner ^ (1 << order[0]), c2 = c1 ^ (1 << order[1]),
                    c3 = c2 ^ (1 << order[2]);
          const auto t = oriented({inner, c1, c2, c3});
          tets.push_back({cell_corner(i, j, k, t[0], sx, sy), cell_corner(i, j, k, t[1], sx, sy),
                          cell_corner(i, j, k, t[2], sx, sy), cell_corner(i, j, k, t[3], sx, sy)});
        }
      }
  return tets;
}

// A warp that is not affine does not keep orientation by construction: checked (cheap next to
// building the mesh).
void check_warped_orientation(const char* fn, const TetMesh& m, const std::string& args) {
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const auto& tet = m.tets[t];
    const Vec3d& x0 = m.X[static_cast<std::size_t>(tet[0])];
    const double volume = dot(m.X[static_cast<std::size_t>(tet[1])] - x0,
                              cross(m.X[static_cast<std::size_t>(tet[2])] - x0,
                                    m.X[static_cast<std::size_t>(tet[3])] - x0));
    if (!(volume > 0.0))
      throw std::logic_error(std::string(fn) + ": tet " + std::to_string(t) +
                             " is not positively oriented after the warp (" + args + ")");
  }
}

}  // namespace

TetMesh make_tet_box(int nx, int ny, int nz, const Vec3d& size, const Vec3d& origin) {
  constexpr const char* FN = "make_tet_box";
  require_count(FN, "nx", nx);
  require_count(FN, "ny", ny);
  require_count(FN, "nz", nz);
  require_positive(FN, "size[0]", size[0]);
  require_positive(FN, "size[1]", size[1]);
  require_positive(FN, "size[2]", size[2]);
  require_finite(FN, "origin", origin);
  require_addressable(FN, {nx, ny, nz});

  TetMesh m;
  m.X.reserve(static_cast<std::size_t>(nx + 1) * static_cast<std::size_t>(ny + 1) *
              static_cast<std::size_t>(nz + 1));
  // i / nx * size, so the last layer lands exactly on origin + size
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        m.X.push_back({{origin[0] + size[0] * (static_cast<double>(i) / nx),
                        origin[1] + size[1] * (static_cast<double>(j) / ny),
                        origin[2] + size[2] * (static_cast<double>(k) / nz)}});
  m.tets = box_tets(nx, ny, nz);
  return m;
}

TetMesh make_tet_ball(double radius, int n, const Vec3d& center) {
  constexpr const char* FN = "make_tet_ball";
  require_positive(FN, "radius", radius);
  require_count(FN, "n", n);
  require_finite(FN, "center", center);
  require_addressable(FN, {n, n, n});

  TetMesh m;
  m.X.reserve(static_cast<std::size_t>(n + 1) * static_cast<std::size_t>(n + 1) *
              static_cast<std::size_t>(n + 1));
  // (2i − n) / n: the grid over [-1, 1]³, exactly symmetric about 0
  auto coord = [n](int i) { return static_cast<double>(2 * i - n) / n; };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const Vec3d p{{coord(i), coord(j), coord(k)}};
        const double max_norm = std::max({std::abs(p[0]), std::abs(p[1]), std::abs(p[2])});
        // Radial warp: the cube shell at max-norm t lands on the sphere of radius t · radius,
        // so the grid's surface (max-norm 1) lands on the sphere.
        const double scale = max_norm > 0.0 ? max_norm / norm(p) * radius : 0.0;
        m.X.push_back(center + scale * p);
      }
  m.tets = ball_tets(n, n, n);
  // tests/mesh/test_builders.cpp also checks quality for many n.
  check_warped_orientation(FN, m, "n = " + std::to_string(n));
  return m;
}

long long tet_capsule_axis_cells(double radius, double height, int n) {
  if (!(radius > 0.0 && std::isfinite(radius) && std::isfinite(height) && height >= 0.0) ||
      n < 2 || n % 2 != 0 || n > 4096)
    return -1;
  const double cells = std::round(0.5 * height / radius * n);
  if (!(cells <= 1e6)) return -1;
  const long long cylinder = height > 0.0 ? std::max(1LL, static_cast<long long>(cells)) : 0;
  return n + cylinder;
}

TetMesh make_tet_capsule(double radius, double height, int n, const Vec3d& center) {
  constexpr const char* FN = "make_tet_capsule";
  require_positive(FN, "radius", radius);
  if (!(std::isfinite(height) && height >= 0.0))
    throw InvalidInput(std::string(FN) + ": height must be finite and >= 0 (got " +
                       format_double(height) + ")");
  if (n < 2 || n % 2 != 0 || n > 4096)
    throw InvalidInput(std::string(FN) + ": n (cells across) must be even, in [2, 4096] (got " +
                       std::to_string(n) + ")");
  require_finite(FN, "center", center);
  // The grid in units of the radius: x, z over [-1, 1] in n cells, y over [-(H + 1), H + 1]
  // with n/2 cells per cap and m in the cylinder, whose cells are as close to cubes as whole
  // cells allow.
  const double half = 0.5 * height / radius;  // H
  const long long axis = tet_capsule_axis_cells(radius, height, n);
  if (axis < 0)
    throw InvalidInput(std::string(FN) + ": height / radius = " + format_double(height / radius) +
                       " needs more than 1000000 cells along the cylinder");
  const int cap = n / 2, ny = static_cast<int>(axis), m_cyl = ny - 2 * cap;
  require_addressable(FN, {n, ny, n});

  auto coord = [n](int i) { return static_cast<double>(2 * i - n) / n; };
  auto coord_y = [&](int j) {
    if (j <= cap) return -half - 1.0 + static_cast<double>(j) / cap;  // bottom cap
    if (j >= cap + m_cyl) return half + static_cast<double>(j - cap - m_cyl) / cap;  // top cap
    return -half + 2.0 * half * static_cast<double>(j - cap) / m_cyl;
  };
  TetMesh m;
  m.X.reserve(static_cast<std::size_t>(n + 1) * static_cast<std::size_t>(ny + 1) *
              static_cast<std::size_t>(n + 1));
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= n; ++i) {
        const double x = coord(i), y = coord_y(j), z = coord(k);
        // Cylinder: the square cross-section's shell of max-norm t onto the circle of radius
        // t. Caps: the half cube above (below) the cap's centre onto the hemisphere, as in the
        // ball. The two agree on the planes y = ±H, so the map is continuous.
        const double ay = std::abs(y) > half ? std::abs(y) - half : 0.0;
        const double max_norm = std::max({std::abs(x), ay, std::abs(z)});
        const double len = std::sqrt(x * x + ay * ay + z * z);
        const double scale = max_norm > 0.0 ? max_norm / len : 0.0;
        const double wy = std::abs(y) > half ? std::copysign(half + scale * ay, y) : y;
        m.X.push_back(center + radius * Vec3d{{scale * x, wy, scale * z}});
      }
  m.tets = ball_tets(n, ny, n);
  check_warped_orientation(FN, m, "n = " + std::to_string(n));
  return m;
}

SpringMesh make_spring_chain(int num_springs, double segment, const Vec3d& top,
                             const Vec3d& direction) {
  constexpr const char* FN = "make_spring_chain";
  require_count(FN, "num_springs", num_springs);
  require_positive(FN, "segment", segment);
  require_finite(FN, "top", top);
  const Vec3d d = require_direction(FN, "direction", direction);
  require_addressable(FN, {num_springs});

  SpringMesh m;
  m.X.reserve(static_cast<std::size_t>(num_springs) + 1);
  m.edges.reserve(static_cast<std::size_t>(num_springs));
  for (int i = 0; i <= num_springs; ++i) m.X.push_back(top + (segment * i) * d);
  for (Index i = 0; i < num_springs; ++i) m.edges.push_back({i, i + 1});
  return m;
}

TriMesh make_cloth_grid(int nx, int ny, double size_u, double size_v, const Vec3d& origin,
                        const Vec3d& axis_u, const Vec3d& axis_v) {
  constexpr const char* FN = "make_cloth_grid";
  require_count(FN, "nx", nx);
  require_count(FN, "ny", ny);
  require_positive(FN, "size_u", size_u);
  require_positive(FN, "size_v", size_v);
  require_finite(FN, "origin", origin);
  const Vec3d u = require_direction(FN, "axis_u", axis_u);
  const Vec3d v = require_direction(FN, "axis_v", axis_v);
  if (!(norm(cross(u, v)) > 1e-9))
    throw InvalidInput(std::string(FN) + ": axis_u " + format_vec(axis_u) + " and axis_v " +
                       format_vec(axis_v) + " must not be parallel");
  require_addressable(FN, {nx, ny});

  TriMesh m;
  m.X.reserve(static_cast<std::size_t>(nx + 1) * static_cast<std::size_t>(ny + 1));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i)
      m.X.push_back(origin + (size_u * (static_cast<double>(i) / nx)) * u +
                    (size_v * (static_cast<double>(j) / ny)) * v);

  // Vertex (i, j) is i + (nx+1) j. Every quad a=(i,j) b=(i+1,j) c=(i+1,j+1) d=(i,j+1) is split
  // along the same diagonal a–c into (a, b, c) and (a, c, d): counter-clockwise seen from the
  // side u × v points to. One consistent diagonal makes the vertex graph a triangular lattice
  // (6 neighbours per interior vertex), which 3 colors cover; a checkerboard of diagonals
  // gives degree-8 vertices and needs 4.
  m.tris.reserve(2 * static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny));
  const Index row = static_cast<Index>(nx + 1);
  for (Index j = 0; j < ny; ++j)
    for (Index i = 0; i < nx; ++i) {
      const Index a = i + row * j, b = a + 1, c = a + 1 + row, d = a + row;
      m.tris.push_back({a, b, c});
      m.tris.push_back({a, c, d});
    }
  return m;
}


// ---- closed surfaces ------------------------------------------------------------------------

namespace {

void require_range(const char* fn, const char* arg, int n, int lo, int hi) {
  if (n < lo || n > hi)
    throw InvalidInput(std::string(fn) + ": " + arg + " must be in [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "] (got " + std::to_string(n) + ")");
}

// A convex surface of revolution about the y axis through `center`: a pole vertex at the top
// (y = top) and bottom (y = bottom) and `ring_r`/`ring_y` rings between, top to bottom,
// `segments` vertices each. Triangles are oriented outwards (the surface is convex, so the
// face normal points away from `center`).
TriMesh revolve(const std::vector<double>& ring_r, const std::vector<double>& ring_y, double top,
                double bottom, int segments, const Vec3d& center) {
  TriMesh m;
  const double pi = std::numbers::pi;
  const int rings = int(ring_r.size());
  m.X.reserve(std::size_t(rings) * std::size_t(segments) + 2);
  m.X.push_back(center + Vec3d{{0.0, top, 0.0}});
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const double ph = 2.0 * pi * i / segments;
      m.X.push_back(center + Vec3d{{ring_r[j] * std::cos(ph), ring_y[j], ring_r[j] * std::sin(ph)}});
    }
  const Index south = Index(m.X.size());
  m.X.push_back(center + Vec3d{{0.0, bottom, 0.0}});
  auto ring = [&](int j, int i) { return Index(1 + j * segments + (i % segments)); };
  auto add = [&](Index a, Index b, Index c) {
    const Vec3d n = cross(m.X[b] - m.X[a], m.X[c] - m.X[a]);
    if (dot(n, m.X[a] + m.X[b] + m.X[c] - 3.0 * center) < 0.0) std::swap(b, c);
    m.tris.push_back({a, b, c});
  };
  for (int i = 0; i < segments; ++i) {
    add(0, ring(0, i), ring(0, i + 1));
    add(south, ring(rings - 1, i), ring(rings - 1, i + 1));
    for (int j = 0; j + 1 < rings; ++j) {
      add(ring(j, i), ring(j + 1, i), ring(j + 1, i + 1));
      add(ring(j, i), ring(j + 1, i + 1), ring(j, i + 1));
    }
  }
  return m;
}

constexpr int MAX_AROUND = 100'000;

}  // namespace

TriMesh make_box_surface(const Vec3d& lo, const Vec3d& hi) {
  constexpr const char* FN = "make_box_surface";
  require_finite(FN, "lo", lo);
  require_finite(FN, "hi", hi);
  for (int a = 0; a < 3; ++a)
    if (!(hi[a] > lo[a]))
      throw InvalidInput(std::string(FN) + ": hi " + format_vec(hi) + " must exceed lo " +
                         format_vec(lo) + " on every axis");
  TriMesh m;
  for (int k = 0; k < 8; ++k)
    m.X.push_back({{(k & 1) ? hi[0] : lo[0], (k & 2) ? hi[1] : lo[1], (k & 4) ? hi[2] : lo[2]}});
  // Outward, counter-clockwise: -x, +x, -y, +y, -z, +z.
  m.tris = {{0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}, {0, 1, 5}, {0, 5, 4},
            {2, 6, 7}, {2, 7, 3}, {0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}};
  return m;
}

TriMesh make_icosphere(double radius, int subdivisions, const Vec3d& center) {
  constexpr const char* FN = "make_icosphere";
  require_positive(FN, "radius", radius);
  require_range(FN, "subdivisions", subdivisions, 0, 7);
  require_finite(FN, "center", center);
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3d> X{{{-1, t, 0}}, {{1, t, 0}}, {{-1, -t, 0}}, {{1, -t, 0}},
                       {{0, -1, t}}, {{0, 1, t}}, {{0, -1, -t}}, {{0, 1, -t}},
                       {{t, 0, -1}}, {{t, 0, 1}}, {{-t, 0, -1}}, {{-t, 0, 1}}};
  std::vector<std::array<Index, 3>> F{{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                      {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                      {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                      {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& x : X) x = (1.0 / norm(x)) * x;
  for (int level = 0; level < subdivisions; ++level) {
    std::map<std::pair<Index, Index>, Index> mid;
    auto midpoint = [&](Index a, Index b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const Vec3d m = 0.5 * (X[a] + X[b]);
      X.push_back((1.0 / norm(m)) * m);
      const Index id = Index(X.size() - 1);
      mid.emplace(key, id);
      return id;
    };
    std::vector<std::array<Index, 3>> G;
    G.reserve(F.size() * 4);
    for (const auto& f : F) {
      const Index a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      G.push_back({f[0], a, c});
      G.push_back({f[1], b, a});
      G.push_back({f[2], c, b});
      G.push_back({a, b, c});
    }
    F = std::move(G);
  }
  TriMesh m;
  m.X.reserve(X.size());
  for (const auto& x : X) m.X.push_back(center + radius * x);
  m.tris = std::move(F);
  return m;
}

TriMesh make_uv_sphere(double radius, int rings, int segments, const Vec3d& center) {
  constexpr const char* FN = "make_uv_sphere";
  require_positive(FN, "radius", radius);
  require_range(FN, "rings", rings, 2, MAX_AROUND);
  require_range(FN, "segments", segments, 3, MAX_AROUND);
  require_finite(FN, "center", center);
  require_addressable(FN, {rings, segments});
  std::vector<double> r, y;
  for (int j = 1; j < rings; ++j) {
    const double th = std::numbers::pi * j / rings;
    r.push_back(radius * std::sin(th));
    y.push_back(radius * std::cos(th));
  }
  return revolve(r, y, radius, -radius, segments, center);
}

TriMesh make_cylinder_surface(double radius, double height, int segments, int bands,
                              const Vec3d& center) {
  constexpr const char* FN = "make_cylinder_surface";
  require_positive(FN, "radius", radius);
  require_positive(FN, "height", height);
  require_range(FN, "segments", segments, 3, MAX_AROUND);
  require_range(FN, "bands", bands, 1, MAX_AROUND);
  require_finite(FN, "center", center);
  require_addressable(FN, {bands, segments});
  std::vector<double> r, y;
  for (int j = 0; j <= bands; ++j) {
    r.push_back(radius);
    y.push_back(0.5 * height - height * j / bands);
  }
  return revolve(r, y, 0.5 * height, -0.5 * height, segments, center);
}

TriMesh make_capsule_surface(double radius, double height, int segments, int cap_rings,
                             const Vec3d& center) {
  constexpr const char* FN = "make_capsule_surface";
  require_positive(FN, "radius", radius);
  if (!(std::isfinite(height) && height >= 0.0))
    throw InvalidInput(std::string(FN) + ": height must be finite and >= 0 (got " +
                       format_double(height) + ")");
  require_range(FN, "segments", segments, 3, MAX_AROUND);
  require_range(FN, "cap_rings", cap_rings, 1, MAX_AROUND);
  require_finite(FN, "center", center);
  require_addressable(FN, {2 * cap_rings, segments});
  std::vector<double> r, y;
  const double half = 0.5 * height;
  // The top hemisphere's rings down to its equator, then the bottom one's from its equator
  // (the two equators coincide when height = 0: one ring).
  for (int j = 1; j <= cap_rings; ++j) {
    const double th = 0.5 * std::numbers::pi * j / cap_rings;
    r.push_back(radius * std::sin(th));
    y.push_back(half + radius * std::cos(th));
  }
  for (int j = height > 0.0 ? 0 : 1; j < cap_rings; ++j) {
    const double th = 0.5 * std::numbers::pi * (1.0 + double(j) / cap_rings);
    r.push_back(radius * std::sin(th));
    y.push_back(-half + radius * std::cos(th));
  }
  return revolve(r, y, half + radius, -half - radius, segments, center);
}

}  // namespace vbd
