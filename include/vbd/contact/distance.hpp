/// \file
/// Exact closest points between the primitives of a contact: point–plane, point–segment,
/// point–triangle and segment–segment (docs/method.md §5: the contact points x_a, x_b and the normal n̂).
///
/// Every query is VBD_HD, allocation free and templated on the scalar (float or double). Each
/// handles its degenerate inputs (zero-length segments, zero-area or collinear triangles,
/// parallel segments, coincident points) without dividing by zero: no result is ever NaN for
/// finite inputs.
///
/// Reference: C. Ericson, Real-Time Collision Detection, Morgan Kaufmann, 2004, §5.1
/// ("Closest-point computations"): §5.1.1 point–plane, §5.1.2 point–segment, §5.1.5
/// point–triangle, §5.1.9 segment–segment. The point–triangle query below classifies the
/// Voronoi region with signed areas instead of Ericson's dot-product minors (see there), and the
/// segment–segment query treats (nearly) parallel segments by their overlap (see there).
#pragma once

#include <cmath>

#include "vbd/core/types.hpp"

namespace vbd {

namespace detail {

/// Machine epsilon without <limits> (std::numeric_limits is not callable in device code
/// without --expt-relaxed-constexpr).
template <typename Real>
struct Epsilon;
template <>
struct Epsilon<float> {
  static constexpr float value = 1.1920928955078125e-7f;
};
template <>
struct Epsilon<double> {
  static constexpr double value = 2.220446049250313080847e-16;
};

template <typename Real>
VBD_HD constexpr Real min2(Real a, Real b) {
  return b < a ? b : a;
}
template <typename Real>
VBD_HD constexpr Real max2(Real a, Real b) {
  return a < b ? b : a;
}
/// Clamp to [0, 1]; NaN (never produced by the callers for finite input) maps to 0.
template <typename Real>
VBD_HD constexpr Real clamp01(Real x) {
  return x > Real(0) ? (x < Real(1) ? x : Real(1)) : Real(0);
}

/// Non-deduced context, so that `edge_edge_ccd(floats..., 0.1)` deduces Real from the vectors.
template <typename T>
struct TypeIdentity {
  using type = T;
};
template <typename T>
using identity_t = typename TypeIdentity<T>::type;

}  // namespace detail

// ---- point–plane ------------------------------------------------------------------------

/// Signed distance of p to the plane through `origin` with normal `normal` (any length):
///
///   d = (p − o) · n / ‖n‖        (Ericson §5.1.1)
///
/// Positive on the side n points to. A zero normal has no plane: the result is 0.
template <typename Real>
VBD_HD inline Real point_plane_signed_distance(const Vec3T<Real>& p, const Vec3T<Real>& origin,
                                               const Vec3T<Real>& normal) {
  using std::sqrt;
  const Real n2 = squared_norm(normal);
  if (!(n2 > Real(0))) return Real(0);
  return dot(p - origin, normal) / sqrt(n2);
}

/// Signed distance of p to the plane of triangle (a, b, c), normal n = (b − a) × (c − a)
/// (counter-clockwise a → b → c seen from the positive side). 0 for a degenerate triangle.
template <typename Real>
VBD_HD inline Real point_plane_signed_distance(const Vec3T<Real>& p, const Vec3T<Real>& a,
                                               const Vec3T<Real>& b, const Vec3T<Real>& c) {
  return point_plane_signed_distance(p, a, cross(b - a, c - a));
}

// ---- point–segment ----------------------------------------------------------------------

// Feature of a segment [a, b] the closest point lies on.
namespace edge_region {
inline constexpr int VERTEX_A = 0;  ///< t = 0
inline constexpr int VERTEX_B = 1;  ///< t = 1
inline constexpr int INTERIOR = 2;  ///< 0 < t < 1
}  // namespace edge_region

/// Result of point_edge_closest.
template <typename Real>
struct PointEdgeClosest {
  Vec3T<Real> point;      ///< closest point on the segment, a + t (b − a)
  Real t;                 ///< ∈ [0, 1]
  int region;             ///< edge_region::*
  Real squared_distance;  ///< ‖p − point‖²
};

/// Closest point of segment [a, b] to p (Ericson §5.1.2):
///
///   t = clamp((p − a) · (b − a) / ‖b − a‖², 0, 1),   x = a + t (b − a)
///
/// A zero-length segment is the point a (t = 0).
template <typename Real>
VBD_HD inline PointEdgeClosest<Real> point_edge_closest(const Vec3T<Real>& p, const Vec3T<Real>& a,
                                                        const Vec3T<Real>& b) {
  const Vec3T<Real> ab = b - a;
  const Real l2 = squared_norm(ab);
  const Real num = dot(p - a, ab);
  PointEdgeClosest<Real> r{};
  if (!(num > Real(0)) || !(l2 > Real(0))) {
    r.t = Real(0);
    r.region = edge_region::VERTEX_A;
    r.point = a;
  } else if (num >= l2) {
    r.t = Real(1);
    r.region = edge_region::VERTEX_B;
    r.point = b;
  } else {
    r.t = num / l2;  // 0 < num < l2: strictly inside (or rounds to an end)
    r.region = edge_region::INTERIOR;
    r.point = a + r.t * ab;
  }
  r.squared_distance = squared_norm(p - r.point);
  return r;
}

// ---- point–triangle ---------------------------------------------------------------------

// The 7 Voronoi regions of a triangle (a, b, c): where its closest point to p lies.
namespace triangle_region {
inline constexpr int VERTEX_A = 0;  ///< the vertex a: bary = (1, 0, 0)
inline constexpr int VERTEX_B = 1;  ///< the vertex b: bary = (0, 1, 0)
inline constexpr int VERTEX_C = 2;  ///< the vertex c: bary = (0, 0, 1)
inline constexpr int EDGE_AB = 3;   ///< interior of edge ab: bary[2] = 0
inline constexpr int EDGE_BC = 4;   ///< interior of edge bc: bary[0] = 0
inline constexpr int EDGE_CA = 5;   ///< interior of edge ca: bary[1] = 0
inline constexpr int FACE = 6;      ///< interior of the triangle: all three weights > 0
}  // namespace triangle_region

/// Result of point_triangle_closest.
template <typename Real>
struct PointTriangleClosest {
  Vec3T<Real> point;      ///< closest point, bary[0] a + bary[1] b + bary[2] c
  Real bary[3];           ///< barycentric weights: ≥ 0, sum 1
  int region;             ///< triangle_region::*
  Real squared_distance;  ///< ‖p − point‖²
};

namespace detail {

/// Candidate from segment (u, v), the triangle's edge `edge` (0: ab, 1: bc, 2: ca): stored in
/// `r` when `first` or closer than what `r` holds.
template <typename Real>
VBD_HD inline void triangle_edge_candidate(const Vec3T<Real>& p, const Vec3T<Real>& u,
                                           const Vec3T<Real>& v, int edge, bool first,
                                           PointTriangleClosest<Real>& r) {
  const PointEdgeClosest<Real> e = point_edge_closest(p, u, v);
  if (!first && !(e.squared_distance < r.squared_distance)) return;
  const int i0 = edge;                      // vertex index of u
  const int i1 = edge == 2 ? 0 : edge + 1;  // vertex index of v
  r.point = e.point;
  r.squared_distance = e.squared_distance;
  r.bary[0] = r.bary[1] = r.bary[2] = Real(0);
  r.bary[i0] = Real(1) - e.t;
  r.bary[i1] = e.t;
  if (e.region == edge_region::VERTEX_A)
    r.region = triangle_region::VERTEX_A + i0;
  else if (e.region == edge_region::VERTEX_B)
    r.region = triangle_region::VERTEX_A + i1;
  else
    r.region = triangle_region::EDGE_AB + edge;
}

}  // namespace detail

/// Closest point of triangle (a, b, c) to p, with its barycentric weights and Voronoi region.
///
/// With n = (b − a) × (c − a), the projection p' of p on the plane has barycentric weights
///
///   w_a = n · ((b − p) × (c − p)) / ‖n‖²,  w_b = n · ((c − p) × (a − p)) / ‖n‖²,
///   w_c = n · ((a − p) × (b − p)) / ‖n‖²,                    w_a + w_b + w_c = 1
///
/// (the components of p − p' along n cancel in each triple product). If all are ≥ 0, p' is the
/// closest point (face region) and the squared distance is ((p − x_k) · n)² / ‖n‖² for any
/// vertex x_k (the one of largest weight is used). Otherwise the minimizer of the convex
/// ‖p − x‖² over the triangle lies on its boundary, on an edge whose line separates p' from the
/// triangle: the edge opposite each vertex with w < 0 is a candidate, solved as a point–segment
/// query (Ericson §5.1.5 derives the same regions from dot-product minors). For thin triangles
/// the signed-area weights lose accuracy like 1/‖n‖, the minors like 1/‖n‖².
///
/// Degenerate triangles, ‖n‖² ≤ ε ℓ⁴ (ℓ the longest edge, ε the machine epsilon: zero area,
/// collinear or coincident vertices, sin of the smallest angle below ~√ε), are the union of
/// their edges, so the closest of the three edge segments is taken.
template <typename Real>
VBD_HD inline PointTriangleClosest<Real> point_triangle_closest(const Vec3T<Real>& p,
                                                                const Vec3T<Real>& a,
                                                                const Vec3T<Real>& b,
                                                                const Vec3T<Real>& c) {
  using Vec3 = Vec3T<Real>;
  const Vec3 ab = b - a;
  const Vec3 ac = c - a;
  const Vec3 n = cross(ab, ac);
  const Real n2 = squared_norm(n);
  const Real l2 =
      detail::max2(detail::max2(squared_norm(ab), squared_norm(ac)), squared_norm(c - b));

  PointTriangleClosest<Real> r{};
  bool edge[3] = {true, true, true};  // candidate edges ab, bc, ca
  if (n2 > detail::Epsilon<Real>::value * l2 * l2) {
    const Vec3 pa = a - p;
    const Vec3 pb = b - p;
    const Vec3 pc = c - p;
    const Real wa = dot(n, cross(pb, pc));
    const Real wb = dot(n, cross(pc, pa));
    const Real wc = dot(n, cross(pa, pb));
    if (wa >= Real(0) && wb >= Real(0) && wc >= Real(0)) {
      // Sum > 0: at least one weight is positive since their exact sum is n2 > 0; dividing by
      // the computed sum makes the weights sum to 1 to rounding.
      const Real inv = Real(1) / (wa + wb + wc);
      r.bary[0] = wa * inv;
      r.bary[1] = wb * inv;
      r.bary[2] = wc * inv;
      r.point = r.bary[0] * a + r.bary[1] * b + r.bary[2] * c;
      // Height over the plane from the vertex of largest weight, the nearest one to p' in
      // that sense: its rounding scales with ‖p − x_k‖ (and is 0 when p is on the vertex).
      const Vec3& pk = wa >= wb ? (wa >= wc ? pa : pc) : (wb >= wc ? pb : pc);
      const Real h = dot(pk, n);  // −(p − x_k) · n
      r.squared_distance = h * h / n2;
      // A weight that is exactly 0 puts p' on an edge (two: on a vertex).
      const int zero = (wa == Real(0) ? 1 : 0) | (wb == Real(0) ? 2 : 0) | (wc == Real(0) ? 4 : 0);
      constexpr int by_zeros[8] = {triangle_region::FACE,     triangle_region::EDGE_BC,
                                   triangle_region::EDGE_CA,  triangle_region::VERTEX_C,
                                   triangle_region::EDGE_AB,  triangle_region::VERTEX_B,
                                   triangle_region::VERTEX_A, triangle_region::FACE};
      r.region = by_zeros[zero];
      return r;
    }
    edge[0] = wc < Real(0);  // ab is opposite c
    edge[1] = wa < Real(0);  // bc is opposite a
    edge[2] = wb < Real(0);  // ca is opposite b
  }
  // Non-finite input can leave no candidate flagged: then all three are tried.
  if (!edge[0] && !edge[1] && !edge[2]) edge[0] = edge[1] = edge[2] = true;
  bool first = true;
  if (edge[0]) {
    detail::triangle_edge_candidate(p, a, b, 0, first, r);
    first = false;
  }
  if (edge[1]) {
    detail::triangle_edge_candidate(p, b, c, 1, first, r);
    first = false;
  }
  if (edge[2]) detail::triangle_edge_candidate(p, c, a, 2, first, r);
  return r;
}

/// Squared distance only (same computation).
template <typename Real>
VBD_HD inline Real point_triangle_squared_distance(const Vec3T<Real>& p, const Vec3T<Real>& a,
                                                   const Vec3T<Real>& b, const Vec3T<Real>& c) {
  return point_triangle_closest(p, a, b, c).squared_distance;
}

// ---- segment–segment --------------------------------------------------------------------

/// Result of edge_edge_closest.
template <typename Real>
struct EdgeEdgeClosest {
  Real s;                 ///< parameter on [p0, p1], ∈ [0, 1]: pa = p0 + s (p1 − p0)
  Real t;                 ///< parameter on [q0, q1], ∈ [0, 1]: pb = q0 + t (q1 − q0)
  Vec3T<Real> pa;         ///< closest point on the first segment
  Vec3T<Real> pb;         ///< closest point on the second segment
  Real squared_distance;  ///< ‖pa − pb‖²
  bool parallel;          ///< the segments were treated as parallel (or one is a point)
};

/// Closest points of segments [p0, p1] and [q0, q1] (Ericson §5.1.9). With d₁ = p1 − p0,
/// d₂ = q1 − q0, r = p0 − q0 and
///
///   a = d₁·d₁,  e = d₂·d₂,  b = d₁·d₂,  c = d₁·r,  f = d₂·r,  D = a e − b² = ‖d₁ × d₂‖² ≥ 0,
///
/// the lines' closest parameters are s = (b f − c e)/D, t = (b s + f)/e. s is clamped to
/// [0, 1]; t is recomputed for that s and, if outside [0, 1], clamped, and s is recomputed for
/// that t, s = clamp((b t − c)/a). Each step is the exact minimizer of the convex ‖pa − pb‖²
/// along a face of [0, 1]² where the previous one left the square, which makes the result the
/// global minimizer (the KKT conditions hold; Ericson §5.1.9).
///
/// Parallel: when D ≤ ε a e (the sine of the angle below ~√ε) the lines' solution is
/// ill-conditioned and every s of the overlap has the same distance: s is taken at the middle
/// of the overlap of [0, 1] with the projection of [q0, q1] on the first line (or at its
/// nearest end if they do not overlap), then t and s follow as above. The distance error this
/// choice makes for nearly parallel segments is at most D/e·δs² ≤ ε a, at the rounding level
/// of the lines' solution itself.
///
/// A zero-length segment is a point: the query becomes point–segment (both points: their
/// distance).
template <typename Real>
VBD_HD inline EdgeEdgeClosest<Real> edge_edge_closest(const Vec3T<Real>& p0, const Vec3T<Real>& p1,
                                                      const Vec3T<Real>& q0,
                                                      const Vec3T<Real>& q1) {
  using Vec3 = Vec3T<Real>;
  const Vec3 d1 = p1 - p0;
  const Vec3 d2 = q1 - q0;
  const Vec3 rr = p0 - q0;
  const Real a = squared_norm(d1);
  const Real e = squared_norm(d2);
  const Real f = dot(d2, rr);

  EdgeEdgeClosest<Real> out{};
  Real s = Real(0);
  Real t = Real(0);
  out.parallel = false;
  if (!(a > Real(0)) && !(e > Real(0))) {
    out.parallel = true;  // two points
  } else if (!(a > Real(0))) {
    out.parallel = true;  // first segment is a point: closest point of [q0, q1] to p0
    t = detail::clamp01(f / e);
  } else {
    const Real c = dot(d1, rr);
    if (!(e > Real(0))) {
      out.parallel = true;  // second segment is a point
      s = detail::clamp01(-c / a);
    } else {
      const Real b = dot(d1, d2);
      const Real denom = a * e - b * b;
      if (denom > detail::Epsilon<Real>::value * a * e) {
        s = detail::clamp01((b * f - c * e) / denom);
      } else {
        out.parallel = true;
        // q0 and q1 project on the first line at −c/a and (b − c)/a.
        const Real s0 = -c / a;
        const Real s1 = (b - c) / a;
        const Real lo = detail::max2(Real(0), detail::min2(s0, s1));
        const Real hi = detail::min2(Real(1), detail::max2(s0, s1));
        s = detail::clamp01(Real(0.5) * (lo + hi));
      }
      t = (b * s + f) / e;
      if (t < Real(0)) {
        t = Real(0);
        s = detail::clamp01(-c / a);
      } else if (t > Real(1)) {
        t = Real(1);
        s = detail::clamp01((b - c) / a);
      }
    }
  }
  out.s = s;
  out.t = t;
  out.pa = p0 + s * d1;
  out.pb = q0 + t * d2;
  out.squared_distance = squared_norm(out.pa - out.pb);
  return out;
}

/// Squared distance only (same computation).
template <typename Real>
VBD_HD inline Real edge_edge_squared_distance(const Vec3T<Real>& p0, const Vec3T<Real>& p1,
                                              const Vec3T<Real>& q0, const Vec3T<Real>& q1) {
  return edge_edge_closest(p0, p1, q0, q1).squared_distance;
}

}  // namespace vbd
