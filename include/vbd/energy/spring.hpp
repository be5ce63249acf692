/// \file
/// Linear spring between two vertices.
///
///   E = ½ k (l − L)²,  l = ‖x₀ − x₁‖,  d = (x₀ − x₁)/l
///   ∂E/∂x₀ = k (l − L) d = −∂E/∂x₁
///   ∂²E/∂x₀² = k [ d dᵀ + (1 − L/l)(I − d dᵀ) ] = −∂²E/∂x₀∂x₁
///
/// The transverse term is negative for a compressed spring (l < L); the PSD option drops it
/// (clamps 1 − L/l at 0), which is the exact projection of this block.
#pragma once

#include <cmath>

#include "vbd/core/types.hpp"

namespace vbd {

/// Linear spring element (see the header comment); RealT is float or double.
template <typename RealT>
struct Spring {
  using Real = RealT;                            ///< scalar type
  using Vec3 = Vec3T<Real>;                      ///< 3-vector of Real
  using Mat3 = Mat3T<Real>;                      ///< 3×3 matrix of Real
  static constexpr int VERTICES = 2;             ///< vertices per element
  static constexpr const char* NAME = "spring";  ///< type name in messages
  static constexpr bool RIGID_INVARIANT = true;  ///< traits.hpp

  /// One spring.
  struct Element {
    Index v[2];        ///< the two end vertices (model numbering)
    Real rest_length;  ///< L, m
    Real k;  ///< stiffness, N/m
    Real k_d;          ///< Rayleigh damping, s
  };

  /// ½ k (l − L)², J.
  VBD_HD static Real energy(const Element& e, const Vec3* x) {
    const Real s = norm(x[0] - x[1]) - e.rest_length;
    return Real(0.5) * e.k * s * s;
  }

  /// g[0] = k (l − L) d = −g[1], N; both zero for coincident ends.
  VBD_HD static void gradient(const Element& e, const Vec3* x, Vec3* g) {
    const Vec3 d = x[0] - x[1];
    const Real l = norm(d);
    const Real c = l > Real(0) ? e.k * (l - e.rest_length) / l : Real(0);
    g[0] = c * d;
    g[1] = -(c * d);
  }

  /// ∂²E/∂x₀² (= ∂²E/∂x₁²), N/m; PROJECT clamps 1 − L/l at 0 (PSD). Coincident ends give k I.
  template <bool PROJECT = false>
  VBD_HD static Mat3 diagonal_block(const Element& e, const Vec3* x) {
    const Vec3 d = x[0] - x[1];
    const Real l2 = squared_norm(d);
    Mat3 H = Mat3::zero();
    if (l2 <= Real(0)) {
      // Coincident ends: the direction is undefined; the isotropic limit k I keeps the block
      // invertible and is the PSD choice.
      add_diagonal(H, e.k);
      return H;
    }
    using std::sqrt;
    const Real l = sqrt(l2);
    Real t = Real(1) - e.rest_length / l;
    if constexpr (PROJECT) t = t > Real(0) ? t : Real(0);
    add_diagonal(H, e.k * t);
    add_outer(H, e.k * (Real(1) - t) / l2, d, d);
    return H;
  }

  /// Hij = ∂²E/∂x_i∂x_j, exact: the diagonal block for i = j, its negative for i ≠ j.
  VBD_HD static void hessian_block(const Element& e, const Vec3* x, int i, int j, Mat3& Hij) {
    Hij = diagonal_block<false>(e, x);
    if (i != j) Hij = Real(-1) * Hij;
  }

  /// Damping matrix: the projected block (transverse term clamped at 0), PSD.
  VBD_HD VBD_FORCE_INLINE static void damping(const Element& e, const Vec3* x, int i, const Vec3* d, Vec3& Kd,
                             Mat3& Kii) {
    Kii = diagonal_block<true>(e, x);
    const Vec3 r = Kii * (d[0] - d[1]);
    Kd = i == 0 ? r : -r;
  }

  /// Adds −∂E/∂x_i to f and diagonal_block<PROJECT>() to H.
  template <bool PROJECT>
  VBD_HD VBD_FORCE_INLINE static void accumulate(const Element& e, const Vec3* x, int i, Vec3& f, Mat3& H) {
    const Vec3 d = x[0] - x[1];
    const Real l = norm(d);
    if (l > Real(0)) {
      const Real c = e.k * (l - e.rest_length) / l;
      if (i == 0) f -= c * d;
      else f += c * d;
    }
    H += diagonal_block<PROJECT>(e, x);
  }
};

}  // namespace vbd
