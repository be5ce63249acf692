/// \file
/// Ablations of VBD for one implicit Euler step: Jacobi VBD (every vertex block at once, no
/// coloring) and plain gradient descent on G. Both iterate on a Solver that has begun a step
/// (begin_step), so they minimize exactly the same G as its colored Gauss–Seidel sweeps and
/// the Newton reference (newton.hpp), and their iterates can be measured with error.hpp.
///
/// API
///   JacobiVbd<Real> j(JacobiSettings{omega});  j.iterate(solver)   one Jacobi iteration
///   GradientDescent<Real> gd(GradientDescentSettings{});  gd.iterate(solver)   one GD step
///   run_jacobi_vbd(solver, n, settings), run_gradient_descent(solver, n, settings)
/// Typical loop:  solver.begin_step(h); for (...) j.iterate(solver); solver.end_step();
///
/// Jacobi VBD. From the same iterate x, every free vertex's block step of docs/method.md §2,
///   Δx_i = H_i⁻¹ f_i      (restricted to the vertex's line / plane as in the solver),
/// then all together x ← x + ω Δx. Near x* this is damped block Jacobi on ∇²G = A with D its
/// 3×3 diagonal blocks, which converges iff ω λ_max(D⁻¹A) < 2. λ_max(D⁻¹A) <= 2 when A is block
/// diagonally dominant (inertia-dominated steps), so ω = 1 is then at the edge and fails as soon
/// as the coupling wins (stiff meshes); the default ω = 2/3 (the classic damped-Jacobi value)
/// allows λ_max up to 3. It is the ablation of the coloring: with the colors, each
/// vertex sees its neighbours' new positions (Gauss–Seidel) and needs no relaxation. Vertices
/// with a numerically singular H_i are skipped, as in the solver. The forces include damping,
/// friction and contacts exactly as in a sweep (Solver::vertex_system).
///
/// Gradient descent. d = −∇G(x) over the free directions, and a backtracking (Armijo) line
/// search: the first α = α₀/2^k (k <= max_halvings) with G(x + α d) <= G(x) − c α ‖d‖²,
/// where α₀ is `growth` times the last accepted α (the first call of a step: h²/m_min, the
/// exact step for the lightest vertex's inertia term). Each trial costs one evaluation of G.
/// G must be the potential of the forces it evaluates: Rayleigh damping (no potential) and
/// plane friction (a term of G, docs/method.md §5, that this G leaves out) are rejected with
/// InvalidInput.
///
/// Both are deterministic for any thread count: per-vertex work is independent and every
/// reduction runs serially in vertex order. They allocate only on the first call (workspace).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "vbd/core/parallel.hpp"
#include "vbd/solver/solver.hpp"

namespace vbd {

/// Settings of JacobiVbd.
struct JacobiSettings {
  double omega = 2.0 / 3.0;  ///< relaxation factor, in (0, 1]: x ← x + ω Δx
};

/// Settings of GradientDescent's line search (see the top of this file).
struct GradientDescentSettings {
  double armijo = 1e-4;   ///< sufficient-decrease constant c
  int max_halvings = 60;  ///< backtracking steps per iteration before giving up
  double growth = 2.0;    ///< α₀ of the next iteration = growth × the α just accepted
};

namespace detail {

/// Δx = H⁻¹ f restricted to the vertex's free directions: the solver's own rule
/// (kernel::solve_vertex); false for a fixed vertex or a numerically singular block.
template <typename Real>
bool solve_restricted_block(VertexConstraint c, const Vec3T<Real>& a, const Mat3T<Real>& H,
                            const Vec3T<Real>& f, Real eps, Vec3T<Real>& dx) {
  if (c == VertexConstraint::fixed) return false;
  return kernel::solve_vertex(c, a, H, f, eps, dx);
}

/// d restricted to the free directions of a vertex.
template <typename Real>
Vec3T<Real> project_free(VertexConstraint c, const Vec3T<Real>& a, const Vec3T<Real>& d) {
  return kernel::project_to_subspace(c, a, d);
}

}  // namespace detail

/// Jacobi VBD (see the top of this file): every free vertex's block step from the same iterate,
/// applied together with relaxation ω. Keeps a workspace and counters, no reference to a solver.
template <typename Real>
class JacobiVbd {
 public:
  /// Vector and 3×3 matrix of the solver's scalar type.
  ///@{
  using Vec3 = Vec3T<Real>;
  using Mat3 = Mat3T<Real>;
  ///@}

  /// Throws InvalidInput unless omega ∈ (0, 1].
  explicit JacobiVbd(const JacobiSettings& settings = {}) : m_settings(settings) {
    if (!(settings.omega > 0.0 && settings.omega <= 1.0))
      throw InvalidInput("JacobiSettings: omega = " + std::to_string(settings.omega) +
                         ", expected a value in (0, 1]");
  }

  /// One Jacobi iteration on the step `solver` has begun. Returns false, leaving the iterate
  /// unchanged, when some Δx_i is non-finite (non_finite_vertex() then names the first).
  bool iterate(Solver<Real>& solver);

  const JacobiSettings& settings() const { return m_settings; }  ///< as constructed
  int iterations() const { return m_iterations; }      ///< successful calls so far
  long long skipped() const { return m_skipped; }      ///< vertex updates skipped (singular H_i)
  Index non_finite_vertex() const { return m_bad; }    ///< -1 when none

 private:
  JacobiSettings m_settings;
  std::vector<Vec3> m_x;
  std::vector<unsigned char> m_flag;  ///< 0 moved/fixed, 1 skipped, 2 non-finite
  int m_iterations = 0;
  long long m_skipped = 0;
  Index m_bad = -1;
};

/// Gradient descent on G with a backtracking line search (see the top of this file). Keeps the
/// step length between calls of one step, a workspace and counters.
template <typename Real>
class GradientDescent {
 public:
  /// Vector and 3×3 matrix of the solver's scalar type.
  ///@{
  using Vec3 = Vec3T<Real>;
  using Mat3 = Mat3T<Real>;
  ///@}

  /// Throws InvalidInput unless armijo ∈ (0, 1), max_halvings >= 0 and growth is finite and
  /// >= 1.
  explicit GradientDescent(const GradientDescentSettings& settings = {}) : m_settings(settings) {
    if (!(settings.armijo > 0.0 && settings.armijo < 1.0))
      throw InvalidInput("GradientDescentSettings: armijo = " + std::to_string(settings.armijo) +
                         ", expected a value in (0, 1)");
    if (settings.max_halvings < 0)
      throw InvalidInput("GradientDescentSettings: max_halvings = " +
                         std::to_string(settings.max_halvings) + ", expected >= 0");
    if (!(settings.growth >= 1.0) || !std::isfinite(settings.growth))
      throw InvalidInput("GradientDescentSettings: growth = " + std::to_string(settings.growth) +
                         ", expected a finite value >= 1");
  }

  /// One gradient step with backtracking on the step `solver` has begun. Returns false,
  /// leaving the iterate unchanged, when no trial decreased G enough (converged to what G can
  /// resolve, or stalled) or the gradient is zero or non-finite.
  bool iterate(Solver<Real>& solver);
  /// Forget the step length. iterate() does it by itself when called for another solver or
  /// after the solver's time advanced (a new step).
  void reset() { m_alpha = 0.0; }

  const GradientDescentSettings& settings() const { return m_settings; }  ///< as constructed
  double step_length() const { return m_alpha; }        ///< last accepted α, m/N
  double objective() const { return m_G; }             ///< G after the last call, J
  double gradient_norm() const { return m_gnorm; }     ///< ‖∇G‖ at the start of the last call, N
  int iterations() const { return m_iterations; }      ///< accepted steps so far
  long long evaluations() const { return m_evals; }    ///< evaluations of G so far

 private:
  void check_model(const Model<Real>& model);

  GradientDescentSettings m_settings;
  std::vector<Vec3> m_x, m_d, m_trial;
  const Model<Real>* m_checked = nullptr;
  const Solver<Real>* m_step_solver = nullptr;  ///< the step the step length belongs to
  double m_step_time = 0.0;
  double m_alpha = 0.0, m_G = 0.0, m_gnorm = 0.0;
  int m_iterations = 0;
  long long m_evals = 0;
};

/// `iterations` iterations on the step `solver` has begun; returns how many succeeded (it
/// stops at the first failure).
template <typename Real>
int run_jacobi_vbd(Solver<Real>& solver, int iterations, const JacobiSettings& settings = {}) {
  JacobiVbd<Real> j(settings);
  int done = 0;
  while (done < iterations && j.iterate(solver)) ++done;
  return done;
}

/// `iterations` gradient steps on the step `solver` has begun; returns how many succeeded (it
/// stops at the first failure).
template <typename Real>
int run_gradient_descent(Solver<Real>& solver, int iterations,
                         const GradientDescentSettings& settings = {}) {
  GradientDescent<Real> gd(settings);
  int done = 0;
  while (done < iterations && gd.iterate(solver)) ++done;
  return done;
}

// ---- implementation ---------------------------------------------------------------------

template <typename Real>
bool JacobiVbd<Real>::iterate(Solver<Real>& solver) {
  const auto x = solver.positions();
  const std::size_t n = x.size();
  m_x.resize(n);
  m_flag.resize(n);
  const auto cons = solver.constraints();  // the solver's run-time constraints
  const auto axes = solver.constraint_axes();
  const Real eps = std::max(Real(solver.settings().singular_epsilon),
                            Real(10) * std::numeric_limits<Real>::epsilon());
  const Real w = Real(m_settings.omega);
  // The solver's executor (Solver::set_executor), so that a host's task system runs this too.
  parallel_for(solver.executor(), n, 256, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      m_x[i] = x[i];
      m_flag[i] = 0;
      if (cons[i] == VertexConstraint::fixed) continue;
      Vec3 f;
      Mat3 H;
      solver.vertex_system(Index(i), f, H);
      Vec3 dx;
      if (!detail::solve_restricted_block(cons[i], axes[i], H, f, eps, dx)) {
        m_flag[i] = (all_finite(f) && all_finite(H)) ? 1 : 2;
        continue;
      }
      if (!all_finite(dx)) {
        m_flag[i] = 2;
        continue;
      }
      m_x[i] = x[i] + w * dx;
    }
  });
  m_bad = -1;
  long long skipped = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (m_flag[i] == 2) {
      m_bad = Index(i);
      return false;
    }
    skipped += m_flag[i];
  }
  m_skipped += skipped;
  solver.set_iterate(m_x);
  ++m_iterations;
  return true;
}

template <typename Real>
void GradientDescent<Real>::check_model(const Model<Real>& model) {
  if (m_checked == &model) return;
  std::apply(
      [&](const auto&... b) {
        (
            [&](const auto& block) {
              using E = typename std::remove_cvref_t<decltype(block)>::Type;
              for (std::size_t k = 0; k < block.elements.size(); ++k)
                if (block.elements[k].k_d != 0)
                  throw InvalidInput(std::string("GradientDescent: ") + E::NAME + " " +
                                     std::to_string(k) + " has Rayleigh damping k_d = " +
                                     std::to_string(double(block.elements[k].k_d)) +
                                     ", which has no potential; expected k_d = 0");
            }(b),
            ...);
      },
      model.blocks());
  for (std::size_t p = 0; p < model.planes().size(); ++p)
    if (model.planes()[p].mu_c > Real(0))
      throw InvalidInput("GradientDescent: plane " + std::to_string(p) + " has friction mu_c = " +
                         std::to_string(double(model.planes()[p].mu_c)) +
                         ", which this G leaves out; expected mu_c = 0");
  m_checked = &model;
}

template <typename Real>
bool GradientDescent<Real>::iterate(Solver<Real>& solver) {
  const Model<Real>& model = solver.model();
  check_model(model);
  if (m_step_solver != &solver || m_step_time != solver.time()) {
    // A new step (or another solver): the old step length means nothing here.
    m_alpha = 0.0;
    m_step_solver = &solver;
    m_step_time = solver.time();
  }
  const auto x = solver.positions();
  const std::size_t n = x.size();
  m_x.assign(x.begin(), x.end());
  m_d.resize(n);
  m_trial.resize(n);
  const auto cons = solver.constraints();  // the solver's run-time constraints
  const auto axes = solver.constraint_axes();
  parallel_for(solver.executor(), n, 256, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      if (cons[i] == VertexConstraint::fixed) {
        m_d[i] = Vec3::zero();
        continue;
      }
      Vec3 f;
      Mat3 H;
      solver.vertex_system(Index(i), f, H);
      m_d[i] = detail::project_free(cons[i], axes[i], f);  // f = −∂G/∂x_i
    }
  });
  double d2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) d2 += double(squared_norm(m_d[i]));
  m_gnorm = std::sqrt(d2);
  m_G = double(solver.objective());
  ++m_evals;
  if (!(d2 > 0.0) || !std::isfinite(d2)) return false;
  if (!(m_alpha > 0.0)) {
    double m_min = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i)
      if (cons[i] != VertexConstraint::fixed && model.masses()[i] > Real(0))
        m_min = std::min(m_min, double(model.masses()[i]));
    const double h = solver.step_size();
    m_alpha = std::isfinite(m_min) ? h * h / m_min : 1.0 / m_gnorm;
  } else {
    m_alpha *= m_settings.growth;
  }
  double alpha = m_alpha;
  for (int k = 0; k <= m_settings.max_halvings; ++k, alpha *= 0.5) {
    const Real a = Real(alpha);
    for (std::size_t i = 0; i < n; ++i) m_trial[i] = m_x[i] + a * m_d[i];
    solver.set_iterate(m_trial);
    const double Gn = double(solver.objective());
    ++m_evals;
    if (Gn <= m_G - m_settings.armijo * alpha * d2) {
      m_alpha = alpha;
      m_G = Gn;
      ++m_iterations;
      return true;
    }
  }
  solver.set_iterate(m_x);
  return false;
}

}  // namespace vbd
