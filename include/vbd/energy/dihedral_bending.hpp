/// \file
/// Dihedral-angle (hinge) bending of a triangle-mesh shell: "discrete shells".
///
///   energy = k̄ (θ − θ₀)²,   k̄ = stiffness = k ‖ē‖² / (Ā₁ + Ā₂)   (rest edge length, areas)
///
/// Grinspun, Hirani, Desbrun & Schröder, "Discrete Shells", SCA 2003 (their per-edge weight
/// 3‖ē‖²/(Ā₁+Ā₂) with its constant folded into k: see "Material" below). The angle gradient is that of
/// Bridson, Marino & Fedkiw, "Simulation of clothing with folds and wrinkles", SCA 2003, and the
/// exact Hessian follows by differentiating it (cf. Tamstorf & Grinspun, "Discrete bending
/// forces and their Jacobians", Graphical Models 75(6), 2013).
///
/// Vertices. v[0], v[1] are the shared edge, v[2] and v[3] the opposite vertices of the two
/// triangles (v0, v1, v2) and (v1, v0, v3), whose normals (consistently oriented meshes)
///   N₁ = (x₁−x₀) × (x₂−x₀),   N₂ = (x₀−x₁) × (x₃−x₁),   e = x₁ − x₀
/// agree on a flat hinge.
///
/// Sign convention. θ = atan2((N₁ × N₂)·ê, N₁·N₂) ∈ (−π, π]: 0 when flat, > 0 when the hinge is
/// convex seen from the side the normals point to (a ridge: both wings bend away from the
/// normals, as on every edge of a convex closed surface with outward normals), < 0 for a
/// valley. ±π is the fully folded hinge (the wings lie on top of each other). The energy uses
/// δ = θ − θ₀ wrapped into (−π, π], so it is continuous through θ = ±π for any rest angle.
///
/// Derivatives (w_T = N_T/‖N_T‖², ê = e/‖e‖):
///   ∇₂θ = −‖e‖ w₁,   ∇₃θ = −‖e‖ w₂
///   ∇₀θ = ((x₁−x₂)·ê) w₁ + ((x₁−x₃)·ê) w₂,   ∇₁θ = ((x₂−x₀)·ê) w₁ + ((x₃−x₀)·ê) w₂
/// i.e. ∇_kθ = Σ_T c_kT w_T with scalar c_kT (Σ_k c_kT = 0). Then
///   ∂²θ/∂x_k∂x_l = Σ_T [ w_T (∇_l c_kT)ᵀ + c_kT (I − 2 w_T N_Tᵀ) (∂N_T/∂x_l) / ‖N_T‖² ]
/// with ∂N/∂x_a = [x_c − x_b]× for a triangle (a, b, c) in cyclic order and
/// ∂ê/∂x₁ = −∂ê/∂x₀ = (I − êêᵀ)/‖e‖. The energy's blocks are
///   ∂²E/∂x_i∂x_j = 2k̄ (∇_iθ ∇_jθᵀ + δ ∂²θ/∂x_i∂x_j).
///
/// Projection. accumulate<true> uses the Gauss–Newton block 2k̄ ∇_iθ ∇_iθᵀ (the damping
/// matrix's K⁺_ii): PSD and analytic, exact for δ = 0. The dropped δ ∂²θ_ii part is indefinite
/// (for an opposite vertex it is traceless), and computing it to eigen-clamp the block cost
/// 4× the rest of the vertex update on a 64×64 cloth; the force stays exact, so only the
/// local convergence rate can differ.
///
/// Damping. K⁺ = 2k̄ ∇θ ∇θᵀ (Gauss–Newton): PSD, and zero on rigid translations and rotations
/// (θ is invariant under both, so Σ_i ∇_iθ = 0 and Σ_i x_i × ∇_iθ = 0).
///
/// Degenerate hinges. If the edge has zero length or either triangle's height is below
/// DEGENERATE·‖e‖ (its normal is then numerically meaningless) the element is switched off:
/// energy, forces, Hessian and damping are all exactly zero. Near-degenerate triangles above
/// the threshold give large (∝ 1/height) but finite forces. A fully folded hinge (θ = ±π) with
/// non-degenerate triangles is regular: finite θ, forces and Hessian.
///
/// Material. For a plate of thickness t, Young's modulus E and Poisson ratio ν the bending
/// modulus is D = E t³ / (12 (1 − ν²)). On an equilateral triangulation, bending onto a
/// cylinder of curvature κ (any axis direction) this element gives the energy density
/// k κ² per unit area against the continuum D/2 κ², so k = D/2 reproduces cylindrical
/// (developable, i.e. cloth-like) bending; the response to doubly-curved bending is that of an
/// effective ν = −1/3 (a known property of hinge energies), and other triangulations differ by
/// O(1) factors. Grinspun et al.'s k_B (weight 3‖ē‖²/(Ā₁+Ā₂)) is k/3.
#pragma once

#include <cmath>

#include "vbd/core/prefetch.hpp"
#include "vbd/core/types.hpp"
#include "vbd/energy/records.hpp"
#include "vbd/energy/traits.hpp"
#include "vbd/math/atan2.hpp"
#include "vbd/math/small_matrix.hpp"

namespace vbd {

/// Dihedral-angle bending element of a hinge (see the header comment); RealT is float or double.
template <typename RealT>
struct DihedralBending {
  using Real = RealT;                                       ///< scalar type
  using Vec3 = Vec3T<Real>;                                 ///< 3-vector of Real
  using Mat3 = Mat3T<Real>;                                 ///< 3×3 matrix of Real
  static constexpr int VERTICES = 4;                        ///< vertices per element
  static constexpr const char* NAME = "dihedral_bending";   ///< type name in messages
  static constexpr bool RIGID_INVARIANT = true;  ///< traits.hpp
  static constexpr TearRole TEAR = TearRole::hinge;  ///< traits.hpp: wings (v0 v1 v2), (v0 v1 v3)
  static constexpr Real PI = Real(3.14159265358979323846);  ///< π, the bound of θ and δ
  /// Relative triangle height (height/‖e‖) below which the hinge is treated as degenerate.
  static constexpr Real DEGENERATE = sizeof(Real) <= 4 ? Real(1e-5) : Real(1e-12);

  /// One hinge: vertices, rest angle, stiffness and damping (make_element() fills it).
  struct Element {
    Index v[4];       ///< shared edge v0–v1, opposite vertices v2 (of v0 v1 v2) and v3 (of v1 v0 v3)
    Real rest_angle;  ///< θ₀ in (−π, π]
    Real stiffness;   ///< k̄ = k ‖ē‖²/(Ā₁ + Ā₂), N·m
    Real k_d;         ///< Rayleigh damping
  };

  // ---- rest data (double) -------------------------------------------------------------------
  /// θ of the hinge at rest positions X0..X3 (the vertex order of Element), radians in
  /// (−π, π]; 0 for a degenerate hinge.
  VBD_HD static double rest_dihedral_angle(const Vec3d& X0, const Vec3d& X1, const Vec3d& X2,
                                           const Vec3d& X3) {
    using std::sqrt;
    const Vec3d e = X1 - X0;
    const Vec3d N1 = cross(e, X2 - X0);
    const Vec3d N2 = cross(X0 - X1, X3 - X1);
    const double le = sqrt(squared_norm(e));
    if (!(le > 0.0)) return 0.0;
    const double s = dot(cross(N1, N2), e);
    const double c = le * dot(N1, N2);
    if (s == 0.0 && c == 0.0) return 0.0;
    return atan2_poly(s, c);  // the same θ as the sweep's, so a rest hinge has δ = 0
  }

  /// Stiffness from the rest shape: k̄ = k ‖ē‖²/(Ā₁ + Ā₂); a degenerate rest hinge (zero total
  /// area) gets k̄ = 0. Throws nothing: the caller validates.
  VBD_HD static Element make_element(const Vec3d& X0, const Vec3d& X1, const Vec3d& X2,
                                     const Vec3d& X3, Index a, Index b, Index c, Index d,
                                     double k, double rest_angle, double k_d) {
    using std::sqrt;
    const Vec3d e = X1 - X0;
    const double A = 0.5 * (sqrt(squared_norm(cross(e, X2 - X0))) +
                            sqrt(squared_norm(cross(X0 - X1, X3 - X1))));
    Element el{};
    el.v[0] = a;
    el.v[1] = b;
    el.v[2] = c;
    el.v[3] = d;
    el.rest_angle = static_cast<Real>(rest_angle);
    el.stiffness = static_cast<Real>(A > 0.0 ? k * squared_norm(e) / A : 0.0);
    el.k_d = static_cast<Real>(k_d);
    return el;
  }

  // ---- geometry -----------------------------------------------------------------------------
  /// The hinge at x: its edge, the two wings' normals, the angle and the angle's gradient
  /// coefficients (shared by energy, gradient and Hessian).
  struct Geometry {
    /// edge x₁ − x₀ and its direction
    ///@{
    Vec3 e, eh;
    ///@}
    Real le;          ///< ‖e‖
    Vec3 N[2];        ///< triangle normals (unnormalized)
    Real nsq[2];      ///< ‖N_T‖²
    Vec3 w[2];        ///< N_T/‖N_T‖²
    Real c[4][2];     ///< ∇_kθ = Σ_T c[k][T] w[T]
    Real theta;       ///< θ ∈ (−π, π]
  };

  /// False for a degenerate hinge (see the header comment); g is then incomplete.
  VBD_HD static bool geometry(const Vec3* x, Geometry& g) {
    using std::sqrt;
    g.e = x[1] - x[0];
    const Real le2 = squared_norm(g.e);
    g.N[0] = cross(g.e, x[2] - x[0]);
    g.N[1] = cross(x[0] - x[1], x[3] - x[1]);
    g.nsq[0] = squared_norm(g.N[0]);
    g.nsq[1] = squared_norm(g.N[1]);
    // ‖N_T‖ = height_T ‖e‖ > DEGENERATE ‖e‖²  ⇔  ‖N_T‖² > DEGENERATE² ‖e‖⁴.
    const Real lim = DEGENERATE * DEGENERATE * le2 * le2;
    if (!(le2 > Real(0)) || !(g.nsq[0] > lim) || !(g.nsq[1] > lim)) return false;
    g.le = sqrt(le2);
    g.eh = (Real(1) / g.le) * g.e;
    for (int T = 0; T < 2; ++T) g.w[T] = (Real(1) / g.nsq[T]) * g.N[T];
    g.theta = atan2_poly(dot(cross(g.N[0], g.N[1]), g.e), g.le * dot(g.N[0], g.N[1]));
    g.c[0][0] = dot(x[1] - x[2], g.eh);
    g.c[1][0] = dot(x[2] - x[0], g.eh);
    g.c[2][0] = -g.le;
    g.c[3][0] = Real(0);
    g.c[0][1] = dot(x[1] - x[3], g.eh);
    g.c[1][1] = dot(x[3] - x[0], g.eh);
    g.c[2][1] = Real(0);
    g.c[3][1] = -g.le;
    return true;
  }

  /// ∇_kθ = Σ_T c[k][T] w[T] (k < 4) from a complete (non-degenerate) g.
  VBD_HD static Vec3 angle_gradient(const Geometry& g, int k) {
    return g.c[k][0] * g.w[0] + g.c[k][1] * g.w[1];
  }

  /// ∇_l c[k][T] (T = 0: opposite vertex 2, T = 1: opposite vertex 3).
  VBD_HD static Vec3 coefficient_gradient(const Geometry& g, const Vec3* x, int T, int k, int l) {
    const int o = 2 + T;
    if (k == o) {
      if (l == 0) return g.eh;
      if (l == 1) return -g.eh;
      return Vec3::zero();
    }
    if (k == 0 || k == 1) {
      // c = u·ê with u = x₁ − x_o (k = 0) or x_o − x₀ (k = 1).
      const Vec3 u = k == 0 ? x[1] - x[o] : x[o] - x[0];
      const Vec3 Pu = (Real(1) / g.le) * (u - dot(u, g.eh) * g.eh);  // (∂ê/∂x₁) u
      if (l == o) return k == 0 ? -g.eh : g.eh;
      if (l == 0) return k == 0 ? -Pu : -g.eh - Pu;
      if (l == 1) return k == 0 ? g.eh + Pu : Pu;
      return Vec3::zero();
    }
    return Vec3::zero();
  }

  /// ∂N_T/∂x_l as the vector c of [c]×, with `zero` set when it vanishes.
  VBD_HD static Vec3 normal_derivative(const Vec3* x, int T, int l, bool& zero) {
    zero = false;
    if (T == 0) {  // triangle (0, 1, 2)
      if (l == 0) return x[2] - x[1];
      if (l == 1) return x[0] - x[2];
      if (l == 2) return x[1] - x[0];
    } else {  // triangle (1, 0, 3)
      if (l == 1) return x[3] - x[0];
      if (l == 0) return x[1] - x[3];
      if (l == 3) return x[0] - x[1];
    }
    zero = true;
    return Vec3::zero();
  }

  /// ∂²θ/∂x_k∂x_l.
  VBD_HD static Mat3 angle_hessian(const Geometry& g, const Vec3* x, int k, int l) {
    Mat3 H = Mat3::zero();
    for (int T = 0; T < 2; ++T) {
      add_outer(H, Real(1), g.w[T], coefficient_gradient(g, x, T, k, l));
      const Real ck = g.c[k][T];
      if (ck == Real(0)) continue;
      bool zero = false;
      const Vec3 a = normal_derivative(x, T, l, zero);
      if (zero) continue;
      // ∂w/∂x_l = (I − 2 w Nᵀ) [a]× / ‖N‖², and Nᵀ[a]× = ([a]×ᵀ N)ᵀ = (N × a)ᵀ.
      Mat3 D = cross_matrix(a);
      add_outer(D, Real(-2), g.w[T], cross(g.N[T], a));
      H += (ck / g.nsq[T]) * D;
    }
    return H;
  }

  /// δ = θ − θ₀ wrapped into (−π, π], for θ and θ₀ in [−π, π].
  VBD_HD static Real wrapped_delta(const Element& el, Real theta) {
    Real d = theta - el.rest_angle;
    if (d > PI) d -= Real(2) * PI;
    else if (d <= -PI) d += Real(2) * PI;
    return d;
  }

  // ---- ForceElement interface ---------------------------------------------------------------
  /// E = k̄ δ², δ = θ − θ₀ wrapped into (−π, π]; 0 for a degenerate hinge.
  VBD_HD static Real energy(const Element& el, const Vec3* x) {
    Geometry g;
    if (!geometry(x, g)) return Real(0);
    const Real d = wrapped_delta(el, g.theta);
    return el.stiffness * d * d;
  }

  /// grad[k] = 2k̄ δ ∇_kθ; all zero for a degenerate hinge.
  VBD_HD static void gradient(const Element& el, const Vec3* x, Vec3* grad) {
    Geometry g;
    if (!geometry(x, g)) {
      for (int k = 0; k < 4; ++k) grad[k] = Vec3::zero();
      return;
    }
    const Real s = Real(2) * el.stiffness * wrapped_delta(el, g.theta);
    for (int k = 0; k < 4; ++k) grad[k] = s * angle_gradient(g, k);
  }

  /// Hij = 2k̄ (∇_iθ ∇_jθᵀ + δ ∂²θ/∂x_i∂x_j), exact; zero for a degenerate hinge.
  VBD_HD static void hessian_block(const Element& el, const Vec3* x, int i, int j, Mat3& Hij) {
    Geometry g;
    Hij = Mat3::zero();
    if (!geometry(x, g)) return;
    const Real d = wrapped_delta(el, g.theta);
    const Real k2 = Real(2) * el.stiffness;
    add_outer(Hij, k2, angle_gradient(g, i), angle_gradient(g, j));
    Hij += (k2 * d) * angle_hessian(g, x, i, j);
  }

  /// Damping matrix K⁺ = 2k̄ ∇θ ∇θᵀ (see the header comment): Kd = 2k̄ (Σ_j ∇_jθ·d_j) ∇_iθ,
  /// Kii = 2k̄ ∇_iθ ∇_iθᵀ; both zero for a degenerate hinge.
  VBD_HD VBD_FORCE_INLINE static void damping(const Element& el, const Vec3* x, int i, const Vec3* d, Vec3& Kd,
                             Mat3& Kii) {
    Geometry g;
    Kd = Vec3::zero();
    Kii = Mat3::zero();
    if (!geometry(x, g)) return;
    const Real k2 = Real(2) * el.stiffness;
    const Vec3 gi = angle_gradient(g, i);
    Real s = Real(0);
    for (int j = 0; j < 4; ++j) s += dot(angle_gradient(g, j), d[j]);
    Kd = (k2 * s) * gi;
    add_outer(Kii, k2, gi, gi);
  }

  // ---- vertex-centric form (the solver's sweep; see StableNeoHookeanTet::Local) -----------
  ///
  /// The record is the hinge seen from one of its vertices, stored so that the vertex is v[0]
  /// (an edge vertex) or v[2] (an opposite vertex): a vertex at v[1] or v[3] is brought to v[0]
  /// or v[2] by swapping v0 ↔ v1 and v2 ↔ v3, which swaps the two triangles, negates e and
  /// leaves N₁ × N₂ · e, N₁ · N₂ and so θ unchanged (N₁' = N₂, N₂' = N₁). The projected block
  /// needs θ and ∇_iθ of that one vertex only:
  ///   v[0]: ∇₀θ = a₀ N₁ + a₁ N₂, a_T = ((x₁ − x_o) · e)/(‖e‖ ‖N_T‖²), o = 2, 3;
  ///   v[2]: ∇₂θ = −‖e‖/‖N₁‖² N₁.
  /// accumulate_local_all evaluates a vertex's records as one branch-free loop (selects for
  /// the role, the angle wrap and the degenerate hinges; atan2_poly for θ), which the compiler
  /// vectorizes across records. The unprojected block (δ ∂²θ_ii) goes through accumulate().
  ///
  /// Damped (DAMPED, k_d/h = c): damping()'s row is k2 (Σ_j ∇_jθ·d_j) ∇_iθ with d_j = x_j − x_j^t,
  /// and Σ_j ∇_jθ·d_j (θ's derivative along d, the same in the record's vertex order) is, with
  /// e = x₁ − x₀, p = x₂ − x₀, q = x₃ − x₁ as in the loop,
  ///   [N₁·((‖e‖² − p·e) d₀ + (p·e) d₁ − ‖e‖² d₂)] / (‖e‖ ‖N₁‖²)
  ///   + [N₂·(−(q·e) d₀ + (q·e + ‖e‖²) d₁ − ‖e‖² d₃)] / (‖e‖ ‖N₂‖²)
  /// (the loop subtracts d₀ from every d_j first, which changes nothing as Σ_j ∇_jθ = 0);
  /// K⁺_ii = k2 ∇_iθ ∇_iθᵀ is the projected block.
  ///
  /// Layout: 32 bytes in float and double (a power of two, so the vectorizer loads the fields
  /// of consecutive records as strided groups); the role is the sign of the last index: v3 holds
  /// x₃'s index for a v[0] record and its complement ~index (negative) for a v[2] record.
  struct alignas(32) Local {
    Index v[3];       ///< the hinge's v0, v1, v2 in the record's order (model numbering)
    Index v3;         ///< index of v[3], or ~index when the vertex is v[2]
    Real rest_angle;  ///< θ₀
    Real k2;          ///< 2 k̄
    /// True when the record's vertex is v[2] (an opposite vertex), false for v[0].
    VBD_HD bool opposite() const { return v3 < 0; }
    /// Index of the hinge's v3 (model numbering), the role sign removed.
    VBD_HD Index vertex3() const { return v3 < 0 ? ~v3 : v3; }
  };
  static_assert(sizeof(Local) == 32);

  /// The record of e's vertex i (0…3): for i = 1 or 3 the vertices are swapped (v0 ↔ v1,
  /// v2 ↔ v3) so that the vertex is v[0] or v[2].
  static Local make_local(const Element& e, int i) {
    Local l{};
    const bool swap = i == 1 || i == 3;
    l.v[0] = e.v[swap ? 1 : 0];
    l.v[1] = e.v[swap ? 0 : 1];
    l.v[2] = e.v[swap ? 3 : 2];
    const Index v3 = e.v[swap ? 2 : 3];
    l.v3 = i >= 2 ? ~v3 : v3;
    l.rest_angle = e.rest_angle;
    l.k2 = Real(2) * e.stiffness;
    return l;
  }

  /// The element a record stands for (vertex order of the record, no damping).
  VBD_HD static Element element_of(const Local& l) {
    Element e{};
    for (int k = 0; k < 3; ++k) e.v[k] = l.v[k];
    e.v[3] = l.vertex3();
    e.rest_angle = l.rest_angle;
    e.stiffness = Real(0.5) * l.k2;
    e.k_d = Real(0);
    return e;
  }

  /// All of one vertex's records: f −= Σ k2 δ ∇_iθ, H += Σ k2 ∇_iθ ∇_iθᵀ (PROJECT), or the
  /// exact blocks through accumulate() (!PROJECT); DAMPED adds the damping terms (k_d of
  /// record k: damp.k_d[k]).
  template <bool PROJECT, bool DAMPED = false>
  VBD_HD VBD_FORCE_INLINE static void accumulate_local_all(const Local* rec, Index n,
                                                           const Vec3& xi, const Vec3* x,
                                                           Vec3& f, SymMat3T<Real>& H,
                                                           const RecordDamping<Real>& damp = {}) {
    (void)xi;  // x[v[0]] or x[v[2]] is xi
    if constexpr (!PROJECT) {
      for (Index k = 0; k < n; ++k) {
        const Local& l = rec[k];
        const Index vs[4] = {l.v[0], l.v[1], l.v[2], l.vertex3()};
        const Vec3 xs[4] = {x[vs[0]], x[vs[1]], x[vs[2]], x[vs[3]]};
        const int role = l.opposite() ? 2 : 0;
        Mat3 Hi = Mat3::zero();
        accumulate<false>(element_of(l), xs, role, f, Hi);
        if constexpr (DAMPED) {
          Vec3 ds[4];
          for (int q = 0; q < 4; ++q) ds[q] = xs[q] - damp.x_t[vs[q]];
          Vec3 Kd;
          Mat3 Kii;
          damping(element_of(l), xs, role, ds, Kd, Kii);
          const Real c = damp.k_d[k] * damp.inv_h;
          f -= c * Kd;
          Hi += c * Kii;
        }
        H.xx += Hi.m[0][0];
        H.yy += Hi.m[1][1];
        H.zz += Hi.m[2][2];
        H.xy += Real(0.5) * (Hi.m[0][1] + Hi.m[1][0]);
        H.xz += Real(0.5) * (Hi.m[0][2] + Hi.m[2][0]);
        H.yz += Real(0.5) * (Hi.m[1][2] + Hi.m[2][1]);
      }
    } else {
      using std::sqrt;
      Real fx = Real(0), fy = Real(0), fz = Real(0);
      Real hxx = Real(0), hyy = Real(0), hzz = Real(0), hxy = Real(0), hxz = Real(0),
           hyz = Real(0);
      const Real* xr = x[0].v;  // Vec3T is exactly three Reals (types.hpp)
      const Real* tr = DAMPED ? damp.x_t[0].v : nullptr;
      const Real dix = damp.dxi[0], diy = damp.dxi[1], diz = damp.dxi[2];
      // the next vertex's records (the sweep reads them in storage order; see prefetch.hpp)
      detail::prefetch_following(rec, std::size_t(n) * sizeof(Local));
      VBD_PRAGMA_SIMD("omp simd reduction(+ : fx, fy, fz, hxx, hyy, hzz, hxy, hxz, hyz)")
      for (Index k = 0; k < n; ++k) {
        const Local& l = rec[k];
        // positions through one flat base and 3·index offsets (a vector gather)
        const bool opp = l.v3 < 0;
        const Index i0 = 3 * l.v[0], i1 = 3 * l.v[1], i2 = 3 * l.v[2];
        const Index i3 = 3 * (opp ? ~l.v3 : l.v3);
        const Real ex = xr[i1] - xr[i0], ey = xr[i1 + 1] - xr[i0 + 1], ez = xr[i1 + 2] - xr[i0 + 2];
        const Real px = xr[i2] - xr[i0], py = xr[i2 + 1] - xr[i0 + 1], pz = xr[i2 + 2] - xr[i0 + 2];
        const Real qx = xr[i3] - xr[i1], qy = xr[i3 + 1] - xr[i1 + 1], qz = xr[i3 + 2] - xr[i1 + 2];
        // N₁ = e × (x₂ − x₀), N₂ = (x₀ − x₁) × (x₃ − x₁) = q × e
        const Real ax = ey * pz - ez * py, ay = ez * px - ex * pz, az = ex * py - ey * px;
        const Real bx = qy * ez - qz * ey, by = qz * ex - qx * ez, bz = qx * ey - qy * ex;
        const Real le2 = ex * ex + ey * ey + ez * ez;
        const Real n0 = ax * ax + ay * ay + az * az, n1 = bx * bx + by * by + bz * bz;
        const Real lim = DEGENERATE * DEGENERATE * le2 * le2;
        const bool ok = (le2 > Real(0)) & (n0 > lim) & (n1 > lim);  // no short circuit
        const Real le = sqrt(le2);
        // (N₁ × N₂) · e and ‖e‖ N₁ · N₂
        const Real cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
        const Real sn = cx * ex + cy * ey + cz * ez;
        const Real cs = le * (ax * bx + ay * by + az * bz);
        const Real theta = atan2_poly(sn, cs);
        const Real d0 = theta - l.rest_angle;
        const Real dm = d0 - Real(2) * PI, dp = d0 + Real(2) * PI;
        const Real d = d0 > PI ? dm : (d0 <= -PI ? dp : d0);
        // role coefficients (the divisions of a degenerate hinge are discarded below)
        const Real r0 = Real(1) / (le * n0), r1 = Real(1) / (le * n1);
        // (x₁ − x₂) · e = le² − p · e,  (x₁ − x₃) · e = −q · e
        const Real pe = px * ex + py * ey + pz * ez, qe = qx * ex + qy * ey + qz * ez;
        const Real a0o = -le2 * r0, a0e = (le2 - pe) * r0, a1e = -qe * r1;
        const Real a0 = ok ? (opp ? a0o : a0e) : Real(0);
        const Real a1 = ok ? (opp ? Real(0) : a1e) : Real(0);
        const Real gx = a0 * ax + a1 * bx, gy = a0 * ay + a1 * by, gz = a0 * az + a1 * bz;
        const Real k2d = l.k2 * d;
        Real c = ok ? k2d : Real(0);
        Real k2 = l.k2;
        if constexpr (DAMPED) {
          // θ's derivative along d (see above) with d₀ subtracted from every d_j (Σ_j ∇_jθ = 0):
          // D_j = d_j − d₀, then [N₁·((p·e) D₁ − ‖e‖² D₂)]/(‖e‖‖N₁‖²) + [N₂·((q·e + ‖e‖²) D₁
          // − ‖e‖² D₃)]/(‖e‖‖N₂‖²). The record's own vertex (v[0] or v[2]) has d = damp.dxi,
          // so x^t is read at the three others only.
          const Index io = opp ? i0 : i2;  // the one of v[0], v[2] that is not the vertex
          const Real dox = xr[io] - tr[io], doy = xr[io + 1] - tr[io + 1],
                     doz = xr[io + 2] - tr[io + 2];
          const Real d0x = opp ? dox : dix, d0y = opp ? doy : diy, d0z = opp ? doz : diz;
          const Real d2x = opp ? dix : dox, d2y = opp ? diy : doy, d2z = opp ? diz : doz;
          const Real D1x = (xr[i1] - tr[i1]) - d0x, D1y = (xr[i1 + 1] - tr[i1 + 1]) - d0y,
                     D1z = (xr[i1 + 2] - tr[i1 + 2]) - d0z;
          const Real D2x = d2x - d0x, D2y = d2y - d0y, D2z = d2z - d0z;
          const Real D3x = (xr[i3] - tr[i3]) - d0x, D3y = (xr[i3 + 1] - tr[i3 + 1]) - d0y,
                     D3z = (xr[i3 + 2] - tr[i3 + 2]) - d0z;
          const Real aD1 = ax * D1x + ay * D1y + az * D1z, aD2 = ax * D2x + ay * D2y + az * D2z;
          const Real bD1 = bx * D1x + by * D1y + bz * D1z, bD3 = bx * D3x + by * D3y + bz * D3z;
          const Real sd = r0 * (pe * aD1 - le2 * aD2) + r1 * ((qe + le2) * bD1 - le2 * bD3);
          const Real ch = damp.k_d[k] * damp.inv_h;
          const Real cd = ch * l.k2 * sd;
          c = ok ? k2d + cd : Real(0);
          k2 = (Real(1) + ch) * l.k2;
        }
        fx -= c * gx;
        fy -= c * gy;
        fz -= c * gz;
        hxx += k2 * gx * gx;
        hyy += k2 * gy * gy;
        hzz += k2 * gz * gz;
        hxy += k2 * gx * gy;
        hxz += k2 * gx * gz;
        hyz += k2 * gy * gz;
      }
      add_sums(f, H, fx, fy, fz, hxx, hyy, hzz, hxy, hxz, hyz);
    }
  }

  /// One record (tests; the sweep uses accumulate_local_all).
  template <bool PROJECT, bool DAMPED = false>
  VBD_HD VBD_FORCE_INLINE static void accumulate_local(const Local& l, const Vec3& xi,
                                                       const Vec3* x, Vec3& f,
                                                       SymMat3T<Real>& H,
                                                       const RecordDamping<Real>& damp = {}) {
    accumulate_local_all<PROJECT, DAMPED>(&l, 1, xi, x, f, H, damp);
  }

  /// Adds −2k̄ δ ∇_iθ to f and 2k̄ ∇_iθ ∇_iθᵀ to H, plus 2k̄ δ ∂²θ/∂x_i² unless PROJECT;
  /// nothing for a degenerate hinge.
  template <bool PROJECT>
  VBD_HD VBD_FORCE_INLINE static void accumulate(const Element& el, const Vec3* x, int i, Vec3& f, Mat3& H) {
    Geometry g;
    if (!geometry(x, g)) return;
    const Real d = wrapped_delta(el, g.theta);
    const Real k2 = Real(2) * el.stiffness;
    const Vec3 gi = angle_gradient(g, i);
    f -= (k2 * d) * gi;
    Mat3 Hi = Mat3::zero();
    add_outer(Hi, k2, gi, gi);
    if constexpr (!PROJECT) {
      if (d != Real(0)) Hi += (k2 * d) * angle_hessian(g, x, i, i);
    }
    H += Hi;
  }
};

}  // namespace vbd
