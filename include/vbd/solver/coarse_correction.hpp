/// \file
/// The two-level correction of the long-wavelength deformation (docs/method.md §16): the
/// definitions of Solver::coarse_active, forces_into, assemble_coarse and correct_coarse.
/// Included by solver.hpp; the declarations are in the Solver class, the coarse grid and its
/// dense factorization in coarse_space.hpp.
#pragma once

#include "vbd/solver/solver.hpp"

namespace vbd {

template <typename Real, typename Elements>
bool Solver<Real, Elements>::coarse_active() const {
  // Not with contacts yet, half-spaces included: measured, a ν = 0.4995 cube dropped on a
  // plane kept bouncing at 1.4 m/s with it (the coarse matrix holds the contacts of the guess
  // only), see docs/method.md §16.
  return m_settings.coarse_correction && !m_contacts && m_planes.empty() &&
         !m_model->has_tearing() && m_model->num_elements() > 0;
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::forces_into(std::vector<Vec3>& f) const {
  f.resize(m_x.size());
  const auto& cell = m_coarse.cell;
  const View view = read_view();
  parallel_for(m_exec, m_x.size(), 512, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      if (cell[i] < 0) {
        f[i] = Vec3::zero();
        continue;
      }
      Mat3 H;
      bool contact = false;
      accumulate_vertex<false>(view, Index(i), f[i], H, contact);
    }
  });
}

/// The coarse matrix Pᵀ H P at the current iterate: inertia M/h² and every element's exact
/// Hessian blocks (times 1 + k_d/h for a damped element, the damping force being (k_d/h) times
/// a PSD part of it), restricted to the coarse fields. Serial
/// and in element order, so it is the same for every thread count.
template <typename Real, typename Elements>
void Solver<Real, Elements>::assemble_coarse() {
  if (m_coarse_built_cells != m_settings.coarse_cells ||
      m_coarse.cell.size() != m_x.size()) {
    std::vector<unsigned char> in_space(m_x.size(), 0);
    for (std::size_t v = 0; v < m_x.size(); ++v)
      in_space[v] = m_cons[v] == VertexConstraint::free && m_model->masses()[v] > Real(0);
    m_coarse = make_coarse_space(*m_model, in_space, m_settings.coarse_cells);
    m_coarse_built_cells = m_settings.coarse_cells;
  }
  m_coarse_factored = false;
  m_coarse_age = 0;
  m_coarse_h = double(m_h);
  m_coarse_inv_h2 = double(m_inv_h2);
  m_coarse_drag = m_settings.drag;
  if (m_coarse.empty()) return;
  const int nc = 3 * m_coarse.num_nodes;
  std::vector<double>& A = m_coarse_l;
  A.assign(std::size_t(nc) * std::size_t(nc), 0.0);
  auto add = [&](int a, int b, double w, const Mat3& B) {  // A[a-block, b-block] += w B
    double* row = A.data() + std::size_t(3 * a) * std::size_t(nc) + std::size_t(3 * b);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) row[std::size_t(r) * std::size_t(nc) + std::size_t(c)] += w * double(B(r, c));
  };
  const Real* mass = inertia_mass();  // the inertia weights (with body drag, not the masses)
  int node[8];
  double phi[8];
  for (std::size_t v = 0; v < m_x.size(); ++v) {
    if (m_coarse.cell[v] < 0) continue;
    Mat3 B = Mat3::zero();
    add_diagonal(B, mass[v] * m_inv_h2);  // (no half-space terms: skipped with planes)
    m_coarse.corners(Index(v), node, phi);
    for (int a = 0; a < 8; ++a)
      for (int b = 0; b < 8; ++b)
        if (node[a] >= 0 && node[b] >= 0) add(node[a], node[b], phi[a] * phi[b], B);
  }
  const Real inv_h = Real(1) / m_h;
  std::apply(
      [&](const auto&... block) {
        (
            [&](const auto& blk) {
              if (blk.empty()) return;
              using E = typename std::remove_cvref_t<decltype(blk)>::Type;
              constexpr int N = E::VERTICES;
              constexpr int L = 8 * N;  // coarse nodes an element can reach, at most
              int nodes[L];             // the element's distinct coarse nodes
              double W[N][L];           // W[p][l] = φ_l(X_p)
              Mat3 T[N][L];             // T[p][l] = Σ_q H_pq W[q][l]
              Mat3 Hpq;
              Vec3 xs[N];
              bool in[N];
              for (const auto& e : blk.elements) {
                int nl = 0;
                for (int q = 0; q < N; ++q) {
                  xs[q] = m_x[e.v[q]];
                  in[q] = m_coarse.cell[std::size_t(e.v[q])] >= 0;
                }
                for (int q = 0; q < N; ++q)
                  for (int l = 0; l < L; ++l) W[q][l] = 0.0;
                for (int q = 0; q < N; ++q) {
                  if (!in[q]) continue;
                  int cn[8];
                  double cp[8];
                  m_coarse.corners(e.v[q], cn, cp);
                  for (int a = 0; a < 8; ++a) {
                    if (cn[a] < 0) continue;
                    int l = 0;
                    while (l < nl && nodes[l] != cn[a]) ++l;
                    if (l == nl) nodes[nl++] = cn[a];
                    W[q][l] += cp[a];
                  }
                }
                if (nl == 0) continue;
                const Real scale = Real(1) + e.k_d * inv_h;
                for (int p = 0; p < N; ++p)
                  for (int l = 0; l < nl; ++l) T[p][l] = Mat3::zero();
                for (int p = 0; p < N; ++p) {
                  for (int q = 0; q < N; ++q) {
                    if (!in[q]) continue;
                    E::hessian_block(e, xs, p, q, Hpq);
                    for (int l = 0; l < nl; ++l)
                      if (W[q][l] != 0.0) T[p][l] += (scale * Real(W[q][l])) * Hpq;
                  }
                }
                for (int l = 0; l < nl; ++l)
                  for (int m = 0; m < nl; ++m) {
                    Mat3 C = Mat3::zero();
                    for (int p = 0; p < N; ++p)
                      if (W[p][l] != 0.0) C += Real(W[p][l]) * T[p][m];
                    add(nodes[l], nodes[m], 1.0, C);
                  }
              }
            }(block),
            ...);
      },
      m_model->blocks());
  // symmetrize (element blocks are symmetric up to rounding) and factorize
  for (int i = 0; i < nc; ++i)
    for (int j = 0; j < i; ++j) {
      const double v = 0.5 * (A[std::size_t(i) * nc + j] + A[std::size_t(j) * nc + i]);
      A[std::size_t(i) * nc + j] = v;
      A[std::size_t(j) * nc + i] = v;
    }
  // An indefinite element Hessian (compression, near incompressibility) can make the sum
  // indefinite: shift the diagonal by a growing fraction of its largest entry until it
  // factorizes (a shifted matrix still gives a descent direction; the line search sizes it).
  m_coarse_a = A;
  double dmax = 0.0;
  for (int i = 0; i < nc; ++i) dmax = std::max(dmax, A[std::size_t(i) * nc + i]);
  for (double shift : {0.0, 1e-8, 1e-6, 1e-4, 1e-2, 1.0}) {
    if (shift > 0.0) {
      A = m_coarse_a;
      for (int i = 0; i < nc; ++i) A[std::size_t(i) * nc + i] += shift * dmax;
    }
    m_coarse_factored = cholesky_factor(A, nc);
    if (m_coarse_factored) break;
  }
}

/// One coarse correction: d = P c with (Pᵀ H P) c = Pᵀ f, f = −∇G at x (all of the step's
/// forces, damping and lagged friction included), then x += α d with α = 1 when G still falls
/// at the end of d (f(x + d)·d ≥ 0), else the secant minimizer of G along d
/// α = f(x)·d / (f(x)·d − f(x + d)·d). Sums run in vertex order.
template <typename Real, typename Elements>
void Solver<Real, Elements>::correct_coarse(bool history) {
  m_coarse_at_sweep = m_sweeps;
  if (!m_coarse_ok) return;
  const int nc = 3 * m_coarse.num_nodes;
  forces_into(m_coarse_f);
  m_coarse_b.assign(std::size_t(nc), 0.0);
  int node[8];
  double phi[8];
  const std::size_t n = m_x.size();
  for (std::size_t v = 0; v < n; ++v) {
    if (m_coarse.cell[v] < 0) continue;
    m_coarse.corners(Index(v), node, phi);
    for (int a = 0; a < 8; ++a)
      if (node[a] >= 0)
        for (int r = 0; r < 3; ++r) m_coarse_b[std::size_t(3 * node[a] + r)] += phi[a] * double(m_coarse_f[v][r]);
  }
  cholesky_solve(m_coarse_l, nc, m_coarse_b);
  m_coarse_d.assign(n, Vec3::zero());
  double slope0 = 0.0;  // f(x)·d = −G'(0)
  for (std::size_t v = 0; v < n; ++v) {
    if (m_coarse.cell[v] < 0) continue;
    m_coarse.corners(Index(v), node, phi);
    double d[3] = {0, 0, 0};
    for (int a = 0; a < 8; ++a)
      if (node[a] >= 0)
        for (int r = 0; r < 3; ++r) d[r] += phi[a] * m_coarse_b[std::size_t(3 * node[a] + r)];
    for (int r = 0; r < 3; ++r) {
      m_coarse_d[v][r] = Real(d[r]);
      slope0 += double(m_coarse_f[v][r]) * d[r];
    }
  }
  if (!(slope0 > 0.0) || !std::isfinite(slope0)) return;  // converged or no descent
  for (std::size_t v = 0; v < n; ++v) m_x[v] += m_coarse_d[v];
  forces_into(m_coarse_f);
  double slope1 = 0.0;
  for (std::size_t v = 0; v < n; ++v)
    if (m_coarse.cell[v] >= 0) slope1 += double(dot(m_coarse_f[v], m_coarse_d[v]));
  double alpha = 1.0;
  if (!std::isfinite(slope1)) alpha = 0.0;
  else if (slope1 < 0.0) alpha = slope0 / (slope0 - slope1);
  if (alpha < 1.0) {
    const Real back = Real(alpha - 1.0);
    for (std::size_t v = 0; v < n; ++v) m_x[v] += back * m_coarse_d[v];
  }
  if (history && alpha > 0.0) {  // the extrapolation history moves along
    const Real a = Real(alpha);
    for (std::size_t v = 0; v < n; ++v) {
      m_cheb_prev1[v] += a * m_coarse_d[v];
      m_cheb_prev2[v] += a * m_coarse_d[v];
    }
  }
}

}  // namespace vbd
