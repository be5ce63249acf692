/// \file
/// Reference solver for one implicit Euler step: Newton's method on G (docs/method.md §1, §11) with a
/// sparse direct solve (Eigen SimplicialLDLT) and a backtracking (Armijo) line search.
///
/// It gives x*, the exact minimizer of G for the step that a Solver has begun, so the VBD
/// iterate's error can be measured against it. Each iteration first tries the true Hessian
/// (quadratic convergence near x*); when that is not a descent direction it falls back to the
/// per-element PSD-projected Hessian, then to a shifted one.
///
/// Covers: every element type, inertia, fixed / line / plane vertices, plane contacts.
/// Not covered (rejected with InvalidInput): Rayleigh damping (a force with no potential) and
/// plane friction (its lagged form is a term of G, docs/method.md §5, but this reference does
/// not evaluate it); newton_minimize also refuses a solver whose planes were moved
/// (set_plane) or that has drag, since the reference reads the model's planes and the masses.
#pragma once

#include <algorithm>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "vbd/solver/solver.hpp"

namespace vbd {

/// Stopping rules of NewtonReference::solve and newton_minimize.
struct NewtonSettings {
  int max_iterations = 100;  ///< Newton iterations at most
  double tolerance = 1e-11;  ///< stop at ‖∇G‖ <= tolerance · ‖∇G(x_init)‖
  int max_line_search = 60;  ///< line-search trials per iteration: α = 1, 1/2, 1/4, ...
};

/// Result of NewtonReference::solve and newton_minimize. Gradient norms are over the free
/// directions of the vertices.
template <typename Real>
struct NewtonResult {
  std::vector<Vec3T<Real>> x;     ///< positions at the result (#V; fixed vertices as in x_init), m
  int iterations = 0;             ///< iterations run (one whose line search failed included)
  double initial_gradient = 0.0;  ///< ‖∇G(x_init)‖, N
  double gradient = 0.0;  ///< ‖∇G‖ at the result
  double objective = 0.0;  ///< G at the result (in double), J
  bool converged = false;  ///< ‖∇G‖ <= tolerance · max(‖∇G(x_init)‖, scale) reached
};

namespace detail {

/// Per vertex: the columns spanning its free directions (3, 2, 1 or 0 of them).
template <typename Real>
struct DofMap {
  std::vector<int> first;            ///< first dof of each vertex, -1 if fixed
  std::vector<int> count;            ///< 0..3
  std::vector<Eigen::Matrix3d> basis;  ///< first `count` columns used
  int num_dofs = 0;
  template <typename ModelT>
  explicit DofMap(const ModelT& m) {
    const Index n = m.num_vertices();
    first.assign(n, -1);
    count.assign(n, 0);
    basis.assign(n, Eigen::Matrix3d::Identity());
    for (Index i = 0; i < n; ++i) {
      const auto c = m.constraints()[i];
      const auto& a = m.constraint_axes()[i];
      const Eigen::Vector3d ax(a[0], a[1], a[2]);
      int k = 3;
      if (c == VertexConstraint::fixed) k = 0;
      else if (c == VertexConstraint::line) {
        k = 1;
        basis[i].col(0) = ax;
      } else if (c == VertexConstraint::plane) {
        k = 2;
        Eigen::Vector3d t1 = ax.unitOrthogonal();
        basis[i].col(0) = t1;
        basis[i].col(1) = ax.cross(t1);
      }
      count[i] = k;
      if (k > 0) {
        first[i] = num_dofs;
        num_dofs += k;
      }
    }
  }
};

/// Throws InvalidInput, naming `who`, for what the reference does not evaluate: an element
/// with Rayleigh damping (k_d ≠ 0: a force with no potential) or a plane with friction
/// (mu_c > 0: a term of G the reference leaves out).
template <typename ModelT>
void require_gradient_model(const ModelT& model, const char* who) {
  bool damped = false;
  std::apply(
      [&](const auto&... b) {
        auto any = [](const auto& blk) {
          for (const auto& e : blk.elements)
            if (e.k_d != 0) return true;
          return false;
        };
        ((damped = damped || any(b)), ...);
      },
      model.blocks());
  if (damped)
    throw InvalidInput(std::string(who) + ": Rayleigh damping has no potential; use k_d = 0");
  for (const auto& p : model.planes())
    if (p.mu_c > 0)
      throw InvalidInput(std::string(who) + ": plane friction is not in the reference's G; use mu_c = 0");
}

/// G(x) = Σ m_i/(2h²)‖x_i − y_i‖² over the free vertices + the half-space penalties + E(x),
/// in double.
template <typename ModelT, typename Vec3>
double step_objective(const ModelT& model, const DofMap<typename ModelT::Real>& dofs,
                      std::span<const Vec3> y, double h, std::span<const Vec3> x) {
  double g = 0.0;
  const double inv_h2 = 1.0 / (h * h);
  for (Index i = 0; i < model.num_vertices(); ++i) {
    if (dofs.count[i] > 0)
      g += 0.5 * inv_h2 * double(model.masses()[i]) * double(squared_norm(x[i] - y[i]));
    for (const auto& p : model.planes())
      g += plane_penalty(double(p.k_c), double(plane_depth(p, x[i])));
  }
  return g + double(model.elastic_energy(x));
}

/// Replaces the symmetric matrix A by its PSD projection: its eigenvalues clamped at 0.
template <int M>
void project_psd(Eigen::Matrix<double, M, M>& A) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, M, M>> es(A);
  auto w = es.eigenvalues();
  if (w.minCoeff() >= 0.0) return;
  for (int k = 0; k < M; ++k) w[k] = std::max(w[k], 0.0);
  A = es.eigenvectors() * w.asDiagonal() * es.eigenvectors().transpose();
}

/// The dense 3N×3N Hessian of element e at its vertices' positions xs (blocks (p, q) from
/// E::hessian_block), in double; `project`: its eigenvalues clamped at 0 (the per-element PSD
/// projection).
template <typename E>
void element_hessian(const typename E::Element& e, const Vec3T<typename E::Real>* xs,
                     bool project, Eigen::Matrix<double, 3 * E::VERTICES, 3 * E::VERTICES>& He) {
  constexpr int N = E::VERTICES;
  for (int p = 0; p < N; ++p)
    for (int q = 0; q < N; ++q) {
      Mat3T<typename E::Real> Hpq;
      E::hessian_block(e, xs, p, q, Hpq);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) He(3 * p + r, 3 * q + c) = double(Hpq(r, c));
    }
  if (project) project_psd(He);
}

/// Inertia and half-space terms of G at vertex i (x_i, its target y_i, inv_h2 = 1/h²): adds
/// their gradient m_i/h² (x_i − y_i) − Σ k_c depth n to g (when given) and returns their
/// Hessian m_i/h² I + Σ k_c n nᵀ over the planes x_i is below.
template <typename ModelT, typename Vec3>
Eigen::Matrix3d vertex_terms(const ModelT& model, std::span<const Vec3> y, double inv_h2,
                             std::span<const Vec3> x, Index i, Eigen::Vector3d* g) {
  const double m = double(model.masses()[i]);
  const Vec3 d = x[i] - y[i];
  if (g) *g += inv_h2 * m * Eigen::Vector3d(d[0], d[1], d[2]);
  Eigen::Matrix3d Hi = inv_h2 * m * Eigen::Matrix3d::Identity();
  for (const auto& p : model.planes()) {
    const double pen = double(dot(p.point - x[i], p.normal));
    if (pen <= 0) continue;
    const Eigen::Vector3d nn(p.normal[0], p.normal[1], p.normal[2]);
    if (g) *g -= double(p.k_c) * pen * nn;
    Hi += double(p.k_c) * nn * nn.transpose();
  }
  return Hi;
}

/// The Newton iteration's backtracking (Armijo) line search on G: α = 1, 1/2, ... at most
/// s.max_line_search times. trial(α) returns G at x + α d (the caller keeps that point);
/// slope = ∇G·d. Once the predicted decrease is below what G resolves in double, the gradient
/// norm is the merit function instead: trial_gradient_norm() at the kept point against
/// gnorm. True, with G updated, when a point was accepted.
template <typename Trial, typename TrialGradientNorm>
bool armijo_search(const NewtonSettings& s, double slope, double gnorm, double& G, Trial&& trial,
                   TrialGradientNorm&& trial_gradient_norm) {
  double alpha = 1.0;
  for (int ls = 0; ls < s.max_line_search; ++ls, alpha *= 0.5) {
    const double Gn = trial(alpha);
    const double predicted = alpha * slope;
    const bool accept = std::abs(predicted) > 1e-10 * std::max(1.0, std::abs(G))
                            ? Gn <= G + 1e-4 * predicted
                            : trial_gradient_norm() < gnorm;
    if (accept) {
      G = Gn;
      return true;
    }
  }
  return false;
}

}  // namespace detail

/// Newton's method on the G of one implicit Euler step, given the model, the inertial target y
/// and the step size h: the reference minimizer x* (see the top of this file).
template <typename Real, typename Elements = ElementTypes<Real>>
class NewtonReference {
 public:
  using Vec3 = Vec3T<Real>;  ///< position vector of the model's scalar type
  /// G for `model` (kept by reference: it must outlive this object), the inertial target y
  /// (#V, copied; m) and the step size h > 0 (s). Throws InvalidInput for an element with
  /// Rayleigh damping (k_d ≠ 0) or a plane with friction (mu_c > 0).
  NewtonReference(const Model<Real, Elements>& model, std::span<const Vec3> y, double h)
      : m_model(model), m_y(y.begin(), y.end()), m_h(h), m_dofs(model) {
    detail::require_gradient_model(model, "NewtonReference");
  }

  /// G(x) in double.
  double objective(std::span<const Vec3> x) const {
    return detail::step_objective(m_model, m_dofs, std::span<const Vec3>(m_y), m_h, x);
  }

  /// Reduced gradient (over the free dofs) and, when H is given, the reduced Hessian.
  /// mode: 0 exact, 1 per-element PSD projection.
  Eigen::VectorXd gradient(std::span<const Vec3> x, Eigen::SparseMatrix<double>* H = nullptr,
                           int mode = 0) const {
    const int nd = m_dofs.num_dofs;
    std::vector<Eigen::Vector3d> g(m_model.num_vertices(), Eigen::Vector3d::Zero());
    std::vector<Eigen::Triplet<double>> trip;
    std::vector<std::pair<std::pair<Index, Index>, Eigen::Matrix3d>> blocks;
    const double inv_h2 = 1.0 / (m_h * m_h);
    for (Index i = 0; i < m_model.num_vertices(); ++i) {
      const double m = double(m_model.masses()[i]);
      const Vec3 d = x[i] - m_y[i];
      g[i] += inv_h2 * m * Eigen::Vector3d(d[0], d[1], d[2]);
      Eigen::Matrix3d Hi = inv_h2 * m * Eigen::Matrix3d::Identity();
      for (const auto& p : m_model.planes()) {
        Vec3d fp = Vec3d::zero();
        Mat3d Hp = Mat3d::zero();
        if (!plane_penalty_force(double(p.k_c), double(plane_depth(p, x[i])), cast<double>(p.normal),
                                 fp, Hp))
          continue;
        g[i] -= Eigen::Vector3d(fp[0], fp[1], fp[2]);
        for (int r = 0; r < 3; ++r)
          for (int q = 0; q < 3; ++q) Hi(r, q) += Hp(r, q);
      }
      if (H) blocks.push_back({{i, i}, Hi});
    }
    std::apply([&](const auto&... b) { (add_block(b, x, g, H ? &blocks : nullptr, mode), ...); },
               m_model.blocks());
    Eigen::VectorXd r(nd);
    for (Index i = 0; i < m_model.num_vertices(); ++i) {
      const int k = m_dofs.count[i];
      if (k == 0) continue;
      r.segment(m_dofs.first[i], k) = m_dofs.basis[i].leftCols(k).transpose() * g[i];
    }
    if (H) {
      for (const auto& [ij, B] : blocks) {
        const auto [i, j] = ij;
        const int ki = m_dofs.count[i], kj = m_dofs.count[j];
        if (ki == 0 || kj == 0) continue;
        const Eigen::MatrixXd R =
            m_dofs.basis[i].leftCols(ki).transpose() * B * m_dofs.basis[j].leftCols(kj);
        for (int a = 0; a < ki; ++a)
          for (int c = 0; c < kj; ++c)
            trip.emplace_back(m_dofs.first[i] + a, m_dofs.first[j] + c, R(a, c));
      }
      H->resize(nd, nd);
      H->setFromTriplets(trip.begin(), trip.end());
    }
    return r;
  }

  /// Minimizes G from x_init.
  /// The tolerance is relative to max(‖∇G(x_init)‖, scale): a start that is already close
  /// (a solver's corrected initial guess) does not make it unreachable in double.
  NewtonResult<Real> solve(std::span<const Vec3> x_init, const NewtonSettings& s = {},
                           double scale = 0.0) const {
    NewtonResult<Real> out;
    std::vector<Vec3> x(x_init.begin(), x_init.end());
    Eigen::VectorXd g = gradient(x);
    out.initial_gradient = g.norm();
    const double ref = std::max(out.initial_gradient, scale);
    double G = objective(x);
    for (int it = 0; it < s.max_iterations; ++it) {
      if (g.norm() <= s.tolerance * ref || g.norm() == 0.0) {
        out.converged = true;
        break;
      }
      Eigen::VectorXd dir;
      bool found = false;
      for (int mode = 0; mode < 3 && !found; ++mode) {
        Eigen::SparseMatrix<double> H;
        gradient(x, &H, mode == 0 ? 0 : 1);
        if (mode == 2) {
          const double shift = 1e-3 * H.diagonal().cwiseAbs().maxCoeff();
          for (int k = 0; k < H.rows(); ++k) H.coeffRef(k, k) += shift;
        }
        Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
        if (ldlt.info() != Eigen::Success) continue;
        dir = ldlt.solve(-g);
        if (ldlt.info() != Eigen::Success || !dir.allFinite()) continue;
        found = g.dot(dir) < 0;
      }
      if (!found) dir = -g;
      std::vector<Vec3> xn(x.size());
      const bool accepted = detail::armijo_search(
          s, g.dot(dir), g.norm(), G,
          [&](double alpha) {
            apply(x, dir, alpha, xn);
            return objective(xn);
          },
          [&] { return gradient(xn).norm(); });
      out.iterations = it + 1;
      if (!accepted) break;  // no progress possible in double precision
      x.swap(xn);
      g = gradient(x);
    }
    out.gradient = g.norm();
    out.converged = out.converged || out.gradient <= s.tolerance * ref;
    out.objective = G;
    out.x = std::move(x);
    return out;
  }

 private:
  void apply(const std::vector<Vec3>& x, const Eigen::VectorXd& dir, double alpha,
             std::vector<Vec3>& xn) const {
    for (Index i = 0; i < m_model.num_vertices(); ++i) {
      xn[i] = x[i];
      const int k = m_dofs.count[i];
      if (k == 0) continue;
      const Eigen::Vector3d d = alpha * (m_dofs.basis[i].leftCols(k) * dir.segment(m_dofs.first[i], k));
      for (int a = 0; a < 3; ++a) xn[i][a] += Real(d[a]);
    }
  }

  template <typename B>
  void add_block(const B& b, std::span<const Vec3> x, std::vector<Eigen::Vector3d>& g,
                 std::vector<std::pair<std::pair<Index, Index>, Eigen::Matrix3d>>* blocks,
                 int mode) const {
    using E = typename B::Type;
    constexpr int N = E::VERTICES;
    Vec3 xs[N];
    Vec3 ge[N];
    for (const auto& e : b.elements) {
      for (int q = 0; q < N; ++q) xs[q] = x[e.v[q]];
      E::gradient(e, xs, ge);
      for (int q = 0; q < N; ++q) g[e.v[q]] += Eigen::Vector3d(ge[q][0], ge[q][1], ge[q][2]);
      if (!blocks) continue;
      Eigen::Matrix<double, 3 * N, 3 * N> He;
      detail::element_hessian<E>(e, xs, mode == 1, He);
      for (int p = 0; p < N; ++p)
        for (int q = 0; q < N; ++q)
          blocks->push_back({{e.v[p], e.v[q]}, He.template block<3, 3>(3 * p, 3 * q)});
    }
  }

  const Model<Real, Elements>& m_model;
  std::vector<Vec3> m_y;
  double m_h;
  detail::DofMap<Real> m_dofs;
};

/// The minimizer of G for the step `solver` has begun (after begin_step), from its iterate
/// (the initial guess and its corrections), converged relative to ‖∇G‖ at the larger of the
/// iterate's and the inertial target y's.
template <typename Real, typename Elements>
NewtonResult<Real> newton_minimize(const Solver<Real, Elements>& solver,
                                   const NewtonSettings& s = {}) {
  const auto rc = solver.constraints();
  const auto& mc = solver.model().constraints();
  const auto ra = solver.constraint_axes();
  const auto& ma = solver.model().constraint_axes();
  bool same = std::equal(rc.begin(), rc.end(), mc.begin(), mc.end()) && ra.size() == ma.size();
  for (std::size_t i = 0; same && i < ra.size(); ++i)
    for (int c = 0; c < 3; ++c) same = same && ra[i][c] == ma[i][c];
  if (!same)
    throw InvalidInput(
        "newton_minimize: the solver's run-time constraints differ from the model's; the "
        "reference solves with the model's constraints only");
  const auto sp = solver.planes();
  const auto& mp = solver.model().planes();
  for (std::size_t k = 0; k < sp.size() && k < mp.size(); ++k)
    for (int c = 0; c < 3; ++c)
      if (sp[k].point[c] != mp[k].point[c] || sp[k].normal[c] != mp[k].normal[c])
        throw InvalidInput("newton_minimize: plane " + std::to_string(k) +
                           " was moved (set_plane); the reference solves with the model's planes");
  bool drag = solver.settings().drag != 0.0;
  for (Index b = 0; b < solver.model().num_bodies() && !drag; ++b) {
    const BodyDrag d = solver.body_drag(b);
    drag = d.rate != 0.0 || d.area != 0.0;
  }
  if (drag)
    throw InvalidInput("newton_minimize: the solver has drag (SolverSettings::drag or "
                       "set_body_drag); the reference's inertia term uses the masses only");
  NewtonReference<Real, Elements> ref(solver.model(), solver.inertial_target(), solver.step_size());
  return ref.solve(solver.positions(), s, ref.gradient(solver.inertial_target()).norm());
}

/// Compiled once in the vbd::reference library (src/reference.cpp) for the default element
/// lists; other lists are instantiated where they are used.
extern template class NewtonReference<float>;
extern template class NewtonReference<double>;
/// newton_minimize for the default element lists, compiled into the vbd::reference library.
///@{
extern template NewtonResult<float> newton_minimize(const Solver<float>&, const NewtonSettings&);
extern template NewtonResult<double> newton_minimize(const Solver<double>&,
                                                      const NewtonSettings&);
///@}

}  // namespace vbd
