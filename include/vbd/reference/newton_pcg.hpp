/// \file
/// Inexact Newton with a matrix-free Hessian (Newton–PCG) for the G of one implicit Euler step
/// (docs/method.md §1, §11): a second kind of opponent for the run-time-against-error
/// benchmark, besides the factorizing TunedNewton (newton_tuned.hpp).
///
/// Each Newton iteration:
///   - computes the per-element Hessians, each projected to PSD (eigenvalues clamped at 0;
///     an element whose Hessian a pivoted LDLᵀ already finds semidefinite is kept as it is,
///     skipping the eigensolver), and the per-vertex inertia and half-space blocks; they are
///     stored element by element and never assembled into a sparse matrix;
///   - solves H d = −∇G by preconditioned conjugate gradients, H applied element by element,
///     to ‖H d + ∇G‖ <= η ‖∇G‖ with η from Eisenstat–Walker (choice 2) or fixed;
///   - takes NewtonReference's Armijo line search on the same G (detail::armijo_search).
/// The vertex constraints (fixed / line / plane) enter as the projection onto each vertex's
/// free directions, so CG runs on the reduced system, in 3-vectors.
///
/// Preconditioners (PcgPreconditioner): block Jacobi (the inverse of each vertex's reduced
/// 3×3 diagonal block) and VBD: one symmetric block Gauss–Seidel sweep over the model's vertex
/// coloring (the VBD solver's), the colors forward then backward, each vertex solving its 3×3
/// diagonal block against the current values of its neighbours, i.e. (D + L) D⁻¹ (D + Lᵀ) with
/// the vertices ordered by color. Symmetric and positive definite, so CG's theory holds.
///
/// Covers and refuses what TunedNewton does (no Rayleigh damping, no plane friction); the
/// model's constraints are used.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <span>
#include <tuple>
#include <utility>
#include <vector>

#include "vbd/reference/newton.hpp"

namespace vbd {

/// Preconditioner of NewtonPcg's conjugate gradients.
enum class PcgPreconditioner {
  block_jacobi,  ///< inverse of each vertex's 3×3 diagonal block
  vbd,           ///< one colored symmetric block Gauss–Seidel sweep (forward, then backward)
};

/// Settings of NewtonPcg's inner solve.
struct NewtonPcgSettings {
  PcgPreconditioner preconditioner = PcgPreconditioner::vbd;  ///< CG's preconditioner
  /// η from Eisenstat–Walker's choice 2 (η_k = γ (‖∇G_k‖/‖∇G_{k−1}‖)², safeguarded, at most
  /// `forcing`, which is also η_0); false: η = `forcing` every iteration.
  bool eisenstat_walker = true;
  double forcing = 0.1;   ///< fixed η, or Eisenstat–Walker's η_0 and upper bound
  double gamma = 0.9;     ///< Eisenstat–Walker's γ
  double min_forcing = 1e-10;  ///< η never below this (nor below what the outer tolerance needs)
  int max_cg = 2000;      ///< CG iterations per Newton iteration at most
};

/// NewtonResult with the inner solver's work.
template <typename Real>
struct NewtonPcgResult : NewtonResult<Real> {
  int cg_iterations = 0;  ///< CG iterations over all Newton iterations
};

/// Newton–PCG on G (see the top of this file). Build it once for a model and call solve()
/// for each step.
template <typename Real, typename Elements = ElementTypes<Real>>
class NewtonPcg {
 public:
  using Vec3 = Vec3T<Real>;  ///< position vector of the model's scalar type

  /// For `model` (kept by reference: it must outlive this object; finalized, so that it has
  /// its coloring). Throws InvalidInput for an element with Rayleigh damping (k_d ≠ 0) or a
  /// plane with friction (mu_c > 0), as NewtonReference does.
  explicit NewtonPcg(const Model<Real, Elements>& model, const NewtonPcgSettings& settings = {})
      : m_model(model), m_dofs(model), m_set(settings) {
    if (!model.finalized())
      throw InvalidInput("NewtonPcg: finalize the model first (the preconditioner reads its "
                         "incidence and coloring)");
    detail::require_gradient_model(model, "NewtonPcg");
    const Index n = model.num_vertices();
    m_P.resize(std::size_t(n));
    for (Index i = 0; i < n; ++i) {
      const int k = m_dofs.count[i];
      const auto B = m_dofs.basis[i].leftCols(k);
      m_P[i] = k == 3 ? Eigen::Matrix3d::Identity() : Eigen::Matrix3d(B * B.transpose());
    }
    for_blocks([&](const auto& b, auto& H) { H.resize(b.elements.size()); });
    m_D.resize(std::size_t(n));
    m_Dinv.resize(std::size_t(n));
    m_Hv.resize(std::size_t(n));
  }

  /// The inner solve's settings (may be changed between solves).
  NewtonPcgSettings& settings() { return m_set; }
  /// Number of free directions.
  int num_dofs() const { return m_dofs.num_dofs; }

  /// G(x) for the inertial target y and step size h, in double.
  double objective(std::span<const Vec3> y, double h, std::span<const Vec3> x) const {
    return detail::step_objective(m_model, m_dofs, y, h, x);
  }

  /// Minimizes G for the inertial target y (#V, m) and step size h > 0 (s) from x_init (#V),
  /// with NewtonReference::solve's stopping rules: ‖∇G‖ <= tolerance · max(‖∇G(x_init)‖,
  /// scale).
  NewtonPcgResult<Real> solve(std::span<const Vec3> y, double h, std::span<const Vec3> x_init,
                              const NewtonSettings& s = {}, double scale = 0.0) {
    NewtonPcgResult<Real> out;
    const std::size_t n = std::size_t(m_model.num_vertices());
    m_x.assign(x_init.begin(), x_init.end());
    m_xn.resize(n);
    gradient(y, h, m_x, m_g);
    out.initial_gradient = m_g.norm();
    const double ref = std::max(out.initial_gradient, scale);
    double G = objective(y, h, m_x);
    double eta = m_set.forcing, gprev = 0.0;
    for (int it = 0; it < s.max_iterations; ++it) {
      const double gnorm = m_g.norm();
      if (gnorm <= s.tolerance * ref || gnorm == 0.0) {
        out.converged = true;
        break;
      }
      if (m_set.eisenstat_walker && it > 0) {
        const double r = gnorm / gprev;
        const double safeguard = m_set.gamma * eta * eta;
        eta = m_set.gamma * r * r;
        if (safeguard > 0.1) eta = std::max(eta, safeguard);
        eta = std::min(eta, m_set.forcing);
      }
      eta = std::max({eta, m_set.min_forcing, 0.5 * s.tolerance * ref / gnorm});
      hessian(y, h, m_x);
      out.cg_iterations += pcg(eta);
      double slope = m_g.dot(m_dir);
      if (!(slope < 0) || !m_dir.allFinite()) {  // not expected: H is positive definite
        m_dir = -m_g;
        slope = -gnorm * gnorm;
      }
      const bool accepted = detail::armijo_search(
          s, slope, gnorm, G,
          [&](double alpha) {
            for (std::size_t i = 0; i < n; ++i)
              for (int a = 0; a < 3; ++a) m_xn[i][a] = m_x[i][a] + Real(alpha * m_dir[3 * i + a]);
            return objective(y, h, m_xn);
          },
          [&] {
            gradient(y, h, m_xn, m_g_trial);
            return m_g_trial.norm();
          });
      out.iterations = it + 1;
      if (!accepted) break;  // no progress possible in double precision
      gprev = gnorm;
      m_x.swap(m_xn);
      gradient(y, h, m_x, m_g);
    }
    out.gradient = m_g.norm();
    out.converged = out.converged || out.gradient <= s.tolerance * ref;
    out.objective = G;
    out.x = m_x;
    return out;
  }

 private:
  using Blocks = typename Model<Real, Elements>::Blocks;
  static constexpr std::size_t NB = std::tuple_size_v<Blocks>;
  template <typename B>
  using HessiansOf = std::vector<Eigen::Matrix<double, 3 * B::Type::VERTICES, 3 * B::Type::VERTICES>>;
  template <typename>
  struct StoreOf;
  template <typename... B>
  struct StoreOf<std::tuple<B...>> {
    using type = std::tuple<HessiansOf<B>...>;
  };
  using Store = typename StoreOf<Blocks>::type;  // per block type, its elements' Hessians

  template <typename F, std::size_t... I>
  void for_blocks(F&& f, std::index_sequence<I...>) {
    (f(std::get<I>(m_model.blocks()), std::get<I>(m_He)), ...);
  }
  template <typename F>
  void for_blocks(F&& f) {
    for_blocks(f, std::make_index_sequence<NB>{});
  }

  // The projected gradient (3 per vertex, 0 along fixed directions).
  void gradient(std::span<const Vec3> y, double h, std::span<const Vec3> x, Eigen::VectorXd& g) {
    const Index n = m_model.num_vertices();
    m_gv.assign(std::size_t(n), Eigen::Vector3d::Zero());
    const double inv_h2 = 1.0 / (h * h);
    for (Index i = 0; i < n; ++i) detail::vertex_terms(m_model, y, inv_h2, x, i, &m_gv[i]);
    for_blocks([&](const auto& blk, auto&) {
      using E = typename std::remove_cvref_t<decltype(blk)>::Type;
      constexpr int N = E::VERTICES;
      Vec3 xs[N], ge[N];
      for (const auto& e : blk.elements) {
        for (int q = 0; q < N; ++q) xs[q] = x[e.v[q]];
        E::gradient(e, xs, ge);
        for (int q = 0; q < N; ++q) m_gv[e.v[q]] += Eigen::Vector3d(ge[q][0], ge[q][1], ge[q][2]);
      }
    });
    g.resize(3 * n);
    for (Index i = 0; i < n; ++i) g.template segment<3>(3 * i) = m_P[i] * m_gv[i];
  }

  // The stored Hessians at x: per element (PSD-projected), per vertex (inertia, planes), the
  // diagonal blocks and their reduced inverses.
  void hessian(std::span<const Vec3> y, double h, std::span<const Vec3> x) {
    const Index n = m_model.num_vertices();
    const double inv_h2 = 1.0 / (h * h);
    for (Index i = 0; i < n; ++i) {
      m_Hv[i] = detail::vertex_terms(m_model, y, inv_h2, x, i, nullptr);
      m_D[i] = m_Hv[i];
    }
    for_blocks([&](const auto& blk, auto& store) {
      using E = typename std::remove_cvref_t<decltype(blk)>::Type;
      constexpr int N = E::VERTICES;
      Vec3 xs[N];
      for (std::size_t k = 0; k < blk.elements.size(); ++k) {
        const auto& e = blk.elements[k];
        for (int q = 0; q < N; ++q) xs[q] = x[e.v[q]];
        auto& He = store[k];
        detail::element_hessian<E>(e, xs, false, He);
        if (!semidefinite(He)) detail::project_psd(He);
        for (int p = 0; p < N; ++p) m_D[e.v[p]] += He.template block<3, 3>(3 * p, 3 * p);
      }
    });
    for (Index i = 0; i < n; ++i) {
      const int k = m_dofs.count[i];
      if (k == 0) {
        m_Dinv[i].setZero();
        continue;
      }
      // At most 3 × 3: fixed-size storage, nothing on the heap per vertex and iteration.
      using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>;
      const Small B = m_dofs.basis[i].leftCols(k);
      const Small R = B.transpose() * m_D[i] * B;
      const Small Rinv = R.inverse();
      m_Dinv[i] = B * Rinv * B.transpose();
    }
  }

  // A pivoted LDLᵀ finds no pivot below −1e-10 of the largest: the matrix is PSD up to
  // rounding, and the projection would change nothing that matters.
  template <int M>
  static bool semidefinite(const Eigen::Matrix<double, M, M>& A) {
    const Eigen::LDLT<Eigen::Matrix<double, M, M>> ldlt(A);
    const auto d = ldlt.vectorD();
    const double big = d.cwiseAbs().maxCoeff();
    return ldlt.info() == Eigen::Success && d.minCoeff() >= -1e-10 * big;
  }

  // out = P H v (v in the free directions).
  void apply_hessian(const Eigen::VectorXd& v, Eigen::VectorXd& out) {
    const Index n = m_model.num_vertices();
    out.resize(3 * n);
    for (Index i = 0; i < n; ++i) out.template segment<3>(3 * i) = m_Hv[i] * v.template segment<3>(3 * i);
    for_blocks([&](const auto& blk, const auto& store) {
      using E = typename std::remove_cvref_t<decltype(blk)>::Type;
      constexpr int N = E::VERTICES;
      Eigen::Matrix<double, 3 * N, 1> ve;
      for (std::size_t k = 0; k < blk.elements.size(); ++k) {
        const auto& e = blk.elements[k];
        for (int q = 0; q < N; ++q) ve.template segment<3>(3 * q) = v.template segment<3>(3 * e.v[q]);
        const Eigen::Matrix<double, 3 * N, 1> he = store[k] * ve;
        for (int q = 0; q < N; ++q) out.template segment<3>(3 * e.v[q]) += he.template segment<3>(3 * q);
      }
    });
    for (Index i = 0; i < n; ++i)
      if (m_dofs.count[i] < 3) out.template segment<3>(3 * i) = m_P[i] * out.template segment<3>(3 * i);
  }

  // Vertex i of the Gauss–Seidel sweep: z_i = D_i⁻¹ (r_i − Σ_j H_ij z_j), j over its
  // neighbours (through its elements).
  void relax(Index i, const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    Eigen::Vector3d acc = r.template segment<3>(3 * i);
    for_blocks([&](const auto& blk, const auto& store) {
      using E = typename std::remove_cvref_t<decltype(blk)>::Type;
      constexpr int N = E::VERTICES;
      for (const Incidence inc : blk.incident(i)) {
        const auto& e = blk.elements[inc.element];
        const auto& He = store[inc.element];
        const int p = int(inc.local);
        for (int q = 0; q < N; ++q)
          if (q != p)
            acc -= He.template block<3, 3>(3 * p, 3 * q) * z.template segment<3>(3 * e.v[q]);
      }
    });
    z.template segment<3>(3 * i) = m_Dinv[i] * acc;
  }

  // z = M⁻¹ r.
  void precondition(const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    const Index n = m_model.num_vertices();
    z.resize(3 * n);
    if (m_set.preconditioner == PcgPreconditioner::block_jacobi) {
      for (Index i = 0; i < n; ++i) z.template segment<3>(3 * i) = m_Dinv[i] * r.template segment<3>(3 * i);
      return;
    }
    // Forward over the colors from z = 0, then backward; the last color's backward update
    // would repeat its forward one (its neighbours have not changed since), so it is skipped.
    z.setZero();
    const Coloring& col = m_model.coloring();
    const int C = col.num_colors();
    for (int c = 0; c < C; ++c)
      for (const Index i : col.group(c)) relax(i, r, z);
    for (int c = C - 2; c >= 0; --c)
      for (const Index i : col.group(c)) relax(i, r, z);
  }

  // m_dir ≈ −H⁻¹ g to ‖H d + g‖ <= eta ‖g‖; returns the CG iterations.
  int pcg(double eta) {
    const Index n = m_model.num_vertices();
    m_dir.setZero(3 * n);
    m_r = -m_g;
    const double target = eta * m_r.norm();
    precondition(m_r, m_z);
    m_p = m_z;
    double rz = m_r.dot(m_z);
    int j = 0;
    while (j < m_set.max_cg && m_r.norm() > target) {
      apply_hessian(m_p, m_q);
      const double pq = m_p.dot(m_q);
      if (!(pq > 0)) break;  // not expected: H is positive definite on the free directions
      const double alpha = rz / pq;
      m_dir += alpha * m_p;
      m_r -= alpha * m_q;
      ++j;
      if (m_r.norm() <= target) break;
      precondition(m_r, m_z);
      const double rz_new = m_r.dot(m_z);
      m_p = m_z + (rz_new / rz) * m_p;
      rz = rz_new;
    }
    return j;
  }

  const Model<Real, Elements>& m_model;
  detail::DofMap<Real> m_dofs;
  NewtonPcgSettings m_set;
  std::vector<Eigen::Matrix3d> m_P;     // projection onto each vertex's free directions
  std::vector<Eigen::Matrix3d> m_Hv;    // inertia + planes, per vertex
  std::vector<Eigen::Matrix3d> m_D;     // diagonal blocks of H
  std::vector<Eigen::Matrix3d> m_Dinv;  // B (Bᵀ D B)⁻¹ Bᵀ
  Store m_He;
  Eigen::VectorXd m_g, m_g_trial, m_dir, m_r, m_z, m_p, m_q;
  std::vector<Eigen::Vector3d> m_gv;
  std::vector<Vec3> m_x, m_xn;
};

}  // namespace vbd
