/// \file
/// The smoothed, lagged friction potential shared by every contact of the library: the half
/// spaces (solver/plane.hpp, the vertex kernel) and the mesh contacts (contact_set.hpp), in G,
/// its forces and blocks, the residual and the line search alike (docs/method.md §5).
///
/// Li et al. 2020, "Incremental Potential Contact", eq. 15, with ε = ε_v h: the potential of a
/// contact with lagged normal force λ and tangential motion u over the step is μ λ f0(‖u‖),
///   f0(s) = −s³/(3ε²) + s²/ε + ε/3   for s < ε,   s otherwise   (C¹, f0(0) = ε/3),
/// its force −μ λ f1(s) u/s with f1 = f0', and f1(s)/s finite as s → 0 (2/ε); f1' for the
/// exact block along the motion.
#pragma once

#include "vbd/core/macros.hpp"

namespace vbd {

/// f0(s) above: the friction potential per unit μ λ for a tangential motion of length s ≥ 0
/// (m); eps = ε_v h > 0 (m) is the length below which the friction is smoothed. Result in m.
template <typename Real>
VBD_HD inline Real friction_f0(Real s, Real eps) {
  return s < eps ? -s * s * s / (Real(3) * eps * eps) + s * s / eps + eps / Real(3) : s;
}

/// f1(s)/s = f0'(s)/s, 1/m: 2/ε − s/ε² for s < ε, 1/s otherwise; finite (2/ε) at s = 0. The
/// friction force is −μ λ (f1(s)/s) u.
template <typename Real>
VBD_HD inline Real friction_f1_over_s(Real s, Real eps) {
  return s < eps ? Real(2) / eps - s / (eps * eps) : Real(1) / s;
}

/// f1'(s) = f0''(s), 1/m: 2/ε − 2s/ε² for s < ε, 0 otherwise (a sliding contact's force is
/// constant along its motion). The exact friction block along û = u/s is μ λ f1'(s) ûûᵀ
/// (solver/plane.hpp plane_friction_force_exact, the rigid correction's Newton step).
template <typename Real>
VBD_HD inline Real friction_f1_prime(Real s, Real eps) {
  return s < eps ? Real(2) / eps - Real(2) * s / (eps * eps) : Real(0);
}

}  // namespace vbd
