/// \file
/// The vertex kernel: one Vertex Block Descent update of one vertex (docs/method.md §2), as
/// free VBD_HD functions over plain views of the rest data and the run-time state.
///
/// Nothing here owns memory, allocates, throws or calls anything virtual: the views are raw
/// pointers and sizes, the element types are a compile-time list, and every function is
/// callable from host and device code. The CPU solver (solver.hpp) calls these very functions
/// from its sweep; a device backend calls them from a kernel, one thread per vertex of a color.
///
///   accumulate_vertex   f_i = −∇_i G, H_i = ∇²_i G of the step objective G (docs/method.md §1):
///                       inertia + every incident element (+ its Rayleigh damping, §3)
///                       + the half spaces and their lagged friction (§5)
///   solve_vertex        Δx_i = H_i⁻¹ f_i, restricted to the vertex's line or plane (§4)
///   local_objective     G restricted to vertex i (the line search's objective, §2)
///   update_vertex       the whole update: accumulate, solve, optional backtracking line search
///
/// Terms the kernel does not own (the mesh contacts of contact_set.hpp on the CPU) enter
/// through an `Extra` hook: accumulate(i, x_i, f, H) → touching, energy(i, x_i) and
/// after_update(i, x_i); NoExtra adds nothing.
#pragma once

#include "vbd/core/macros.hpp"
#include "vbd/core/types.hpp"
#include "vbd/energy/records.hpp"
#include "vbd/math/small_matrix.hpp"
#include "vbd/solver/plane.hpp"
#include "vbd/solver/vertex_types.hpp"

namespace vbd::kernel {

/// The rest data of one element type: its elements, the vertex → element incidence
/// (entries[first[v] .. last[v])) and, where the type has them, its vertex-centric records
/// in sweep order (vertex v's are local[local_range[v].begin .. local_range[v].end)) with the
/// elements' k_d aligned with them (null when no element is damped).
template <typename E>
struct BlockView {
  using Type = E;                                         ///< the element type
  using Real = typename E::Real;                          ///< its scalar
  using Local = typename detail::LocalRecordOf<E>::type;  ///< its vertex-centric record type
  const typename E::Element* elements = nullptr;  ///< the elements (`num_elements`)
  Index num_elements = 0;                         ///< 0: the type is not in the scene
  const Index* first = nullptr;        ///< per vertex: its first entry in `entries`
  const Index* last = nullptr;         ///< per vertex: one past its last entry in `entries`
  const Incidence* entries = nullptr;  ///< (element, local vertex) pairs, grouped by vertex
  const Local* local = nullptr;        ///< null: no records (the incidence path runs)
  const IndexRange* local_range = nullptr;  ///< one per vertex
  const Real* local_k_d = nullptr;     ///< null: no element of the block is damped
  /// local_k_d holds the block's one k_d for every record of any vertex (read from its start),
  /// not one per record (ElementBlock::local_k_d).
  bool local_k_d_uniform = false;
};

/// One BlockView per element type, as a recursive list (device code has no std::tuple).
template <typename... E>
struct BlockViews {};
/// A non-empty list: the first type's view and the list of the others.
template <typename E, typename... Rest>
struct BlockViews<E, Rest...> {
  BlockView<E> head;         ///< the view of E
  BlockViews<Rest...> tail;  ///< the views of Rest...
};

/// The I-th view of the list (the I-th element type).
template <int I, typename E, typename... Rest>
VBD_HD constexpr auto& get(BlockViews<E, Rest...>& b) {
  if constexpr (I == 0) return b.head;
  else return get<I - 1>(b.tail);
}

/// Everything the update of vertex i reads, and the iterate it writes.
template <typename Real, typename... E>
struct SystemView {
  using Vec3 = Vec3T<Real>;      ///< position / force vector
  Index num_vertices = 0;        ///< length of every per-vertex array
  /// Inertia weight per vertex in kg: the lumped mass, or with drag per body the weight
  /// w_i = m_i (1 + (c + c_b) h) + γ_b A_i h (docs/method.md §1); the inertia term is
  /// mass[i] · inv_h2 / 2 · ‖x_i − y_i‖².
  const Real* mass = nullptr;
  Vec3* x = nullptr;             ///< the iterate (the update writes x[i])
  const Vec3* x_t = nullptr;     ///< x^t, the step's start positions
  /// inertial target x^t + (h v^t + h² a_ext)/(1 + c h) (drag c), or x^t + (m_i/w_i)(h v^t +
  /// h² a_ext) with drag per body
  const Vec3* y = nullptr;
  const VertexConstraint* constraint = nullptr;  ///< per vertex: free, fixed, line or plane
  const Vec3* axis = nullptr;    ///< unit line direction / plane normal of constrained vertices
  const Plane<Real>* planes = nullptr;  ///< the half spaces at t + h (`num_planes`)
  int num_planes = 0;                   ///< number of half spaces, >= 0
  /// h: the step size, s; inv_h = 1/h (damping); inv_h2: the inertia weight per unit mass,
  /// (1 + c h)/h² (1/h² without drag, and with drag per body, whose weights are in `mass`;
  /// docs/method.md §1)
  ///@{
  Real h = Real(0), inv_h = Real(0), inv_h2 = Real(0);
  ///@}
  BlockViews<E...> blocks;  ///< the rest data, one view per element type
};

/// How update_vertex solves and accepts a step.
template <typename Real>
struct UpdateParams {
  /// Relative singularity threshold of the block solve (solve_symmetric3); 0 where H_i is known
  /// positive definite (every block PSD-projected, no indefinite extra terms, m_i > 0).
  Real singular_epsilon = Real(0);
  bool definite_when_massive = false;  ///< use 0 for vertices with m_i > 0
  bool line_search = false;            ///< backtracking line search on G_i (docs/method.md §2)
  int line_search_max_halvings = 0;    ///< α = 1, ½, …: at most this many halvings, then rejected
};

/// What update_vertex did with the vertex.
enum class UpdateOutcome : unsigned char {
  moved,       ///< x_i changed
  rejected,    ///< the line search found no decrease, or the vertex is fixed: x_i unchanged
  singular,    ///< H_i singular to the threshold: skipped
  non_finite,  ///< f_i, H_i or Δx_i not finite: x_i unchanged
};

/// The `Extra` hook of update_vertex that adds no term.
struct NoExtra {
  /// Adds nothing to f and H; returns false (no contact).
  template <typename Real>
  VBD_HD bool accumulate(Index, const Vec3T<Real>&, Vec3T<Real>&, Mat3T<Real>&) const {
    return false;
  }
  /// No energy: 0.
  template <typename Real>
  VBD_HD Real energy(Index, const Vec3T<Real>&) const {
    return Real(0);
  }
  /// Does nothing after an accepted update.
  template <typename Real>
  VBD_HD void after_update(Index, Vec3T<Real>&) const {}
};

// ---- the terms of f_i and H_i -------------------------------------------------------------

/// Inertia: f = −(m/h²)(x_i − y_i), H = (m/h²) I (docs/method.md §1). Sets f and H.
template <typename Real, typename... E>
VBD_HD VBD_FORCE_INLINE void accumulate_inertia(const SystemView<Real, E...>& s, Index i,
                                                Vec3T<Real>& f, Mat3T<Real>& H) {
  const Real mh = s.mass[i] * s.inv_h2;
  f = (-mh) * (s.x[i] - s.y[i]);
  H = Mat3T<Real>::zero();
  add_diagonal(H, mh);
}

/// The elements of one type incident to vertex i, with their Rayleigh damping (§3):
///   f −= (k_d/h) Σ_j K⁺_ij (x_j − x_j^t)  (the whole row: a rigid translation is not damped),
///   H += (k_d/h) K⁺_ii.
/// The vertex-centric records when the type has them, else the elements through the incidence.
/// Not forced inline: one element type's loop stays a function of its own, small enough for
/// the compiler to inline the small-matrix algebra into it (measured: forcing it into the
/// update left dot() and cross() as calls and doubled the cost of a tet vertex update).
template <bool PROJECT, typename E, typename Real, typename... All>
VBD_HD inline void accumulate_block(const BlockView<E>& b,
                                              const SystemView<Real, All...>& s, Index i,
                                              const Vec3T<Real>& xi, Vec3T<Real>& f,
                                              Mat3T<Real>& H) {
  // xi is s.x[i]: the records read the vertex's own position from s.x too.
  using Vec3 = Vec3T<Real>;
  if (b.num_elements == 0) return;  // element type not in this scene
  const Vec3* x = s.x;
  if constexpr (HasVertexLocal<E>) {
    if (b.local) {
      const Index r0 = b.local_range[i].begin, r1 = b.local_range[i].end;
      SymMat3T<Real> Hs = SymMat3T<Real>::zero();
      if (!b.local_k_d) {
        accumulate_records<E, PROJECT, false>(b.local + r0, r1 - r0, xi, x, f, Hs, {});
      } else {
        const Real* k_d = b.local_k_d_uniform ? b.local_k_d : b.local_k_d + r0;
        const RecordDamping<Real> damp{s.x_t, k_d, xi - s.x_t[i], s.inv_h};
        accumulate_records<E, PROJECT, true>(b.local + r0, r1 - r0, xi, x, f, Hs, damp);
      }
      add_to(H, Hs);
      return;
    }
  }
  for (Index k = b.first[i]; k < b.last[i]; ++k) {
    const Incidence inc = b.entries[k];
    const auto& e = b.elements[inc.element];
    Vec3 xs[E::VERTICES];
    for (int q = 0; q < E::VERTICES; ++q) xs[q] = x[e.v[q]];
    E::template accumulate<PROJECT>(e, xs, int(inc.local), f, H);
    if (e.k_d != Real(0)) {
      Vec3 dxs[E::VERTICES];
      for (int q = 0; q < E::VERTICES; ++q) dxs[q] = xs[q] - s.x_t[e.v[q]];
      Vec3 Kd;
      Mat3T<Real> Kii;
      E::damping(e, xs, int(inc.local), dxs, Kd, Kii);
      const Real c = e.k_d * s.inv_h;
      f -= c * Kd;
      H += c * Kii;
    }
  }
}

/// accumulate_block for every element type of the list b, in list order (nothing for the
/// empty list); xi is s.x[i].
///@{
template <bool PROJECT, typename Real, typename... All>
VBD_HD VBD_FORCE_INLINE void accumulate_blocks(const BlockViews<>&, const SystemView<Real, All...>&,
                                               Index, const Vec3T<Real>&, Vec3T<Real>&,
                                               Mat3T<Real>&) {}
template <bool PROJECT, typename E, typename... Rest, typename Real, typename... All>
VBD_HD VBD_FORCE_INLINE void accumulate_blocks(const BlockViews<E, Rest...>& b,
                                               const SystemView<Real, All...>& s, Index i,
                                               const Vec3T<Real>& xi, Vec3T<Real>& f,
                                               Mat3T<Real>& H) {
  accumulate_block<PROJECT>(b.head, s, i, xi, f, H);
  accumulate_blocks<PROJECT>(b.tail, s, i, xi, f, H);
}
///@}

/// Every element incident to vertex i (all types), at the positions s.x.
template <bool PROJECT, typename Real, typename... E>
VBD_HD VBD_FORCE_INLINE void accumulate_elements(const SystemView<Real, E...>& s, Index i,
                                                 Vec3T<Real>& f, Mat3T<Real>& H) {
  accumulate_blocks<PROJECT>(s.blocks, s, i, s.x[i], f, H);
}

/// The half spaces (§5): penalty ½ k_c d², d = (p − x)·n when positive, and the lagged,
/// smoothed friction μ_c λ f0(‖u‖) with λ = k_c d(x^t) held for the step and u the tangential
/// motion of this step; it is the gradient of plane_energy, the potential G and the line
/// search see (its block leaves out the derivative through ‖u‖, which keeps it PSD, §5).
/// Returns whether vertex i penetrates a half space.
template <typename Real, typename... E>
VBD_HD VBD_FORCE_INLINE bool accumulate_planes(const SystemView<Real, E...>& s, Index i,
                                               Vec3T<Real>& f, Mat3T<Real>& H) {
  const Vec3T<Real> xi = s.x[i];
  bool touching = false;
  for (int k = 0; k < s.num_planes; ++k) {
    const Plane<Real>& p = s.planes[k];
    if (plane_penalty_force(p, xi, f, H)) touching = true;
    plane_friction_force(p, xi, s.x_t[i], s.h, f, H);
  }
  return touching;
}

/// f_i = −∇_i G and H_i (the exact block of ∇²_i G, or its PSD form with PROJECT) at the
/// positions s.x: inertia, elements, half spaces. Sets f and H; returns whether vertex i
/// penetrates a half space.
template <bool PROJECT, typename Real, typename... E>
VBD_HD VBD_FORCE_INLINE bool accumulate_vertex(const SystemView<Real, E...>& s, Index i,
                                               Vec3T<Real>& f, Mat3T<Real>& H) {
  accumulate_inertia(s, i, f, H);
  accumulate_elements<PROJECT>(s, i, f, H);
  return accumulate_planes(s, i, f, H);
}

/// The square of the part of vertex i's residual ‖f_i‖ that rounding the positions alone can
/// make: (ε ‖H_i‖_F ‖x_i‖_∞)², with ε the machine epsilon of Real (0 for a fixed vertex). The
/// forces come from differences of positions of magnitude ‖x‖, each rounded to ε ‖x‖, and H_i
/// turns a position error into a force error. Summed over the vertices it is the floor below
/// which a step's residual says nothing (the stall test of docs/method.md §15).
template <typename Real, typename... E>
VBD_HD inline double residual_rounding_term(const SystemView<Real, E...>& s, Index i) {
  using std::abs;
  using std::sqrt;
  if (s.constraint[i] == VertexConstraint::fixed) return 0.0;
  Vec3T<Real> f;
  Mat3T<Real> H;
  accumulate_vertex<false>(s, i, f, H);
  const Vec3T<Real>& x = s.x[i];
  double xn = double(abs(x[0]));
  if (double(abs(x[1])) > xn) xn = double(abs(x[1]));
  if (double(abs(x[2])) > xn) xn = double(abs(x[2]));
  const double eps = sizeof(Real) == sizeof(float) ? 1.1920928955078125e-07 : 2.220446049250313e-16;
  double h2 = 0.0;  // ‖H_i‖_F² in double: in float it overflows for ‖H_i‖ above 1.8e19
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) h2 += double(H(r, c)) * double(H(r, c));
  const double t = eps * sqrt(h2) * xn;
  return t * t;
}

// ---- the block solve ------------------------------------------------------------------------

/// d restricted to the vertex's subspace: its line, its plane, nothing (fixed) or all of R³.
template <typename Real>
VBD_HD inline Vec3T<Real> project_to_subspace(VertexConstraint c, const Vec3T<Real>& a,
                                              const Vec3T<Real>& d) {
  switch (c) {
    case VertexConstraint::line: return dot(a, d) * a;
    case VertexConstraint::plane: return d - dot(a, d) * a;
    case VertexConstraint::fixed: return Vec3T<Real>::zero();
    default: return d;
  }
}

/// Δx = H⁻¹ f, or restricted to the constraint's subspace (§4): on a line a (aᵀHa)⁻¹ aᵀf, on
/// a plane P (PᵀHP)⁻¹ Pᵀf with P an orthonormal basis of the plane; Δx = 0 for a fixed vertex.
/// False when the (reduced) system is singular relative to ‖H‖ at threshold eps, or not finite.
template <typename Real>
VBD_HD inline bool solve_vertex(VertexConstraint c, const Vec3T<Real>& a, const Mat3T<Real>& H,
                                const Vec3T<Real>& f, Real eps, Vec3T<Real>& dx) {
  using std::abs;
  using std::sqrt;
  using Vec3 = Vec3T<Real>;
  if (c == VertexConstraint::free) return solve_symmetric3(H, f, eps, dx);
  if (c == VertexConstraint::fixed) {
    dx = Vec3::zero();
    return true;
  }
  const Real hn = sqrt(frobenius_dot(H, H));
  if (c == VertexConstraint::line) {
    const Real k = dot(a, H * a);
    if (!(abs(k) > eps * hn)) return false;
    dx = (dot(a, f) / k) * a;
    return true;
  }
  const Vec3 helper = abs(a[0]) < Real(0.9) ? Vec3{{1, 0, 0}} : Vec3{{0, 1, 0}};
  Vec3 t1 = cross(a, helper);
  t1 = (Real(1) / norm(t1)) * t1;
  const Vec3 t2 = cross(a, t1);
  const Vec3 Ht1 = H * t1, Ht2 = H * t2;
  const Real h11 = dot(t1, Ht1), h12 = dot(t1, Ht2), h22 = dot(t2, Ht2);
  const Real det = h11 * h22 - h12 * h12;
  // |det| against ‖H‖ ‖adj(PᵀHP)‖: the 2×2 analogue of solve_symmetric3's test.
  if (!(abs(det) > eps * hn * sqrt(h11 * h11 + h22 * h22 + Real(2) * h12 * h12))) return false;
  const Real r1 = dot(t1, f), r2 = dot(t2, f);
  const Real u1 = (h22 * r1 - h12 * r2) / det, u2 = (h11 * r2 - h12 * r1) / det;
  dx = u1 * t1 + u2 * t2;
  return true;
}

// ---- the line-search objective --------------------------------------------------------------

/// Adds to g the energies of the elements of the list b incident to vertex i, with x_i
/// replaced by xi (all types, through the incidence; nothing for the empty list).
///@{
template <typename Real, typename... All>
VBD_HD inline void add_block_energies(const BlockViews<>&, const SystemView<Real, All...>&, Index,
                                      const Vec3T<Real>&, Real&) {}
template <typename E, typename... Rest, typename Real, typename... All>
VBD_HD inline void add_block_energies(const BlockViews<E, Rest...>& b,
                                      const SystemView<Real, All...>& s, Index i,
                                      const Vec3T<Real>& xi, Real& g) {
  const BlockView<E>& v = b.head;
  if (v.num_elements > 0) {
    for (Index k = v.first[i]; k < v.last[i]; ++k) {
      const Incidence inc = v.entries[k];
      const auto& e = v.elements[inc.element];
      Vec3T<Real> xs[E::VERTICES];
      for (int q = 0; q < E::VERTICES; ++q) xs[q] = s.x[e.v[q]];
      xs[inc.local] = xi;
      g += E::energy(e, xs);
    }
  }
  add_block_energies(b.tail, s, i, xi, g);
}
///@}

/// The terms of G that depend on x_i, at x_i = xi: ½ (m_i/h²)‖xi − y_i‖² + the incident
/// elements' energies + the half spaces' potentials (friction included).
template <typename Real, typename... E>
VBD_HD inline Real local_objective(const SystemView<Real, E...>& s, Index i, const Vec3T<Real>& xi) {
  Real g = Real(0.5) * s.mass[i] * s.inv_h2 * squared_norm(xi - s.y[i]);
  add_block_energies(s.blocks, s, i, xi, g);
  for (int k = 0; k < s.num_planes; ++k) g += plane_energy(s.planes[k], xi, s.x_t[i], s.h);
  return g;
}

/// The Rayleigh damping of the elements of the list b incident to vertex i at the positions
/// s.x (§3), summed over the damped ones: r += Σ (k_d/h) K⁺_i· (x − x^t) and
/// K += Σ (k_d/h) K⁺_ii. With K⁺ frozen there, the damping force of x_i' is
/// −r − K (x_i' − x_i), the gradient of the quadratic (x_i' − x_i)·r + ½ (x_i' − x_i)ᵀK(x_i' − x_i):
/// the line search adds it to the local objective, so it judges a step by the function whose
/// gradient and block the update used.
///@{
template <typename Real, typename... All>
VBD_HD inline void add_block_damping(const BlockViews<>&, const SystemView<Real, All...>&, Index,
                                     Vec3T<Real>&, Mat3T<Real>&) {}
template <typename E, typename... Rest, typename Real, typename... All>
VBD_HD inline void add_block_damping(const BlockViews<E, Rest...>& b,
                                     const SystemView<Real, All...>& s, Index i, Vec3T<Real>& r,
                                     Mat3T<Real>& K) {
  const BlockView<E>& v = b.head;
  if constexpr (requires(const typename E::Element& e, const Vec3T<Real>* x, Vec3T<Real>& kd,
                         Mat3T<Real>& kii) { E::damping(e, x, 0, x, kd, kii); }) {
    if (v.num_elements > 0) {
      for (Index k = v.first[i]; k < v.last[i]; ++k) {
        const Incidence inc = v.entries[k];
        const auto& e = v.elements[inc.element];
        if (e.k_d == Real(0)) continue;
        Vec3T<Real> xs[E::VERTICES], ds[E::VERTICES];
        for (int q = 0; q < E::VERTICES; ++q) {
          xs[q] = s.x[e.v[q]];
          ds[q] = xs[q] - s.x_t[e.v[q]];
        }
        Vec3T<Real> Kd;
        Mat3T<Real> Kii;
        E::damping(e, xs, int(inc.local), ds, Kd, Kii);
        const Real c = e.k_d * s.inv_h;
        r += c * Kd;
        K += c * Kii;
      }
    }
  }
  add_block_damping(b.tail, s, i, r, K);
}
///@}

// ---- the update -----------------------------------------------------------------------------

/// The backtracking line search of update_vertex (docs/method.md §2): x_i + α dx for
/// α = 1, ½, … while G_i (plus the damping's frozen quadratic) does not fall below its value
/// at x_i. Kept out of line: it is off by default and large.
template <typename Real, typename... E, typename Extra>
VBD_HD VBD_NOINLINE UpdateOutcome line_search_update(const SystemView<Real, E...>& s, Index i,
                                                     const Vec3T<Real>& xi, const Vec3T<Real>& dx,
                                                     int max_halvings, Extra& extra) {
  using Vec3 = Vec3T<Real>;
  const Real g0 = local_objective(s, i, xi) + extra.energy(i, xi);
  // The damping's quadratic at xi (zero there), so that the search sees the damping the
  // update solved with.
  Vec3 damp_r = Vec3::zero();
  Mat3T<Real> damp_K = Mat3T<Real>::zero();
  add_block_damping(s.blocks, s, i, damp_r, damp_K);  // nothing for undamped elements
  Real alpha = Real(1);
  for (int k = 0; k <= max_halvings; ++k, alpha *= Real(0.5)) {
    const Vec3 step = alpha * dx;
    const Vec3 xn = xi + step;
    const Real damping = dot(step, damp_r) + Real(0.5) * dot(step, damp_K * step);
    if (local_objective(s, i, xn) + extra.energy(i, xn) + damping < g0) {
      s.x[i] = xn;
      extra.after_update(i, s.x[i]);
      return UpdateOutcome::moved;
    }
  }
  return UpdateOutcome::rejected;
}

/// One VBD update of vertex i in place in s.x; a fixed vertex stays where it is (rejected).
/// in_contact reports a half space or an extra term touching the vertex.
template <bool PROJECT, typename Real, typename... E, typename Extra>
VBD_HD VBD_FORCE_INLINE UpdateOutcome update_vertex(const SystemView<Real, E...>& s, Index i,
                                                    const UpdateParams<Real>& p, Extra& extra,
                                                    bool& in_contact) {
  using Vec3 = Vec3T<Real>;
  if (s.constraint[i] == VertexConstraint::fixed) {
    in_contact = false;
    return UpdateOutcome::rejected;
  }
  const Vec3 xi = s.x[i];
  Vec3 f;
  Mat3T<Real> H;
  in_contact = accumulate_vertex<PROJECT>(s, i, f, H);
  in_contact = extra.accumulate(i, xi, f, H) || in_contact;
  const Real eps = p.definite_when_massive && s.mass[i] > Real(0) ? Real(0) : p.singular_epsilon;
  Vec3 dx;
  if (!solve_vertex(s.constraint[i], s.axis[i], H, f, eps, dx))
    return all_finite(f) && all_finite(H) ? UpdateOutcome::singular : UpdateOutcome::non_finite;
  if (!all_finite(dx)) return UpdateOutcome::non_finite;
  if (p.line_search) return line_search_update(s, i, xi, dx, p.line_search_max_halvings, extra);
  s.x[i] = xi + dx;
  extra.after_update(i, s.x[i]);
  return UpdateOutcome::moved;
}

}  // namespace vbd::kernel
