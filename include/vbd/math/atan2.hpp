/// \file
/// atan2 by argument reduction and a polynomial: branch free (selects only, so a loop over it
/// vectorizes), inlinable, and within a few ulps of std::atan2 for finite arguments.
///
/// Reduction. With a = |x|, b = |y|, t = min(a, b)/max(a, b) ∈ [0, 1]; for t > tan(π/8) the
/// identity atan t = π/4 + atan((t − 1)/(t + 1)) maps t into [−tan(π/8), tan(π/8)]. There
///   atan t = t + t³ g(t²),
/// with g the polynomial interpolating (atan √u − √u)/u^{3/2} at Chebyshev nodes of
/// u ∈ [0, tan²(π/8)] (degree 10 for double: relative error of the reduced atan 7e-18; degree 4
/// for float: 2.3e-9; coefficients from scripts/atan_coefficients.py in 60-digit arithmetic).
/// Then atan(b/a) = π/2 − atan(a/b) when b > a, and the quadrant follows from the signs:
/// π − r for a negative sign bit of x (so x = −0 gives π like std::atan2), and the sign of y.
///
/// Special values: atan2(±0, +0) = ±0, atan2(±0, −0) = ±π (as std::atan2); a NaN argument gives
/// NaN. Infinite arguments are not supported (atan2(∞, ∞) is NaN here, π/4 for std::atan2), nor
/// magnitudes above half the largest finite value (the reduction forms |x| + |y|).
#pragma once

#include <cmath>
#include <cstddef>
#include <utility>

#include "vbd/core/macros.hpp"

namespace vbd {

namespace detail {
template <typename Real>
struct Atan2Poly;
template <>
struct Atan2Poly<double> {
  static constexpr int N = 11;
  /// a function-local array: usable in CUDA device code, unlike a static data member
  VBD_HD static constexpr double coef(int k) {
    constexpr double c[N] = {-0.3333333333333333,  0.1999999999999552,
                             -0.14285714284666542, 0.11111111015256361,
                             -0.09090904578123903, 0.07692183190826087,
                             -0.06664511447381948, 0.0585814891280221,
                             -0.0508544973794026,  0.03923165829558719,
                             -0.01917688711906226};
    return c[k];
  }
};
template <>
struct Atan2Poly<float> {
  static constexpr int N = 5;
  VBD_HD static constexpr float coef(int k) {
    constexpr float c[N] = {-0.3333333176116852f, 0.19999540483648964f, -0.1426395559798464f,
                            0.10743731490791084f, -0.06451928208121749f};
    return c[k];
  }
};

/// Σ_k c_k u^k by Horner's rule, written out (a fold, no loop): a loop here would be an inner
/// loop of the caller's vectorized loop, which blocks its if-conversion.
template <typename Real, std::size_t... K>
VBD_HD VBD_FORCE_INLINE Real horner(Real u, std::index_sequence<K...>) {
  using P = Atan2Poly<Real>;
  Real p = Real(0);
  ((p = p * u + P::coef(P::N - 1 - int(K))), ...);
  return p;
}
}  // namespace detail

/// atan2(y, x) in [−π, π] for Real = float or double, within a few ulps of std::atan2; finite
/// arguments of magnitude up to half the largest finite value only (see the top of this file).
template <typename Real>
VBD_HD VBD_FORCE_INLINE Real atan2_poly(Real y, Real x) {
  using std::abs;
  using std::copysign;
  constexpr Real PI = Real(3.14159265358979323846);
  constexpr Real TAN_PI_8 = Real(0.41421356237309504880);
  // Every candidate is computed and then selected (no conditional arithmetic), so the
  // function if-converts inside vectorized loops.
  const Real a = abs(x), b = abs(y);
  const bool swap = b > a;
  const Real num = swap ? a : b;
  const Real den = swap ? b : a;
  const bool big = num > TAN_PI_8 * den;
  const Real n2 = big ? num - den : num;
  const Real d2 = big ? num + den : den;
  // d2 = 0 only when x = y = 0 (then n2 = 0 and t = 0); a NaN d2 gives a NaN t
  const Real t = n2 / (d2 == Real(0) ? Real(1) : d2);
  const Real u = t * t;
  using P = detail::Atan2Poly<Real>;
  const Real p = detail::horner<Real>(u, std::make_index_sequence<P::N>{});
  const Real r0 = t + (t * u) * p;
  const Real r1 = big ? r0 + Real(0.25) * PI : r0;
  const Real r2 = swap ? Real(0.5) * PI - r1 : r1;
  // the sign bit of x (x = −0 included) through copysign, which vectorizes (signbit does not)
  const Real r = copysign(Real(1), x) < Real(0) ? PI - r2 : r2;
  return copysign(r, y);
}

}  // namespace vbd
