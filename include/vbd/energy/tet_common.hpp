/// \file
/// Linear tetrahedron kinematics shared by the tet energies.
///
/// F = D_s D_m⁻¹ with D_s = [x₁−x₀, x₂−x₀, x₃−x₀]. F is linear in each vertex:
/// ∂F/∂x_i = (·) ⊗ g_i, g_i = row i−1 of D_m⁻¹ (i ≥ 1), g₀ = −(g₁+g₂+g₃). So the gradient of
/// V Ψ(F) for vertex i is V P(F) g_i, and its Hessian block (i, j) is V (∂P/∂F : (· ⊗ g_j)) g_i.
#pragma once

#include <cstddef>

#include "vbd/core/prefetch.hpp"
#include "vbd/core/types.hpp"

namespace vbd::detail {

template <typename Real>
VBD_HD constexpr Mat3T<Real> deformation_gradient(const Mat3T<Real>& Dm_inv,
                                                  const Vec3T<Real>* x) {
  Mat3T<Real> Ds{};
  for (int k = 0; k < 3; ++k) Ds.set_col(k, x[k + 1] - x[0]);
  return Ds * Dm_inv;
}

template <typename Real>
VBD_HD constexpr Vec3T<Real> shape_gradient(const Mat3T<Real>& Dm_inv, int i) {
  if (i > 0) return Dm_inv.row(i - 1);
  return -(Dm_inv.row(0) + Dm_inv.row(1) + Dm_inv.row(2));
}

}  // namespace vbd::detail
