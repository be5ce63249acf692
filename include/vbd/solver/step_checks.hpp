/// \file
/// What the end of a step checks and reports, shared by every backend (docs/method.md §15):
/// the text of a non-finite update (describe_non_finite), the progress checks
/// (check_step_progress) and the largest λ/μ for StepReport::near_incompressible
/// (max_lame_ratio).
#pragma once

#include <string>
#include <tuple>
#include <type_traits>

#include "vbd/solver/model.hpp"
#include "vbd/solver/settings.hpp"

namespace vbd {
namespace detail {

/// What a non-finite vertex update met, for StepReport::message: vertex i of `model` at the
/// positions x, and the incident elements whose force or Hessian is not finite (every backend
/// reports it the same way).
template <typename Real, typename Elements>
std::string describe_non_finite(const Model<Real, Elements>& model, const Vec3T<Real>* x, Index i) {
  using Vec3 = Vec3T<Real>;
  using Mat3 = Mat3T<Real>;
  std::string msg = "non-finite value at vertex " + std::to_string(i);
  if (!all_finite(x[i])) msg += " (its position is non-finite)";
  std::string elements;
  std::apply(
      [&](const auto&... block) {
        (
            [&](const auto& b) {
              if (b.empty()) return;
              using E = typename std::remove_cvref_t<decltype(b)>::Type;
              for (const Incidence inc : b.incident(i)) {
                const auto& e = b.elements[inc.element];
                Vec3 xs[E::VERTICES];
                for (int q = 0; q < E::VERTICES; ++q) xs[q] = x[e.v[q]];
                Vec3 f = Vec3::zero();
                Mat3 H = Mat3::zero();
                E::template accumulate<false>(e, xs, int(inc.local), f, H);
                if (!all_finite(f) || !all_finite(H))
                  elements += std::string(elements.empty() ? "" : ", ") + E::NAME + " " +
                              std::to_string(inc.element);
              }
            }(block),
            ...);
      },
      model.blocks());
  if (!elements.empty()) msg += "; element(s) with a non-finite force or Hessian: " + elements;
  else msg += "; its 3x3 solve produced a non-finite update (ill-conditioned H)";
  return msg;
}

/// The largest λ/μ (Lamé) of the element types that state one (energy/traits.hpp), 0 without.
template <typename Real, typename Elements>
double max_lame_ratio(const Model<Real, Elements>& model) {
  double r = 0.0;
  std::apply(
      [&](const auto&... block) {
        (
            [&](const auto& b) {
              using E = typename std::remove_cvref_t<decltype(b)>::Type;
              if constexpr (HasLameRatio<E>)
                for (const auto& e : b.elements) r = std::max(r, E::lame_ratio(e));
            }(block),
            ...);
      },
      model.blocks());
  return r;
}

/// The failure checks at the end of a step (every backend's): no_progress when every attempted
/// update (sweeps × free vertices) was skipped or the residual is not finite (false, with the
/// report's status and message set), the stalled flag when the residual did not fall.
bool check_step_progress(StepReport& report, const SolverSettings& settings, int sweeps,
                         Index num_free, long long skipped, double force_scale);

}  // namespace detail
}  // namespace vbd
