/// \file
/// The two-level correction of the long-wavelength deformation (docs/method.md §16): the
/// definitions of Solver::coarse_active, forces_into, assemble_coarse and correct_coarse.
/// Included by solver.hpp; the declarations are in the Solver class, the coarse grid and its
/// dense factorization in coarse_space.hpp.
#pragma once

#include "vbd/energy/traits.hpp"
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
  // The sweep's instruction set (vbd/core/simd.hpp): the AVX2 copy inlines the whole vertex
  // kernel. The forces are the same with or without the PSD projection, which only changes the
  // block H_i (unused here); the projected form is the sweep's vectorized record loop, where
  // the exact one evaluates, say, every hinge's full angle Hessian (2.3 sweeps a pass on
  // cloth_hang).
  const SimdLevel level = simd_level();
  parallel_for(m_exec, m_x.size(), 512, [&](std::size_t b, std::size_t e) {
    detail::run_simd(level, [&] {
      for (std::size_t i = b; i < e; ++i) {
        if (cell[i] < 0) {
          f[i] = Vec3::zero();
          continue;
        }
        Mat3 H;
        bool contact = false;
        accumulate_vertex<true>(view, Index(i), f[i], H, contact);
      }
    });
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
  const std::size_t ncs = std::size_t(nc);
  // Only the lower block triangle (coarse node a ≥ b) is accumulated: the factorization reads
  // the lower triangle alone. A block for a < b goes in transposed, as the block (b, a).
  std::vector<double>& A = m_coarse_l;
  A.assign(ncs * ncs, 0.0);  // the capacity stays: no allocation after the first assembly
  auto add_block = [&](int a, int b, const Mat3& B) {
    if (a >= b) {
      double* row = A.data() + std::size_t(3 * a) * ncs + std::size_t(3 * b);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) row[std::size_t(r) * ncs + std::size_t(c)] += double(B(r, c));
    } else {
      double* row = A.data() + std::size_t(3 * b) * ncs + std::size_t(3 * a);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) row[std::size_t(r) * ncs + std::size_t(c)] += double(B(c, r));
    }
  };
  const Real* mass = inertia_mass();  // the inertia weights (with body drag, not the masses)
  int node[8];
  double phi[8];
  for (std::size_t v = 0; v < m_x.size(); ++v) {
    if (m_coarse.cell[v] < 0) continue;
    const double w = double(mass[v] * m_inv_h2);  // (no half-space terms: skipped with planes)
    m_coarse.corners(Index(v), node, phi);
    // corners come in increasing node order (CoarseSpace::corners), so b ≤ a is the lower half
    for (int a = 0; a < 8; ++a) {
      if (node[a] < 0 || phi[a] == 0.0) continue;
      double* row = A.data() + std::size_t(3 * node[a]) * ncs;
      for (int b = 0; b <= a; ++b) {
        if (node[b] < 0 || phi[b] == 0.0) continue;
        const double wab = w * phi[a] * phi[b];
        for (int r = 0; r < 3; ++r) row[std::size_t(r) * ncs + std::size_t(3 * node[b] + r)] += wab;
      }
    }
  }
  const Real inv_h = Real(1) / m_h;
  // Per element, Wᵀ H_e W, W[k][l] = φ_l(X_p) for the element's vertices p = ins[k] in the
  // space and the coarse nodes l they weigh. An energy that translations leave unchanged has
  // Σ_q H_pq = 0, so when every vertex is in the space W may be replaced by W − 1 W[0]: its
  // row 0 drops out, and with it that vertex's Hessian blocks. The blocks H_pq are evaluated
  // for p ≤ q only (H_qp = H_pqᵀ), then T[k][m] = Σ_j H_kj W[j][m] and C_lm = Σ_k W[k][l]
  // T[k][m] for m ≤ l only. Run with the sweep's instruction set (serial all the same).
  detail::run_simd(simd_level(), [&] {
    std::apply(
        [&](const auto&... block) {
          (
              [&](const auto& blk) {
                if (blk.empty()) return;
                using E = typename std::remove_cvref_t<decltype(blk)>::Type;
                constexpr int N = E::VERTICES;
                constexpr int L = 8 * N;  // coarse nodes an element can reach, at most
                int nodes[L];             // the element's distinct coarse nodes
                Real W[N][L];
                Mat3 He[N][N];  // He[i][j] = H_pq, p = ins[i], q = ins[j] (times the damping scale)
                Mat3 T[N][L];
                Vec3 xs[N];
                int ins[N];  // the element's vertices in the space
                for (const auto& e : blk.elements) {
                  int nl = 0, ni = 0;
                  for (int q = 0; q < N; ++q) {
                    xs[q] = m_x[e.v[q]];
                    if (m_coarse.cell[std::size_t(e.v[q])] >= 0) ins[ni++] = q;
                  }
                  if (ni == 0) continue;
                  for (int k = 0; k < ni; ++k)
                    for (int l = 0; l < L; ++l) W[k][l] = Real(0);
                  for (int k = 0; k < ni; ++k) {
                    int cn[8];
                    double cp[8];
                    m_coarse.corners(e.v[ins[k]], cn, cp);
                    for (int a = 0; a < 8; ++a) {
                      if (cn[a] < 0 || cp[a] == 0.0) continue;
                      int l = 0;
                      while (l < nl && nodes[l] != cn[a]) ++l;
                      if (l == nl) nodes[nl++] = cn[a];
                      W[k][l] += Real(cp[a]);
                    }
                  }
                  if (nl == 0) continue;
                  int k0 = 0;
                  if constexpr (rigid_invariant<E>()) {
                    if (ni == N) {
                      for (int k = 1; k < ni; ++k)
                        for (int l = 0; l < nl; ++l) W[k][l] -= W[0][l];
                      k0 = 1;
                    }
                  }
                  const Real scale = Real(1) + e.k_d * inv_h;
                  for (int i = k0; i < ni; ++i)
                    for (int j = i; j < ni; ++j) {
                      E::hessian_block(e, xs, ins[i], ins[j], He[i][j]);
                      He[i][j] = scale * He[i][j];
                      if (j != i) He[j][i] = transpose(He[i][j]);
                    }
                  for (int i = k0; i < ni; ++i)
                    for (int m = 0; m < nl; ++m) {
                      Mat3 t = Mat3::zero();
                      for (int j = k0; j < ni; ++j) t += W[j][m] * He[i][j];
                      T[i][m] = t;
                    }
                  for (int l = 0; l < nl; ++l)
                    for (int m = 0; m <= l; ++m) {
                      Mat3 C = Mat3::zero();
                      for (int k = k0; k < ni; ++k) C += W[k][l] * T[k][m];
                      add_block(nodes[l], nodes[m], C);
                    }
                }
              }(block),
              ...);
        },
        m_model->blocks());
  });
  // Symmetrize the diagonal blocks (an element's is symmetric up to rounding); the blocks off
  // the diagonal were computed once, for the lower triangle.
  for (int a = 0; a < m_coarse.num_nodes; ++a)
    for (int r = 1; r < 3; ++r)
      for (int c = 0; c < r; ++c) {
        const std::size_t i = std::size_t(3 * a + r), j = std::size_t(3 * a + c);
        const double v = 0.5 * (A[i * ncs + j] + A[j * ncs + i]);
        A[i * ncs + j] = v;
        A[j * ncs + i] = v;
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
