/// \file
/// Saint Venant–Kirchhoff tetrahedron.
///
///   Ψ(F) = μ ‖E‖² + λ/2 tr(E)²,   E = ½(FᵀF − I),   energy = V Ψ(F)
///   P = F S,   S = 2μ E + λ tr(E) I
///   (∂²E/∂x_i∂x_j) = V [ (g_jᵀ S g_i) I + μ (F g_j)(F g_i)ᵀ + μ (g_i·g_j) F Fᵀ + λ (F g_i)(F g_j)ᵀ ]
///
/// (Sifakis & Barbič, "FEM simulation of 3D deformable solids", SIGGRAPH course 2012.)
/// The diagonal block is indefinite under compression (the first term); the PSD option clamps
/// its eigenvalues.
#pragma once

#include "vbd/energy/tet_common.hpp"
#include "vbd/energy/traits.hpp"
#include "vbd/math/small_matrix.hpp"

namespace vbd {

/// Saint Venant–Kirchhoff tetrahedron element (see the header comment); RealT is float or
/// double.
template <typename RealT>
struct StVKTet {
  using Real = RealT;                                               ///< scalar type
  using Vec3 = Vec3T<Real>;                                         ///< 3-vector of Real
  using Mat3 = Mat3T<Real>;                                         ///< 3×3 matrix of Real
  static constexpr int VERTICES = 4;                                ///< vertices per element
  static constexpr const char* NAME = "stvk_tet";                   ///< type name in messages
  static constexpr bool RIGID_INVARIANT = true;  ///< traits.hpp
  static constexpr SurfaceKind SURFACE = SurfaceKind::tetrahedron;  ///< traits.hpp

  /// One tetrahedron: vertices, rest data and material.
  struct Element {
    Index v[4];   ///< vertices x₀…x₃ (model numbering)
    Mat3 Dm_inv;  ///< inverse rest shape matrix
    Real volume;  ///< rest volume
    /// 3D Lamé parameters μ, λ (lame_from_young_poisson), Pa
    ///@{
    Real mu, lambda;
    ///@}
    Real k_d;  ///< Rayleigh damping
  };
  /// λ/μ of the material (traits.hpp).
  static double lame_ratio(const Element& e) {
    return e.mu > Real(0) ? double(e.lambda) / double(e.mu) : 0.0;
  }

  /// Second Piola–Kirchhoff stress S = 2μ E + λ tr(E) I of the deformation gradient F, Pa.
  VBD_HD static void stress(const Element& e, const Mat3& F, Mat3& S) {
    Mat3 E = transpose(F) * F;
    add_diagonal(E, Real(-1));
    E = Real(0.5) * E;
    S = (Real(2) * e.mu) * E;
    add_diagonal(S, e.lambda * trace(E));
  }

  /// V (μ ‖E‖² + λ/2 tr(E)²), J.
  VBD_HD static Real energy(const Element& e, const Vec3* x) {
    const Mat3 F = detail::deformation_gradient(e.Dm_inv, x);
    Mat3 E = transpose(F) * F;
    add_diagonal(E, Real(-1));
    E = Real(0.5) * E;
    const Real tr = trace(E);
    return e.volume * (e.mu * frobenius_dot(E, E) + Real(0.5) * e.lambda * tr * tr);
  }

  /// g[k] = V P g_k, P = F S, for the four vertices.
  VBD_HD static void gradient(const Element& e, const Vec3* x, Vec3* g) {
    const Mat3 F = detail::deformation_gradient(e.Dm_inv, x);
    Mat3 S;
    stress(e, F, S);
    const Mat3 P = F * S;
    for (int k = 0; k < 4; ++k) g[k] = e.volume * (P * detail::shape_gradient(e.Dm_inv, k));
  }

  /// Hij = ∂²E/∂x_i∂x_j, exact (the formula in the header comment).
  VBD_HD static void hessian_block(const Element& e, const Vec3* x, int i, int j, Mat3& Hij) {
    const Mat3 F = detail::deformation_gradient(e.Dm_inv, x);
    Mat3 S;
    stress(e, F, S);
    const Vec3 gi = detail::shape_gradient(e.Dm_inv, i);
    const Vec3 gj = detail::shape_gradient(e.Dm_inv, j);
    const Vec3 Fgi = F * gi, Fgj = F * gj;
    Hij = Mat3::zero();
    add_diagonal(Hij, dot(gj, S * gi));
    add_outer(Hij, e.mu, Fgj, Fgi);
    Hij += (e.mu * dot(gi, gj)) * (F * transpose(F));
    add_outer(Hij, e.lambda, Fgi, Fgj);
    Hij = e.volume * Hij;
  }

  /// Damping matrix K⁺: the Hessian with S replaced by its PSD projection S⁺ in the
  /// geometric term, ∂P⁺ = δF S⁺ + F (2μ δE + λ tr(δE) I), δE = ½(δFᵀF + FᵀδF). Both terms
  /// are PSD and vanish for δF = 0 (translations). Equal to the Hessian when S is PSD.
  VBD_HD VBD_FORCE_INLINE static void damping(const Element& e, const Vec3* x, int i, const Vec3* d, Vec3& Kd,
                             Mat3& Kii) {
    const Mat3 F = detail::deformation_gradient(e.Dm_inv, x);
    const Mat3 dF = detail::deformation_gradient(e.Dm_inv, d);
    Mat3 S;
    stress(e, F, S);
    const Mat3 Sp = project_psd(S);
    const Mat3 FtdF = transpose(F) * dF;
    const Mat3 dE = Real(0.5) * (FtdF + transpose(FtdF));
    Mat3 dS = (Real(2) * e.mu) * dE;
    add_diagonal(dS, e.lambda * trace(dE));
    const Vec3 g = detail::shape_gradient(e.Dm_inv, i);
    Kd = e.volume * (dF * (Sp * g) + F * (dS * g));
    const Vec3 Fg = F * g;
    Kii = (e.mu * dot(g, g)) * (F * transpose(F));
    add_outer(Kii, e.mu + e.lambda, Fg, Fg);
    add_diagonal(Kii, dot(g, Sp * g));
    Kii = e.volume * Kii;
  }

  /// Adds −V P g_i to f and the diagonal block (i, i) to H; PROJECT clamps its eigenvalues
  /// when g_iᵀ S g_i < 0, the only case it can be indefinite.
  template <bool PROJECT>
  VBD_HD VBD_FORCE_INLINE static void accumulate(const Element& e, const Vec3* x, int i, Vec3& f, Mat3& H) {
    const Mat3 F = detail::deformation_gradient(e.Dm_inv, x);
    Mat3 S;
    stress(e, F, S);
    const Vec3 g = detail::shape_gradient(e.Dm_inv, i);
    const Vec3 Fg = F * g;
    const Vec3 Sg = S * g;
    f -= e.volume * (F * Sg);
    Mat3 Hi = (e.mu * dot(g, g)) * (F * transpose(F));
    add_outer(Hi, e.mu + e.lambda, Fg, Fg);
    add_diagonal(Hi, dot(g, Sg));
    Hi = e.volume * Hi;
    if constexpr (PROJECT) {
      // Only the (gᵀSg) I term can be negative: the rest is PSD by construction.
      if (dot(g, Sg) < Real(0)) Hi = project_psd(Hi);
    }
    H += Hi;
  }
};

}  // namespace vbd
