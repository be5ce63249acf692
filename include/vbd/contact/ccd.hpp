/// \file
/// Conservative continuous collision detection: Additive CCD (ACCD).
///
/// M. Li, D. M. Kaufman, C. Jiang, "Codimensional Incremental Potential Contact", ACM
/// Transactions on Graphics 40(4), 2021, §5 and Algorithm 1.
///
/// The four vertices of a point–triangle or edge–edge pair move linearly over t ∈ [0, 1],
/// x_i(t) = x_i⁰ + t p_i with p_i = x_i¹ − x_i⁰. ACCD advances t by steps that provably keep the
/// distance d(t) above the thickness ξ = d_min:
///
///   1. Subtract the mean displacement, p_i ← p_i − p̄ (a rigid translation of the whole pair,
///      which leaves d(t) unchanged but shrinks the bound below).
///   2. l_p bounds the relative speed of the two closest points: for point–triangle
///      l_p = ‖p_0‖ + max(‖p_1‖, ‖p_2‖, ‖p_3‖), for edge–edge l_p = max(‖p_0‖, ‖p_1‖) +
///      max(‖p_2‖, ‖p_3‖) (the closest points are convex combinations of the vertices), so
///      |d(t + τ) − d(t)| ≤ l_p τ. l_p = 0 is a rigid translation: no impact.
///   3. First step t_l = (1 − s)(d₀ − ξ)/l_p, after which d − ξ ≥ s (d₀ − ξ) still holds; then
///      repeatedly t_l = 0.9 (d − ξ)/l_p from the current distance d, a step over which d cannot
///      reach ξ. (d − ξ is evaluated as (d² − ξ²)/(d + ξ), without cancellation in d².)
///   4. Stop at the first step whose end has d − ξ < s (d₀ − ξ): the time before it is the
///      toi. Stop with "no impact" as soon as the accumulated time passes t_max.
///
/// Guarantees (up to the rounding of the distance evaluation):
///   * no false miss: d(t) > ξ on all of [0, toi], and on [0, t_max] when no impact is reported;
///     if d(t*) ≤ ξ for some t* ≤ t_max then hit is true and toi < t*;
///   * at toi, d(toi) ≥ s (d₀ − ξ) + ξ: a positive separation left for the next solve.
/// s ∈ (0, 1) is the fraction of the initial gap d₀ − ξ kept at toi: small s lets toi come close
/// to the actual impact (more iterations), large s is more conservative (fewer iterations).
/// The paper's and Codim-IPC's value is s = 0.1 (IPC Toolkit's "conservative_rescaling" η = 0.9
/// is 1 − s).
///
/// Iterations: head-on approaches end in a few steps (each step removes ~90% of the gap);
/// tangential motion at a small gap needs about l_p / (0.9 (d − ξ)) steps. `max_iterations`
/// bounds them: the search then stops at the time reached so far, which is still safe, and
/// reports it as a (possible) impact with `capped` set.
///
/// A swept-AABB test runs first: if the boxes of the two primitives' start and end positions
/// are more than d_min apart along some axis, no impact can happen in [0, 1] (every position
/// x_i(t) lies in its vertex's box).
#pragma once

#include <cmath>

#include "vbd/contact/distance.hpp"
#include "vbd/core/types.hpp"

namespace vbd {

/// Default `max_iterations` of point_triangle_ccd and edge_edge_ccd: distance evaluations
/// before the search stops with `capped` set.
inline constexpr int ACCD_DEFAULT_MAX_ITERATIONS = 10000;

/// Outcome of point_triangle_ccd / edge_edge_ccd, times as fractions of the motion over [0, 1].
template <typename Real>
struct CcdResult {
  Real toi;        ///< ∈ [0, t_max]: earliest time the pair may come within d_min, conservatively;
                   ///< t_max when !hit
  bool hit;        ///< an impact (distance reaching d_min) may happen in [0, t_max]
  bool capped;     ///< max_iterations (or a step below t's rounding) stopped the search; hit is
                   ///< then true and toi conservative
  int iterations;  ///< distance evaluations after the initial one
};

namespace detail {

/// Axis-aligned box of n points.
template <typename Real>
struct Box3 {
  Vec3T<Real> lo, hi;
};
template <typename Real>
VBD_HD inline Box3<Real> swept_box(const Vec3T<Real>* x0, const Vec3T<Real>* x1, int n) {
  Box3<Real> b{x0[0], x0[0]};
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = min2(b.lo[k], min2(x0[i][k], x1[i][k]));
      b.hi[k] = max2(b.hi[k], max2(x0[i][k], x1[i][k]));
    }
  return b;
}
/// True when the boxes may come within d of each other. The sums round monotonically, so a
/// rounded `hi + d < lo` implies the exact one.
template <typename Real>
VBD_HD inline bool boxes_within(const Box3<Real>& a, const Box3<Real>& b, Real d) {
  for (int k = 0; k < 3; ++k)
    if (a.hi[k] + d < b.lo[k] || b.hi[k] + d < a.lo[k]) return false;
  return true;
}

/// The ACCD loop shared by both pairs. `dist2(x)` is the squared distance of the pair at
/// positions x[0..3]; x0 the start positions, dx the mean-free displacements, lp their bound.
template <typename Real, typename Dist2>
VBD_HD inline CcdResult<Real> additive_ccd(const Vec3T<Real>* x0, const Vec3T<Real>* dx, Real lp,
                                           Real d0_sq, const Dist2& dist2, Real d_min, Real s,
                                           Real t_max, int max_iterations) {
  using std::sqrt;
  CcdResult<Real> r{t_max, false, false, 0};
  if (!(t_max > Real(0))) return r;
  const Real xi2 = d_min * d_min;
  Real d_sq = d0_sq;
  Real d = sqrt(d_sq);
  // Gap d − ξ = (d² − ξ²)/(d + ξ); d > ξ ≥ 0 here, so d + ξ > 0.
  const Real gap0 = (d_sq - xi2) / (d + d_min);
  const Real keep = s * gap0;  // the gap to keep at toi
  Real t = Real(0);
  Real t_l = (Real(1) - s) * gap0 / lp;
  Vec3T<Real> x[4];
  for (int it = 0;; ++it) {
    if (it >= max_iterations) {
      r.toi = t;
      r.hit = true;
      r.capped = true;
      return r;
    }
    const Real t_next = t + t_l;
    // The first step's end is not tested against the gap to keep (the step keeps it by
    // construction): when it already passes t_max, the pair stays apart over [0, t_max] and
    // the distance there is not needed.
    if (t == Real(0) && t_next > t_max) return r;
    if (!(t_next > t)) {
      // The step is below t's rounding (or the gap rounded to 0): no progress is possible; t
      // is still safe.
      r.toi = t;
      r.hit = true;
      r.capped = true;
      return r;
    }
    for (int i = 0; i < 4; ++i) x[i] = x0[i] + t_next * dx[i];  // no drift from accumulating
    d_sq = dist2(x);
    d = sqrt(d_sq);
    ++r.iterations;
    const Real gap = (d_sq - xi2) / (d + d_min);
    // `!(gap >= keep)` also stops on a NaN gap (d = ξ = 0 exactly) instead of looping.
    if (t > Real(0) && !(gap >= keep)) {
      r.toi = t;
      r.hit = true;
      return r;
    }
    t = t_next;
    if (t > t_max) return r;  // safe past t_max: no impact
    t_l = Real(0.9) * gap / lp;
  }
}

/// Squared distances of the two pairs at positions x[0..3] (function objects rather than
/// lambdas, so that their execution space is explicit under nvcc).
struct PointTriangleDist2 {
  template <typename Real>
  VBD_HD Real operator()(const Vec3T<Real>* x) const {
    return point_triangle_squared_distance(x[0], x[1], x[2], x[3]);
  }
};
struct EdgeEdgeDist2 {
  template <typename Real>
  VBD_HD Real operator()(const Vec3T<Real>* x) const {
    return edge_edge_squared_distance(x[0], x[1], x[2], x[3]);
  }
};

}  // namespace detail

/// Swept-AABB rejection for a point–triangle pair: false when the point and the triangle
/// provably stay more than d_min apart during [0, 1].
template <typename Real>
VBD_HD inline bool point_triangle_ccd_may_hit(const Vec3T<Real>& p_t0, const Vec3T<Real>& a_t0,
                                              const Vec3T<Real>& b_t0, const Vec3T<Real>& c_t0,
                                              const Vec3T<Real>& p_t1, const Vec3T<Real>& a_t1,
                                              const Vec3T<Real>& b_t1, const Vec3T<Real>& c_t1,
                                              detail::identity_t<Real> d_min) {
  const Vec3T<Real> t0[3] = {a_t0, b_t0, c_t0};
  const Vec3T<Real> t1[3] = {a_t1, b_t1, c_t1};
  return detail::boxes_within(detail::swept_box(&p_t0, &p_t1, 1), detail::swept_box(t0, t1, 3),
                              d_min);
}

/// Swept-AABB rejection for an edge–edge pair (see point_triangle_ccd_may_hit).
template <typename Real>
VBD_HD inline bool edge_edge_ccd_may_hit(const Vec3T<Real>& p0_t0, const Vec3T<Real>& p1_t0,
                                         const Vec3T<Real>& q0_t0, const Vec3T<Real>& q1_t0,
                                         const Vec3T<Real>& p0_t1, const Vec3T<Real>& p1_t1,
                                         const Vec3T<Real>& q0_t1, const Vec3T<Real>& q1_t1,
                                         detail::identity_t<Real> d_min) {
  const Vec3T<Real> a0[2] = {p0_t0, p1_t0};
  const Vec3T<Real> a1[2] = {p0_t1, p1_t1};
  const Vec3T<Real> b0[2] = {q0_t0, q1_t0};
  const Vec3T<Real> b1[2] = {q0_t1, q1_t1};
  return detail::boxes_within(detail::swept_box(a0, a1, 2), detail::swept_box(b0, b1, 2), d_min);
}

/// Point p against triangle (a, b, c), each moving linearly from *_t0 to *_t1.
///
/// d_min ≥ 0: thickness (a negative value is taken as 0); s ∈ (0, 1): fraction of the initial
/// gap kept at toi (see the top of this file; s ≥ 1 leaves no room to advance and returns a
/// capped toi = 0); t_max ∈ (0, 1]: end of the searched interval. An initial distance ≤ d_min
/// is an impact at toi = 0.
template <typename Real>
VBD_HD inline CcdResult<Real> point_triangle_ccd(const Vec3T<Real>& p_t0, const Vec3T<Real>& a_t0,
                                                 const Vec3T<Real>& b_t0, const Vec3T<Real>& c_t0,
                                                 const Vec3T<Real>& p_t1, const Vec3T<Real>& a_t1,
                                                 const Vec3T<Real>& b_t1, const Vec3T<Real>& c_t1,
                                                 detail::identity_t<Real> d_min,
                                                 detail::identity_t<Real> s = Real(0.1),
                                                 detail::identity_t<Real> t_max = Real(1),
                                                 int max_iterations = ACCD_DEFAULT_MAX_ITERATIONS) {
  using Vec3 = Vec3T<Real>;
  using std::sqrt;
  const Real xi = d_min > Real(0) ? Real(d_min) : Real(0);  // a negative thickness is 0
  if (!point_triangle_ccd_may_hit(p_t0, a_t0, b_t0, c_t0, p_t1, a_t1, b_t1, c_t1, xi))
    return CcdResult<Real>{t_max, false, false, 0};
  const Real d0_sq = point_triangle_squared_distance(p_t0, a_t0, b_t0, c_t0);
  if (!(d0_sq > xi * xi)) return CcdResult<Real>{Real(0), true, false, 0};

  const Vec3 x0[4] = {p_t0, a_t0, b_t0, c_t0};
  Vec3 dx[4] = {p_t1 - p_t0, a_t1 - a_t0, b_t1 - b_t0, c_t1 - c_t0};
  const Vec3 mean = Real(0.25) * (dx[0] + dx[1] + dx[2] + dx[3]);
  for (auto& v : dx) v -= mean;
  const Real lp = sqrt(squared_norm(dx[0])) +
                  sqrt(detail::max2(squared_norm(dx[1]),
                                    detail::max2(squared_norm(dx[2]), squared_norm(dx[3]))));
  if (!(lp > Real(0))) return CcdResult<Real>{t_max, false, false, 0};  // rigid translation

  return detail::additive_ccd(x0, dx, lp, d0_sq, detail::PointTriangleDist2{}, xi, Real(s),
                              Real(t_max), max_iterations);
}

/// Segment [p0, p1] against segment [q0, q1], each vertex moving linearly from *_t0 to *_t1.
/// Arguments as point_triangle_ccd.
template <typename Real>
VBD_HD inline CcdResult<Real> edge_edge_ccd(const Vec3T<Real>& p0_t0, const Vec3T<Real>& p1_t0,
                                            const Vec3T<Real>& q0_t0, const Vec3T<Real>& q1_t0,
                                            const Vec3T<Real>& p0_t1, const Vec3T<Real>& p1_t1,
                                            const Vec3T<Real>& q0_t1, const Vec3T<Real>& q1_t1,
                                            detail::identity_t<Real> d_min,
                                            detail::identity_t<Real> s = Real(0.1),
                                            detail::identity_t<Real> t_max = Real(1),
                                            int max_iterations = ACCD_DEFAULT_MAX_ITERATIONS) {
  using Vec3 = Vec3T<Real>;
  using std::sqrt;
  const Real xi = d_min > Real(0) ? Real(d_min) : Real(0);  // a negative thickness is 0
  if (!edge_edge_ccd_may_hit(p0_t0, p1_t0, q0_t0, q1_t0, p0_t1, p1_t1, q0_t1, q1_t1, xi))
    return CcdResult<Real>{t_max, false, false, 0};
  const Real d0_sq = edge_edge_squared_distance(p0_t0, p1_t0, q0_t0, q1_t0);
  if (!(d0_sq > xi * xi)) return CcdResult<Real>{Real(0), true, false, 0};

  const Vec3 x0[4] = {p0_t0, p1_t0, q0_t0, q1_t0};
  Vec3 dx[4] = {p0_t1 - p0_t0, p1_t1 - p1_t0, q0_t1 - q0_t0, q1_t1 - q1_t0};
  const Vec3 mean = Real(0.25) * (dx[0] + dx[1] + dx[2] + dx[3]);
  for (auto& v : dx) v -= mean;
  const Real lp = sqrt(detail::max2(squared_norm(dx[0]), squared_norm(dx[1]))) +
                  sqrt(detail::max2(squared_norm(dx[2]), squared_norm(dx[3])));
  if (!(lp > Real(0))) return CcdResult<Real>{t_max, false, false, 0};  // rigid translation

  return detail::additive_ccd(x0, dx, lp, d0_sq, detail::EdgeEdgeDist2{}, xi, Real(s), Real(t_max),
                              max_iterations);
}

}  // namespace vbd
