/// \file
/// Contacts between the deformable surfaces and with static or kinematic collider meshes:
/// detection (DCD on x^t, CCD over x^t → x), the penalty and friction response per vertex, and
/// the per-vertex incidence the VBD solver reads (docs/method.md §5, §8, §9).
///
// ---- what a contact is ------------------------------------------------------------------
/// A vertex–triangle (VT) or edge–edge (EE) pair of primitives whose distance is, or may come,
/// below the pair's contact distance τ = τ(body of the first) + τ(body of the second) (each
/// body's and collider's thickness τ defaults to d_hat / 2). At detection the pair's contact
/// frame is fixed: the signed barycentric weights w (4) with
///
///   x_a − x_b = Σ_k w_k x_k        VT: w = (1, −β₀, −β₁, −β₂)    EE: w = (1−s, s, −(1−t), −t)
///
/// (x_a the vertex / closest point of the first edge, x_b the closest point on the triangle /
/// second edge) and the unit normal n̂ from x_b to x_a: for VT the triangle normal, oriented to
/// the vertex's side, when the closest point is inside the face, else the closest-point
/// direction; for EE the direction between the closest points. DCD takes the frame at x^t;
/// CCD at the additive CCD's time of impact, the last configuration where the pair is known to
/// be apart (so the normal says which side the vertex came from, even when x has passed
/// through). Between detections the frame stays fixed and the pair is a linearized penalty:
///
///   E_c = ½ k_c d²,   d = max(0, τ − n̂ · Σ_k w_k x_k)
///   f_i = −∂E_c/∂x_i = k_c d w_i n̂,   H_i = ∂²E_c/∂x_i² = k_c w_i² n̂ n̂ᵀ   (exact for the
///   fixed frame, and PSD: the Gauss–Newton Hessian of the nonlinear contact)
///
/// Friction, IPC-style lagged and smoothed (docs/method.md §5), when μ_c > 0 (at μ_c = 0 nothing of it is
/// built or evaluated): with the tangent basis T = [t₁ t₂] ⊥ n̂ and λ = k_c min(d, τ), d taken
/// at x^t in the contact's frame at each detection (DCD and CCD) and held until the next one,
///
///   δx = Σ_k w_k (x_k − x_k^t),  u = Tᵀ δx,  D = μ_c λ f₀(‖u‖),  f₀' = f₁,
///   f₁(s) = 2 s/(ε_v h) − s²/(ε_v h)²  (s < ε_v h),  1 otherwise,
///   f_i = −μ_c λ w_i f₁(‖u‖) T u/‖u‖,   H_i += μ_c λ w_i² (f₁(‖u‖)/‖u‖) T Tᵀ
///
/// (the Hessian drops the derivative through ‖u‖: PSD). Contacts with a collider read the
/// collider's vertices at t + h (and at t for x^t).
///
/// Every pair found is kept in the list (growable vectors, no per-vertex slots): a vertex near
/// an edge of a convex ridge gets one VT contact per adjacent triangle. A pair that another
/// pair of the list covers is kept but marked `covered` and applies no force (it is not in the
/// incidence, nor in energy()): its normal is that of a vertex–edge or vertex–vertex distance,
/// tilted against the surface where the surface is flat, and a set of such tilted penalties
/// pushes a resting body sideways (measured: a 3×3×3-cell tet cube resting on a collider box,
/// μ_c = 0.5, crept 1.4e-4 m in 700 steps across the diagonal of the box's top face; with
/// these rules it stays within 1e-5 m). Covered, at the pair's frame configuration:
///   VT (p, T) with the closest point on an edge or a corner of T, when a triangle T' sharing
///     that feature (not containing p) is strictly closer to p and (p, T') is in the list: the
///     closer pair holds p (on a flat or concave spot it is a face contact; on a convex ridge
///     the two triangles are equally close and both stay);
///   EE (e, e') with the closest point at an endpoint p of one edge, or parallel edges, when p
///     has a VT contact in the list with a triangle adjacent to the other edge (not containing
///     p): that pair is at most as far (parallel edges: their overlap ends at an endpoint);
///   EE (e, e') with interior closest points x_e, x_e', when x_e is strictly closer to a face
///     adjacent to e' than to e' (an edge near a face, not near a ridge: the normal between the
///     closest points would be tilted against the face) and an endpoint of e has a VT pair in
///     the list at most as far (a segment comes closest to a face's plane at an endpoint).
/// Neither rule drops a pair that is not held by another one of the list.
///
// ---- filtering ----------------------------------------------------------------------------
/// Primitives that share a vertex never collide. Pairs within one body need self_contact,
/// pairs of two deformable bodies body_contact; collider–collider pairs are never formed.
/// empty() is true when no pair can ever form (no deformable triangle, or no collider and
/// neither self nor body–body contact possible): then detection does nothing.
///
// ---- broad phase ----------------------------------------------------------------------------
/// Six box sets (surface vertices, edges, triangles; deformable and collider), each a
/// BroadPhase (FCL's dynamic AABB tree by default when built with FCL, refitted every call).
/// Boxes: DCD the primitive at x^t, CCD the primitive's start and end positions; inflated by
/// the primitive's thickness, so that two boxes overlap whenever the pair may come within τ.
/// A first stage runs before them: the box of each deformable body's surface vertices (and of
/// each collider's vertices) over the same positions, inflated by its thickness and a margin
/// that covers the primitive boxes' own. It contains every primitive box of its body, so when
/// no body box overlaps a collider box no deformable–collider pair can be a candidate: the
/// collider sets are left untouched, and when no deformable pair can form either (no self
/// or body contact) detection stops there, with the same empty result as the full one.
///
// ---- candidate reuse (ContactParams::candidate_margin) ----------------------------------
/// Consecutive detections see nearly the same boxes: a step's CCD runs on iterates a sweep
/// apart, and the next step starts where this one ended. So a search grows every vertex's
/// motion box [min(p0, p1), max(p0, p1)] (p0, p1 the positions the boxes span) by a margin
/// m (ContactParams::candidate_margin times the largest contact distance of a pair), builds
/// the primitive boxes from the grown ones, and keeps the filtered, sorted pairs of the broad
/// phase with the grown vertex boxes. A later detection can use the kept list when no setter
/// other than a collider's pose, transform or motion was called in between, the margin is
/// the same, and it has collider pairs if collider pairs can now form (the first stage
/// above). It then checks that the motion box of every deformable surface vertex, and of
/// every enabled collider vertex when the list has collider pairs, lies inside its kept box,
/// shrunk by a slack of 1e-9 of the coordinates (it covers the rounding of the inflation).
/// Then every primitive box lies inside its kept one, two boxes that overlap now overlapped
/// then, and the pair is in the kept list: the detection tests each kept pair's exact boxes
/// (the values the broad phase would be given: the same minima, maxima and inflation) and
/// keeps those that overlap, in the kept order, leaving out the collider pairs when none can
/// form. That is the broad phase's candidate list, sorted: the contacts are the same bits as
/// a search's, for any margin and broad phase. Otherwise the detection searches again. A
/// search always filters its own grown pairs the same way. A box with a coordinate that is
/// not finite, or reaches 1e29 in magnitude, is never kept (the FCL broad phase clamps
/// coordinates at 1e30, where its pairs may differ from the exact test). The margin trades a
/// longer kept list (the filter is linear in it) for fewer searches
/// (bench/results/contact_reuse_2026-12-24/).
///
// ---- the per-vertex query and the same-color coupling (docs/method.md §8) ------------------------------
/// Contacts are not in the coloring: two vertices of one color can share a contact. Reading
/// each other's position while both are updated in parallel would be a data race (and make
/// the result depend on the thread schedule). So accumulate() reads the vertex being updated
/// from the caller's x, and every OTHER vertex of a contact from a snapshot the ContactSet
/// holds, refreshed by snapshot() between colors. With the snapshot refreshed at the start of
/// each sweep and after each color (snapshot(x, group)), a vertex sees the latest positions of
/// every other color (Gauss–Seidel) and the start-of-color positions of its own color's
/// contact partners (a Jacobi update for that pair). The snapshot is written only between
/// colors, never while a color runs: race free and bit-identical for any thread count.
///
// ---- displacement bound (Chen et al. 2024, §4) -------------------------------------------
/// Penalty contacts alone do not keep a surface from passing through itself: a pair farther
/// than τ at a detection is not in the list, and a vertex squeezed by other contacts can cross
/// it before the next detection. So DCD, and every refresh_bounds (the solver calls it at a
/// sweep's start when a vertex was clamped), records the positions x^det and, for every
/// deformable surface vertex v,
///   b_v = γ_p · min(d_min(v), r),
/// d_min(v) the smallest distance at x^det over the pairs that can collide (same filtering
/// as contacts, deformable surfaces only) that involve v: v against a triangle not containing
/// it, an edge of v against an edge sharing no vertex with it, and a vertex not in a triangle
/// of v against that triangle. The solver keeps ‖x_v − x_v^det‖ ≤ b_v (clamp()).
/// Why no edge can then cross a triangle, and no vertex pass one, on the straight path from
/// x^det (intersection-free) to any such x: for a segment and a triangle sharing no vertex to
/// meet, some VT pair (an endpoint of the segment, the triangle) or EE pair (the segment, an
/// edge of the triangle) has to reach distance 0 first (the distance of a disjoint segment and
/// triangle is the least of these pair distances). Take such a pair A, B at distance d at
/// x^det. Every point of A or B is a convex combination of its vertices, so it moves at most
/// the largest bound of those vertices. If d < r the pair is one of those that define the
/// bounds of all its (up to four) vertices, so each point moves at most γ_p d and the
/// distance stays ≥ d − 2 γ_p d > 0 for γ_p < 0.5. If d ≥ r each point moves at most γ_p r
/// and the distance stays ≥ r − 2 γ_p r > 0. By induction (each x^det is an x of the
/// previous bound) the surface stays intersection-free. Vertices that are not on a surface
/// are unbounded (+∞). Colliders are not part of the bound (a kinematic collider's motion is
/// not the solver's to limit; its contacts are the penalty's and CCD's).
/// The search: each vertex u first gets ρ_u = min(r, distance to its nearest probe triangle,
/// distance of its witness) — the probes are the triangles across the opposite edges of u's
/// ring, those of them u can collide with; the witness is the pair that gave b_u at the last
/// refresh, if it can still collide — and b_u starts at γ ρ_u (ρ_u is the distance of a pair
/// of u, or r). Only a pair closer than
/// the largest ρ of its vertices can lower a bound further: for any other pair P and vertex
/// u of P, d_P ≥ ρ_u and b_u ≤ γ ρ_u ≤ γ d_P already. Such pairs are found with the broad
/// phase on boxes at x^det inflated by the largest ρ of the primitive's vertices (two boxes
/// then overlap whenever the pair is closer than the larger of the two), so the bounds are
/// those of a search of every pair within r (in exact arithmetic; in floating point a pair
/// within rounding of ρ may be filtered, which leaves a bound larger by that rounding's relative
/// size, ~1e-4 at most in float: the 1 − 2 γ_p margin of the argument above absorbs it), at a
/// fraction of the pairs on a surface whose nearest neighbours are much closer than r (the
/// witness makes ρ_u about the gap where u is in contact). The distances are computed in
/// fixed chunks and reduced by min (order-independent). The refresh keeps its broad-phase
/// pairs like the detection (candidate_margin; docs/method.md §14, "Kept pairs"): the same
/// bounds, bit for bit, with fewer searches.
///
// ---- how a solver calls it (docs/method.md §9) -------------------------------------------------------
///   once        set_surface, set_params, set_thickness, add_collider; skip it all if empty()
///   each step   set_collider_pose(id, X(t), X(t + h)) for the moving colliders
///               detect_dcd(x^t, h)
///               x ← initial guess; snapshot(x)
///   sweep n     if n mod n_col == 1: detect_ccd(x^t, x, h) (it snapshots x) else snapshot(x)
///               (x may have changed since the last color: Chebyshev, a restore)
///               for each color c:
///                 parallel for i in c: f_i, H_i += accumulate(i, x, x^t, ...) (line search:
///                 + local_energy(i, x_i + αΔx_i, x^t))
///                 snapshot(x, vertices of c)
///   G(x)        + energy(x) + friction_energy(x, x^t); residuals (nothing moving):
///               accumulate(i, x[i], x, x^t, ...)
///   Chebyshev   skipped for in_contact(i) (docs/method.md §7)
///
/// Everything is deterministic and independent of the thread count: boxes and narrow phase run
/// in fixed chunks (vbd::parallel_for), the candidate pairs are sorted before the narrow phase
/// and the per-chunk results are concatenated in chunk order; contacts are ordered VT (by
/// vertex, triangle) then EE (by edge, edge).
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "vbd/broad_phase/broad_phase.hpp"
#include "vbd/contact/ccd.hpp"
#include "vbd/contact/distance.hpp"
#include "vbd/contact/friction.hpp"
#include "vbd/core/error.hpp"
#include "vbd/core/parallel.hpp"
#include "vbd/core/pose.hpp"
#include "vbd/core/types.hpp"
#include "vbd/mesh/mesh.hpp"

namespace vbd {

/// Contact parameters (SI units). Plain aggregate: ContactParams p; p.k_c = 1e4;
struct ContactParams {
  double k_c = 1e5;    ///< penalty stiffness, N/m (> 0)
  double mu_c = 0.0;   ///< friction coefficient (>= 0; 0 builds no friction at all)
  double eps_v = 1e-3; ///< friction smoothing velocity ε_v, m/s (> 0); a sticking contact creeps at about 0.3 ε_v
  double d_hat = 1e-3; ///< default contact distance of a pair, m (>= 0): every body's and
                       ///< collider's thickness is d_hat / 2 unless set
  bool self_contact = true;  ///< pairs within one deformable body
  bool body_contact = true;  ///< pairs between two deformable bodies
  double ccd_s = 0.1;        ///< additive CCD: fraction of the gap kept at the toi, in (0, 1)
  int ccd_max_iterations = 1000;  ///< additive CCD iteration cap (capped = conservative hit)
  /// Conservative per-vertex displacement bound (see "displacement bound" at the top of the
  /// file): b_v = gamma_p · min(d_min(v), r) with r = bound_radius, or 8 d_hat when
  /// bound_radius is 0. gamma_p in [0, 0.5); 0 (or r = 0) turns the bound off. For each step
  /// the anchors are shifted by the mean displacement of the initial guess
  /// (shift_bound_anchor), and r is raised to at least 3× the largest deviation from that
  /// mean (set_motion_hint), so that the bound does not slow down free motion.
  double gamma_p = 0.4;
  double bound_radius = 0.0;  ///< m (>= 0)
  /// Candidate reuse (see "candidate reuse" at the top of the file), finite, >= 0: a
  /// broad-phase search grows every vertex's motion box by a margin, this value times the
  /// largest contact distance of a pair (twice the largest thickness: d_hat by default), and
  /// keeps its pairs; later detections whose motion boxes stay inside the grown ones filter
  /// the kept pairs instead of searching again. The displacement bound's refreshes keep
  /// their pairs the same way, grown by this value times the mean search radius
  /// (docs/method.md §14). The contacts and bounds are the same bits with any value; 0
  /// searches at every detection and refresh.
  double candidate_margin = 1.0;
  /// Incremental refresh of the displacement bound (docs/method.md §14, "Incremental
  /// refresh"): a refresh_bounds that follows clamps re-anchors only the clamped vertices
  /// and the vertices of their near pairs, and keeps every other vertex's anchor and bound.
  /// false (the default): every refresh recomputes all bounds (the full refresh). Off by
  /// default because its pair list makes every full refresh dearer, which the scenes
  /// measured so far do not win back (bench/results/bound_refresh_incremental_2026-12-25/).
  /// With it on, the bounds also depend on the ContactSet's past (its back-off counters and
  /// each vertex's witness pair carry over between steps), so stepping from a state restored
  /// with Solver::restore_state is safe but not the same bits as the run it was saved from.
  bool incremental_bound = false;
};

/// The kind of a contact: a ContactSet holds vertex–triangle and edge–edge pairs; `plane`
/// (a vertex inside a half space) appears only in the contact lists an engine reads
/// (ContactInfo, Solver::contact_list).
enum class ContactKind : std::uint8_t { vertex_triangle, edge_edge, plane };

/// One contact (see the top of this file). Vertex indices below ContactSet::num_vertices()
/// are model vertices; the others are collider vertices (ContactSet::collider_vertex_offset).
template <typename Real>
struct Contact {
  /// A 3-vector of Real.
  using Vec3 = Vec3T<Real>;
  ContactKind kind;    ///< VT or EE: the meaning of primitive and v
  Index primitive[2];  ///< VT: (vertex, triangle); EE: (edge, edge), ContactSet numbering
  Index v[4];          ///< VT: p, a, b, c; EE: p0, p1, q0, q1
  Real w[4];           ///< signed weights: x_a − x_b = Σ w_k x_k
  Vec3 n;              ///< unit normal, from x_b to x_a
  Real thickness;      ///< the pair's contact distance τ
  Real lambda;         ///< lagged normal force k_c min(d, τ) for friction (0 when μ_c = 0)
  Vec3 t1, t2;         ///< tangent basis (zero when μ_c = 0)
  Real toi;            ///< CCD: the frame's time in [0, 1] of x^t → x; DCD: 0
  bool covered;        ///< held by a closer pair of the list: no force (see the top of the file)
};
/// \var Contact::t1
/// The first of the tangent basis t1, t2: unit, ⊥ n and t2 (zero when μ_c = 0).

/// Counters of the last detection.
struct ContactStats {
  std::size_t vt_candidates = 0;  ///< vertex–triangle broad-phase pairs after filtering
  std::size_t ee_candidates = 0;  ///< edge–edge broad-phase pairs after filtering
  std::size_t vt_contacts = 0;    ///< vertex–triangle contacts in the list, covered ones included
  std::size_t ee_contacts = 0;    ///< edge–edge contacts in the list, covered ones included
  std::size_t ccd_capped = 0;  ///< CCD queries stopped by ccd_max_iterations (kept, conservative)
  std::size_t friction_contacts = 0;  ///< uncovered contacts with friction (λ > 0; 0 at μ_c = 0)
  std::size_t covered = 0;  ///< contacts held by a closer pair (no force; in vt/ee_contacts)
  bool ccd = false;            ///< the last detection was CCD
  /// The last detection filtered the kept candidates instead of searching (see "candidate
  /// reuse" at the top of the file).
  bool candidates_reused = false;
  /// Size of the kept candidate lists the last detection filtered (0 when it filtered none,
  /// or stopped at the first stage).
  ///@{
  std::size_t kept_vt_candidates = 0, kept_ee_candidates = 0;
  ///@}
  /// Wall-clock times of its phases, ms (for benchmarks; not deterministic). boxes_ms: the
  /// boxes, with the broad phase's refit (0 when the kept candidates were reused);
  /// broad_phase_ms: the broad-phase queries and the filter of the kept candidates (with
  /// reuse: the check and the filter); narrow_phase_ms: the narrow phase, with the covering
  /// and the incidence; total_ms: all.
  ///@{
  double boxes_ms = 0, broad_phase_ms = 0, narrow_phase_ms = 0, total_ms = 0;
  ///@}
};

/// The contacts of the deformable surfaces with each other and with the colliders: detection,
/// the per-vertex response, the snapshot and the displacement bound (see the top of this file).
/// RealT is float or double. Not thread safe, except the const members marked so.
template <typename RealT>
class ContactSet {
 public:
  /// The scalar type of positions, weights and energies: float or double.
  using Real = RealT;
  /// A 3-vector of Real.
  using Vec3 = Vec3T<Real>;
  /// A 3×3 matrix of Real.
  using Mat3 = Mat3T<Real>;
  /// One contact of the list.
  using ContactType = Contact<Real>;
  /// Three vertex indices of a triangle.
  using Triangle = std::array<Index, 3>;
  /// Two vertex indices of an edge, smaller first.
  using Edge = std::array<Index, 2>;

  /// Index into the contact list and the contact's local vertex (0..3) that is the vertex.
  struct Incidence {
    Index contact;  ///< into contacts()
    Index local;    ///< 0..3: the vertex is the contact's v[local]
  };

  /// No surface, no colliders, default ContactParams, and broad phases of the given kind
  /// (throws InvalidInput for a kind this build lacks).
  explicit ContactSet(BroadPhaseKind broad_phase = BroadPhaseKind::automatic);
  ContactSet(const ContactSet&) = delete;
  ContactSet& operator=(const ContactSet&) = delete;
  ContactSet(ContactSet&&) noexcept = default;             ///< movable, not copyable
  ContactSet& operator=(ContactSet&&) noexcept = default;  ///< movable, not copyable
  ~ContactSet() = default;

  // ---- setup --------------------------------------------------------------------------
  /// The collidable surface of the deformable bodies in model vertex indices: triangles
  /// (#T, cloth triangles and tet boundary triangles), and the body of every model vertex
  /// (#num_vertices, >= 0). A triangle's three vertices must be distinct and of one body.
  /// Its edges are derived (unique); the vertices used by a triangle are the collidable
  /// vertices. Replaces any previous surface; drops the contacts.
  void set_surface(Index num_vertices, std::span<const Triangle> triangles,
                   std::span<const Index> body_of_vertex);
  /// Checks and sets the parameters; throws InvalidInput for one out of its range (see
  /// ContactParams). k_c and μ_c apply at once, the others from the next detection or refresh.
  void set_params(const ContactParams& params);
  /// The executor of its parallel loops (core/parallel.hpp); a Solver hands it its own.
  void set_executor(const Executor& e) { m_exec = e; }
  /// The executor set by set_executor (OpenMP by default).
  const Executor& executor() const { return m_exec; }
  /// The parameters set last (the defaults before any set_params).
  const ContactParams& params() const { return m_params; }
  /// Thickness τ of a deformable body (m, >= 0): the distance its surface keeps; a pair's
  /// contact distance is the sum of its two primitives' thicknesses. Default d_hat / 2.
  void set_thickness(Index body, double thickness);
  /// A body with contacts disabled forms no pairs (with colliders, other bodies or itself)
  /// until enabled again: a ghost that passes through everything, e.g. while an engine
  /// teleports it (enable it again once it is clear of what it overlaps: nothing pushes an
  /// intersection apart). Every body starts enabled. Takes effect at the next detection.
  /// `body` is a surface body, the id set_surface was given (collision_surface: one per
  /// connected piece of the model, so a Model body of several pieces has several;
  /// surface_body(v) gives a vertex's). The flags stay with the ids across set_surface.
  /// Throws InvalidInput for a negative body or one above every vertex's.
  void set_body_contacts(Index body, bool enabled);
  /// The surface body of model vertex v (the id set_surface was given). Throws InvalidInput
  /// for a vertex outside [0, num_vertices()).
  Index surface_body(Index v) const {
    if (v < 0 || v >= m_nv)
      throw InvalidInput("surface_body: vertex " + std::to_string(v) + " out of range [0, " +
                         std::to_string(m_nv) + ")");
    return m_body[std::size_t(v)];
  }
  /// Whether `body` forms contacts (true unless set_body_contacts disabled it).
  bool body_contacts(Index body) const {
    return body >= 0 && (std::size_t(body) >= m_body_off.size() || !m_body_off[std::size_t(body)]);
  }

  /// A static or kinematic collider triangle mesh (vertices #V_c, triangles #T_c in the
  /// collider's own indices), at rest at `vertices` until set_collider_pose. Returns its id.
  /// It may be called between steps: the collider takes part from the next detection on.
  Index add_collider(const std::vector<Vec3d>& vertices, const std::vector<Triangle>& triangles);
  /// The same from a triangle mesh (vbd/mesh/builders.hpp: make_box_surface, make_icosphere,
  /// make_capsule_surface, ...).
  Index add_collider(const TriMesh& mesh) { return add_collider(mesh.X, mesh.tris); }
  /// Removes collider `id` for good, between steps: its vertices and triangles are freed and
  /// the contacts are dropped (the next detection finds the others again). The other ids stay;
  /// the vertex numbering of the colliders added after it moves down
  /// (collider_vertex_offset). Every call with a removed id throws InvalidInput, and
  /// add_collider never reuses it. set_collider_enabled(id, false) is the way to take a
  /// collider out for a while.
  void remove_collider(Index id);
  /// Whether collider `id` was removed (remove_collider). Throws InvalidInput for an id
  /// outside [0, num_colliders()).
  bool collider_removed(Index id) const;
  /// The collider's vertex positions at the step's start (t) and end (t + h), #V_c each;
  /// a static collider passes the same positions (or uses the one-argument form).
  void set_collider_pose(Index id, std::span<const Vec3d> x_start, std::span<const Vec3d> x_end);
  /// The same with x at both t and t + h (a collider at rest over the step).
  void set_collider_pose(Index id, std::span<const Vec3d> x) { set_collider_pose(id, x, x); }
  void set_collider_thickness(Index id, double thickness);  ///< default d_hat / 2
  /// A collider moved as a rigid body: its vertices are pose.apply(V_k) of the vertices V_k
  /// given to add_collider, at t (`at_start`) and at t + h (`at_end`); CCD sweeps each vertex
  /// along the straight line between the two (exact for a translation, a chord of the arc
  /// for a rotation: keep the rotation per step small, a few degrees, for fast spins). Throws
  /// for an out-of-range id or an invalid pose (vbd/core/pose.hpp).
  void set_collider_transform(Index id, const Pose& at_start, const Pose& at_end);
  /// The same with one pose at both t and t + h (a collider at rest over the step).
  void set_collider_transform(Index id, const Pose& pose) { set_collider_transform(id, pose, pose); }
  /// The same from the pose at t and the collider's velocities over the step:
  /// at_end = pose.advanced(linear_velocity, angular_velocity, h).
  void set_collider_motion(Index id, const Pose& pose, const Vec3d& linear_velocity,
                           const Vec3d& angular_velocity, double h);
  /// A disabled collider forms no contacts (detection skips its pairs) until enabled again;
  /// its id and vertex numbering stay valid (remove_collider frees it for good).
  void set_collider_enabled(Index id, bool enabled);
  /// Whether collider `id` forms contacts (true from add_collider on). Throws InvalidInput
  /// for an out-of-range id.
  bool collider_enabled(Index id) const;
  /// The collider's vertex positions at t + h (#V_c), as the contacts read them.
  std::span<const Vec3> collider_positions(Index id) const;
  /// The collider of vertex u of Contact::v (u >= num_vertices()), or −1 for a model vertex.
  Index collider_of_vertex(Index u) const;
  /// Number of colliders added, enabled, disabled or removed: their ids are
  /// [0, num_colliders()).
  Index num_colliders() const { return Index(m_colliders.size()); }
  /// Collider vertex k of collider `id` is vertex collider_vertex_offset(id) + k in Contact::v.
  Index collider_vertex_offset(Index id) const;

  /// True when no contact can ever form: detection does nothing.
  bool empty() const;

  // ---- detection ----------------------------------------------------------------------
  /// Replace the contact list (and the incidence) by the pairs found. x_t (#num_vertices) are
  /// the positions at the start of the step, x the current iterate, h the step (for ε_v h).
  ///   detect_dcd: pairs closer than τ at x^t (colliders at t); frame and λ at x^t.
  ///   detect_ccd: pairs whose distance may reach τ during x^t → x (colliders t → t + h, the
  ///               additive CCD of vbd/contact/ccd.hpp; already closer at x^t: toi 0); frame at
  ///               the toi, λ at x^t.
  /// Both end with snapshot() of the positions they were given (x^t for DCD, x for CCD);
  /// detect_dcd then refreshes the displacement bound at x^t (refresh_bounds).
  void detect_dcd(std::span<const Vec3> x_t, Real h);
  /// CCD over x^t → x (one position per model vertex each), as above; ends with snapshot(x).
  void detect_ccd(std::span<const Vec3> x_t, std::span<const Vec3> x, Real h);
  void clear();  ///< drops the contacts

  // ---- displacement bound (see the top of this file) ----------------------------------
  /// Whether a bound is kept: γ_p > 0, r > 0 and deformable pairs can collide. When false,
  /// refresh_bounds does nothing and clamp never moves a vertex.
  bool bounds_active() const;
  /// Recomputes the bounds at x (#num_vertices, intersection-free), x^det ← x. detect_dcd
  /// calls it on x^t. A bound stays valid until it is refreshed (x^det is intersection-free
  /// and the clamped iterate stays within it), so a caller refreshes it only to give a vertex
  /// that reached its bound new room (the solver: at a sweep's start after a clamp).
  /// After clamp() moved a vertex (and with ContactParams::incremental_bound), the refresh is
  /// incremental (docs/method.md §14, "Incremental refresh"): only the clamped vertices, any
  /// vertex outside its ball, and the vertices of their near pairs whose bound would no
  /// longer hold them get x^det_v ← x_v and a new bound; the other anchors stay, and their
  /// bounds only shrink. It falls back to the full refresh when a re-anchored vertex drifted
  /// farther from the last full refresh than its pair list covers. Without a clamp since the
  /// last refresh it is the full refresh.
  void refresh_bounds(std::span<const Vec3> x);
  /// The largest displacement expected in this step (m, >= 0; non-finite counts as 0): the
  /// bound radius of the following refreshes is at least 3× it (see ContactParams::gamma_p).
  void set_motion_hint(double displacement) {
    m_motion = std::isfinite(displacement) && displacement > 0 ? displacement : 0.0;
  }
  /// The radius r the next refresh uses.
  double bound_radius_now() const {
    const double r = m_params.bound_radius > 0 ? m_params.bound_radius : 8.0 * m_params.d_hat;
    return r > 0 ? std::max(r, 3.0 * m_motion) : 0.0;
  }
  /// The bound b_v (+∞ off the surface) and x^det, #num_vertices each (empty before the
  /// first refresh, or when inactive).
  std::span<const Real> bounds() const { return m_bound; }
  /// x^det, the anchors of the bounds: one per model vertex, empty when bounds() is.
  std::span<const Vec3> bound_anchor() const { return m_bound_x; }
  /// Moves every anchor x_i^det by the same T (a uniform translation keeps every distance
  /// between deformable primitives, so the argument above holds for the shifted anchors): the
  /// solver passes the mean displacement of its initial guess, so that a body's common motion
  /// is not limited by the bound, only its deviation from it.
  void shift_bound_anchor(const Vec3& T) {
    for (auto& a : m_bound_x) a = a + T;
    for (auto& a : m_inc_x) a = a + T;  // the incremental refresh's reference (§14)
  }
  /// Clamps xi to the ball of radius b_i around x_i^det; returns whether it moved it, and
  /// then records i as clamped for the next refresh_bounds (its incremental refresh). Thread
  /// safe for distinct i (it writes only vertex i's flag); nothing happens when inactive.
  bool clamp(Index i, Vec3& xi) const {
    if (m_bound.empty()) return false;
    const Real b = m_bound[i];
    const Vec3 d = xi - m_bound_x[i];
    const Real d2 = squared_norm(d);
    if (!(d2 > b * b)) return false;
    using std::sqrt;
    xi = m_bound_x[i] + (b / sqrt(d2)) * d;
    if (std::size_t(i) < m_clamped.size()) m_clamped[std::size_t(i)] = 1;
    return true;
  }

  // ---- snapshot (see the top of this file) --------------------------------------------
  /// Copies x (#num_vertices) of every model vertex in a contact into the snapshot.
  void snapshot(std::span<const Vec3> x);
  /// The same restricted to `vertices` (e.g. the color just updated).
  void snapshot(std::span<const Vec3> x, std::span<const Index> vertices);
  /// The snapshot the contacts' other vertices are read from, one position per model vertex;
  /// only those of the model vertices in a contact are kept current.
  std::span<const Vec3> snapshot_positions() const { return m_snap; }

  // ---- response -----------------------------------------------------------------------
  /// Adds to f the contact and friction force on model vertex i, −∂(E_c + D)/∂x_i, and to H
  /// their Hessian block, over every contact incident to i: x_i from x[i], the contact's
  /// other model vertices from the snapshot, colliders at t + h; x_t (#num_vertices) for the
  /// friction motion. Returns whether a contact pushes (d > 0) or rubs (λ > 0) on i.
  /// Thread safe for distinct i (reads only).
  bool accumulate(Index i, std::span<const Vec3> x, std::span<const Vec3> x_t, Vec3& f,
                  Mat3& H) const {
    return accumulate(i, x[i], m_snap, x_t, f, H);
  }
  /// The same with x_i = xi and the other vertices read from x_others (#num_vertices): e.g.
  /// x itself where nothing moves concurrently (residuals, tests).
  bool accumulate(Index i, const Vec3& xi, std::span<const Vec3> x_others,
                  std::span<const Vec3> x_t, Vec3& f, Mat3& H) const;
  /// Penalty and friction energy of the contacts incident to i with x_i = xi (others from
  /// x_others): the contact part of G_i for a line search.
  Real local_energy(Index i, const Vec3& xi, std::span<const Vec3> x_others,
                    std::span<const Vec3> x_t) const;
  /// The same with the other vertices from the snapshot, as accumulate reads them in a sweep.
  Real local_energy(Index i, const Vec3& xi, std::span<const Vec3> x_t) const {
    return local_energy(i, xi, m_snap, x_t);
  }
  /// Whether vertex i has an incident contact (with a non-zero weight).
  bool in_contact(Index i) const { return m_inc_first[i + 1] > m_inc_first[i]; }
  /// Σ_c ½ k_c d_c² at x (#num_vertices; colliders at t + h).
  Real energy(std::span<const Vec3> x) const;
  /// Σ_c μ_c λ_c f₀(‖u_c‖), the lagged friction potential (0 when μ_c = 0).
  Real friction_energy(std::span<const Vec3> x, std::span<const Vec3> x_t) const;
  /// The lagged friction force of contact `c` (one of contacts()) on its first side (the VT
  /// vertex, the EE first edge), N: −μ_c λ f₁(‖u‖)/‖u‖ u with u the tangential relative motion
  /// from x^t to x (docs/method.md §5); zero without friction. The second side gets its
  /// opposite.
  Vec3 friction_force(const ContactType& c, std::span<const Vec3> x, std::span<const Vec3> x_t) const;

  // ---- one contact as a function of its gap (the rigid-mode correction, docs/method.md §13)
  // A contact's penalty and friction depend on its vertices only through the gap
  // s = Σ_q w_q x_q (d = τ − n·s; the friction's motion is s − s^t), so a rigid motion of
  // some of its vertices changes them through s alone. In double.
  /// s = Σ_q w_q x_q of contact c, model vertices from x (#num_vertices), colliders at t + h.
  Vec3d gap(const ContactType& c, std::span<const Vec3> x) const;
  /// The same at the step's start (model vertices from x_t, colliders at t): s^t.
  Vec3d start_gap(const ContactType& c, std::span<const Vec3> x_t) const;
  /// ½ k_c d² (d = τ − n·s > 0) + μ_c λ f₀(‖u‖), u the tangential part of s − s^t: the
  /// contact's energy at gap s (covered contacts included: the caller skips them).
  double gap_energy(const ContactType& c, const Vec3d& s, const Vec3d& s_t) const;
  /// Adds that energy's gradient with respect to s to g and its Hessian to H: the penalty's
  /// k_c n nᵀ and the friction's exact block (f₁' along the motion, as
  /// plane_friction_force_exact has it).
  void gap_derivatives(const ContactType& c, const Vec3d& s, const Vec3d& s_t, Vec3d& g,
                       Mat3d& H) const;

  // ---- reading ------------------------------------------------------------------------
  /// Number of contacts in the list, covered ones included.
  std::size_t size() const { return m_contacts.size(); }
  /// The contact list of the last detection, covered ones included: VT (by vertex, triangle),
  /// then EE (by edge, edge). Valid until the next detection or clear().
  std::span<const ContactType> contacts() const { return m_contacts; }
  /// The entries of model vertex i (in [0, num_vertices())), in contact order: its uncovered
  /// contacts in which its weight is not zero. Valid until the next detection or clear().
  std::span<const Incidence> incident(Index i) const {
    return {m_inc.data() + m_inc_first[i], std::size_t(m_inc_first[i + 1] - m_inc_first[i])};
  }
  /// Counters and timings of the last detection (zero after clear()).
  const ContactStats& stats() const { return m_stats; }
  /// Detections that reached the candidate stage since this set was made: those that ran
  /// the broad phase and those that filtered kept candidates instead (see "candidate reuse"
  /// at the top of the file).
  struct DetectionCount {
    std::size_t searches = 0;  ///< broad-phase searches
    std::size_t reuses = 0;    ///< filters of the kept candidates
    std::size_t bound_searches = 0;  ///< refresh_bounds calls that ran the broad phase
    std::size_t bound_reuses = 0;    ///< refresh_bounds calls that filtered the kept pairs
    double bound_ms = 0.0;           ///< wall time in refresh_bounds, ms
    /// refresh_bounds calls done incrementally (docs/method.md §14, "Incremental refresh");
    /// they are in neither bound_searches nor bound_reuses
    std::size_t bound_incremental = 0;
    /// incremental refreshes that fell back to the full refresh (counted in bound_searches or
    /// bound_reuses too)
    std::size_t bound_fallbacks = 0;
    /// pair distances computed by all refreshes: probe and witness distances and the
    /// distances of the near pairs (vertex-triangle and edge-edge)
    std::size_t bound_distances = 0;
    /// vertices re-anchored by the incremental refreshes
    std::size_t bound_reanchored = 0;
  };
  /// The counts since construction (never reset: for benchmarks and tests).
  const DetectionCount& detection_count() const { return m_detection_count; }
  /// Number of model vertices of set_surface (0 before it).
  Index num_vertices() const { return m_nv; }
  /// The broad-phase implementation in use (never `automatic`).
  BroadPhaseKind broad_phase_kind() const { return m_bp[0]->kind(); }
  /// The primitives, in the numbering of Contact::primitive: triangles and edges, deformable
  /// ones first, then those of the colliders, in vertex numbering of Contact::v. Rebuilt by
  /// the first detection or refresh_bounds after set_surface or add_collider.
  std::span<const Triangle> triangles() const { return m_tris; }
  /// The same for the edges: unique, derived from the triangles.
  std::span<const Edge> edges() const { return m_edges; }

 private:
  struct Collider {
    Index vertex_offset;  ///< into m_col_x0 / m_col_x1
    Index num_vertices;
    std::vector<Triangle> triangles;  ///< collider-local indices
    double thickness = -1;            ///< < 0: d_hat / 2
    std::vector<Vec3d> local;         ///< the vertices as given (set_collider_transform)
    bool enabled = true;
    bool removed = false;  ///< remove_collider: no vertices, no triangles, id kept
  };
  /// Throws InvalidInput naming `what` for an id out of range or removed.
  void check_collider(Index id, const char* what) const;
  enum Set { VD = 0, VC, TD, TC, ED, EC, NUM_SETS };

  void rebuild_topology();
  void refresh_thickness();
  /// The full refresh of the bound at x (every anchor and bound; docs/method.md §14).
  void refresh_bounds_full(std::span<const Vec3> x);
  /// The incremental refresh (§14, "Incremental refresh"): 0 when done; when it gave up (the
  /// full refresh must follow: the bounds are left partly updated) 1 if more than half the
  /// surface was clamped, 2 if a vertex drifted beyond the list, 3 after the last round.
  int refresh_bounds_incremental(std::span<const Vec3> x);
  /// The four vertices of pair `id` of the incremental refresh's list (VT pairs, then EE).
  void incremental_pair_vertices(std::size_t id, Index v[4]) const;
  template <bool CCD>
  void detect(std::span<const Vec3> x_t, std::span<const Vec3> x, Real h);
  template <bool CCD>
  bool colliders_in_reach(std::span<const Vec3> x_t, std::span<const Vec3> x);
  void build_incidence();
  void sort_pairs(std::vector<IndexPair>& pairs, Index num_keys);
  bool allowed(Index owner_a, Index owner_b) const;
  Vec3 position(Index u, std::span<const Vec3> x_deformable) const {
    return u < m_nv ? x_deformable[u] : m_col_x1[u - m_nv];
  }
  Vec3 start_position(Index u, std::span<const Vec3> x_t) const {
    return u < m_nv ? x_t[u] : m_col_x0[u - m_nv];
  }
  void check_positions(std::span<const Vec3> x, const char* what) const;

  ContactParams m_params;
  Executor m_exec;
  Real m_k_c = Real(1e5), m_mu_c = Real(0), m_eps_vh = Real(1);

  /// deformable surface
  Index m_nv = 0;
  std::vector<Index> m_body;          ///< #m_nv
  std::vector<Triangle> m_surface;    ///< as given
  std::vector<double> m_body_tau;     ///< per body; < 0: default
  std::vector<char> m_body_off;       ///< per body: 1 when set_body_contacts disabled it
  Index m_num_surface_bodies = 0;     ///< distinct bodies with a triangle
  std::vector<Index> m_vd_slot;       ///< #m_vd: its body's rank among the surface bodies
  std::vector<Aabb> m_body_box;       ///< per surface body: first-stage box (detect)
  std::vector<double> m_body_reach;   ///< per surface body: its thickness (first stage)
  std::vector<Collider> m_colliders;
  std::vector<Vec3> m_col_x0, m_col_x1;  ///< all collider vertices, at t and t + h

  /// unified primitives (rebuilt by rebuild_topology when m_dirty)
  bool m_dirty = true;
  std::vector<Triangle> m_tris;   ///< deformable [0, m_ntd), then colliders
  std::vector<Edge> m_edges;      ///< deformable [0, m_ned), then colliders
  std::vector<Index> m_tri_owner, m_edge_owner;  ///< body >= 0, or −1 − collider id
  Index m_ntd = 0, m_ned = 0;
  std::vector<Index> m_vd, m_vc;  ///< collidable vertices: deformable, collider (unified)
  std::vector<Index> m_ring_first, m_ring;  ///< triangles incident to each unified vertex (CSR)
  std::vector<Index> m_vertex_owner;  ///< #(m_nv + collider vertices)
  std::vector<Real> m_tau;            ///< per unified vertex, refreshed at each detection

  std::unique_ptr<BroadPhase> m_bp[NUM_SETS];
  std::unique_ptr<BroadPhase> m_bbp[3];  ///< displacement bound: vertices, triangles, edges
  std::vector<Real> m_bound;             ///< #m_nv when active
  std::vector<Vec3> m_bound_x;           ///< x^det
  double m_motion = 0.0;                 ///< set_motion_hint
  std::vector<IndexPair> m_bound_vt, m_bound_ee;
  std::vector<Real> m_bound_dvt, m_bound_dee;
  std::vector<Index> m_probe_first, m_probe;  ///< per deformable vertex: its probe triangles (CSR)
  std::vector<Real> m_rho;                    ///< per model vertex: search radius of the bound
  std::vector<Aabb> m_boxes;
  /// kept pairs of the displacement bound (candidate_margin; see refresh_bounds): whether they
  /// exist, the grown box of every primitive of the three sets (float, rounded outwards) and
  /// the pairs of those boxes that can collide, (surface vertex slot, triangle) and (edge, edge)
  struct BoxF {
    float lo[3], hi[3];
  };
  bool m_bkeep_valid = false;
  int m_bkeep_uses = 0;     ///< refreshes that filtered the current kept pairs
  int m_bkeep_backoff = 0;  ///< length of the last back-off, in searches (0, 1, 2, ... 32)
  int m_bkeep_wait = 0;     ///< searches left that keep nothing
  std::vector<BoxF> m_bkeep_box[3];
  std::vector<IndexPair> m_bkeep_vt, m_bkeep_ee;
  /// per model vertex, the pair that gave its bound at the last refresh: (vertex, triangle),
  /// or (−1 − edge, edge) for an edge pair; NO_WITNESS when none did (see refresh_bounds)
  std::vector<IndexPair> m_witness;
  static constexpr IndexPair NO_WITNESS{-1, -1};
  /// The incremental refresh (docs/method.md §14, "Incremental refresh"). Per model vertex,
  /// whether clamp() moved it since the last refresh (written by clamp, distinct vertices from
  /// distinct threads; empty, and not written, with incremental_bound off). From the last
  /// full refresh: whether its pair list is usable, its
  /// radius r, the positions X it was made at (shifted with the anchors), and the list L of
  /// the pairs whose boxes at X are closer than max ρ + (ρ_A + ρ_B)/2 (vertex-triangle pairs
  /// as (vertex, triangle), then edge pairs), with the L pairs of each vertex (CSR, ids: VT
  /// k, EE n_vt + k). Scratch of a refresh: its rounds' vertices, pairs and flags.
  mutable std::vector<char> m_clamped;
  bool m_inc_valid = false;
  double m_inc_r = 0.0;
  std::vector<Vec3> m_inc_x;
  std::vector<IndexPair> m_inc_vt, m_inc_ee;
  std::vector<Index> m_ilist_first, m_ilist;
  std::vector<Index> m_inc_pending, m_inc_lowered, m_inc_work;
  std::vector<Real> m_inc_d2;
  std::vector<char> m_inc_in_r, m_inc_mark;
  std::vector<std::uint32_t> m_inc_seen;
  std::uint32_t m_inc_stamp = 0;
  /// back-off after an incremental refresh gave up because most of the surface was clamped:
  /// the next 1, 2, 4, ... 16 full refreshes make no list L (it would not be used)
  int m_inc_backoff = 0, m_inc_wait = 0;
  std::vector<std::size_t> m_probe_count;  ///< per chunk: probe and witness distances
  /// The squared distance at x of witness w (+∞ when its primitives may no longer collide).
  Real witness_distance2(std::span<const Vec3> x, const IndexPair& w) const;
  /// candidate reuse (ContactParams::candidate_margin): whether a kept list exists, whether
  /// it has collider pairs, the margin and largest thickness it was built with, the grown
  /// motion box of each vertex it covers (m_vd, then m_vc when it has collider pairs), the
  /// kept pairs (sorted) and the filter's flags
  bool m_keep_valid = false, m_keep_colliders = false;
  double m_keep_margin = 0.0, m_keep_tau = 0.0;
  std::vector<Aabb> m_keep_box;
  std::vector<Aabb> m_now_box;     ///< this detection's motion boxes, in m_keep_box's order
  std::vector<Index> m_keep_slot;  ///< per unified vertex: its m_now_box index (−1: none)
  std::vector<IndexPair> m_keep_vt, m_keep_ee;
  std::vector<char> m_keep_flag;
  /// per chunk of a containment check's parallel loop (detect, refresh_bounds): 1 when every
  /// box of the chunk passed; each chunk writes its own, reduced after the loop (no atomics)
  std::vector<char> m_chunk_ok;
  DetectionCount m_detection_count;
  std::vector<IndexPair> m_pairs, m_cand_vt, m_cand_ee, m_sort_tmp;
  std::vector<Index> m_sort_count;
  std::vector<std::array<Index, 3>> m_inc_tmp;  ///< (vertex, contact, local)
  std::vector<char> m_referenced;
  struct ChunkOut {
    std::vector<ContactType> contacts;
    std::size_t capped = 0;
  };
  std::vector<ChunkOut> m_chunks;  ///< narrow-phase output per chunk, kept between calls

  std::vector<ContactType> m_contacts;
  std::vector<Index> m_inc_first;  ///< #(m_nv + 1)
  std::vector<Incidence> m_inc;
  std::vector<Index> m_contact_vertices;  ///< model vertices referenced by a contact, sorted
  std::vector<Vec3> m_snap;               ///< #m_nv
  ContactStats m_stats;
};

}  // namespace vbd

// The members by topic, each in its own file (included here; declared in the class):
#include "vbd/contact/collision_mesh.hpp"      // setup, colliders and their motion, topology
#include "vbd/contact/displacement_bound.hpp"  // bounds_active, refresh_bounds (§14)
#include "vbd/contact/detection.hpp"           // detect (DCD/CCD), candidates, incidence (§5)
#include "vbd/contact/potentials.hpp"          // snapshot, accumulate, energies (§5)

namespace vbd {

extern template class ContactSet<float>;
extern template class ContactSet<double>;

}  // namespace vbd
