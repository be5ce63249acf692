/// \file
/// Small fixed-size vector and matrix types used by the energies and the solver.
///
/// They are plain aggregates (no constructors that allocate, no virtuals) so they can be used
/// in device code (VBD_HD) and in hot loops. Matrices are stored row major: m[r][c].
#pragma once

#include <cmath>
#include <cstdint>

#include "vbd/core/macros.hpp"

namespace vbd {

/// Index of a vertex, element, body or other item (signed 32-bit).
using Index = std::int32_t;

/// A vector of N scalars of type Real; an aggregate, as in `Vec3d v{{1.0, 2.0, 3.0}}`.
template <typename Real, int N>
struct Vec {
  Real v[N];  ///< the components
  /// Component i, in [0, N) (unchecked).
  ///@{
  VBD_HD constexpr Real& operator[](int i) { return v[i]; }
  VBD_HD constexpr const Real& operator[](int i) const { return v[i]; }
  ///@}
  /// The zero vector.
  VBD_HD static constexpr Vec zero() {
    Vec r{};
    for (int i = 0; i < N; ++i) r.v[i] = Real(0);
    return r;
  }
};

/// A 2-vector of Real.
template <typename Real>
using Vec2T = Vec<Real, 2>;
/// A 3-vector of Real.
template <typename Real>
using Vec3T = Vec<Real, 3>;

/// An R×C matrix of Real, stored row major; an aggregate, as in
/// `Mat<double, 2, 2> a{{{1.0, 0.0}, {0.0, 1.0}}}`.
template <typename Real, int R, int C>
struct Mat {
  Real m[R][C];  ///< the entries: m[r][c] is row r, column c
  /// Entry (r, c): row r in [0, R), column c in [0, C) (unchecked).
  ///@{
  VBD_HD constexpr Real& operator()(int r, int c) { return m[r][c]; }
  VBD_HD constexpr const Real& operator()(int r, int c) const { return m[r][c]; }
  ///@}
  /// The zero matrix.
  VBD_HD static constexpr Mat zero() {
    Mat a{};
    for (int r = 0; r < R; ++r)
      for (int c = 0; c < C; ++c) a.m[r][c] = Real(0);
    return a;
  }
  /// The identity matrix (square matrices only).
  VBD_HD static constexpr Mat identity() {
    static_assert(R == C, "identity needs a square matrix");
    Mat a = zero();
    for (int r = 0; r < R; ++r) a.m[r][r] = Real(1);
    return a;
  }
  /// Column c, in [0, C).
  VBD_HD constexpr Vec<Real, R> col(int c) const {
    Vec<Real, R> v{};
    for (int r = 0; r < R; ++r) v[r] = m[r][c];
    return v;
  }
  /// Row r, in [0, R).
  VBD_HD constexpr Vec<Real, C> row(int r) const {
    Vec<Real, C> v{};
    for (int c = 0; c < C; ++c) v[c] = m[r][c];
    return v;
  }
  /// Sets column c, in [0, C), to v.
  VBD_HD constexpr void set_col(int c, const Vec<Real, R>& v) {
    for (int r = 0; r < R; ++r) m[r][c] = v[r];
  }
};

/// A 3×3 matrix of Real.
template <typename Real>
using Mat3T = Mat<Real, 3, 3>;
/// A 2×2 matrix of Real.
template <typename Real>
using Mat2T = Mat<Real, 2, 2>;

// ---- vector arithmetic ------------------------------------------------------------------
/// The sum a + b.
template <typename Real, int N>
VBD_HD constexpr Vec<Real, N> operator+(const Vec<Real, N>& a, const Vec<Real, N>& b) {
  Vec<Real, N> r{};
  for (int i = 0; i < N; ++i) r[i] = a[i] + b[i];
  return r;
}
/// The difference a − b.
template <typename Real, int N>
VBD_HD constexpr Vec<Real, N> operator-(const Vec<Real, N>& a, const Vec<Real, N>& b) {
  Vec<Real, N> r{};
  for (int i = 0; i < N; ++i) r[i] = a[i] - b[i];
  return r;
}
/// The negation −a.
template <typename Real, int N>
VBD_HD constexpr Vec<Real, N> operator-(const Vec<Real, N>& a) {
  Vec<Real, N> r{};
  for (int i = 0; i < N; ++i) r[i] = -a[i];
  return r;
}
/// a scaled by s.
template <typename Real, int N>
VBD_HD constexpr Vec<Real, N> operator*(Real s, const Vec<Real, N>& a) {
  Vec<Real, N> r{};
  for (int i = 0; i < N; ++i) r[i] = s * a[i];
  return r;
}
/// a scaled by s (the same as s a).
template <typename Real, int N>
VBD_HD constexpr Vec<Real, N> operator*(const Vec<Real, N>& a, Real s) {
  return s * a;
}
/// a += b; returns a.
template <typename Real, int N>
VBD_HD constexpr Vec<Real, N>& operator+=(Vec<Real, N>& a, const Vec<Real, N>& b) {
  for (int i = 0; i < N; ++i) a[i] += b[i];
  return a;
}
/// a -= b; returns a.
template <typename Real, int N>
VBD_HD constexpr Vec<Real, N>& operator-=(Vec<Real, N>& a, const Vec<Real, N>& b) {
  for (int i = 0; i < N; ++i) a[i] -= b[i];
  return a;
}
/// a *= s; returns a.
template <typename Real, int N>
VBD_HD constexpr Vec<Real, N>& operator*=(Vec<Real, N>& a, Real s) {
  for (int i = 0; i < N; ++i) a[i] *= s;
  return a;
}
/// The dot product a · b.
template <typename Real, int N>
VBD_HD constexpr Real dot(const Vec<Real, N>& a, const Vec<Real, N>& b) {
  Real s = Real(0);
  for (int i = 0; i < N; ++i) s += a[i] * b[i];
  return s;
}
/// ‖a‖² = a · a.
template <typename Real, int N>
VBD_HD constexpr Real squared_norm(const Vec<Real, N>& a) {
  return dot(a, a);
}
/// The Euclidean norm ‖a‖.
template <typename Real, int N>
VBD_HD inline Real norm(const Vec<Real, N>& a) {
  using std::sqrt;
  return sqrt(dot(a, a));
}
/// The cross product a × b.
template <typename Real>
VBD_HD constexpr Vec3T<Real> cross(const Vec3T<Real>& a, const Vec3T<Real>& b) {
  return Vec3T<Real>{{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                      a[0] * b[1] - a[1] * b[0]}};
}
/// True when every component is finite (no infinity, no NaN).
template <typename Real, int N>
VBD_HD inline bool all_finite(const Vec<Real, N>& a) {
  using std::isfinite;
  for (int i = 0; i < N; ++i)
    if (!isfinite(a[i])) return false;
  return true;
}

// ---- matrix arithmetic ------------------------------------------------------------------
/// The sum a + b.
template <typename Real, int R, int C>
VBD_HD constexpr Mat<Real, R, C> operator+(const Mat<Real, R, C>& a, const Mat<Real, R, C>& b) {
  Mat<Real, R, C> o{};
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) o.m[r][c] = a.m[r][c] + b.m[r][c];
  return o;
}
/// The difference a − b.
template <typename Real, int R, int C>
VBD_HD constexpr Mat<Real, R, C> operator-(const Mat<Real, R, C>& a, const Mat<Real, R, C>& b) {
  Mat<Real, R, C> o{};
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) o.m[r][c] = a.m[r][c] - b.m[r][c];
  return o;
}
/// a scaled by s.
template <typename Real, int R, int C>
VBD_HD constexpr Mat<Real, R, C> operator*(Real s, const Mat<Real, R, C>& a) {
  Mat<Real, R, C> o{};
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) o.m[r][c] = s * a.m[r][c];
  return o;
}
/// a += b; returns a.
template <typename Real, int R, int C>
VBD_HD constexpr Mat<Real, R, C>& operator+=(Mat<Real, R, C>& a, const Mat<Real, R, C>& b) {
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) a.m[r][c] += b.m[r][c];
  return a;
}
/// a -= b; returns a.
template <typename Real, int R, int C>
VBD_HD constexpr Mat<Real, R, C>& operator-=(Mat<Real, R, C>& a, const Mat<Real, R, C>& b) {
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) a.m[r][c] -= b.m[r][c];
  return a;
}
/// The matrix product a b (R×K times K×C).
template <typename Real, int R, int K, int C>
VBD_HD constexpr Mat<Real, R, C> operator*(const Mat<Real, R, K>& a, const Mat<Real, K, C>& b) {
  Mat<Real, R, C> o{};
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) {
      Real s = Real(0);
      for (int k = 0; k < K; ++k) s += a.m[r][k] * b.m[k][c];
      o.m[r][c] = s;
    }
  return o;
}
/// The matrix–vector product a x.
template <typename Real, int R, int C>
VBD_HD constexpr Vec<Real, R> operator*(const Mat<Real, R, C>& a, const Vec<Real, C>& x) {
  Vec<Real, R> o{};
  for (int r = 0; r < R; ++r) {
    Real s = Real(0);
    for (int c = 0; c < C; ++c) s += a.m[r][c] * x[c];
    o[r] = s;
  }
  return o;
}
/// The transpose aᵀ.
template <typename Real, int R, int C>
VBD_HD constexpr Mat<Real, C, R> transpose(const Mat<Real, R, C>& a) {
  Mat<Real, C, R> o{};
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) o.m[c][r] = a.m[r][c];
  return o;
}
/// a bᵀ
template <typename Real, int R, int C>
VBD_HD constexpr Mat<Real, R, C> outer(const Vec<Real, R>& a, const Vec<Real, C>& b) {
  Mat<Real, R, C> o{};
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) o.m[r][c] = a[r] * b[c];
  return o;
}
/// a += s u wᵀ, the rank-one update used by every energy's Hessian block.
template <typename Real, int R, int C>
VBD_HD constexpr void add_outer(Mat<Real, R, C>& a, Real s, const Vec<Real, R>& u,
                                const Vec<Real, C>& w) {
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) a.m[r][c] += s * u[r] * w[c];
}
/// a += s I.
template <typename Real, int N>
VBD_HD constexpr void add_diagonal(Mat<Real, N, N>& a, Real s) {
  for (int i = 0; i < N; ++i) a.m[i][i] += s;
}
/// The Frobenius inner product Σ_rc a_rc b_rc = tr(aᵀ b).
template <typename Real, int R, int C>
VBD_HD constexpr Real frobenius_dot(const Mat<Real, R, C>& a, const Mat<Real, R, C>& b) {
  Real s = Real(0);
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) s += a.m[r][c] * b.m[r][c];
  return s;
}
/// The trace Σ_i a_ii.
template <typename Real, int N>
VBD_HD constexpr Real trace(const Mat<Real, N, N>& a) {
  Real s = Real(0);
  for (int i = 0; i < N; ++i) s += a.m[i][i];
  return s;
}
/// True when every entry is finite (no infinity, no NaN).
template <typename Real, int R, int C>
VBD_HD inline bool all_finite(const Mat<Real, R, C>& a) {
  using std::isfinite;
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c)
      if (!isfinite(a.m[r][c])) return false;
  return true;
}

/// Cast between scalar types (rest data is computed in double, used in float or double).
template <typename To, typename From, int N>
VBD_HD constexpr Vec<To, N> cast(const Vec<From, N>& a) {
  Vec<To, N> o{};
  for (int i = 0; i < N; ++i) o[i] = static_cast<To>(a[i]);
  return o;
}
/// The same for a matrix.
template <typename To, typename From, int R, int C>
VBD_HD constexpr Mat<To, R, C> cast(const Mat<From, R, C>& a) {
  Mat<To, R, C> o{};
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) o.m[r][c] = static_cast<To>(a.m[r][c]);
  return o;
}

/// Double and float 3-vectors and 3×3 matrices.
///@{
using Vec3d = Vec3T<double>;
using Vec3f = Vec3T<float>;
using Mat3d = Mat3T<double>;
using Mat3f = Mat3T<float>;
///@}

}  // namespace vbd
