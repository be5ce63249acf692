/// \file
/// A tuned Newton solver for the G of one implicit Euler step (docs/method.md §1, §11): the
/// opponent of the run-time-against-error benchmark.
///
/// NewtonReference (newton.hpp) is written to be obviously right: each iteration collects the
/// Hessian as a list of 3×3 blocks, sorts it into a new sparse matrix and factorizes from
/// scratch, ordering included. TunedNewton solves the same problem the way a production
/// Newton solver does:
///   - the sparsity pattern of the reduced Hessian (lower triangle, free directions only) is
///     built once per model, with, for every element, the position in the matrix's value array
///     of each entry of its Hessian;
///   - the fill-reducing ordering and the symbolic factorization (Eigen SimplicialLDLT,
///     approximate minimum degree) are computed once, in the constructor;
///   - each iteration writes the values in place (no triplets, no sort) and refactorizes
///     numerically only (Eigen's factorize still copies the matrix into its ordering); the
///     gradient is assembled once per accepted step (and at a line-search trial that falls
///     back to ‖∇G‖), the Hessian once per iteration (twice when the exact one is rejected).
/// The iteration is NewtonReference's: the exact Hessian first, the per-element PSD-projected
/// one when that gives no descent direction, then a diagonal shift; an Armijo line search on G.
/// So both reach the same minimizer; the tests check that they agree.
///
/// Two factorizations (NewtonFactorization): Eigen's SimplicialLDLT (the default, always
/// there) and, where the build found SuiteSparse (VBD_HAVE_CHOLMOD = 1: the tests and
/// bench_error_time, never the vbd::vbd library), CHOLMOD's supernodal Cholesky (LLᵀ, through
/// Eigen's CholmodSupport; ordering and supernodal analysis once, numeric factorization per
/// iteration). LLᵀ refuses an indefinite matrix (CHOLMOD stops at the first non-positive
/// pivot), so with CHOLMOD an exact Hessian that is not positive definite goes straight to the
/// per-element PSD projection, where LDLᵀ may still find a descent direction in it; the
/// iteration is otherwise the same.
///
/// Covers what NewtonReference covers (every element type, inertia, fixed / line / plane
/// vertices, plane contacts) and refuses what it refuses (Rayleigh damping, friction). The
/// model's constraints are used; a Solver's run-time constraints are not seen.
#pragma once

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <span>
#include <tuple>
#include <string>
#include <utility>
#include <vector>

#include "vbd/reference/newton.hpp"

/// \def VBD_HAVE_CHOLMOD
/// 1 where the build links CHOLMOD (SuiteSparse) and compiles its factorization into
/// TunedNewton (CMake defines it for the tests and bench_error_time when it finds cholmod.h
/// and libcholmod, option VBD_WITH_CHOLMOD); 0 otherwise.
#ifndef VBD_HAVE_CHOLMOD
#define VBD_HAVE_CHOLMOD 0
#endif
#if VBD_HAVE_CHOLMOD
#include <Eigen/CholmodSupport>
#endif

namespace vbd {

/// The sparse factorization TunedNewton refactorizes each iteration.
enum class NewtonFactorization {
  simplicial_ldlt,     ///< Eigen SimplicialLDLT (AMD ordering), always available
  cholmod_supernodal,  ///< CHOLMOD supernodal LLᵀ; only where VBD_HAVE_CHOLMOD is 1
};

/// Whether this build has the CHOLMOD factorization (VBD_HAVE_CHOLMOD).
constexpr bool cholmod_available() { return VBD_HAVE_CHOLMOD != 0; }

/// Newton's method on G with the symbolic analysis done once per model (see the top of this
/// file). Build it once for a model and call solve() for each step.
template <typename Real, typename Elements = ElementTypes<Real>>
class TunedNewton {
 public:
  using Vec3 = Vec3T<Real>;  ///< position vector of the model's scalar type

  /// Builds the pattern and the symbolic factorization for `model` (kept by reference: it
  /// must outlive this object) with factorization `f`. Throws InvalidInput for an element
  /// with Rayleigh damping (k_d ≠ 0) or a plane with friction (mu_c > 0), as NewtonReference
  /// does, and for NewtonFactorization::cholmod_supernodal in a build without CHOLMOD.
  explicit TunedNewton(const Model<Real, Elements>& model,
                       NewtonFactorization f = NewtonFactorization::simplicial_ldlt)
      : m_model(model), m_dofs(model), m_factorization(f) {
    detail::require_gradient_model(model, "TunedNewton");
    if (f == NewtonFactorization::cholmod_supernodal && !cholmod_available())
      throw InvalidInput("TunedNewton: this build has no CHOLMOD (VBD_HAVE_CHOLMOD = 0)");
#if VBD_HAVE_CHOLMOD
    if (f == NewtonFactorization::cholmod_supernodal) {
      m_cholmod = std::make_unique<Cholmod>();
      m_cholmod->cholmod().print = 0;  // a refused indefinite matrix is expected, not news
      m_cholmod->cholmod().quick_return_if_not_posdef = 1;
    }
#endif
    build_pattern();
  }

  /// The factorization this solver uses.
  NewtonFactorization factorization() const { return m_factorization; }

  /// Number of free directions (rows of the reduced Hessian).
  int num_dofs() const { return m_dofs.num_dofs; }
  /// Stored entries of the reduced Hessian's lower triangle.
  std::size_t nonzeros() const { return std::size_t(m_H.nonZeros()); }

  /// G(x) for the inertial target y and step size h, in double.
  double objective(std::span<const Vec3> y, double h, std::span<const Vec3> x) const {
    return detail::step_objective(m_model, m_dofs, y, h, x);
  }

  /// Minimizes G for the inertial target y (#V, m) and step size h > 0 (s) from x_init (#V),
  /// with NewtonReference::solve's stopping rules: ‖∇G‖ <= tolerance · max(‖∇G(x_init)‖,
  /// scale).
  NewtonResult<Real> solve(std::span<const Vec3> y, double h, std::span<const Vec3> x_init,
                           const NewtonSettings& s = {}, double scale = 0.0) {
    NewtonResult<Real> out;
    m_x.assign(x_init.begin(), x_init.end());
    m_xn.resize(m_x.size());
    assemble(y, h, m_x, -1, true);
    out.initial_gradient = m_g.norm();
    const double ref = std::max(out.initial_gradient, scale);
    double G = objective(y, h, m_x);
    for (int it = 0; it < s.max_iterations; ++it) {
      const double gnorm = m_g.norm();
      if (gnorm <= s.tolerance * ref || gnorm == 0.0) {
        out.converged = true;
        break;
      }
      bool found = false;
      for (int mode = 0; mode < 3 && !found; ++mode) {
        // mode 0: exact Hessian; 1: per-element PSD projection; 2: projection and a shift.
        if (mode <= 1) assemble(y, h, m_x, mode, false);
        if (mode == 2) {
          double dmax = 0.0;
          for (const int k : m_diag_slot) dmax = std::max(dmax, std::abs(m_H.valuePtr()[k]));
          for (const int k : m_diag_slot) m_H.valuePtr()[k] += 1e-3 * dmax;
        }
        if (!factorize_and_solve()) continue;
        found = m_g.dot(m_dir) < 0;
      }
      if (!found) m_dir = -m_g;
      const bool accepted = detail::armijo_search(
          s, m_g.dot(m_dir), gnorm, G,
          [&](double alpha) {
            apply(alpha);
            return objective(y, h, m_xn);
          },
          [&] { return gradient_norm(y, h, m_xn); });
      out.iterations = it + 1;
      if (!accepted) break;  // no progress possible in double precision
      m_x.swap(m_xn);
      assemble(y, h, m_x, -1, true);
    }
    out.gradient = m_g.norm();
    out.converged = out.converged || out.gradient <= s.tolerance * ref;
    out.objective = G;
    out.x = m_x;
    return out;
  }

 private:
  // Value slots of one block type: for element k, vertex pair (p, q) and entry (a, c) of the
  // reduced block, slots[((k·N + p)·N + q)·9 + 3a + c] is the index into m_H's values, or -1
  // (an upper-triangle entry, or a fixed direction).
  struct Slots {
    std::vector<int> slots;
  };
  using Blocks = typename Model<Real, Elements>::Blocks;
  static constexpr std::size_t NB = std::tuple_size_v<Blocks>;

  // f(block, its slots) for each element type of the model.
  template <typename F, std::size_t... I>
  void for_blocks(F&& f, std::index_sequence<I...>) {
    (f(std::get<I>(m_model.blocks()), m_slots[I]), ...);
  }
  template <typename F>
  void for_blocks(F&& f) {
    for_blocks(f, std::make_index_sequence<NB>{});
  }

  // Column-major index of entry (r, c), r >= c, in m_H; -1 when absent.
  int find_slot(int r, int c) const {
    const int* outer = m_H.outerIndexPtr();
    const int* inner = m_H.innerIndexPtr();
    const int* b = inner + outer[c];
    const int* e = inner + outer[c + 1];
    const int* it = std::lower_bound(b, e, r);
    return (it != e && *it == r) ? int(it - inner) : -1;
  }

  void build_pattern() {
    const Index n = m_model.num_vertices();
    const int nd = m_dofs.num_dofs;
    // Coupled vertex pairs: the vertex graph of the elements, plus each vertex with itself.
    std::vector<std::vector<Index>> adj(static_cast<std::size_t>(n));
    for (Index i = 0; i < n; ++i) adj[std::size_t(i)].push_back(i);
    std::apply(
        [&](const auto&... b) {
          (
              [&](const auto& blk) {
                using E = typename std::remove_cvref_t<decltype(blk)>::Type;
                for (const auto& e : blk.elements)
                  for (int p = 0; p < E::VERTICES; ++p)
                    for (int q = 0; q < E::VERTICES; ++q)
                      if (p != q) adj[std::size_t(e.v[p])].push_back(e.v[q]);
              }(b),
              ...);
        },
        m_model.blocks());
    std::vector<Eigen::Triplet<double>> trip;
    for (Index i = 0; i < n; ++i) {
      auto& a = adj[std::size_t(i)];
      std::sort(a.begin(), a.end());
      a.erase(std::unique(a.begin(), a.end()), a.end());
      const int ki = m_dofs.count[i];
      for (const Index j : a) {
        const int kj = m_dofs.count[j];
        for (int r = 0; r < ki; ++r)
          for (int c = 0; c < kj; ++c) {
            const int R = m_dofs.first[i] + r, C = m_dofs.first[j] + c;
            if (R >= C) trip.emplace_back(R, C, 0.0);
          }
      }
    }
    m_H.resize(nd, nd);
    m_H.setFromTriplets(trip.begin(), trip.end());
    m_H.makeCompressed();
    // Slots of the vertex blocks (inertia, planes) and of every element's blocks.
    m_vertex_slot.assign(std::size_t(n) * 9, -1);
    for (Index i = 0; i < n; ++i)
      for (int r = 0; r < m_dofs.count[i]; ++r)
        for (int c = 0; c <= r; ++c)
          m_vertex_slot[std::size_t(i) * 9 + 3 * r + c] =
              find_slot(m_dofs.first[i] + r, m_dofs.first[i] + c);
    m_diag_slot.clear();
    for (int d = 0; d < nd; ++d) m_diag_slot.push_back(find_slot(d, d));
    for_blocks([&](const auto& b, Slots& s) { fill_slots(b, s); });
    if (nd > 0) {  // nothing to order without a free direction
#if VBD_HAVE_CHOLMOD
      if (m_cholmod) {
        m_cholmod->analyzePattern(m_H);
        // A failed analysis (out of memory, too many entries for CHOLMOD's int interface)
        // leaves no factor: the first factorize would crash.
        if (m_cholmod->info() != Eigen::Success)
          throw InvalidInput("TunedNewton: CHOLMOD's symbolic analysis failed for a Hessian of " +
                             std::to_string(nd) + " rows and " + std::to_string(m_H.nonZeros()) +
                             " stored entries");
      } else
#endif
        m_ldlt.analyzePattern(m_H);
    }
    m_g.resize(nd);
  }

  template <typename B>
  void fill_slots(const B& blk, Slots& s) {
    using E = typename B::Type;
    constexpr int N = E::VERTICES;
    s.slots.assign(blk.elements.size() * N * N * 9, -1);
    for (std::size_t k = 0; k < blk.elements.size(); ++k) {
      const auto& e = blk.elements[k];
      for (int p = 0; p < N; ++p)
        for (int q = 0; q < N; ++q) {
          const Index i = e.v[p], j = e.v[q];
          for (int a = 0; a < m_dofs.count[i]; ++a)
            for (int c = 0; c < m_dofs.count[j]; ++c) {
              const int R = m_dofs.first[i] + a, C = m_dofs.first[j] + c;
              if (R >= C) s.slots[((k * N + p) * N + q) * 9 + 3 * a + c] = find_slot(R, C);
            }
        }
    }
  }

  // The reduced 3×3 block B_iᵀ M B_j of vertices i, j (the first count[i] × count[j] entries).
  Eigen::Matrix3d reduce(Index i, Index j, const Eigen::Matrix3d& M) const {
    if (m_dofs.count[i] == 3 && m_dofs.count[j] == 3) return M;  // basis = identity
    return m_dofs.basis[i].transpose() * M * m_dofs.basis[j];
  }

  // With `gradient`, the gradient (m_g, reduced); for mode 0 (exact) or 1 (projected), the
  // Hessian's values.
  void assemble(std::span<const Vec3> y, double h, std::span<const Vec3> x, int mode,
                bool gradient) {
    const Index n = m_model.num_vertices();
    const bool hessian = mode >= 0;
    if (gradient) m_gv.assign(std::size_t(n), Eigen::Vector3d::Zero());
    if (hessian) std::fill(m_H.valuePtr(), m_H.valuePtr() + m_H.nonZeros(), 0.0);
    const double inv_h2 = 1.0 / (h * h);
    double* val = m_H.valuePtr();
    for (Index i = 0; i < n; ++i) {
      const Eigen::Matrix3d Hi =
          detail::vertex_terms(m_model, y, inv_h2, x, i, gradient ? &m_gv[i] : nullptr);
      if (!hessian || m_dofs.count[i] == 0) continue;
      const Eigen::Matrix3d R = reduce(i, i, Hi);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c <= r; ++c) {
          const int k = m_vertex_slot[std::size_t(i) * 9 + 3 * r + c];
          if (k >= 0) val[k] += R(r, c);
        }
    }
    for_blocks([&](const auto& b, Slots& s) { add_block(b, s, x, mode, gradient); });
    if (!gradient) return;
    for (Index i = 0; i < n; ++i) {
      const int k = m_dofs.count[i];
      if (k == 0) continue;
      m_g.segment(m_dofs.first[i], k) = m_dofs.basis[i].leftCols(k).transpose() * m_gv[i];
    }
  }

  template <typename B>
  void add_block(const B& blk, const Slots& s, std::span<const Vec3> x, int mode,
                 bool gradient) {
    using E = typename B::Type;
    constexpr int N = E::VERTICES;
    Vec3 xs[N];
    Vec3 ge[N];
    double* val = m_H.valuePtr();
    Eigen::Matrix<double, 3 * N, 3 * N> He;
    for (std::size_t k = 0; k < blk.elements.size(); ++k) {
      const auto& e = blk.elements[k];
      for (int q = 0; q < N; ++q) xs[q] = x[e.v[q]];
      if (gradient) {
        E::gradient(e, xs, ge);
        for (int q = 0; q < N; ++q) m_gv[e.v[q]] += Eigen::Vector3d(ge[q][0], ge[q][1], ge[q][2]);
      }
      if (mode < 0) continue;
      detail::element_hessian<E>(e, xs, mode == 1, He);
      const int* sl = s.slots.data() + k * N * N * 9;
      for (int p = 0; p < N; ++p)
        for (int q = 0; q < N; ++q, sl += 9) {
          const Index i = e.v[p], j = e.v[q];
          if (m_dofs.count[i] == 0 || m_dofs.count[j] == 0) continue;
          const Eigen::Matrix3d R = reduce(i, j, He.template block<3, 3>(3 * p, 3 * q));
          for (int a = 0; a < 3; ++a)
            for (int c = 0; c < 3; ++c)
              if (sl[3 * a + c] >= 0) val[sl[3 * a + c]] += R(a, c);
        }
    }
  }

  // Numeric factorization of m_H and m_dir = −H⁻¹ m_g; false when either fails.
  bool factorize_and_solve() {
#if VBD_HAVE_CHOLMOD
    if (m_cholmod) {
      m_cholmod->factorize(m_H);
      if (m_cholmod->info() != Eigen::Success) return false;
      m_dir = m_cholmod->solve(-m_g);
      return m_cholmod->info() == Eigen::Success && m_dir.allFinite();
    }
#endif
    m_ldlt.factorize(m_H);
    if (m_ldlt.info() != Eigen::Success) return false;
    m_dir = m_ldlt.solve(-m_g);
    return m_ldlt.info() == Eigen::Success && m_dir.allFinite();
  }

  double gradient_norm(std::span<const Vec3> y, double h, std::span<const Vec3> x) {
    m_g_saved = m_g;  // no allocation after the first call
    assemble(y, h, x, -1, true);
    const double r = m_g.norm();
    m_g.swap(m_g_saved);
    return r;
  }

  void apply(double alpha) {
    for (Index i = 0; i < m_model.num_vertices(); ++i) {
      m_xn[i] = m_x[i];
      const int k = m_dofs.count[i];
      if (k == 0) continue;
      const Eigen::Vector3d d =
          alpha * (m_dofs.basis[i].leftCols(k) * m_dir.segment(m_dofs.first[i], k));
      for (int a = 0; a < 3; ++a) m_xn[i][a] += Real(d[a]);
    }
  }

  const Model<Real, Elements>& m_model;
  detail::DofMap<Real> m_dofs;
  Eigen::SparseMatrix<double> m_H;  // lower triangle of the reduced Hessian
  NewtonFactorization m_factorization;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> m_ldlt;
#if VBD_HAVE_CHOLMOD
  using Cholmod = Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower>;
  std::unique_ptr<Cholmod> m_cholmod;  // set for NewtonFactorization::cholmod_supernodal
#endif
  std::vector<int> m_vertex_slot, m_diag_slot;
  std::array<Slots, NB> m_slots;
  Eigen::VectorXd m_g, m_g_saved, m_dir;
  std::vector<Eigen::Vector3d> m_gv;
  std::vector<Vec3> m_x, m_xn;
};

}  // namespace vbd
