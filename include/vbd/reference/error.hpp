/// \file
/// The three per-step error measures of docs/method.md §11: how far an iterate x is from x*, the exact
/// minimizer of G for the same step (from NewtonReference / newton_minimize).
///
/// API
///   StepError measure_step_error(Solver&, x, x_star, x_init)   all three, G and ∇G by the solver
///   double relative_residual(r, r_init)                          ‖∇G(x)‖ / ‖∇G(x_init)‖
///   double relative_position_error(x, x_star, x_init)           ‖x − x*‖ / ‖x* − x_init‖
///   double relative_energy_gap(G, G_star, G_init)               (G − G*) / (G_init − G*)
///   double safe_ratio(num, den)                                 the zero-denominator rule
///
/// Zero denominators. When x_init already is the solution (x* = x_init, G_init = G*,
/// ∇G(x_init) = 0) a relative error has no scale. The rule, the same for all three: the error
/// is 0 when its numerator is 0 (or, for the energy gap, <= 0: x is no worse than x*), and
/// +infinity otherwise (x moved away from a solution it started on). Never NaN.
///
/// Precision. G is evaluated by Solver::objective (sums in double, result in Real): for
/// Solver<float> the energy gap is rounding noise once it is below ~1e-6 · |G| / (G_init − G*).
/// The energy gap can be slightly negative when x is closer to the true minimizer than the
/// reference's x* (or by rounding); it is returned as is.
#pragma once

#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "vbd/solver/solver.hpp"

namespace vbd {

/// The three error measures of one iterate x against the step's minimizer x*, as returned by
/// measure_step_error: ratios first, then the absolute values they come from.
struct StepError {
  double residual = 0.0;        ///< ‖∇G(x)‖ / ‖∇G(x_init)‖ (over free directions)
  double position = 0.0;        ///< ‖x − x*‖ / ‖x* − x_init‖ (over all vertices)
  double energy_gap = 0.0;      ///< (G(x) − G(x*)) / (G(x_init) − G(x*))
  /// The absolute values the ratios come from.
  double gradient_norm = 0.0;       ///< ‖∇G(x)‖, N
  double initial_gradient_norm = 0.0;  ///< ‖∇G(x_init)‖, N
  /// G(x), G(x*) and G(x_init), J.
  ///@{
  double G = 0.0, G_star = 0.0, G_init = 0.0;
  ///@}
};

/// num / den with the zero-denominator rule above: den == 0 (or den < 0, which only happens
/// for an energy gap whose reference is not a minimizer) gives 0 when num <= 0, +inf otherwise.
inline double safe_ratio(double num, double den) {
  if (den > 0) return num / den;
  return num <= 0 ? 0.0 : std::numeric_limits<double>::infinity();
}

/// ‖∇G(x)‖ / ‖∇G(x_init)‖, both norms ≥ 0 (N), with the zero-denominator rule.
inline double relative_residual(double gradient_norm, double initial_gradient_norm) {
  return safe_ratio(gradient_norm, initial_gradient_norm);
}

/// (G − G*) / (G_init − G*) from the three energies (J), with the zero-denominator rule; may be
/// slightly negative (see the top of this file).
inline double relative_energy_gap(double G, double G_star, double G_init) {
  return safe_ratio(G - G_star, G_init - G_star);
}

namespace detail {
template <typename Real>
double relative_position_error(std::span<const Vec3T<Real>> x, std::span<const Vec3T<Real>> x_star,
                               std::span<const Vec3T<Real>> x_init) {
  if (x.size() != x_star.size() || x_init.size() != x_star.size())
    throw InvalidInput("relative_position_error: sizes differ (x " + std::to_string(x.size()) +
                       ", x_star " + std::to_string(x_star.size()) + ", x_init " +
                       std::to_string(x_init.size()) + ")");
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    num += squared_norm(cast<double>(x[i]) - cast<double>(x_star[i]));
    den += squared_norm(cast<double>(x_star[i]) - cast<double>(x_init[i]));
  }
  return safe_ratio(std::sqrt(num), std::sqrt(den));
}
}  // namespace detail

/// ‖x − x*‖ / ‖x* − x_init‖ over all vertices (#V each), accumulated in double, with the
/// zero-denominator rule. Throws InvalidInput when the sizes differ.
///@{
inline double relative_position_error(std::span<const Vec3d> x, std::span<const Vec3d> x_star,
                                      std::span<const Vec3d> x_init) {
  return detail::relative_position_error<double>(x, x_star, x_init);
}
inline double relative_position_error(std::span<const Vec3f> x, std::span<const Vec3f> x_star,
                                      std::span<const Vec3f> x_init) {
  return detail::relative_position_error<float>(x, x_star, x_init);
}
///@}

/// All three measures for the step `solver` has begun (begin_step called, end_step not yet):
/// G and ‖∇G‖ at x, x_star and x_init are those of Solver::objective and Solver::residual_norm
/// (the solver's own G, contacts included). x_init is the step's initial guess (the solver's
/// positions() right after begin_step). Fixed vertices are taken at their targets. The
/// solver's iterate is restored before returning. Each call costs three energy and two
/// residual evaluations (about five sweeps without the 3×3 solves).
template <typename Real>
StepError measure_step_error(Solver<Real>& solver,
                             std::type_identity_t<std::span<const Vec3T<Real>>> x,
                             std::type_identity_t<std::span<const Vec3T<Real>>> x_star,
                             std::type_identity_t<std::span<const Vec3T<Real>>> x_init) {
  const std::size_t n = solver.positions().size();
  if (x.size() != n || x_star.size() != n || x_init.size() != n)
    throw InvalidInput("measure_step_error: expected " + std::to_string(n) +
                       " positions each, got x " + std::to_string(x.size()) + ", x_star " +
                       std::to_string(x_star.size()) + ", x_init " + std::to_string(x_init.size()));
  const std::vector<Vec3T<Real>> saved(solver.positions().begin(), solver.positions().end());
  StepError e;
  solver.set_iterate(x_init);
  e.G_init = double(solver.objective());
  e.initial_gradient_norm = solver.residual_norm();
  solver.set_iterate(x_star);
  e.G_star = double(solver.objective());
  solver.set_iterate(x);
  e.G = double(solver.objective());
  e.gradient_norm = solver.residual_norm();
  solver.set_iterate(saved);
  e.residual = relative_residual(e.gradient_norm, e.initial_gradient_norm);
  e.position = relative_position_error(x, x_star, x_init);
  e.energy_gap = relative_energy_gap(e.G, e.G_star, e.G_init);
  return e;
}

}  // namespace vbd
