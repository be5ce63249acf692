/// \file
/// Saint Venant–Kirchhoff membrane (cloth) triangle.
///
///   F = [x₁−x₀, x₂−x₀] D_m⁻¹  (3×2),   E = ½(FᵀF − I₂)  (2×2)
///   Ψ(F) = μ ‖E‖² + λ/2 tr(E)²,   energy = A Ψ(F)
///   P = F S,   S = 2μ E + λ tr(E) I₂
///   (∂²E/∂x_i∂x_j) = A [ (g_jᵀ S g_i) I₃ + μ (F g_j)(F g_i)ᵀ + μ (g_i·g_j) F Fᵀ + λ (F g_i)(F g_j)ᵀ ]
///
/// The continuum membrane model is the plane-stress StVK shell of e.g. Volino, Magnenat-Thalmann
/// & Faure, "A simple approach to nonlinear tensile stiffness for accurate cloth simulation",
/// ACM TOG 28(4), 2009; the discretization is the constant-strain triangle (Sifakis & Barbič,
/// "FEM simulation of 3D deformable solids", SIGGRAPH course 2012, with F 3×2 instead of 3×3:
/// the algebra of stvk_tet.hpp carries over unchanged).
///
/// Rest data. D_m = [X₁−X₀, X₂−X₀] written in a 2D orthonormal frame of the rest triangle's own
/// plane (e₁ along X₁−X₀, e₂ = n̂ × e₁), so D_m is 2×2 upper triangular with det D_m = 2A > 0.
/// A is the rest AREA (not a volume): μ and λ must be the 2D plane-stress Lamé parameters
/// multiplied by the thickness t, i.e. in N/m:
///   μ = t E/(2(1+ν)),   λ = t E ν/(1−ν²)          (lame_plane_stress(E, ν) times t)
/// The shape gradients g_i ∈ R² are the rows of D_m⁻¹ (i ≥ 1) and g₀ = −g₁ − g₂; F = Σ x_k g_kᵀ.
///
/// Projection. In the diagonal block only the geometric (gᵀSg) I₃ term can be negative (the
/// other terms are PSD for μ, λ ≥ 0); accumulate<true> uses S⁺ (the PSD part of S) there,
/// which makes it the damping matrix's K⁺_ii: PSD, analytic, exact where S ⪰ 0. Note that F Fᵀ has rank 2, so even the exact block is singular in the normal
/// direction at rest (a flat membrane has no out-of-plane stiffness: bending is a separate
/// element); VBD's inertia term keeps the per-vertex system regular.
///
/// Damping K⁺ (docs/method.md §3): the Hessian with S replaced by its PSD projection S⁺ (2×2) in the
/// geometric term, ∂P⁺ = δF S⁺ + F (2μ δE + λ tr(δE) I), δE = ½(δFᵀF + FᵀδF): PSD, zero for
/// δF = 0 (translations), equal to the Hessian where S is PSD (in particular at rest, where it
/// also vanishes on infinitesimal rotations).
#pragma once

#include <cmath>

#include "vbd/core/prefetch.hpp"
#include "vbd/core/types.hpp"
#include "vbd/energy/traits.hpp"
#include "vbd/energy/records.hpp"
#include "vbd/math/small_matrix.hpp"

namespace vbd {

namespace detail {

/// Constant-strain triangle kinematics shared by the membrane energies.
template <typename Real>
VBD_HD constexpr Mat<Real, 3, 2> membrane_deformation_gradient(const Mat2T<Real>& Dm_inv,
                                                               const Vec3T<Real>* x) {
  Mat<Real, 3, 2> Ds{};
  Ds.set_col(0, x[1] - x[0]);
  Ds.set_col(1, x[2] - x[0]);
  return Ds * Dm_inv;
}

/// The square of the largest principal stretch of the triangle at x: the larger eigenvalue of
/// FᵀF (the membranes' max_stretch_squared, traits.hpp; tearing compares it, docs/method.md §8).
template <typename Real>
VBD_HD Real membrane_max_stretch_squared(const Mat2T<Real>& Dm_inv, const Vec3T<Real>* x) {
  using std::sqrt;
  const auto F = membrane_deformation_gradient(Dm_inv, x);
  const Vec3T<Real> f0 = F.col(0), f1 = F.col(1);
  const Real a = dot(f0, f0), c = dot(f1, f1), bb = dot(f0, f1);
  return Real(0.5) * (a + c + sqrt((a - c) * (a - c) + Real(4) * bb * bb));
}

template <typename Real>
VBD_HD constexpr Vec2T<Real> membrane_shape_gradient(const Mat2T<Real>& Dm_inv, int i) {
  if (i > 0) return Dm_inv.row(i - 1);
  return -(Dm_inv.row(0) + Dm_inv.row(1));
}

/// PSD projection of a symmetric 2×2 matrix (closed form: with eigenvalues l₁ > 0 > l₂ the
/// result is l₁ v vᵀ = l₁ (S − l₂ I)/(l₁ − l₂)).
template <typename Real>
VBD_HD inline Mat2T<Real> membrane_project_psd2(const Mat2T<Real>& S) {
  using std::sqrt;
  const Real m = Real(0.5) * (S.m[0][0] + S.m[1][1]);
  const Real h = Real(0.5) * (S.m[0][0] - S.m[1][1]);
  const Real b = Real(0.5) * (S.m[0][1] + S.m[1][0]);
  const Real r = sqrt(h * h + b * b);
  const Real l1 = m + r, l2 = m - r;
  if (l2 >= Real(0)) return S;
  if (l1 <= Real(0)) return Mat2T<Real>::zero();
  Mat2T<Real> o = S;
  add_diagonal(o, -l2);
  return (l1 / (l1 - l2)) * o;
}

/// Rest data of a triangle: D_m⁻¹ in the triangle's own orthonormal frame and the rest area.
/// A degenerate triangle (zero area or coincident X₀, X₁) gives D_m⁻¹ = 0 and area 0, i.e. an
/// element with zero energy and zero forces; mesh validation is expected to reject it first.
struct MembraneRest {
  Mat2T<double> Dm_inv;
  double area;
};

VBD_HD inline MembraneRest membrane_rest(const Vec3d& X0, const Vec3d& X1, const Vec3d& X2) {
  using std::sqrt;
  MembraneRest r{Mat2T<double>::zero(), 0.0};
  const Vec3d d1 = X1 - X0, d2 = X2 - X0;
  const Vec3d n = cross(d1, d2);
  const double l1 = sqrt(squared_norm(d1));
  const double nn = sqrt(squared_norm(n));
  if (!(l1 > 0.0) || !(nn > 0.0)) return r;
  const Vec3d e1 = (1.0 / l1) * d1;
  const Vec3d e2 = (1.0 / (nn * l1)) * cross(n, d1);  // n̂ × e₁, unit, in-plane, ⊥ e₁
  const double a = dot(d2, e1), c = dot(d2, e2);       // D_m = [[l1, a], [0, c]], c > 0
  r.Dm_inv.m[0][0] = 1.0 / l1;
  r.Dm_inv.m[0][1] = -a / (l1 * c);
  r.Dm_inv.m[1][0] = 0.0;
  r.Dm_inv.m[1][1] = 1.0 / c;
  r.area = 0.5 * nn;
  return r;
}

}  // namespace detail

/// Saint Venant–Kirchhoff membrane triangle element (see the header comment); RealT is float
/// or double.
template <typename RealT>
struct StVKMembrane {
  using Real = RealT;                 ///< scalar type
  using Vec2 = Vec2T<Real>;           ///< 2-vector of Real (shape gradients)
  using Vec3 = Vec3T<Real>;           ///< 3-vector of Real
  using Mat2 = Mat2T<Real>;           ///< 2×2 matrix of Real (D_m⁻¹, strain, stress)
  using Mat3 = Mat3T<Real>;           ///< 3×3 matrix of Real
  using Mat32 = Mat<Real, 3, 2>;      ///< 3×2 matrix of Real (the deformation gradient F)
  static constexpr int VERTICES = 3;  ///< vertices per element
  static constexpr const char* NAME = "stvk_membrane";           ///< type name in messages
  static constexpr bool RIGID_INVARIANT = true;  ///< traits.hpp
  static constexpr SurfaceKind SURFACE = SurfaceKind::triangle;  ///< traits.hpp
  static constexpr TearRole TEAR = TearRole::triangle;           ///< traits.hpp

  /// One triangle: vertices, rest data and material (make_element() fills it).
  struct Element {
    Index v[3];   ///< vertices x₀, x₁, x₂ (model numbering)
    Mat2 Dm_inv;  ///< inverse rest shape matrix in the triangle's own 2D frame
    Real area;    ///< rest area
    /// Plane-stress Lamé parameters μ, λ times thickness (N/m)
    ///@{
    Real mu, lambda;
    ///@}
    Real k_d;         ///< Rayleigh damping
  };

  /// Tearing's hooks (traits.hpp): the largest principal stretch squared at x, the rest area.
  ///@{
  static Real max_stretch_squared(const Element& e, const Vec3* x) {
    return detail::membrane_max_stretch_squared(e.Dm_inv, x);
  }
  static double rest_area(const Element& e) { return double(e.area); }
  ///@}

  /// Rest data computed in double from the rest positions, then cast. Throws nothing: the
  /// caller validates (a degenerate triangle yields an inert element, see membrane_rest).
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

  /// Green strain E = ½(FᵀF − I₂) of the 3×2 deformation gradient F.
  VBD_HD static void strain(const Mat32& F, Mat2& E) {
    E = transpose(F) * F;
    add_diagonal(E, Real(-1));
    E = Real(0.5) * E;
  }

  /// Second Piola–Kirchhoff stress S = 2μ E + λ tr(E) I₂ of F, N/m.
  VBD_HD static void stress(const Element& e, const Mat32& F, Mat2& S) {
    Mat2 E;
    strain(F, E);
    S = (Real(2) * e.mu) * E;
    add_diagonal(S, e.lambda * trace(E));
  }

  /// A (μ ‖E‖² + λ/2 tr(E)²), J.
  VBD_HD static Real energy(const Element& e, const Vec3* x) {
    const Mat32 F = detail::membrane_deformation_gradient(e.Dm_inv, x);
    Mat2 E;
    strain(F, E);
    const Real tr = trace(E);
    return e.area * (e.mu * frobenius_dot(E, E) + Real(0.5) * e.lambda * tr * tr);
  }

  /// g[k] = A P g_k, P = F S, for the three vertices.
  VBD_HD static void gradient(const Element& e, const Vec3* x, Vec3* g) {
    const Mat32 F = detail::membrane_deformation_gradient(e.Dm_inv, x);
    Mat2 S;
    stress(e, F, S);
    const Mat32 P = F * S;
    for (int k = 0; k < 3; ++k) g[k] = e.area * (P * detail::membrane_shape_gradient(e.Dm_inv, k));
  }

  /// Hij = ∂²E/∂x_i∂x_j, exact (the formula in the header comment).
  VBD_HD static void hessian_block(const Element& e, const Vec3* x, int i, int j, Mat3& Hij) {
    const Mat32 F = detail::membrane_deformation_gradient(e.Dm_inv, x);
    Mat2 S;
    stress(e, F, S);
    const Vec2 gi = detail::membrane_shape_gradient(e.Dm_inv, i);
    const Vec2 gj = detail::membrane_shape_gradient(e.Dm_inv, j);
    const Vec3 Fgi = F * gi, Fgj = F * gj;
    Hij = Mat3::zero();
    add_diagonal(Hij, dot(gj, S * gi));
    add_outer(Hij, e.mu, Fgj, Fgi);
    Hij += (e.mu * dot(gi, gj)) * (F * transpose(F));
    add_outer(Hij, e.lambda, Fgi, Fgj);
    Hij = e.area * Hij;
  }

  /// K⁺ (see the header comment): Kd = A (δF S⁺ g_i + F δS g_i) with δF built from d.
  VBD_HD VBD_FORCE_INLINE static void damping(const Element& e, const Vec3* x, int i, const Vec3* d, Vec3& Kd,
                             Mat3& Kii) {
    const Mat32 F = detail::membrane_deformation_gradient(e.Dm_inv, x);
    const Mat32 dF = detail::membrane_deformation_gradient(e.Dm_inv, d);
    Mat2 S;
    stress(e, F, S);
    const Mat2 Sp = detail::membrane_project_psd2(S);
    const Mat2 FtdF = transpose(F) * dF;
    const Mat2 dE = Real(0.5) * (FtdF + transpose(FtdF));
    Mat2 dS = (Real(2) * e.mu) * dE;
    add_diagonal(dS, e.lambda * trace(dE));
    const Vec2 g = detail::membrane_shape_gradient(e.Dm_inv, i);
    Kd = e.area * (dF * (Sp * g) + F * (dS * g));
    const Vec3 Fg = F * g;
    Kii = (e.mu * dot(g, g)) * (F * transpose(F));
    add_outer(Kii, e.mu + e.lambda, Fg, Fg);
    add_diagonal(Kii, dot(g, Sp * g));
    Kii = e.area * Kii;
  }

  // ---- vertex-centric form (the solver's sweep; see StableNeoHookeanTet::Local) -----------
  ///
  /// With the other vertices o_p (p = 0, 1, local order), e_p = x_{o_p} − x_i and g_p their
  /// shape gradients, F = Σ_p e_p g_pᵀ (Σ_k g_k = 0), so the columns of F are
  /// f_c = Σ_p g_p[c] e_p and F Fᵀ = f₀f₀ᵀ + f₁f₁ᵀ; g_i = −(g₀ + g₁). The block is accumulate()'s
  /// with the area folded into the Lamé parameters (A S is the stress of (Aμ, Aλ), and
  /// (A S)⁺ = A S⁺ for A >= 0).
  ///
  /// Damped (DAMPED, k_d/h = c): with δ_p = d_{o_p} − d_i, d_k = x_k − x_k^t, the columns of δF
  /// are δf_c = Σ_p g_p[c] δ_p; δE = ½(δFᵀF + FᵀδF), and damping()'s row is
  ///   K⁺_i· d = δF (A S⁺ g_i) + F (A δS g_i),   A δS = 2Aμ δE + Aλ tr(δE) I,
  /// while K⁺_ii is the projected block: H gets the block plus c times the projected block.
  /// Padded to 8 Reals (32 bytes in float, 64 in double: a power of two, so the vectorizer loads
  /// the fields of consecutive records as strided groups).
  struct alignas(8 * sizeof(Real)) Local {
    Index v[2];    ///< the other vertices o₀, o₁
    Real G[2][2];  ///< G[p] = g_{o_p}, the shape gradient of o_p
    /// A μ and A λ, N·m
    ///@{
    Real Amu, Alambda;
    ///@}
  };

  /// The record of e's vertex i (0, 1 or 2); rest data in double from D_m⁻¹, then cast.
  static Local make_local(const Element& e, int i) {
    const Mat2T<double> Dm_inv = cast<double>(e.Dm_inv);
    Local l{};
    int p = 0;
    for (int k = 0; k < 3; ++k) {
      if (k == i) continue;
      l.v[p] = e.v[k];
      const Vec2T<double> g = detail::membrane_shape_gradient(Dm_inv, k);
      l.G[p][0] = Real(g[0]);
      l.G[p][1] = Real(g[1]);
      ++p;
    }
    l.Amu = Real(double(e.area) * double(e.mu));
    l.Alambda = Real(double(e.area) * double(e.lambda));
    return l;
  }

  /// Adds vertex xi's block of the record's element, the same as accumulate(); x holds all
  /// vertex positions (model numbering). DAMPED adds the damping terms with k_d = damp.k_d[0]
  /// (see RecordDamping).
  template <bool PROJECT, bool DAMPED = false>
  VBD_HD VBD_FORCE_INLINE static void accumulate_local(const Local& l, const Vec3& xi,
                                                       const Vec3* x, Vec3& f,
                                                       SymMat3T<Real>& H,
                                                       const RecordDamping<Real>& damp = {}) {
    const Vec3 e0 = x[l.v[0]] - xi, e1 = x[l.v[1]] - xi;
    const Vec3 f0 = l.G[0][0] * e0 + l.G[1][0] * e1;
    const Vec3 f1 = l.G[0][1] * e0 + l.G[1][1] * e1;
    const Real gi0 = -(l.G[0][0] + l.G[1][0]), gi1 = -(l.G[0][1] + l.G[1][1]);
    // A S = 2Aμ E + Aλ tr(E) I,  E = ½(FᵀF − I)
    const Real E00 = Real(0.5) * (dot(f0, f0) - Real(1));
    const Real E11 = Real(0.5) * (dot(f1, f1) - Real(1));
    const Real E01 = Real(0.5) * dot(f0, f1);
    const Real lt = l.Alambda * (E00 + E11);
    Mat2 S{};
    S.m[0][0] = Real(2) * l.Amu * E00 + lt;
    S.m[1][1] = Real(2) * l.Amu * E11 + lt;
    S.m[0][1] = S.m[1][0] = Real(2) * l.Amu * E01;
    const Real Sg0 = S.m[0][0] * gi0 + S.m[0][1] * gi1;
    const Real Sg1 = S.m[1][0] * gi0 + S.m[1][1] * gi1;
    f -= Sg0 * f0 + Sg1 * f1;
    const Vec3 Fg = gi0 * f0 + gi1 * f1;
    const Real mgg = l.Amu * (gi0 * gi0 + gi1 * gi1);
    add_outer(H, mgg, f0);
    add_outer(H, mgg, f1);
    add_outer(H, l.Amu + l.Alambda, Fg);
    if constexpr (DAMPED) {
      const Real c = damp.k_d[0] * damp.inv_h;
      const Vec3 d0 = (x[l.v[0]] - damp.x_t[l.v[0]]) - damp.dxi;
      const Vec3 d1 = (x[l.v[1]] - damp.x_t[l.v[1]]) - damp.dxi;
      const Vec3 df0 = l.G[0][0] * d0 + l.G[1][0] * d1;
      const Vec3 df1 = l.G[0][1] * d0 + l.G[1][1] * d1;
      const Mat2 Sp = detail::membrane_project_psd2(S);
      const Real Spg0 = Sp.m[0][0] * gi0 + Sp.m[0][1] * gi1;
      const Real Spg1 = Sp.m[1][0] * gi0 + Sp.m[1][1] * gi1;
      const Real dE00 = dot(df0, f0), dE11 = dot(df1, f1);
      const Real dE01 = Real(0.5) * (dot(df0, f1) + dot(f0, df1));
      const Real dlt = l.Alambda * (dE00 + dE11);
      const Real dS00 = Real(2) * l.Amu * dE00 + dlt, dS11 = Real(2) * l.Amu * dE11 + dlt;
      const Real dS01 = Real(2) * l.Amu * dE01;
      const Real dSg0 = dS00 * gi0 + dS01 * gi1, dSg1 = dS01 * gi0 + dS11 * gi1;
      f -= c * (Spg0 * df0 + Spg1 * df1 + dSg0 * f0 + dSg1 * f1);
      const Real gSpg = gi0 * Spg0 + gi1 * Spg1;
      // K⁺_ii = the projected block
      add_outer(H, c * mgg, f0);
      add_outer(H, c * mgg, f1);
      add_outer(H, c * (l.Amu + l.Alambda), Fg);
      add_diagonal(H, (PROJECT ? Real(1) + c : c) * gSpg);
      if constexpr (!PROJECT) add_diagonal(H, gi0 * Sg0 + gi1 * Sg1);
    } else if constexpr (PROJECT) {
      // See accumulate(): S⁺ in the geometric term.
      const Mat2 Sp = detail::membrane_project_psd2(S);
      add_diagonal(H, gi0 * (Sp.m[0][0] * gi0 + Sp.m[0][1] * gi1) +
                          gi1 * (Sp.m[1][0] * gi0 + Sp.m[1][1] * gi1));
    } else {
      add_diagonal(H, gi0 * Sg0 + gi1 * Sg1);
    }
  }

  /// All of one vertex's records in one branch-free loop (the PSD part of S by selects), which
  /// the compiler vectorizes across records: the same block as accumulate_local, summed in
  /// another order. gᵀS⁺g in closed form: with the eigenvalues l₁ ≥ l₂ of S, S⁺ = S (l₂ ≥ 0),
  /// 0 (l₁ ≤ 0), else l₁/(l₁ − l₂) (S − l₂ I) (membrane_project_psd2), so
  /// gᵀS⁺g = l₁ (gᵀSg − l₂ gᵀg)/(l₁ − l₂).
  /// DAMPED: S⁺g_i = t (S g_i − s g_i) with (t, s) = (1, 0) for l₂ >= 0, (0, 0) for l₁ <= 0,
  /// else (l₁/(l₁ − l₂), l₂): the damping row above, by selects as well.
  template <bool PROJECT, bool DAMPED = false>
  VBD_HD VBD_FORCE_INLINE static void accumulate_local_all(const Local* rec, Index n,
                                                           const Vec3& xi, const Vec3* x,
                                                           Vec3& f, SymMat3T<Real>& H,
                                                           const RecordDamping<Real>& damp = {}) {
    if constexpr (DAMPED) {
      accumulate_local_all_damped<PROJECT>(rec, n, xi, x, f, H, damp);
      return;
    }
    using std::sqrt;
    Real fx = Real(0), fy = Real(0), fz = Real(0);
    Real hxx = Real(0), hyy = Real(0), hzz = Real(0), hxy = Real(0), hxz = Real(0),
         hyz = Real(0);
    const Real xx = xi[0], xy = xi[1], xz = xi[2];
    const Real* xr = x[0].v;  // Vec3T is exactly three Reals (types.hpp)
    // the next vertex's records (the sweep reads them in storage order; see prefetch.hpp)
    detail::prefetch_following(rec, std::size_t(n) * sizeof(Local));
    VBD_PRAGMA_SIMD("omp simd reduction(+ : fx, fy, fz, hxx, hyy, hzz, hxy, hxz, hyz)")
    for (Index k = 0; k < n; ++k) {
      const Local& l = rec[k];
      // positions through one flat base and 3·index offsets (a vector gather)
      const Index i0 = 3 * l.v[0], i1 = 3 * l.v[1];
      const Real ax = xr[i0] - xx, ay = xr[i0 + 1] - xy, az = xr[i0 + 2] - xz;
      const Real bx = xr[i1] - xx, by = xr[i1 + 1] - xy, bz = xr[i1 + 2] - xz;
      const Real g00 = l.G[0][0], g01 = l.G[0][1], g10 = l.G[1][0], g11 = l.G[1][1];
      // columns of F
      const Real f0x = g00 * ax + g10 * bx, f0y = g00 * ay + g10 * by, f0z = g00 * az + g10 * bz;
      const Real f1x = g01 * ax + g11 * bx, f1y = g01 * ay + g11 * by, f1z = g01 * az + g11 * bz;
      const Real gi0 = -(g00 + g10), gi1 = -(g01 + g11);
      const Real E00 = Real(0.5) * (f0x * f0x + f0y * f0y + f0z * f0z - Real(1));
      const Real E11 = Real(0.5) * (f1x * f1x + f1y * f1y + f1z * f1z - Real(1));
      const Real E01 = Real(0.5) * (f0x * f1x + f0y * f1y + f0z * f1z);
      const Real lt = l.Alambda * (E00 + E11);
      const Real S00 = Real(2) * l.Amu * E00 + lt;
      const Real S11 = Real(2) * l.Amu * E11 + lt;
      const Real S01 = Real(2) * l.Amu * E01;
      const Real Sg0 = S00 * gi0 + S01 * gi1;
      const Real Sg1 = S01 * gi0 + S11 * gi1;
      fx -= Sg0 * f0x + Sg1 * f1x;
      fy -= Sg0 * f0y + Sg1 * f1y;
      fz -= Sg0 * f0z + Sg1 * f1z;
      const Real Fgx = gi0 * f0x + gi1 * f1x, Fgy = gi0 * f0y + gi1 * f1y,
                 Fgz = gi0 * f0z + gi1 * f1z;
      const Real gg = gi0 * gi0 + gi1 * gi1;
      const Real mgg = l.Amu * gg;
      const Real ml = l.Amu + l.Alambda;
      const Real gSg = gi0 * Sg0 + gi1 * Sg1;
      Real q = gSg;
      if constexpr (PROJECT) {
        const Real m = Real(0.5) * (S00 + S11), hd = Real(0.5) * (S00 - S11);
        const Real r = sqrt(hd * hd + S01 * S01);
        const Real l1 = m + r, l2 = m - r;
        // used only when l₁ > 0 > l₂; computed always (selects, no conditional arithmetic)
        const Real mixed = l1 * (gSg - l2 * gg) / (l1 - l2);
        q = l2 >= Real(0) ? gSg : (l1 <= Real(0) ? Real(0) : mixed);
      }
      hxx += mgg * (f0x * f0x + f1x * f1x) + ml * Fgx * Fgx + q;
      hyy += mgg * (f0y * f0y + f1y * f1y) + ml * Fgy * Fgy + q;
      hzz += mgg * (f0z * f0z + f1z * f1z) + ml * Fgz * Fgz + q;
      hxy += mgg * (f0x * f0y + f1x * f1y) + ml * Fgx * Fgy;
      hxz += mgg * (f0x * f0z + f1x * f1z) + ml * Fgx * Fgz;
      hyz += mgg * (f0y * f0z + f1y * f1z) + ml * Fgy * Fgz;
    }
    add_sums(f, H, fx, fy, fz, hxx, hyy, hzz, hxy, hxz, hyz);
  }

  /// The damped loop of accumulate_local_all (a separate loop so that the undamped one stays
  /// as it is).
  template <bool PROJECT>
  VBD_HD VBD_FORCE_INLINE static void accumulate_local_all_damped(
      const Local* rec, Index n, const Vec3& xi, const Vec3* x, Vec3& f, SymMat3T<Real>& H,
      const RecordDamping<Real>& damp) {
    using std::sqrt;
    Real fx = Real(0), fy = Real(0), fz = Real(0);
    Real hxx = Real(0), hyy = Real(0), hzz = Real(0), hxy = Real(0), hxz = Real(0),
         hyz = Real(0);
    const Real xx = xi[0], xy = xi[1], xz = xi[2];
    const Real dx = damp.dxi[0], dy = damp.dxi[1], dz = damp.dxi[2];
    const Real* xr = x[0].v;  // Vec3T is exactly three Reals (types.hpp)
    const Real* tr = damp.x_t[0].v;
    const Real* kd = damp.k_d;
    const Real inv_h = damp.inv_h;
    detail::prefetch_following(rec, std::size_t(n) * sizeof(Local));
    VBD_PRAGMA_SIMD("omp simd reduction(+ : fx, fy, fz, hxx, hyy, hzz, hxy, hxz, hyz)")
    for (Index k = 0; k < n; ++k) {
      const Local& l = rec[k];
      const Index i0 = 3 * l.v[0], i1 = 3 * l.v[1];
      const Real ax = xr[i0] - xx, ay = xr[i0 + 1] - xy, az = xr[i0 + 2] - xz;
      const Real bx = xr[i1] - xx, by = xr[i1 + 1] - xy, bz = xr[i1 + 2] - xz;
      // δ_p = (x_{o_p} − x_{o_p}^t) − (x_i − x_i^t)
      const Real pax = (xr[i0] - tr[i0]) - dx, pay = (xr[i0 + 1] - tr[i0 + 1]) - dy,
                 paz = (xr[i0 + 2] - tr[i0 + 2]) - dz;
      const Real pbx = (xr[i1] - tr[i1]) - dx, pby = (xr[i1 + 1] - tr[i1 + 1]) - dy,
                 pbz = (xr[i1 + 2] - tr[i1 + 2]) - dz;
      const Real g00 = l.G[0][0], g01 = l.G[0][1], g10 = l.G[1][0], g11 = l.G[1][1];
      const Real f0x = g00 * ax + g10 * bx, f0y = g00 * ay + g10 * by, f0z = g00 * az + g10 * bz;
      const Real f1x = g01 * ax + g11 * bx, f1y = g01 * ay + g11 * by, f1z = g01 * az + g11 * bz;
      const Real q0x = g00 * pax + g10 * pbx, q0y = g00 * pay + g10 * pby,
                 q0z = g00 * paz + g10 * pbz;
      const Real q1x = g01 * pax + g11 * pbx, q1y = g01 * pay + g11 * pby,
                 q1z = g01 * paz + g11 * pbz;
      const Real gi0 = -(g00 + g10), gi1 = -(g01 + g11);
      const Real E00 = Real(0.5) * (f0x * f0x + f0y * f0y + f0z * f0z - Real(1));
      const Real E11 = Real(0.5) * (f1x * f1x + f1y * f1y + f1z * f1z - Real(1));
      const Real E01 = Real(0.5) * (f0x * f1x + f0y * f1y + f0z * f1z);
      const Real lt = l.Alambda * (E00 + E11);
      const Real S00 = Real(2) * l.Amu * E00 + lt;
      const Real S11 = Real(2) * l.Amu * E11 + lt;
      const Real S01 = Real(2) * l.Amu * E01;
      const Real Sg0 = S00 * gi0 + S01 * gi1;
      const Real Sg1 = S01 * gi0 + S11 * gi1;
      const Real gg = gi0 * gi0 + gi1 * gi1;
      const Real gSg = gi0 * Sg0 + gi1 * Sg1;
      // S⁺ g_i by selects
      const Real m = Real(0.5) * (S00 + S11), hd = Real(0.5) * (S00 - S11);
      const Real r = sqrt(hd * hd + S01 * S01);
      const Real l1 = m + r, l2 = m - r;
      const Real tm = l1 / (l1 - l2);  // used only when l₁ > 0 > l₂
      const Real t = l2 >= Real(0) ? Real(1) : (l1 <= Real(0) ? Real(0) : tm);
      const Real sh = l2 >= Real(0) ? Real(0) : l2;
      const Real Spg0 = t * (Sg0 - sh * gi0), Spg1 = t * (Sg1 - sh * gi1);
      const Real gSpg = t * (gSg - sh * gg);
      // A δS g_i
      const Real dE00 = q0x * f0x + q0y * f0y + q0z * f0z;
      const Real dE11 = q1x * f1x + q1y * f1y + q1z * f1z;
      const Real dE01 = Real(0.5) * (q0x * f1x + q0y * f1y + q0z * f1z + f0x * q1x +
                                     f0y * q1y + f0z * q1z);
      const Real dlt = l.Alambda * (dE00 + dE11);
      const Real dS00 = Real(2) * l.Amu * dE00 + dlt, dS11 = Real(2) * l.Amu * dE11 + dlt;
      const Real dS01 = Real(2) * l.Amu * dE01;
      const Real dSg0 = dS00 * gi0 + dS01 * gi1, dSg1 = dS01 * gi0 + dS11 * gi1;
      const Real c = kd[k] * inv_h;
      // f −= A S g_i's row + c K⁺_i· d
      const Real u0 = Sg0 + c * dSg0, u1 = Sg1 + c * dSg1;
      const Real v0 = c * Spg0, v1 = c * Spg1;
      fx -= u0 * f0x + u1 * f1x + v0 * q0x + v1 * q1x;
      fy -= u0 * f0y + u1 * f1y + v0 * q0y + v1 * q1y;
      fz -= u0 * f0z + u1 * f1z + v0 * q0z + v1 * q1z;
      const Real Fgx = gi0 * f0x + gi1 * f1x, Fgy = gi0 * f0y + gi1 * f1y,
                 Fgz = gi0 * f0z + gi1 * f1z;
      const Real s = Real(1) + c;
      const Real mgg = s * (l.Amu * gg);
      const Real ml = s * (l.Amu + l.Alambda);
      const Real q = PROJECT ? s * gSpg : gSg + c * gSpg;
      hxx += mgg * (f0x * f0x + f1x * f1x) + ml * Fgx * Fgx + q;
      hyy += mgg * (f0y * f0y + f1y * f1y) + ml * Fgy * Fgy + q;
      hzz += mgg * (f0z * f0z + f1z * f1z) + ml * Fgz * Fgz + q;
      hxy += mgg * (f0x * f0y + f1x * f1y) + ml * Fgx * Fgy;
      hxz += mgg * (f0x * f0z + f1x * f1z) + ml * Fgx * Fgz;
      hyz += mgg * (f0y * f0z + f1y * f1z) + ml * Fgy * Fgz;
    }
    add_sums(f, H, fx, fy, fz, hxx, hyy, hzz, hxy, hxz, hyz);
  }

  /// Adds −A P g_i to f and the diagonal block (i, i) to H; PROJECT uses S⁺ in the geometric
  /// term (see the header comment).
  template <bool PROJECT>
  VBD_HD VBD_FORCE_INLINE static void accumulate(const Element& e, const Vec3* x, int i, Vec3& f, Mat3& H) {
    const Mat32 F = detail::membrane_deformation_gradient(e.Dm_inv, x);
    Mat2 S;
    stress(e, F, S);
    const Vec2 g = detail::membrane_shape_gradient(e.Dm_inv, i);
    const Vec3 Fg = F * g;
    const Vec2 Sg = S * g;
    f -= e.area * (F * Sg);
    Mat3 Hi = (e.mu * dot(g, g)) * (F * transpose(F));
    add_outer(Hi, e.mu + e.lambda, Fg, Fg);
    if constexpr (PROJECT) {
      // Only the geometric (gᵀSg) I term can be negative; with S replaced by its PSD part
      // S⁺ (closed-form 2×2) the block is a sum of PSD terms — the damping matrix's K⁺_ii,
      // equal to the exact block wherever S ⪰ 0. Cloth buckles all the time, so this
      // analytic form matters: an eigenvalue clamp per compressed triangle cost 3× the
      // whole unprojected update.
      add_diagonal(Hi, dot(g, detail::membrane_project_psd2(S) * g));
    } else {
      add_diagonal(Hi, dot(g, Sg));
    }
    Hi = e.area * Hi;
    H += Hi;
  }
};

}  // namespace vbd
