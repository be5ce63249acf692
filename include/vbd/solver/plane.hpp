/// \file
/// A static half space of the scene (ground, walls, the world box).
#pragma once

#include <cmath>

#include "vbd/contact/friction.hpp"  // friction_f0, friction_f1_over_s
#include "vbd/core/macros.hpp"
#include "vbd/core/types.hpp"

namespace vbd {

/// A static half space {x : (x − point)·normal >= 0}, as a penalty contact (docs/method.md §5):
///   E = ½ k_c d², d = max(0, (point − x)·normal), with optional lagged friction μ_c.
template <typename Real>
struct Plane {
  Vec3T<Real> point;   ///< a point on the boundary plane, m
  Vec3T<Real> normal;  ///< unit
  Real k_c;            ///< contact stiffness, N/m
  Real mu_c;           ///< friction coefficient (0: no friction work at all)
  Real eps_v;          ///< friction smoothing velocity, m/s
  /// How far the plane moved along its normal in this step ((point − point at t)·normal,
  /// Solver::set_plane; 0 for a plane at rest): the lagged normal force of friction is taken
  /// at x^t against the plane where it was at t, d_t = (point − x^t)·normal − shift.
  Real shift = Real(0);
};

/// Energy of a half space at x: ½ k_c d² (d = (point − x)·normal, when positive) plus the
/// lagged friction potential μ_c λ f0(‖u‖), with λ = k_c d_t taken at the step's start x_t
/// (when positive) and u the tangential motion x − x_t.
template <typename Real>
VBD_HD inline Real plane_energy(const Plane<Real>& p, const Vec3T<Real>& x, const Vec3T<Real>& x_t,
                                Real h) {
  using std::sqrt;
  const Real d = dot(p.point - x, p.normal);
  Real e = d > Real(0) ? Real(0.5) * p.k_c * d * d : Real(0);
  if (p.mu_c > Real(0)) {
    const Real d_t = dot(p.point - x_t, p.normal) - p.shift;
    if (d_t > Real(0)) {
      const Vec3T<Real> dx = x - x_t;
      const Vec3T<Real> u = dx - dot(dx, p.normal) * p.normal;
      e += p.mu_c * p.k_c * d_t * friction_f0(sqrt(dot(u, u)), p.eps_v * h);
    }
  }
  return e;
}

/// The lagged friction of a half space at x (docs/method.md §5): when the plane has friction
/// and x_t was inside it (λ = k_c d_t > 0), sets u to the tangential motion of x − x_t and
/// returns c = μ_c λ f₁(‖u‖)/‖u‖, so that the friction force is −c u and its PSD block
/// c (I − n nᵀ); else returns 0 and leaves u alone. The vertex update, the energy guard and
/// the contact queries all take it from here.
template <typename Real>
VBD_HD VBD_FORCE_INLINE Real plane_friction(const Plane<Real>& p, const Vec3T<Real>& x,
                                            const Vec3T<Real>& x_t, Real h, Vec3T<Real>& u) {
  if (!(p.mu_c > Real(0))) return Real(0);
  const Real d_t = dot(p.point - x_t, p.normal) - p.shift;
  if (!(d_t > Real(0))) return Real(0);
  const Vec3T<Real> dx = x - x_t;
  u = dx - dot(dx, p.normal) * p.normal;
  return p.mu_c * p.k_c * d_t * friction_f1_over_s(norm(u), p.eps_v * h);
}

}  // namespace vbd
