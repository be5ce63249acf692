/// \file
/// A static half space of the scene (ground, walls, the world box).
#pragma once

#include <cmath>

#include "vbd/contact/friction.hpp"  // friction_f0, friction_f1_over_s, friction_f1_prime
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

// ---- the one module of the half-space potential (docs/method.md §5) ---------------------------
// Every caller of the library takes the half spaces' penalty and friction from here: the vertex
// update (vertex_kernel.hpp) and its local objective, the energy guard and Solver::objective,
// the rigid correction (rigid_correction.hpp, in double through plane_cast), the reference
// Newton solver and the queries. The friction functions f0, f1/s and f1' are those of the mesh
// contacts (contact/friction.hpp).

/// The plane p with its fields converted to To (the rigid correction works in double).
template <typename To, typename From>
VBD_HD inline Plane<To> plane_cast(const Plane<From>& p) {
  return Plane<To>{cast<To>(p.point), cast<To>(p.normal), To(p.k_c),
                   To(p.mu_c),        To(p.eps_v),        To(p.shift)};
}

/// Penetration depth of x into p: d = (point − x)·normal, m (positive inside).
template <typename Real>
VBD_HD VBD_FORCE_INLINE Real plane_depth(const Plane<Real>& p, const Vec3T<Real>& x) {
  return dot(p.point - x, p.normal);
}

/// The penalty ½ k_c d² of a depth d when positive, else 0 (J).
template <typename Real>
VBD_HD VBD_FORCE_INLINE Real plane_penalty(Real k_c, Real d) {
  return d > Real(0) ? Real(0.5) * k_c * d * d : Real(0);
}

/// Adds the penalty's force k_c d n to f and its block k_c n nᵀ to H when d > 0; returns
/// whether it did (x is inside the half space).
template <typename Real>
VBD_HD VBD_FORCE_INLINE bool plane_penalty_force(Real k_c, Real d, const Vec3T<Real>& n,
                                                 Vec3T<Real>& f, Mat3T<Real>& H) {
  if (!(d > Real(0))) return false;
  f += (k_c * d) * n;
  add_outer(H, k_c, n, n);
  return true;
}

/// ½ k_c d² of x in p (d = plane_depth, when positive).
template <typename Real>
VBD_HD VBD_FORCE_INLINE Real plane_penalty_energy(const Plane<Real>& p, const Vec3T<Real>& x) {
  return plane_penalty(p.k_c, plane_depth(p, x));
}

/// −∇ and ∇² of plane_penalty_energy at x added to f and H; returns whether x is inside.
template <typename Real>
VBD_HD VBD_FORCE_INLINE bool plane_penalty_force(const Plane<Real>& p, const Vec3T<Real>& x,
                                                 Vec3T<Real>& f, Mat3T<Real>& H) {
  return plane_penalty_force(p.k_c, plane_depth(p, x), p.normal, f, H);
}

/// The lagged normal force of friction, times μ_c: when p has friction and x_t was inside it
/// where it was at t (d_t = (point − x_t)·normal − shift > 0), sets ml = μ_c k_c d_t and
/// returns true; else returns false and leaves ml alone.
template <typename Real>
VBD_HD VBD_FORCE_INLINE bool plane_friction_weight(const Plane<Real>& p, const Vec3T<Real>& x_t,
                                                   Real& ml) {
  if (!(p.mu_c > Real(0))) return false;
  const Real d_t = dot(p.point - x_t, p.normal) - p.shift;
  if (!(d_t > Real(0))) return false;
  ml = p.mu_c * p.k_c * d_t;
  return true;
}

/// The tangential motion u = (I − n nᵀ)(x − x_t) of the step.
template <typename Real>
VBD_HD VBD_FORCE_INLINE Vec3T<Real> plane_tangential(const Plane<Real>& p, const Vec3T<Real>& x,
                                                     const Vec3T<Real>& x_t) {
  const Vec3T<Real> dx = x - x_t;
  return dx - dot(dx, p.normal) * p.normal;
}

/// The lagged friction potential μ_c λ f0(‖u‖) of x (λ = k_c d_t, plane_friction_weight; u =
/// plane_tangential), 0 where p has no friction or x_t was outside.
template <typename Real>
VBD_HD inline Real plane_friction_energy(const Plane<Real>& p, const Vec3T<Real>& x,
                                         const Vec3T<Real>& x_t, Real h) {
  Real ml;
  if (!plane_friction_weight(p, x_t, ml)) return Real(0);
  return ml * friction_f0(norm(plane_tangential(p, x, x_t)), p.eps_v * h);
}

/// Energy of a half space at x: ½ k_c d² (d = (point − x)·normal, when positive) plus the
/// lagged friction potential μ_c λ f0(‖u‖), with λ = k_c d_t taken at the step's start x_t
/// (when positive) and u the tangential motion x − x_t.
template <typename Real>
VBD_HD inline Real plane_energy(const Plane<Real>& p, const Vec3T<Real>& x, const Vec3T<Real>& x_t,
                                Real h) {
  return plane_penalty_energy(p, x) + plane_friction_energy(p, x, x_t, h);
}

/// The lagged friction of a half space at x (docs/method.md §5): when the plane has friction
/// and x_t was inside it (λ = k_c d_t > 0), sets u to the tangential motion of x − x_t and
/// returns c = μ_c λ f₁(‖u‖)/‖u‖, so that the friction force is −c u and its PSD block
/// c (I − n nᵀ); else returns 0 and leaves u alone. The vertex update and the contact queries
/// take it from here.
template <typename Real>
VBD_HD VBD_FORCE_INLINE Real plane_friction(const Plane<Real>& p, const Vec3T<Real>& x,
                                            const Vec3T<Real>& x_t, Real h, Vec3T<Real>& u) {
  Real ml;
  if (!plane_friction_weight(p, x_t, ml)) return Real(0);
  u = plane_tangential(p, x, x_t);
  return ml * friction_f1_over_s(norm(u), p.eps_v * h);
}

/// The friction's force −c u added to f and its PSD block c (I − n nᵀ) to H (c =
/// plane_friction; the block leaves out the derivative through ‖u‖, §5), as the vertex update
/// takes them. Returns whether friction acts.
template <typename Real>
VBD_HD VBD_FORCE_INLINE bool plane_friction_force(const Plane<Real>& p, const Vec3T<Real>& x,
                                                  const Vec3T<Real>& x_t, Real h, Vec3T<Real>& f,
                                                  Mat3T<Real>& H) {
  Vec3T<Real> u;
  const Real c = plane_friction(p, x, x_t, h, u);
  if (c == Real(0)) return false;
  f -= c * u;
  add_diagonal(H, c);
  add_outer(H, -c, p.normal, p.normal);
  return true;
}

/// The friction's force −∇D added to f and its exact block ∇²D to H, D = μ_c λ f0(‖u‖) with λ
/// held: in the tangent plane ∇²D = μ_c λ (f1'(s) ûûᵀ + f1(s)/s (I − ûûᵀ − nnᵀ)), s = ‖u‖,
/// û = u/s (at s = 0 the isotropic μ_c λ (2/ε)(I − nnᵀ)). Along the sliding direction a
/// sliding contact's force is constant (f1' = 0), which the PSD block of plane_friction_force
/// replaces by f1(s)/s; the rigid correction's 6×6 Newton step needs the exact form, else a
/// body's sliding step shrinks to almost nothing at low speed. Returns whether friction acts.
template <typename Real>
VBD_HD inline bool plane_friction_force_exact(const Plane<Real>& p, const Vec3T<Real>& x,
                                              const Vec3T<Real>& x_t, Real h, Vec3T<Real>& f,
                                              Mat3T<Real>& H) {
  Real ml;
  if (!plane_friction_weight(p, x_t, ml)) return false;
  const Vec3T<Real> u = plane_tangential(p, x, x_t);
  const Real s = norm(u), eh = p.eps_v * h;
  const Real f1s = friction_f1_over_s(s, eh);
  const Real df1 = friction_f1_prime(s, eh);
  f -= (ml * f1s) * u;
  const Vec3T<Real> uh = s > Real(0) ? (Real(1) / s) * u : Vec3T<Real>::zero();
  const Real par = s > Real(0) ? ml * df1 : ml * f1s;  // at s = 0: isotropic, 2/ε
  const Vec3T<Real>& n = p.normal;
  for (int r = 0; r < 3; ++r)
    for (int q = 0; q < 3; ++q) {
      const Real tan = (r == q ? Real(1) : Real(0)) - n[r] * n[q];
      H(r, q) += ml * f1s * (tan - uh[r] * uh[q]) + par * uh[r] * uh[q];
    }
  return true;
}

}  // namespace vbd
