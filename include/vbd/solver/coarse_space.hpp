/// \file
/// Coarse space of the two-level correction (docs/method.md §16): trilinear hat functions of a
/// regular grid laid over the rest shape. Each vertex in the space lies in one grid cell and
/// moves by Σ_a φ_a(X_i) c_a, the 8 corners a of its cell weighted by its trilinear
/// coordinates in it; fixed and line / plane constrained vertices are outside the space (a
/// coarse correction leaves them where they are). The grid is plain data (a cell index and
/// three weights per vertex, a compact index per grid node), so another backend can use it as
/// it is.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "vbd/core/types.hpp"
#include "vbd/solver/model.hpp"

namespace vbd {

/// The grid of the coarse space (make_coarse_space): a cell and trilinear weights per vertex,
/// a compact coarse index per grid node in use.
struct CoarseSpace {
  int cells[3] = {0, 0, 0};  ///< grid cells along x, y, z
  /// per vertex: the linear index of its cell, −1 outside the space
  std::vector<std::int32_t> cell;
  /// per vertex: its trilinear coordinates in its cell, in [0, 1]
  std::vector<std::array<double, 3>> weight;
  /// per grid node ((cells+1) per axis, x fastest): its coarse node index, −1 when no vertex
  /// of the space uses it
  std::vector<std::int32_t> node;
  int num_nodes = 0;  ///< coarse nodes used (3 unknowns each)

  /// Whether no vertex is in the space (no coarse node, nothing to correct).
  bool empty() const { return num_nodes == 0; }

  /// The 8 corners of vertex v's cell (coarse node indices, −1 for a corner of weight 0 that
  /// no vertex uses) and their weights φ_a(X_v).
  void corners(Index v, int out_node[8], double out_phi[8]) const {
    const std::int32_t c = cell[std::size_t(v)];
    const int nx = cells[0], ny = cells[1];
    const int i = c % nx, j = (c / nx) % ny, k = c / (nx * ny);
    const auto& w = weight[std::size_t(v)];
    for (int corner = 0; corner < 8; ++corner) {
      const int di = corner & 1, dj = (corner >> 1) & 1, dk = (corner >> 2) & 1;
      const std::size_t g = std::size_t((k + dk) * (ny + 1) + (j + dj)) * std::size_t(nx + 1) +
                            std::size_t(i + di);
      out_node[corner] = node[g];
      out_phi[corner] = (di ? w[0] : 1.0 - w[0]) * (dj ? w[1] : 1.0 - w[1]) *
                        (dk ? w[2] : 1.0 - w[2]);
    }
  }
};

/// The coarse space of a model: `cells_long` cells along the longest side of the rest
/// bounding box of the free vertices, proportionally fewer (at least 1) along the others.
/// `in_space[v]` says which vertices it moves. Empty when no vertex is in the space.
template <typename Real, typename Elements>
CoarseSpace make_coarse_space(const Model<Real, Elements>& model, std::span<const unsigned char> in_space,
                              int cells_long) {
  CoarseSpace s;
  const auto& X = model.rest_positions();
  const std::size_t n = X.size();
  s.cell.assign(n, -1);
  s.weight.assign(n, {0.0, 0.0, 0.0});
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  bool any = false;
  for (std::size_t v = 0; v < n; ++v) {
    if (!in_space[v]) continue;
    for (int a = 0; a < 3; ++a) {
      const double x = double(X[v][a]);
      lo[a] = any ? std::min(lo[a], x) : x;
      hi[a] = any ? std::max(hi[a], x) : x;
    }
    any = true;
  }
  if (!any || cells_long < 1) return s;
  double longest = 0;
  for (int a = 0; a < 3; ++a) longest = std::max(longest, hi[a] - lo[a]);
  if (!(longest > 0)) return s;
  double size[3];
  for (int a = 0; a < 3; ++a) {
    s.cells[a] = std::max(1, int(std::lround(cells_long * (hi[a] - lo[a]) / longest)));
    size[a] = (hi[a] - lo[a]) / s.cells[a];
  }
  const std::size_t nodes = std::size_t(s.cells[0] + 1) * std::size_t(s.cells[1] + 1) *
                            std::size_t(s.cells[2] + 1);
  s.node.assign(nodes, -1);
  std::vector<unsigned char> used(nodes, 0);
  for (std::size_t v = 0; v < n; ++v) {
    if (!in_space[v]) continue;
    int c[3];
    for (int a = 0; a < 3; ++a) {
      const double u = size[a] > 0 ? (double(X[v][a]) - lo[a]) / size[a] : 0.0;
      c[a] = std::clamp(int(std::floor(u)), 0, s.cells[a] - 1);
      s.weight[v][a] = std::clamp(u - c[a], 0.0, 1.0);
    }
    s.cell[v] = std::int32_t((c[2] * s.cells[1] + c[1]) * s.cells[0] + c[0]);
    const auto& w = s.weight[v];
    for (int corner = 0; corner < 8; ++corner) {
      const int di = corner & 1, dj = (corner >> 1) & 1, dk = (corner >> 2) & 1;
      const double phi = (di ? w[0] : 1.0 - w[0]) * (dj ? w[1] : 1.0 - w[1]) *
                         (dk ? w[2] : 1.0 - w[2]);
      if (phi > 0.0)  // a node no vertex weighs would make the coarse matrix singular
        used[std::size_t((c[2] + dk) * (s.cells[1] + 1) + (c[1] + dj)) *
                 std::size_t(s.cells[0] + 1) +
             std::size_t(c[0] + di)] = 1;
    }
  }
  for (std::size_t g = 0; g < nodes; ++g)
    if (used[g]) s.node[g] = s.num_nodes++;
  return s;
}

/// In-place Cholesky factorization A = L Lᵀ of a dense symmetric n×n matrix (row-major; the
/// lower triangle is read and overwritten by L). False when A is not numerically positive
/// definite.
inline bool cholesky_factor(std::vector<double>& A, int n) {
  for (int j = 0; j < n; ++j) {
    double* rj = A.data() + std::size_t(j) * std::size_t(n);
    double d = rj[j];
    for (int k = 0; k < j; ++k) d -= rj[k] * rj[k];
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    const double l = std::sqrt(d);
    rj[j] = l;
    const double inv = 1.0 / l;
    for (int i = j + 1; i < n; ++i) {
      double* ri = A.data() + std::size_t(i) * std::size_t(n);
      double s = ri[j];
      for (int k = 0; k < j; ++k) s -= ri[k] * rj[k];
      ri[j] = s * inv;
    }
  }
  return true;
}

/// Solves L Lᵀ x = b in place (b becomes x), L from cholesky_factor.
inline void cholesky_solve(const std::vector<double>& L, int n, std::vector<double>& b) {
  for (int i = 0; i < n; ++i) {
    const double* ri = L.data() + std::size_t(i) * std::size_t(n);
    double s = b[std::size_t(i)];
    for (int k = 0; k < i; ++k) s -= ri[k] * b[std::size_t(k)];
    b[std::size_t(i)] = s / ri[i];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = b[std::size_t(i)];
    for (int k = i + 1; k < n; ++k) s -= L[std::size_t(k) * std::size_t(n) + std::size_t(i)] * b[std::size_t(k)];
    b[std::size_t(i)] = s / L[std::size_t(i) * std::size_t(n) + std::size_t(i)];
  }
}

}  // namespace vbd
