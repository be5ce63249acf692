/// \file
/// Small dense kernels: 2×2/3×3 determinants, adjugate solves, symmetric eigen-decomposition
/// and PSD projection. All allocation free and usable in device code.
#pragma once

#include <cmath>

#include "vbd/core/types.hpp"

namespace vbd {

/// det a of a 3×3 matrix.
template <typename Real>
VBD_HD constexpr Real determinant(const Mat3T<Real>& a) {
  return a.m[0][0] * (a.m[1][1] * a.m[2][2] - a.m[1][2] * a.m[2][1]) -
         a.m[0][1] * (a.m[1][0] * a.m[2][2] - a.m[1][2] * a.m[2][0]) +
         a.m[0][2] * (a.m[1][0] * a.m[2][1] - a.m[1][1] * a.m[2][0]);
}
/// det a of a 2×2 matrix.
template <typename Real>
VBD_HD constexpr Real determinant(const Mat2T<Real>& a) {
  return a.m[0][0] * a.m[1][1] - a.m[0][1] * a.m[1][0];
}

/// Cofactor matrix: ∂det(F)/∂F. Its columns are f1×f2, f2×f0, f0×f1 (f_k the columns of F).
template <typename Real>
VBD_HD constexpr Mat3T<Real> cofactor(const Mat3T<Real>& a) {
  Mat3T<Real> c{};
  c.m[0][0] = a.m[1][1] * a.m[2][2] - a.m[1][2] * a.m[2][1];
  c.m[0][1] = a.m[1][2] * a.m[2][0] - a.m[1][0] * a.m[2][2];
  c.m[0][2] = a.m[1][0] * a.m[2][1] - a.m[1][1] * a.m[2][0];
  c.m[1][0] = a.m[0][2] * a.m[2][1] - a.m[0][1] * a.m[2][2];
  c.m[1][1] = a.m[0][0] * a.m[2][2] - a.m[0][2] * a.m[2][0];
  c.m[1][2] = a.m[0][1] * a.m[2][0] - a.m[0][0] * a.m[2][1];
  c.m[2][0] = a.m[0][1] * a.m[1][2] - a.m[0][2] * a.m[1][1];
  c.m[2][1] = a.m[0][2] * a.m[1][0] - a.m[0][0] * a.m[1][2];
  c.m[2][2] = a.m[0][0] * a.m[1][1] - a.m[0][1] * a.m[1][0];
  return c;
}

/// Inverse through the adjugate; the caller checks the determinant first.
template <typename Real>
VBD_HD constexpr Mat3T<Real> inverse(const Mat3T<Real>& a, Real det) {
  const Mat3T<Real> c = cofactor(a);
  const Real s = Real(1) / det;
  Mat3T<Real> o{};
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) o.m[r][k] = s * c.m[k][r];
  return o;
}
/// The same with det a computed here. Unchecked: a singular a gives infinities or NaN.
template <typename Real>
VBD_HD constexpr Mat3T<Real> inverse(const Mat3T<Real>& a) {
  return inverse(a, determinant(a));
}
/// The 2×2 inverse through the adjugate. Unchecked: a singular a gives infinities or NaN.
template <typename Real>
VBD_HD constexpr Mat2T<Real> inverse(const Mat2T<Real>& a) {
  const Real s = Real(1) / determinant(a);
  Mat2T<Real> o{};
  o.m[0][0] = s * a.m[1][1];
  o.m[0][1] = -s * a.m[0][1];
  o.m[1][0] = -s * a.m[1][0];
  o.m[1][1] = s * a.m[0][0];
  return o;
}

/// Solves H dx = f with the adjugate of a symmetric 3×3 H. Returns false (dx untouched) when
/// H is numerically singular: ‖adj H‖_F <= eps ‖H‖_F² (rank <= 1) or
/// |det H| <= eps · ‖H‖_F · ‖adj H‖_F, i.e. (up to a factor of order one) when
/// |λ_min| / |λ_max| <= eps. This is the scale-free form of docs/method.md §2's
/// |det H| <= ε test; unlike |det H| <= eps ‖H‖³ it accepts well-posed but anisotropic blocks
/// (a stiff spring or contact on a light vertex: λ_max/λ_min ~ 1e6).
template <typename Real>
VBD_HD inline bool solve_symmetric3(const Mat3T<Real>& H, const Vec3T<Real>& f, Real eps,
                                    Vec3T<Real>& dx) {
  const Real a00 = H.m[1][1] * H.m[2][2] - H.m[1][2] * H.m[2][1];
  const Real a01 = H.m[0][2] * H.m[2][1] - H.m[0][1] * H.m[2][2];
  const Real a02 = H.m[0][1] * H.m[1][2] - H.m[0][2] * H.m[1][1];
  const Real a11 = H.m[0][0] * H.m[2][2] - H.m[0][2] * H.m[2][0];
  const Real a12 = H.m[0][2] * H.m[1][0] - H.m[0][0] * H.m[1][2];
  const Real a22 = H.m[0][0] * H.m[1][1] - H.m[0][1] * H.m[1][0];
  const Real det = H.m[0][0] * a00 + H.m[1][0] * a01 + H.m[2][0] * a02;
  if (eps > Real(0)) {
    const Real n2 = frobenius_dot(H, H);
    const Real adj2 =
        a00 * a00 + a11 * a11 + a22 * a22 + Real(2) * (a01 * a01 + a02 * a02 + a12 * a12);
    // rank <= 1 (adj ≈ 0, so the first test alone would compare roundoff with roundoff)
    if (!(adj2 > eps * eps * n2 * n2)) return false;
    if (!(det * det > eps * eps * n2 * adj2)) return false;  // also false for NaN
  } else if (!(det > Real(0)) || !(Real(1) / det - Real(1) / det == Real(0))) {
    // eps = 0 (H known to be positive definite): a det that is not positive is rounding
    // garbage, one whose inverse overflows is too small to use
    return false;
  }
  const Real s = Real(1) / det;
  // adj(H) is symmetric because H is.
  dx[0] = s * (a00 * f[0] + a01 * f[1] + a02 * f[2]);
  dx[1] = s * (a01 * f[0] + a11 * f[1] + a12 * f[2]);
  dx[2] = s * (a02 * f[0] + a12 * f[1] + a22 * f[2]);
  return true;
}

/// Eigen-decomposition of a symmetric 3×3 matrix by cyclic Jacobi rotations:
/// A = Q diag(w) Qᵀ, columns of Q are the eigenvectors. Converges to working precision in a
/// handful of sweeps; robust for repeated eigenvalues.
template <typename Real>
VBD_HD inline void symmetric_eigen3(const Mat3T<Real>& A, Vec3T<Real>& w, Mat3T<Real>& Q) {
  using std::abs;
  using std::sqrt;
  Mat3T<Real> a = A;
  Q = Mat3T<Real>::identity();
  for (int sweep = 0; sweep < 12; ++sweep) {
    const Real off = a.m[0][1] * a.m[0][1] + a.m[0][2] * a.m[0][2] + a.m[1][2] * a.m[1][2];
    const Real diag = a.m[0][0] * a.m[0][0] + a.m[1][1] * a.m[1][1] + a.m[2][2] * a.m[2][2];
    // Scale-free stop (no absolute floor, so tiny matrices are still diagonalized); the
    // float threshold is larger so that diag · threshold does not underflow.
    if (off <= diag * (sizeof(Real) == 4 ? Real(1e-14) : Real(1e-32))) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        const Real apq = a.m[p][q];
        if (apq == Real(0)) continue;
        const Real theta = (a.m[q][q] - a.m[p][p]) / (Real(2) * apq);
        const Real t = (theta >= Real(0) ? Real(1) : Real(-1)) /
                       (abs(theta) + sqrt(theta * theta + Real(1)));
        const Real c = Real(1) / sqrt(t * t + Real(1));
        const Real s = t * c;
        for (int k = 0; k < 3; ++k) {  // A ← A J
          const Real akp = a.m[k][p], akq = a.m[k][q];
          a.m[k][p] = c * akp - s * akq;
          a.m[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {  // A ← Jᵀ A
          const Real apk = a.m[p][k], aqk = a.m[q][k];
          a.m[p][k] = c * apk - s * aqk;
          a.m[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {  // Q ← Q J
          const Real qkp = Q.m[k][p], qkq = Q.m[k][q];
          Q.m[k][p] = c * qkp - s * qkq;
          Q.m[k][q] = s * qkp + c * qkq;
        }
      }
  }
  w = Vec3T<Real>{{a.m[0][0], a.m[1][1], a.m[2][2]}};
}

/// True when every principal minor of the symmetric A is >= 0, which is exactly A ⪰ 0.
/// A few multiplies: lets project_psd skip its eigen-solve for blocks that are already PSD.
template <typename Real>
VBD_HD inline bool is_psd3(const Mat3T<Real>& A) {
  const Real m01 = A.m[0][0] * A.m[1][1] - A.m[0][1] * A.m[1][0];
  const Real m02 = A.m[0][0] * A.m[2][2] - A.m[0][2] * A.m[2][0];
  const Real m12 = A.m[1][1] * A.m[2][2] - A.m[1][2] * A.m[2][1];
  return A.m[0][0] >= Real(0) && A.m[1][1] >= Real(0) && A.m[2][2] >= Real(0) &&
         m01 >= Real(0) && m02 >= Real(0) && m12 >= Real(0) && determinant(A) >= Real(0);
}

/// Projects a symmetric 3×3 matrix onto the PSD cone (negative eigenvalues clamped to 0).
template <typename Real>
VBD_HD inline Mat3T<Real> project_psd(const Mat3T<Real>& A) {
  if (is_psd3(A)) return A;
  Vec3T<Real> w;
  Mat3T<Real> Q;
  symmetric_eigen3(A, w, Q);
  if (w[0] >= Real(0) && w[1] >= Real(0) && w[2] >= Real(0)) return A;
  Mat3T<Real> o = Mat3T<Real>::zero();
  for (int k = 0; k < 3; ++k)
    if (w[k] > Real(0)) add_outer(o, w[k], Q.col(k), Q.col(k));
  return o;
}

/// Symmetric 3×3 accumulator holding the six distinct entries: rank-one updates cost six
/// multiply-adds instead of nine. The vertex-centric element kernels sum an incident
/// element's block into it and the solver expands it once per vertex.
template <typename Real>
struct SymMat3T {
  /// The entries: diagonal xx, yy, zz and off-diagonal xy = yx, xz = zx, yz = zy.
  ///@{
  Real xx, yy, zz, xy, xz, yz;
  ///@}
  /// The zero matrix.
  VBD_HD static constexpr SymMat3T zero() {
    return {Real(0), Real(0), Real(0), Real(0), Real(0), Real(0)};
  }
};
/// a += s u uᵀ
template <typename Real>
VBD_HD constexpr void add_outer(SymMat3T<Real>& a, Real s, const Vec3T<Real>& u) {
  const Real s0 = s * u[0], s1 = s * u[1], s2 = s * u[2];
  a.xx += s0 * u[0];
  a.yy += s1 * u[1];
  a.zz += s2 * u[2];
  a.xy += s0 * u[1];
  a.xz += s0 * u[2];
  a.yz += s1 * u[2];
}
/// a += s I.
template <typename Real>
VBD_HD constexpr void add_diagonal(SymMat3T<Real>& a, Real s) {
  a.xx += s;
  a.yy += s;
  a.zz += s;
}
/// f += (fx, fy, fz) and a += the symmetric block (xx, yy, zz, xy, xz, yz): the scalar sums of a
/// vectorized record loop (an `omp simd` reduction takes scalars, not structs) added back.
template <typename Real>
VBD_HD constexpr void add_sums(Vec3T<Real>& f, SymMat3T<Real>& a, Real fx, Real fy, Real fz,
                               Real xx, Real yy, Real zz, Real xy, Real xz, Real yz) {
  f[0] += fx;
  f[1] += fy;
  f[2] += fz;
  a.xx += xx;
  a.yy += yy;
  a.zz += zz;
  a.xy += xy;
  a.xz += xz;
  a.yz += yz;
}
/// H += a (all nine entries).
template <typename Real>
VBD_HD constexpr void add_to(Mat3T<Real>& H, const SymMat3T<Real>& a) {
  H.m[0][0] += a.xx;
  H.m[1][1] += a.yy;
  H.m[2][2] += a.zz;
  H.m[0][1] += a.xy;
  H.m[1][0] += a.xy;
  H.m[0][2] += a.xz;
  H.m[2][0] += a.xz;
  H.m[1][2] += a.yz;
  H.m[2][1] += a.yz;
}

/// [c]× such that [c]× u = c × u.
template <typename Real>
VBD_HD constexpr Mat3T<Real> cross_matrix(const Vec3T<Real>& c) {
  Mat3T<Real> o{};
  o.m[0][0] = Real(0);
  o.m[0][1] = -c[2];
  o.m[0][2] = c[1];
  o.m[1][0] = c[2];
  o.m[1][1] = Real(0);
  o.m[1][2] = -c[0];
  o.m[2][0] = -c[1];
  o.m[2][1] = c[0];
  o.m[2][2] = Real(0);
  return o;
}

}  // namespace vbd
