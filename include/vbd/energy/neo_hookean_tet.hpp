/// \file
/// Stable Neo-Hookean tetrahedron (Smith, de Goes, Kim, "Stable Neo-Hookean Flesh
/// Simulation", ACM TOG 37(2), 2018).
///
///   Ψ(F) = μ/2 (I_C − 3) + λ/2 (J − α)² − μ/2 log(I_C + 1) − Ψ(I),   I_C = ‖F‖², J = det F
///   (the constant Ψ(I) = λ/2 (1 − α)² − μ/2 log 4 makes the rest energy zero)
///   P    = μ (1 − 1/(I_C+1)) F + λ (J − α) C,                 C = ∂J/∂F (cofactor)
///
/// α = 1 + 3μ/(4λ) makes the rest shape stress free with the log term (α = 1 + μ/λ is
/// the value for the energy without the log term, and leaves a residual pressure −μ/4 at
/// rest; docs/method.md §10). The Lamé parameters are re-fitted as in Smith et al. §3.4,
/// μ = 4/3 μ_L, λ = λ_L + 5/6 μ_L, so that small strains match linear elasticity with the
/// user's (E, ν); tests check both facts.
///
/// Hessian block (i, j), with g the shape gradients:
///   V [ μ(1 − 1/(I_C+1)) (g_i·g_j) I + 2μ/(I_C+1)² (F g_i)(F g_j)ᵀ + λ (C g_i)(C g_j)ᵀ
///       − λ (J − α) [F (g_i × g_j)]× ]
/// The last term vanishes for i = j, so every diagonal block is PSD: the projection option
/// costs nothing here.
#pragma once

#include <cmath>

#include "vbd/energy/records.hpp"
#include "vbd/energy/tet_common.hpp"
#include "vbd/energy/traits.hpp"
#include "vbd/math/small_matrix.hpp"

namespace vbd {

/// Stable Neo-Hookean tetrahedron element (see the header comment); RealT is float or double.
template <typename RealT>
struct StableNeoHookeanTet {
  using Real = RealT;                                               ///< scalar type
  using Vec3 = Vec3T<Real>;                                         ///< 3-vector of Real
  using Mat3 = Mat3T<Real>;                                         ///< 3×3 matrix of Real
  static constexpr int VERTICES = 4;                                ///< vertices per element
  static constexpr const char* NAME = "stable_neo_hookean_tet";     ///< type name in messages
  static constexpr bool RIGID_INVARIANT = true;  ///< traits.hpp
  static constexpr SurfaceKind SURFACE = SurfaceKind::tetrahedron;  ///< traits.hpp
  /// traits.hpp: ahead of the other tets in collision_surface, the face (and contact) order
  /// of models with both tet types since the first release.
  static constexpr int SURFACE_ORDER = -1;

  /// One tetrahedron: vertices, rest data and material (set_material() fills the latter).
  struct Element {
    Index v[4];   ///< vertices x₀…x₃ (model numbering)
    Mat3 Dm_inv;  ///< inverse rest shape matrix D_m⁻¹
    Real volume;  ///< rest volume V, m³
    /// Smith et al.'s re-fitted parameters μ = 4/3 μ_L, λ = λ_L + 5/6 μ_L, Pa
    ///@{
    Real mu, lambda;
    ///@}
    Real alpha;       ///< 1 + 3μ/(4λ)
    Real k_d;         ///< Rayleigh damping, s
  };
  /// λ/μ of the material: the element keeps Smith et al.'s μ' = 4/3 μ, λ' = λ + 5/6 μ, so
  /// λ/μ = λ'/(3/4 μ') − 5/6.
  static double lame_ratio(const Element& e) {
    return e.mu > Real(0) ? double(e.lambda) / (0.75 * double(e.mu)) - 5.0 / 6.0 : 0.0;
  }

  /// Fills the re-fitted parameters from linear-elastic Lamé parameters.
  VBD_HD static void set_material(Element& e, Real mu_lame, Real lambda_lame) {
    e.mu = Real(4) / Real(3) * mu_lame;
    e.lambda = lambda_lame + Real(5) / Real(6) * mu_lame;
    e.alpha = Real(1) + Real(0.75) * e.mu / e.lambda;
  }

  /// V Ψ(F), J; zero at rest.
  VBD_HD static Real energy(const Element& e, const Vec3* x) {
    using std::log;
    const Mat3 F = detail::deformation_gradient(e.Dm_inv, x);
    const Real Ic = frobenius_dot(F, F);
    const Real dJ = determinant(F) - e.alpha;
    // Shifted by its value at rest, λ/2 (1 − α)² − μ/2 log 4, so that E(X) = 0.
    const Real rest = Real(0.5) * e.lambda * (Real(1) - e.alpha) * (Real(1) - e.alpha) -
                      Real(0.5) * e.mu * log(Real(4));
    return e.volume * (Real(0.5) * e.mu * (Ic - Real(3)) + Real(0.5) * e.lambda * dJ * dJ -
                       Real(0.5) * e.mu * log(Ic + Real(1)) - rest);
  }

  /// g[k] = V P g_k for the four vertices.
  VBD_HD static void gradient(const Element& e, const Vec3* x, Vec3* g) {
    const Mat3 F = detail::deformation_gradient(e.Dm_inv, x);
    const Real Ic = frobenius_dot(F, F);
    const Mat3 C = cofactor(F);
    const Real J = determinant(F);
    const Mat3 P = (e.mu * (Real(1) - Real(1) / (Ic + Real(1)))) * F + (e.lambda * (J - e.alpha)) * C;
    for (int k = 0; k < 4; ++k) g[k] = e.volume * (P * detail::shape_gradient(e.Dm_inv, k));
  }

  /// Hij = ∂²E/∂x_i∂x_j, exact (the formula in the header comment).
  VBD_HD static void hessian_block(const Element& e, const Vec3* x, int i, int j, Mat3& Hij) {
    const Mat3 F = detail::deformation_gradient(e.Dm_inv, x);
    const Real Ic = frobenius_dot(F, F);
    const Mat3 C = cofactor(F);
    const Real J = determinant(F);
    const Vec3 gi = detail::shape_gradient(e.Dm_inv, i);
    const Vec3 gj = detail::shape_gradient(e.Dm_inv, j);
    const Real r = Real(1) / (Ic + Real(1));
    Hij = Mat3::zero();
    add_diagonal(Hij, e.mu * (Real(1) - r) * dot(gi, gj));
    add_outer(Hij, Real(2) * e.mu * r * r, F * gi, F * gj);
    add_outer(Hij, e.lambda, C * gi, C * gj);
    Hij -= (e.lambda * (J - e.alpha)) * cross_matrix(F * cross(gi, gj));
    Hij = e.volume * Hij;
  }

  /// Damping matrix K⁺: the Hessian without the indefinite −λ(J−α)[F(g_i×g_j)]× term,
  /// ∂P⁺ = μ(1 − 1/(I_C+1)) δF + 2μ/(I_C+1)² (F:δF) F + λ (C:δF) C, a sum of PSD terms that
  /// vanish for δF = 0 (translations). Its diagonal blocks equal the Hessian's.
  VBD_HD VBD_FORCE_INLINE static void damping(const Element& e, const Vec3* x, int i, const Vec3* d, Vec3& Kd,
                             Mat3& Kii) {
    const Mat3 F = detail::deformation_gradient(e.Dm_inv, x);
    const Mat3 dF = detail::deformation_gradient(e.Dm_inv, d);
    const Real Ic = frobenius_dot(F, F);
    const Mat3 C = cofactor(F);
    const Real r = Real(1) / (Ic + Real(1));
    const Real a = e.mu * (Real(1) - r);
    const Mat3 dP = a * dF + (Real(2) * e.mu * r * r * frobenius_dot(F, dF)) * F +
                    (e.lambda * frobenius_dot(C, dF)) * C;
    const Vec3 g = detail::shape_gradient(e.Dm_inv, i);
    const Real V = e.volume;
    Kd = V * (dP * g);
    const Vec3 Fg = F * g, Cg = C * g;
    Kii = Mat3::zero();
    add_diagonal(Kii, V * a * dot(g, g));
    add_outer(Kii, V * Real(2) * e.mu * r * r, Fg, Fg);
    add_outer(Kii, V * e.lambda, Cg, Cg);
  }

  // ---- vertex-centric form (the solver's sweep) -----------------------------------------
  ///
  /// One Local record per (vertex i, incident element), stored by the model next to the
  /// vertex's other records. With the element's other vertices o_p (p = 0, 1, 2, in local
  /// order), e_p = x_{o_p} − x_i and g_p their shape gradients, F = Σ_p e_p g_pᵀ because
  /// Σ_k g_k = 0. So, with M_pq = g_p·g_q and w_p = g_p·g_i = −Σ_q M_pq (g_i = −Σ_p g_p):
  ///   I_C = ‖F‖² = Σ_pq M_pq (e_p·e_q),   F g_i = Σ_p w_p e_p,   ‖g_i‖² = −Σ_p w_p,
  /// and, with κ = det[g₀ g₁ g₂] and n = (e₁ − e₀) × (e₂ − e₀) (the opposite face's area
  /// normal, twice its area), J = det F = κ e₀·n and C g_i = ∂J/∂x_i = −κ n. The block is then
  ///   f −= V (μ(1 − r) F g_i + λ(J − α) C g_i),   r = 1/(I_C + 1)
  ///   H += V μ(1 − r)‖g_i‖² I + 2Vμ r² (F g_i)(F g_i)ᵀ + Vλκ² n nᵀ,
  /// the same as accumulate() in fewer operations (no F, no cofactor matrix) and from data
  /// read contiguously.
  ///
  /// Damped (DAMPED, k_d/h = c): with d_k = x_k − x_k^t and δ_p = d_{o_p} − d_i, δF = Σ_p δ_p g_pᵀ,
  ///   δF g_i = Σ_p w_p δ_p,   F:δF = Σ_pq M_pq (e_p·δ_q),
  ///   C:δF = κ (δ₀·(e₁×e₂) + δ₁·(e₂×e₀) + δ₂·(e₀×e₁))   (the derivative of J = κ det[e₀ e₁ e₂]),
  /// so damping()'s row K⁺_i· d = V ∂P⁺[δF] g_i is
  ///   V μ(1 − r) δF g_i + 2Vμ r² (F:δF) F g_i − Vλκ² (C:δF / κ) n,
  /// and K⁺_ii is the block above: H gets it (1 + c) times.
  struct Local {
    Index v[3];    ///< the other vertices o₀, o₁, o₂
    Real M[6];     ///< M₀₀, M₁₁, M₂₂, M₀₁, M₀₂, M₁₂
    Real Vmu;      ///< V μ
    Real beta;     ///< V λ κ²
    Real alpha_k;  ///< α / κ
  };

  /// How far ahead accumulate_local prefetches, in records (about one vertex's worth: a box
  /// vertex has ~19). The sweep reads the records in storage order, so the record this far
  /// ahead is one it needs soon. Without it the 97K-vertex box (160 MB of records in double)
  /// ran at 1.05 µs per vertex update against 0.40 with it, 1 thread; 8 and 32 measured
  /// within a few percent of 16 (bench_vertex_update --clock cpu).
  static constexpr std::size_t PREFETCH_RECORDS = 16;

  /// Rest data in double from the element's D_m⁻¹, then cast.
  static Local make_local(const Element& e, int i) {
    const Mat3d Dm_inv = cast<double>(e.Dm_inv);
    Local l{};
    Vec3d g[3];
    int p = 0;
    for (int k = 0; k < 4; ++k) {
      if (k == i) continue;
      l.v[p] = e.v[k];
      g[p] = detail::shape_gradient(Dm_inv, k);
      ++p;
    }
    const double M[6] = {dot(g[0], g[0]), dot(g[1], g[1]), dot(g[2], g[2]),
                         dot(g[0], g[1]), dot(g[0], g[2]), dot(g[1], g[2])};
    for (int k = 0; k < 6; ++k) l.M[k] = Real(M[k]);
    const double kappa = dot(g[0], cross(g[1], g[2]));
    const double V = double(e.volume);
    l.Vmu = Real(V * double(e.mu));
    l.beta = Real(V * double(e.lambda) * kappa * kappa);
    l.alpha_k = Real(double(e.alpha) / kappa);
    return l;
  }

  /// Adds vertex xi's block of the record's element; x holds the other vertices' positions.
  /// PSD as it stands (see the header comment), so PROJECT changes nothing. DAMPED adds the
  /// damping terms with k_d = damp.k_d[0] (see RecordDamping).
  template <bool PROJECT, bool DAMPED = false>
  VBD_HD VBD_FORCE_INLINE static void accumulate_local(const Local& l, const Vec3& xi,
                                                       const Vec3* x, Vec3& f,
                                                       SymMat3T<Real>& H,
                                                       const RecordDamping<Real>& damp = {}) {
    // See PREFETCH_RECORDS: the records are read in storage order.
    detail::prefetch_ahead<PREFETCH_RECORDS * sizeof(Local)>(&l);
    if constexpr (DAMPED) {
      accumulate_local_damped(l, xi, x, f, H, damp);
    } else {
      const Vec3 e0 = x[l.v[0]] - xi, e1 = x[l.v[1]] - xi, e2 = x[l.v[2]] - xi;
      const Vec3 n = cross(e1 - e0, e2 - e0);
      const Real detE = dot(e0, n);
      const Real Ic = l.M[0] * dot(e0, e0) + l.M[1] * dot(e1, e1) + l.M[2] * dot(e2, e2) +
                      Real(2) * (l.M[3] * dot(e0, e1) + l.M[4] * dot(e0, e2) + l.M[5] * dot(e1, e2));
      const Real w0 = -(l.M[0] + l.M[3] + l.M[4]);
      const Real w1 = -(l.M[3] + l.M[1] + l.M[5]);
      const Real w2 = -(l.M[4] + l.M[5] + l.M[2]);
      const Real gg = -(w0 + w1 + w2);
      const Vec3 Fg = w0 * e0 + w1 * e1 + w2 * e2;
      const Real r = Real(1) / (Ic + Real(1));
      const Real Va = l.Vmu * (Real(1) - r);
      f += (l.beta * (detE - l.alpha_k)) * n - Va * Fg;
      add_diagonal(H, Va * gg);
      add_outer(H, Real(2) * l.Vmu * r * r, Fg);
      add_outer(H, l.beta, n);
    }
  }

  /// The damped record (see "Damped" above). The same block as the undamped one, arranged to
  /// share work with the damping row: u_q = F g_q = Σ_p M_pq e_p gives I_C = Σ_q e_q·u_q,
  /// F g_i = −Σ_q u_q and F:δF = Σ_q δ_q·u_q; the face products c₀ = e₁×e₂, c₁ = e₂×e₀,
  /// c₂ = e₀×e₁ give n = c₀ + c₁ + c₂, det E = e₀·c₀ and C:δF/κ = Σ_p δ_p·c_p.
  VBD_HD VBD_FORCE_INLINE static void accumulate_local_damped(const Local& l, const Vec3& xi,
                                                              const Vec3* x, Vec3& f,
                                                              SymMat3T<Real>& H,
                                                              const RecordDamping<Real>& damp) {
    const Vec3 x0 = x[l.v[0]], x1 = x[l.v[1]], x2 = x[l.v[2]];
    const Vec3 e0 = x0 - xi, e1 = x1 - xi, e2 = x2 - xi;
    const Vec3* xt = damp.x_t;
    const Vec3 d0 = (x0 - xt[l.v[0]]) - damp.dxi;
    const Vec3 d1 = (x1 - xt[l.v[1]]) - damp.dxi;
    const Vec3 d2 = (x2 - xt[l.v[2]]) - damp.dxi;
    const Vec3 u0 = l.M[0] * e0 + l.M[3] * e1 + l.M[4] * e2;
    const Vec3 u1 = l.M[3] * e0 + l.M[1] * e1 + l.M[5] * e2;
    const Vec3 u2 = l.M[4] * e0 + l.M[5] * e1 + l.M[2] * e2;
    const Real Ic = dot(e0, u0) + dot(e1, u1) + dot(e2, u2);
    const Real FdF = dot(d0, u0) + dot(d1, u1) + dot(d2, u2);
    const Vec3 Fg = -(u0 + u1 + u2);
    const Vec3 c0 = cross(e1, e2), c1 = cross(e2, e0), c2 = cross(e0, e1);
    const Vec3 n = c0 + c1 + c2;
    const Real detE = dot(e0, c0);
    const Real dJ = dot(d0, c0) + dot(d1, c1) + dot(d2, c2);
    const Real w0 = -(l.M[0] + l.M[3] + l.M[4]);
    const Real w1 = -(l.M[3] + l.M[1] + l.M[5]);
    const Real w2 = -(l.M[4] + l.M[5] + l.M[2]);
    const Real gg = -(w0 + w1 + w2);
    const Vec3 dFg = w0 * d0 + w1 * d1 + w2 * d2;
    const Real r = Real(1) / (Ic + Real(1));
    const Real Va = l.Vmu * (Real(1) - r);
    const Real b = Real(2) * l.Vmu * r * r;
    const Real c = damp.k_d[0] * damp.inv_h;
    // −V P g_i − c K⁺_i· d
    f += (l.beta * (detE - l.alpha_k + c * dJ)) * n - (Va + c * b * FdF) * Fg - (c * Va) * dFg;
    const Real s = Real(1) + c;
    add_diagonal(H, s * (Va * gg));
    add_outer(H, s * b, Fg);
    add_outer(H, s * l.beta, n);
  }

  /// Adds −V P g_i to f and the diagonal block (i, i) to H: PSD as it stands, so PROJECT
  /// changes nothing.
  template <bool PROJECT>
  VBD_HD VBD_FORCE_INLINE static void accumulate(const Element& e, const Vec3* x, int i, Vec3& f, Mat3& H) {
    const Mat3 F = detail::deformation_gradient(e.Dm_inv, x);
    const Real Ic = frobenius_dot(F, F);
    const Mat3 C = cofactor(F);
    const Real J = determinant(F);
    const Vec3 g = detail::shape_gradient(e.Dm_inv, i);
    const Real r = Real(1) / (Ic + Real(1));
    const Vec3 Fg = F * g;
    const Vec3 Cg = C * g;
    const Real a = e.mu * (Real(1) - r);
    const Real V = e.volume;
    // −V P g
    f -= V * (a * Fg + (e.lambda * (J - e.alpha)) * Cg);
    // PSD by construction (see the header comment): PROJECT changes nothing.
    add_diagonal(H, V * a * dot(g, g));
    add_outer(H, V * Real(2) * e.mu * r * r, Fg, Fg);
    add_outer(H, V * e.lambda, Cg, Cg);
  }
};

}  // namespace vbd
