/// \file
/// Compressible Neo-Hookean membrane (cloth) triangle.
///
///   F = [x₁−x₀, x₂−x₀] D_m⁻¹ (3×2),  C = FᵀF (2×2),  I₁ = tr C,  J = sqrt(det C) (area ratio)
///   Ψ = μ/2 (I₁ − 2) − μ log J + λ/2 (log J)²,   energy = A Ψ
///
/// the compressible Neo-Hookean energy of Bonet & Wood, "Nonlinear Continuum Mechanics for
/// Finite Element Analysis" (2nd ed., 2008, §6.4.3), written with the invariants of the 2×2
/// membrane metric C: a 2D hyperelastic material in the tangent plane of the cloth (no
/// thickness-stretch condensation as in the shell formulations of Kiendl et al., CMAME 291,
/// 2015). μ and λ are the 2D plane-stress Lamé parameters times the thickness, as for
/// StVKMembrane: both models have the same tangent at rest (tests check the blocks match), i.e.
/// they linearize to the plane-stress membrane with the user's (E, ν, t).
///
/// Written in s = det C = J² = ‖f₀ × f₁‖² (f_c the columns of F), a polynomial in x:
///   Ψ = μ/2 (tr C − 2) + φ(s),   φ(s) = −μ/2 log s + λ/8 (log s)²
///   S = 2 ∂Ψ/∂C = μ I + 2 φ'(s) adj C,   P = F S,   ∂E/∂x_i = A F S g_i
///   φ'(s) = (λ L − μ)/(2 s),   φ''(s) = (2μ + λ (1 − 2L))/(4 s²),   L = log J = ½ log s
/// Second variation, δC = δFᵀF + FᵀδF:
///   δ²Ψ = S : (δFᵀδF) + M[δC, δC],   M[δC, δC] = φ''(s) (adj C : δC)² + 2 φ'(s) det δC
/// In the Frobenius-orthonormal coordinates v(δC) = (δC₀₀, δC₁₁, √2 δC₀₁) of symmetric 2×2
/// matrices M is the 3×3 matrix φ'' a aᵀ + 2φ' D, a = (C₁₁, C₀₀, −√2 C₀₁),
/// D = [[0, ½, 0], [½, 0, 0], [0, 0, −½]]. With W_g = F B_gᵀ, B_gᵀ = [[2g₀, 0, √2 g₁],
/// [0, 2g₁, √2 g₀]] (so v(δC) = W_gᵀ δx for δF = δx gᵀ), the Hessian blocks are
///   ∂²E/∂x_i∂x_j = A [ (g_iᵀ S g_j) I₃ + W_{g_i} M W_{g_j}ᵀ ]
///               = A [ (g_iᵀ S g_j) I₃ + φ'' q_i q_jᵀ + φ' W_{g_i} (2D) W_{g_j}ᵀ ],
/// q_i = W_{g_i} a = ∂s/∂x_i = 2 F adj(C) g_i = 2 (g_i0 f₁ × n + g_i1 n × f₀), n = f₀ × f₁.
/// The code uses the second form with the cross-product q_i: for a squashed triangle |q| ∝ J
/// while W a cancels from O(1) terms, and φ'' ∝ 1/s² would amplify that rounding.
///
/// Collapse (J → 0). log J → −∞, so below s_min = J_MIN² (J_MIN = 1e-3, an area ratio of
/// 0.1 %) φ is replaced by its second-order Taylor expansion at s_min. The energy is then C² in
/// x everywhere, finite for every state including a fully collapsed (zero-area) triangle, and
/// its derivatives stay bounded (φ' and φ'' take their s_min values, everything else is
/// polynomial in x); the extension keeps pushing the area up (φ' < 0 on [0, s_min]). At s = 0
/// exactly ∂s/∂x = 0, so only the μ/2 tr C term acts on a collapsed triangle (no preferred
/// normal exists). The extension does not change the energy for J ≥ J_MIN.
///
/// Projection. The diagonal blocks are indefinite in general: the out-of-plane eigenvalue is
/// μ|g|² + 2φ'|g₀f₁ − g₁f₀|², exactly 0 at rest and negative under area compression (φ' < 0).
/// accumulate<true> returns the eigenvalue-clamped block (project_psd), skipping the eigen
/// solve when the block passes a positive-definiteness test (Sylvester's leading minors).
///
/// Damping K⁺ (docs/method.md §3): the same second variation with S → S⁺ (2×2 PSD projection) and
/// M → M⁺ (3×3 eigenvalue clamp, applied in factored form Σ m_k⁺ (W u_k)(W u_k)ᵀ so the result
/// is PSD to rounding), K⁺_ij = A [ (g_iᵀ S⁺ g_j) I₃ + W_{g_i} M⁺ W_{g_j}ᵀ ]. Both
/// terms are PSD quadratic forms of δF, so K⁺ is PSD and vanishes for δF = 0 (translations).
/// At rest (S = 0, M PSD) it equals the Hessian and also vanishes on infinitesimal rotations,
/// so a rigidly moving cloth is not damped there. (The Gauss–Newton alternative μI + φ''∂s∂sᵀ
/// was rejected: its μ I term damps rotations and out-of-plane motion of a flat cloth.)
#pragma once

#include <cmath>

#include "vbd/core/types.hpp"
#include "vbd/energy/traits.hpp"
#include "vbd/energy/stvk_membrane.hpp"  // detail::membrane_* kinematics and rest data
#include "vbd/math/small_matrix.hpp"

namespace vbd {

/// Compressible Neo-Hookean membrane triangle element (see the header comment); RealT is float
/// or double.
template <typename RealT>
struct NeoHookeanMembrane {
  using Real = RealT;                 ///< scalar type
  using Vec2 = Vec2T<Real>;           ///< 2-vector of Real (shape gradients)
  using Vec3 = Vec3T<Real>;           ///< 3-vector of Real
  using Mat2 = Mat2T<Real>;           ///< 2×2 matrix of Real (D_m⁻¹, C, stress)
  using Mat3 = Mat3T<Real>;           ///< 3×3 matrix of Real
  using Mat32 = Mat<Real, 3, 2>;      ///< 3×2 matrix of Real (the deformation gradient F)
  static constexpr int VERTICES = 3;  ///< vertices per element
  static constexpr const char* NAME = "neo_hookean_membrane";    ///< type name in messages
  static constexpr bool RIGID_INVARIANT = true;  ///< traits.hpp
  static constexpr SurfaceKind SURFACE = SurfaceKind::triangle;  ///< traits.hpp
  static constexpr TearRole TEAR = TearRole::triangle;           ///< traits.hpp
  /// Area ratio below which log J is extended quadratically (in s = J²), see above.
  static constexpr Real J_MIN = Real(1e-3);
  static constexpr Real S_MIN = J_MIN * J_MIN;  ///< s_min = J_MIN², where the extension starts

  /// One triangle: vertices, rest data and material (make_element() fills it).
  struct Element {
    Index v[3];       ///< vertices x₀, x₁, x₂ (model numbering)
    Mat2 Dm_inv;      ///< inverse rest shape matrix in the triangle's own 2D frame
    Real area;        ///< rest area
    /// Plane-stress Lamé parameters μ, λ times thickness (N/m)
    ///@{
    Real mu, lambda;
    ///@}
    Real k_d;         ///< Rayleigh damping
  };

  /// Tearing's hooks (traits.hpp), as StVKMembrane's: the largest principal stretch squared
  /// at x, the rest area.
  ///@{
  static Real max_stretch_squared(const Element& e, const Vec3* x) {
    return detail::membrane_max_stretch_squared(e.Dm_inv, x);
  }
  static double rest_area(const Element& e) { return double(e.area); }
  ///@}

  /// Rest data computed in double from the rest positions, then cast, as
  /// StVKMembrane::make_element (a degenerate triangle yields an inert element).
  VBD_HD static Element make_element(const Vec3d& X0, const Vec3d& X1, const Vec3d& X2,
                                     Index a, Index b, Index c, double mu, double lambda,
                                     double k_d) {
    const detail::MembraneRest r = detail::membrane_rest(X0, X1, X2);
    Element e{};
    e.v[0] = a;
    e.v[1] = b;
    e.v[2] = c;
    e.Dm_inv = cast<Real>(r.Dm_inv);
    e.area = static_cast<Real>(r.area);
    e.mu = static_cast<Real>(mu);
    e.lambda = static_cast<Real>(lambda);
    e.k_d = static_cast<Real>(k_d);
    return e;
  }

  /// Everything the derivatives need at one state.
  struct State {
    Mat32 F;                 ///< deformation gradient, columns f₀, f₁
    Mat2 C;                  ///< C = FᵀF
    Real s;                  ///< det C = ‖f₀ × f₁‖²
    /// φ(s), φ'(s), φ''(s) (extended below S_MIN)
    ///@{
    Real phi, dphi, d2phi;
    ///@}
  };

  /// φ(s), φ'(s) and φ''(s) of the area term, replaced below S_MIN by the second-order Taylor
  /// expansion at S_MIN (see the header comment).
  VBD_HD static void area_terms(const Element& e, Real s, Real& phi, Real& dphi, Real& d2phi) {
    using std::log;
    const Real se = s > S_MIN ? s : S_MIN;
    const Real L = Real(0.5) * log(se);
    phi = -e.mu * L + Real(0.5) * e.lambda * L * L;
    dphi = (e.lambda * L - e.mu) / (Real(2) * se);
    d2phi = (Real(2) * e.mu + e.lambda * (Real(1) - Real(2) * L)) / (Real(4) * se * se);
    if (s < S_MIN) {
      const Real ds = s - S_MIN;
      phi += ds * (dphi + Real(0.5) * d2phi * ds);
      dphi += d2phi * ds;
    }
  }

  /// The State at the element's vertex positions x.
  VBD_HD static State state(const Element& e, const Vec3* x) {
    State st;
    st.F = detail::membrane_deformation_gradient(e.Dm_inv, x);
    st.C = transpose(st.F) * st.F;
    st.s = squared_norm(cross(st.F.col(0), st.F.col(1)));
    area_terms(e, st.s, st.phi, st.dphi, st.d2phi);
    return st;
  }

  /// S = μ I + 2φ' adj C.
  VBD_HD static Mat2 stress(const Element& e, const State& st) {
    const Real t = Real(2) * st.dphi;
    Mat2 S{};
    S.m[0][0] = e.mu + t * st.C.m[1][1];
    S.m[1][1] = e.mu + t * st.C.m[0][0];
    S.m[0][1] = -t * st.C.m[0][1];
    S.m[1][0] = -t * st.C.m[1][0];
    return S;
  }

  /// M in v-coordinates (see the header comment).
  VBD_HD static Mat3 material_tangent(const State& st) {
    using std::sqrt;
    const Real r2 = sqrt(Real(2));
    const Vec3 a{{st.C.m[1][1], st.C.m[0][0], -r2 * st.C.m[0][1]}};
    Mat3 M = Mat3::zero();
    add_outer(M, st.d2phi, a, a);
    M.m[0][1] += st.dphi;
    M.m[1][0] += st.dphi;
    M.m[2][2] -= st.dphi;
    return M;
  }

  /// W_g = F B_gᵀ: columns 2g₀ f₀, 2g₁ f₁, √2 (g₁ f₀ + g₀ f₁).
  VBD_HD static Mat3 strain_map(const Mat32& F, const Vec2& g) {
    using std::sqrt;
    const Real r2 = sqrt(Real(2));
    const Vec3 f0 = F.col(0), f1 = F.col(1);
    Mat3 W{};
    W.set_col(0, (Real(2) * g[0]) * f0);
    W.set_col(1, (Real(2) * g[1]) * f1);
    W.set_col(2, r2 * (g[1] * f0 + g[0] * f1));
    return W;
  }

  /// ∂s/∂x_i = 2 F adj(C) g_i, written as 2 (g₀ f₁ × n + g₁ n × f₀) with n = f₀ × f₁: this
  /// form keeps full relative precision for a nearly collapsed triangle (|∂s/∂x| ∝ J), where
  /// F adj(C) g itself cancels.
  VBD_HD static Vec3 area_gradient(const Mat32& F, const Vec2& g) {
    const Vec3 f0 = F.col(0), f1 = F.col(1);
    const Vec3 n = cross(f0, f1);
    return Real(2) * (g[0] * cross(f1, n) + g[1] * cross(n, f0));
  }

  /// W_i (2D) W_jᵀ = w_i0 w_j1ᵀ + w_i1 w_j0ᵀ − w_i2 w_j2ᵀ (w_ik the columns of W_i).
  VBD_HD static Mat3 det_term(const Mat3& Wi, const Mat3& Wj) {
    Mat3 o = Mat3::zero();
    add_outer(o, Real(1), Wi.col(0), Wj.col(1));
    add_outer(o, Real(1), Wi.col(1), Wj.col(0));
    add_outer(o, Real(-1), Wi.col(2), Wj.col(2));
    return o;
  }

  /// Unscaled Hessian block: (g_iᵀ S g_j) I + φ'' q_i q_jᵀ + φ' W_i (2D) W_jᵀ, which is
  /// (g_iᵀ S g_j) I + W_i M W_jᵀ evaluated without the cancellation in W_i a (= q_i).
  VBD_HD static Mat3 block(const State& st, const Mat2& S, const Vec2& gi, const Vec2& gj,
                           bool same) {
    const Mat3 Wi = strain_map(st.F, gi);
    const Mat3 Wj = same ? Wi : strain_map(st.F, gj);
    const Vec3 qi = area_gradient(st.F, gi);
    const Vec3 qj = same ? qi : area_gradient(st.F, gj);
    Mat3 H = st.dphi * det_term(Wi, Wj);
    add_outer(H, st.d2phi, qi, qj);
    add_diagonal(H, dot(gi, S * gj));
    return H;
  }

  /// A Ψ, J; zero at rest.
  VBD_HD static Real energy(const Element& e, const Vec3* x) {
    const Mat32 F = detail::membrane_deformation_gradient(e.Dm_inv, x);
    const Real s = squared_norm(cross(F.col(0), F.col(1)));
    Real phi, dphi, d2phi;
    area_terms(e, s, phi, dphi, d2phi);
    return e.area * (Real(0.5) * e.mu * (frobenius_dot(F, F) - Real(2)) + phi);
  }

  /// ∂E/∂x_k = A F S g_k = A (μ F g_k + φ' q_k).
  VBD_HD static void gradient(const Element& e, const Vec3* x, Vec3* g) {
    const State st = state(e, x);
    for (int k = 0; k < 3; ++k) {
      const Vec2 gk = detail::membrane_shape_gradient(e.Dm_inv, k);
      g[k] = e.area * (e.mu * (st.F * gk) + st.dphi * area_gradient(st.F, gk));
    }
  }

  /// Hij = ∂²E/∂x_i∂x_j, exact (the second form in the header comment).
  VBD_HD static void hessian_block(const Element& e, const Vec3* x, int i, int j, Mat3& Hij) {
    const State st = state(e, x);
    const Mat2 S = stress(e, st);
    const Vec2 gi = detail::membrane_shape_gradient(e.Dm_inv, i);
    const Vec2 gj = detail::membrane_shape_gradient(e.Dm_inv, j);
    Hij = e.area * block(st, S, gi, gj, i == j);
  }

  /// K⁺ = A [ (g_iᵀ S⁺ g_j) I + W_i M⁺ W_jᵀ ]; Σ_j K⁺_ij d_j = A [ δF S⁺ g_i + W_i M⁺ v(δC) ].
  /// M⁺ = Σ_k m_k⁺ u_k u_kᵀ is applied in factored form, so W M⁺ Wᵀ = Σ_k m_k⁺ (W u_k)(W u_k)ᵀ
  /// is PSD by construction.
  VBD_HD VBD_FORCE_INLINE static void damping(const Element& e, const Vec3* x, int i, const Vec3* d, Vec3& Kd,
                             Mat3& Kii) {
    using std::sqrt;
    const State st = state(e, x);
    const Mat2 Sp = detail::membrane_project_psd2(stress(e, st));
    Vec3 m;
    Mat3 U;
    symmetric_eigen3(material_tangent(st), m, U);
    const Mat32 dF = detail::membrane_deformation_gradient(e.Dm_inv, d);
    const Mat2 FtdF = transpose(st.F) * dF;
    const Vec3 vdC{{Real(2) * FtdF.m[0][0], Real(2) * FtdF.m[1][1],
                    sqrt(Real(2)) * (FtdF.m[0][1] + FtdF.m[1][0])}};
    const Vec2 g = detail::membrane_shape_gradient(e.Dm_inv, i);
    const Mat3 W = strain_map(st.F, g);
    Kd = dF * (Sp * g);
    Kii = Mat3::zero();
    add_diagonal(Kii, dot(g, Sp * g));
    for (int k = 0; k < 3; ++k) {
      if (!(m[k] > Real(0))) continue;
      const Vec3 u = U.col(k);
      const Vec3 Wu = W * u;
      Kd += (m[k] * dot(u, vdC)) * Wu;
      add_outer(Kii, m[k], Wu, Wu);
    }
    Kd = e.area * Kd;
    Kii = e.area * Kii;
  }

  /// Adds −A (μ F g_i + φ' q_i) to f and the diagonal block (i, i) to H; PROJECT clamps its
  /// eigenvalues unless the leading-minor test shows it positive definite.
  template <bool PROJECT>
  VBD_HD VBD_FORCE_INLINE static void accumulate(const Element& e, const Vec3* x, int i, Vec3& f, Mat3& H) {
    const State st = state(e, x);
    const Mat2 S = stress(e, st);
    const Vec2 g = detail::membrane_shape_gradient(e.Dm_inv, i);
    f -= e.area * (e.mu * (st.F * g) + st.dphi * area_gradient(st.F, g));
    Mat3 Hi = e.area * block(st, S, g, g, true);
    if constexpr (PROJECT) {
      // Positive definite (Sylvester: leading minors > 0) blocks are kept as they are;
      // anything else gets its negative eigenvalues clamped.
      const Real m1 = Hi.m[0][0];
      const Real m2 = Hi.m[0][0] * Hi.m[1][1] - Hi.m[0][1] * Hi.m[1][0];
      if (!(m1 > Real(0) && m2 > Real(0) && determinant(Hi) > Real(0))) Hi = project_psd(Hi);
    }
    H += Hi;
  }
};

}  // namespace vbd
