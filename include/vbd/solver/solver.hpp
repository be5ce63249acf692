/// \file
/// The colored Vertex Block Descent solver (docs/method.md §2–§9). A step, stage by stage
/// (each stage is one member function of that name):
///
///   step(h) = begin_step(h); sweep() × iterations (early stop: check_early_stop); end_step()
///
///   begin_step(h)
///     start_step               check h and the settings; x^t, v^t kept; report and flags reset
///     move_targets             kinematic groups' targets at t + h
///     predict_inertial_target  y ← x^t + h v^t + h² a_ext
///     make_initial_guess       x ← the initial guess (adaptive by default, §6)
///     guard_initial_guess      the energy guard on the adaptive guess (§6)
///     detect_contacts          mesh contacts on x^t, the displacement bound (§5, §14)
///     measure_initial_residual ‖∇G(x_init)‖ and the stall test's force scale (§15)
///     correct_rigid_modes      the guess's rigid modes (§13)
///     begin_coarse_correction  the coarse matrix when due and the guess's correction (§16)
///     start_acceleration       Chebyshev history (§7)
///   sweep()
///     update_contacts       CCD / snapshot, bound refresh, and with rigid_correction_contacts
///                           the rigid correction due (before the CCD without a bound)
///     sweep_colors          for each color (in sequence), for each of its vertices (in parallel
///                           chunks through the executor): kernel::update_vertex
///                           (vertex_kernel.hpp: f_i, H_i from inertia, elements, damping,
///                           planes and friction, + mesh contacts; Δx_i = H_i⁻¹ f_i,
///                           restricted for constrained vertices; optional line search)
///     accelerate            Chebyshev extrapolation with its G guard
///     correct_low_modes     rigid-mode (without mesh contacts) and coarse corrections at their
///                           intervals
///   end_step()
///     finish_corrections     the rigid-mode (without mesh contacts) and coarse corrections the
///                            last sweep did not run
///     measure_final_residual the final and relative residual (when reported)
///     check_progress         the step's figures and status (§15); a failure restores x^t
///     update_velocities      v ← (x − x^t)/h, the plane contacts counted
///     advance_time           planes at rest at t + h, t ← t + h
///     tear                   tearing, when the model has it (§8)
///
/// A NaN or Inf found in a vertex update aborts the step, restores the state and reports the
/// vertex and the element. Results are bit-identical for any executor and thread count:
/// vertices of one color touch disjoint data and each update is the same whatever the chunk
/// it falls in; partial sums use chunks that depend on the loop only, combined in chunk order;
/// per-chunk flags are merged by min, sum and or.
///
/// This file holds the Solver class and its stages; the other concepts have files of their
/// own: step_context.hpp (chunk flags and sizing), step_checks.hpp (failure text and checks),
/// free_groups.hpp (color groups, free bodies), surface.hpp, body_drag.hpp,
/// runtime_constraints.hpp, state.hpp (save / restore), solver_tearing.hpp and
/// coarse_correction.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "vbd/contact/contact_set.hpp"
#include "vbd/core/parallel.hpp"
#include "vbd/core/simd.hpp"
#include "vbd/solver/coarse_space.hpp"
#include "vbd/solver/free_groups.hpp"
#include "vbd/solver/model.hpp"
#include "vbd/solver/queries.hpp"
#include "vbd/solver/rigid_contacts.hpp"
#include "vbd/solver/rigid_correction.hpp"
#include "vbd/solver/settings.hpp"
#include "vbd/solver/step_checks.hpp"
#include "vbd/solver/step_context.hpp"
#include "vbd/solver/surface.hpp"
#include "vbd/solver/vertex_kernel.hpp"

namespace vbd {

namespace detail {
/// ω of the n-th Chebyshev sweep (docs/method.md §7), from the previous ω.
inline double chebyshev_omega(int n, double rho, double previous) {
  const double rho2 = rho * rho;
  if (n <= 1) return 1.0;
  if (n == 2) return 2.0 / (2.0 - rho2);
  return 4.0 / (4.0 - rho2 * previous);
}
}  // namespace detail

/// ElementsT: the model's element types (Model's second parameter; the built-in six by default).
template <typename RealT, typename ElementsT = ElementTypes<RealT>>
class Solver {
 public:
  using Real = RealT;                       ///< scalar type (float or double)
  using Elements = ElementsT;               ///< the element types (std::tuple)
  using Vec3 = Vec3T<Real>;                 ///< 3-vector of Real
  using Mat3 = Mat3T<Real>;                 ///< 3×3 matrix of Real
  using ModelType = Model<Real, Elements>;  ///< the model this solver steps

  /// A solver at rest on a finalized model, shared read only (tearing makes a private copy):
  /// x = X, v = 0, the Model's constraints and planes. Throws InvalidInput for a null or not
  /// finalized model, or a bad `VBD_SIMD` (vbd/core/simd.hpp); the settings are checked at each
  /// step (validate()).
  explicit Solver(std::shared_ptr<const ModelType> model, const SolverSettings& settings = {});
  /// The same with a model of its own (moved in).
  explicit Solver(ModelType model, const SolverSettings& settings = {})
      : Solver(std::make_shared<const ModelType>(std::move(model)), settings) {}
  /// Movable (solvers can be kept in a std::vector); not copyable, since a ContactSet is
  /// shared by pointer and a copy would step it twice.
  Solver(Solver&&) noexcept = default;
  /// Move assignment, as the move constructor.
  Solver& operator=(Solver&&) noexcept = default;
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;

  // ---- state --------------------------------------------------------------------------
  /// The model this solver runs (shared, immutable).
  const ModelType& model() const { return *m_model; }
  /// Largest λ/μ (Lamé) of the element types that state one (energy/traits.hpp: the tets), 0
  /// without them (StepReport::near_incompressible).
  double max_lame_ratio() const { return m_max_lame_ratio; }
  /// The settings: read at every step, so they may be changed between steps.
  ///@{
  SolverSettings& settings() { return m_settings; }
  const SolverSettings& settings() const { return m_settings; }
  ///@}
  /// Positions x (#V), m: the iterate during a step, x^{t+1} after it. Invalidated when
  /// tearing adds vertices.
  std::span<const Vec3> positions() const { return m_x; }
  /// Velocities (#V), m/s: v = (x^{t+1} − x^t)/h after a step. Invalidated as positions().
  std::span<const Vec3> velocities() const { return m_v; }
  /// Sets all positions (#V). Fixed vertices take the given position as their target too.
  void set_positions(std::span<const Vec3> x);
  /// Sets all velocities (#V, finite), m/s. The adaptive guess then extrapolates no
  /// acceleration at the next step, and the energy guard compares nothing.
  void set_velocities(std::span<const Vec3> v);
  /// Position a fixed (pinned / kinematic) vertex reaches at the end of the next step, and
  /// keeps until set again. Vertices of a Model kinematic group are driven by its motion
  /// instead (their targets are recomputed every step).
  void set_kinematic_target(Index v, const Vec3& x);
  /// Simulated time: the sum of the steps taken (kinematic groups are evaluated at it).
  double time() const { return m_time; }

  // ---- run-time constraints (docs/method.md §4) -----------------------------------------
  /// The constraints are state: they start as the Model's and change between steps. A fixed
  /// vertex is never updated and reaches its target at the end of each step (set by
  /// set_kinematic_target, or by its Model kinematic group while it is fixed); a released one
  /// resumes dynamics with the velocity of its last motion. A vertex of a Model kinematic
  /// group follows the group's motion while fixed (a target given here is overwritten at the
  /// next step). Free bodies (the rigid-mode
  /// correction) and the color groups follow at the next step. Calling these during a step
  /// (between begin_step and end_step) throws.
  void fix_vertex(Index v);                     ///< pinned where it is now
  void fix_vertex(Index v, const Vec3& target); ///< pinned, moving to `target` in the next step
  void release_vertex(Index v);                 ///< free again
  /// Moves only along `direction` (any length > 0) from the next step on.
  void constrain_to_line(Index v, const Vec3d& direction);
  /// Moves only orthogonally to `normal` (any length > 0) from the next step on.
  void constrain_to_plane(Index v, const Vec3d& normal);
  /// The run-time constraint of every vertex (#V).
  std::span<const VertexConstraint> constraints() const { return m_cons; }
  std::span<const Vec3> constraint_axes() const { return m_axis; }  ///< unit line/plane axes

  // ---- moving half spaces ---------------------------------------------------------------
  /// The Model's planes (add_plane, add_world_box) are state too: set_plane moves plane k
  /// (a point on it and its normal, any length > 0) between steps; the step then solves with
  /// the plane where it is at t + h. Friction is measured against the plane at rest: a plane
  /// that slides along itself does not drag what rests on it. Throws for an out-of-range k, a
  /// non-finite point or a zero or non-finite normal, or during a step.
  void set_plane(Index k, const Vec3d& point, const Vec3d& normal);
  /// Moves the world box whose first plane is `first_plane` (what Model::add_world_box
  /// returned) to [lo, hi], between steps: its six planes through set_plane (their motion
  /// along the normals enters the friction as for set_plane). Throws InvalidInput when hi
  /// does not exceed lo on every axis or the six planes are not such a box.
  void set_world_box(Index first_plane, const Vec3d& lo, const Vec3d& hi);
  /// The half spaces where they are now (the Model's, moved by set_plane).
  std::span<const Plane<Real>> planes() const { return m_planes; }

  // ---- drag per body (docs/method.md §1, "Drag per body") --------------------------------
  /// Sets body `body`'s drag (Model::bodies()), on top of SolverSettings::drag, from the next
  /// step on: mass-proportional and per unit area of surface (BodyDrag). Exact in implicit
  /// Euler and free per vertex update, as the global drag. Part of save_state(). Throws
  /// InvalidInput for a body out of range, a value out of range (see validate(BodyDrag)) or
  /// during a step.
  void set_body_drag(Index body, const BodyDrag& drag);
  /// Body `body`'s drag (zero unless set). Throws InvalidInput for a body out of range.
  BodyDrag body_drag(Index body) const;

  // ---- save / restore ---------------------------------------------------------------------
  /// Everything a step reads besides the Model, settings and contacts (the drag per body and
  /// the coarse correction's matrix included): stepping from a restored state gives the same
  /// bits as stepping from the state when it was saved. The ContactSet's colliders are the
  /// caller's to set again. A state is tied to the vertex count it was saved with (tearing
  /// grows it). Defined in state.hpp.
  struct State;
  /// The current state. Throws InvalidInput during a step.
  State save_state() const;
  /// Returns to a saved state. Throws InvalidInput during a step, or for a state of another
  /// vertex, plane or body count or with a non-finite or out-of-range value.
  void restore_state(const State& s);

  // ---- threads ------------------------------------------------------------------------
  /// The executor that runs the parallel loops (core/parallel.hpp), also those of the attached
  /// ContactSet: OpenMP by default, serial, or a host engine's task system. Any executor and
  /// any number of threads give the same bits.
  void set_executor(const Executor& e) {
    m_exec = e;
    if (m_contacts_attached) m_contacts_attached->set_executor(e);
  }
  /// The executor in use (set_executor).
  const Executor& executor() const { return m_exec; }

  // ---- contacts -----------------------------------------------------------------------
  /// Vertex–triangle and edge–edge contacts (docs/method.md §5) through a ContactSet over this model's
  /// vertices, configured by the caller (set_surface — see collision_surface() —, params,
  /// colliders). Each step runs DCD on x^t; with ccd_interval = n > 0, CCD on the iterate
  /// every n sweeps (Algorithm 1, line 5). When the set keeps a displacement bound
  /// (ContactSet::bounds_active(), Chen et al. 2024 §4) every vertex update, the initial guess
  /// and the Chebyshev extrapolation of the free vertices are clamped to it, and a sweep that
  /// follows a clamp refreshes the bound at its start: the surfaces of the free vertices then
  /// stay intersection-free, the step's end positions included (no detection after the last
  /// sweep is needed). nullptr turns contacts off (the default: no detection work at all).
  /// Not combinable with tearing (the vertex count must not change).
  void set_contacts(std::shared_ptr<ContactSet<Real>> contacts, int ccd_interval = 1);
  /// The attached ContactSet, nullptr without one.
  const ContactSet<Real>* contacts() const { return m_contacts_attached.get(); }
  /// Turns the mesh contacts of Model body `body` (Model::bodies(), BodyHandle::body) on or
  /// off between steps: every surface body of the attached ContactSet that the body's vertices
  /// belong to (ContactSet::set_body_contacts; one per connected piece). Throws InvalidInput
  /// without an attached ContactSet, for a body out of range, or during a step.
  void set_body_contacts(Index body, bool enabled);
  /// The same for a handle that add_* returned.
  void set_body_contacts(const BodyHandle& body, bool enabled) { set_body_contacts(body.body, enabled); }

  // ---- the vertex kernel (vertex_kernel.hpp) -----------------------------------------------
  /// The plain view of the model and this state that the kernel's free functions read, and the
  /// update parameters of the current settings: what the sweep hands to kernel::update_vertex.
  /// A host engine may drive updates itself with them (no mesh contacts: those are not in the
  /// view). Valid until the model, the constraints or the number of vertices change, and
  /// until the next step after set_body_drag (its `mass` then points at the drag weights);
  /// the kernel writes the iterate through it.
  using View = typename ModelType::SystemView;
  /// The view of the model and of the current state (see View); writes through its x move the
  /// iterate, hence not const.
  View kernel_view();
  /// The update parameters of the current settings (see View).
  kernel::UpdateParams<Real> update_params() const;

  // ---- stepping -----------------------------------------------------------------------
  /// Advances the state by one implicit-Euler step of h seconds (> 0, finite):
  /// begin_step, sweeps until the settings' count or tolerance, end_step. The report says
  /// how it went; a failed step leaves the state at the step's start.
  StepReport step(double h);

  /// The pieces of step(), for custom loops and tests: begin_step, then sweep() until done,
  /// then end_step(). sweep() returns false when it found a non-finite value (the state is
  /// then already restored and end_step() must not be called).
  void begin_step(double h);
  /// One sweep over the colors, then the Chebyshev extrapolation and the corrections due;
  /// false when an update was non-finite (the step is then restored). Throws InvalidInput
  /// outside a step.
  bool sweep();
  /// Ends the step: last corrections, residual and status, v ← (x − x^t)/h, time += h and
  /// tearing (a failed status restores the step's start instead). Throws InvalidInput outside
  /// a step.
  StepReport end_step();
  /// The report of the current or last step.
  const StepReport& report() const { return m_report; }

  /// One vertex block update at the current positions (serial; for tests and tools).
  /// Returns whether the vertex moved.
  bool update_vertex(Index i);

  /// G(x) of the current step (docs/method.md §1).
  Real objective() const;

  // ---- what an engine reads (solver/queries.hpp) -----------------------------------------
  /// Mechanical energy, momentum and bounding box of the model or of one body
  /// (Model::bodies()) at the current state, with this solver's gravity, planes and contacts;
  /// and the mesh contacts of the last step with their forces (none without a ContactSet).
  MechanicalEnergy energy(Index body = all_bodies) const {
    return mechanical_energy(*m_model, std::span<const Vec3>(m_x), std::span<const Vec3>(m_v),
                             m_settings.gravity, std::span<const Plane<Real>>(m_planes),
                             m_contacts.get(), body);
  }
  /// Mass, center of mass, linear and angular momentum (model or body).
  Momentum momentum(Index body = all_bodies) const {
    return vbd::momentum(*m_model, std::span<const Vec3>(m_x), std::span<const Vec3>(m_v), body);
  }
  /// Axis-aligned box of the current positions (model or body).
  BoundingBox bounds(Index body = all_bodies) const {
    return bounding_box(*m_model, std::span<const Vec3>(m_x), body);
  }
  /// Replaces `out` with the contacts of the last step at the current positions: the mesh
  /// contacts of the ContactSet (if any), then each vertex inside a half space
  /// (ContactKind::plane, the half spaces as that step used them), with their normal forces
  /// and the lagged friction forces of that step (x^t = step_start_positions()). The mesh
  /// contacts read the colliders where they are now: call it before moving them for the next
  /// step. Before the first step the planes are the current ones and there is no friction.
  void contact_list(std::vector<ContactInfo>& out) const {
    out.clear();
    const std::span<const Vec3> x(m_x), x_t(m_x_prev);
    if (m_contacts) contact_infos(*m_model, *m_contacts, x, out, x_t);
    const bool stepped = m_step_planes.size() == m_planes.size() && m_h > Real(0);
    plane_contact_infos(*m_model, std::span<const Plane<Real>>(stepped ? m_step_planes : m_planes),
                        x, stepped ? x_t : std::span<const Vec3>(), m_h, out);
  }
  /// G_i: the terms of G (objective()) that depend on x_i, with x_i = xi, the other vertices
  /// at the current iterate (mesh contacts: from the ContactSet's snapshot).
  Real local_objective(Index i, const Vec3& xi) const;
  /// ‖∇G(x)‖ at the current iterate over the free directions (fixed vertices left out, line /
  /// plane ones projected), N.
  double residual_norm() const;
  /// The residual that rounding the positions alone makes, at the iterate:
  /// sqrt(Σ_i kernel::residual_rounding_term), N. A residual at or below it carries no
  /// information (the stall test, docs/method.md §15).
  double residual_rounding_floor() const;
  /// Inertial target y of the current step.
  std::span<const Vec3> inertial_target() const { return m_y; }
  /// Step size of the current (or last) step.
  double step_size() const { return double(m_h); }
  /// x^t of the current step.
  std::span<const Vec3> step_start_positions() const { return m_x_prev; }

  /// Vertex i's local system at the current iterate (docs/method.md §2): f = f_i (−∂G_i/∂x_i, plus
  /// damping, friction and contacts as in a sweep) and H = H_i (element blocks PSD-projected
  /// when settings().psd_projection). Contacts read the other vertices from the iterate
  /// itself, not a sweep snapshot. For reference iterations (Jacobi, gradient descent).
  void vertex_system(Index i, Vec3& f, Mat3& H) const;
  /// Replaces the iterate x of the step begun by begin_step (#V entries), for reference
  /// iterations and error measures. Fixed vertices keep their targets (their entries in x
  /// are ignored); x^t, y, the velocities and the targets are untouched.
  void set_iterate(std::span<const Vec3> x);

 private:
  /// kernel_view() for the const queries, which only read through it (the kernel's read
  /// functions never write x).
  View read_view() const;
  /// The mesh contacts as the vertex kernel's extra term (vertex_kernel.hpp: Extra).
  struct ContactTerm;
  /// f_i, H_i of G at the iterate: the kernel's terms plus the mesh contacts.
  template <bool PROJECT>
  void accumulate_vertex(const View& s, Index i, Vec3& f, Mat3& H, bool& in_contact) const;
  template <bool PROJECT, bool CONTACTS>
  bool update_vertex_impl(const View& s, const kernel::UpdateParams<Real>& p, Index i,
                          detail::ChunkFlags& flags);
  /// the stages of begin_step()
  void start_step(double h);
  void move_targets(double h);
  void predict_inertial_target();
  void make_initial_guess();
  void begin_coarse_correction(double h);
  void detect_contacts();
  void start_acceleration();
  /// x^t + h v^t + h² a_ext for free vertex i (scaled by the drag), before its projection.
  Vec3 inertial_point(Index i) const;
  /// the stages of end_step()
  void finish_corrections();
  void measure_final_residual();
  void update_velocities();
  void advance_time();
  /// the stages of sweep()
  void update_contacts();
  bool sweep_colors();
  void accelerate();
  void correct_low_modes();
  Vec3 project_to_subspace(Index i, const Vec3& d) const {
    return kernel::project_to_subspace(m_cons[i], m_axis[i], d);
  }
  std::string describe_non_finite(Index i) const;
  void restore_step_start();
  void guard_initial_guess();
  bool check_early_stop();
  template <typename F>
  double chunked_sum(std::size_t n, F&& term) const;

  /// Rigid-mode correction of the free bodies (SolverSettings::rigid_correction); with
  /// `history` the Chebyshev history moves along. Returns the decrease of G.
  double correct_rigid_modes(bool history);
  /// With mesh contacts (and rigid_correction_contacts): the correction due at the start of a
  /// sweep; whether it moved a body.
  bool correct_rigid_before_sweep();
  void refresh_clamped_bounds();      ///< the bound around x after a clamp (§14)
  /// Two-level correction (SolverSettings::coarse_correction, docs/method.md §16): whether it
  /// runs this step, the coarse matrix at the current iterate (every
  /// coarse_reassembly_interval steps) and one
  /// correction (a Newton step on the coarse fields with a secant line search along it).
  bool coarse_active() const;
  void assemble_coarse();
  void correct_coarse(bool history);  ///< history: move the Chebyshev history along
  void forces_into(std::vector<Vec3>& f) const;  ///< −∇G per vertex, 0 outside the coarse space
  /// The step's figures (iterations, skipped updates, near_incompressible) and the failure
  /// checks of end_step: no_progress when every update was skipped or the residual is not
  /// finite, the stalled flag when the residual did not fall.
  bool check_progress();
  /// Line / plane constraint of vertex v between steps (constrain_to_line / _plane).
  void constrain(Index v, const Vec3d& axis, VertexConstraint kind, const char* what,
                 const char* axis_name);
  /// ‖∇G(x_init)‖ and the force scale of the stall test (when residuals are measured).
  void measure_initial_residual();

  void build_groups();
  void tear();

  std::shared_ptr<const ModelType> m_model;
  std::shared_ptr<ModelType> m_owned_model;  ///< set once tearing made a private copy
  /// The set given to set_contacts; m_contacts is it while it can form a contact
  /// (ContactSet::empty() is false, checked at each step's start), else null: an empty set
  /// costs nothing, and colliders added to it later count from the next step.
  std::shared_ptr<ContactSet<Real>> m_contacts_attached;
  std::shared_ptr<ContactSet<Real>> m_contacts;
  int m_ccd_interval = 1;
  bool m_bounded = false;  ///< m_contacts keeps a displacement bound this step
  SolverSettings m_settings;
  std::vector<std::vector<Index>> m_groups;  ///< free vertices of each color
  Index m_num_free = 0;                      ///< free vertices (all colors)
  BodyPartition m_bodies;                    ///< free bodies (rigid correction)
  std::vector<double> m_body_scratch;        ///< per-body decrease of G
  std::vector<Index> m_body_of;              ///< per vertex: its free body, or −1
  std::vector<Index> m_body_contact_offsets; ///< per body: its first term (rigid with contacts)
  std::vector<RigidContactTerm> m_body_contacts;  ///< the bodies' contact terms, body by body
  int m_rigid_at_sweep = -1;                 ///< sweep count of the last correction
  double m_force_scale = 0.0;                ///< max(‖m a_ext‖, ‖M (x_init − y)‖/h²) (stall test)
  double m_max_lame_ratio = 0.0;             ///< largest λ/μ of the tets (max_lame_ratio)
  CoarseSpace m_coarse;                      ///< coarse grid (built when first needed)
  int m_coarse_built_cells = 0;              ///< coarse_cells it was built with (0: not built)
  std::vector<double> m_coarse_l;            ///< Cholesky factor of this step's coarse matrix
  std::vector<double> m_coarse_a;            ///< the matrix itself (for a shifted retry)
  bool m_coarse_ok = false;                  ///< the coarse correction runs in this step
  bool m_coarse_factored = false;            ///< m_coarse_l holds a factorization
  int m_coarse_age = -1;                     ///< steps since it was assembled (−1: reassemble)
  double m_coarse_h = 0.0;                   ///< the step size it was assembled with
  double m_coarse_inv_h2 = 0.0;              ///< and the inertia weight (drag changes it)
  double m_coarse_drag = 0.0;                ///< and SolverSettings::drag (with body drag)
  int m_coarse_at_sweep = -1;                ///< sweep count of the last coarse correction
  std::vector<Vec3> m_coarse_f, m_coarse_d;  ///< forces, correction (per vertex)
  std::vector<double> m_coarse_b;            ///< coarse right-hand side / solution

  std::vector<Vec3> m_x, m_v;
  std::vector<Vec3> m_x_prev, m_v_prev;  ///< x^t, v^{t-1}
  std::vector<Vec3> m_v_start;           ///< v^t (restored on failure)
  std::vector<Vec3> m_y;
  std::vector<Vec3> m_target;            ///< fixed vertices' targets
  std::vector<VertexConstraint> m_cons;  ///< run-time constraints (from the Model at the start)
  std::vector<Vec3> m_axis;              ///< their axes (line direction / plane normal)
  bool m_groups_dirty = false;           ///< constraints changed: rebuild groups and bodies
  std::vector<unsigned char> m_in_contact;
  /// Chebyshev history: x^{(n-1)}, x^{(n-2)} and the un-extrapolated sweep result.
  std::vector<Vec3> m_cheb_prev1, m_cheb_prev2, m_cheb_xbar;
  mutable std::vector<double> m_chunk_scratch;

  /// m_inv_h2: the inertia weight per unit mass, (1 + c h)/h²; 1/h² with body drag, whose
  /// weights (m_inertia) then replace the masses
  Real m_h = Real(0), m_inv_h2 = Real(0);
  Real m_drag = Real(1);                    ///< 1/(1 + c h), c = SolverSettings::drag
  /// Drag per body (set_body_drag; empty or all zero: off). When on, the inertia term of
  /// vertex i is m_inertia[i]/(2h²)‖x_i − y_i‖² with m_inv_h2 = 1/h², and y_i's displacement
  /// from x^t is scaled by m_drag_factor[i] (detail::drag_inertia).
  std::vector<BodyDrag> m_body_drag;
  bool m_body_drag_on = false;    ///< some body has drag (set_body_drag): the next step uses weights
  bool m_inertia_active = false;  ///< m_y and m_inv_h2 of the current/last step use m_inertia
  std::vector<double> m_surface_area;       ///< rest surface area per vertex (surface_vertex_areas)
  std::vector<Real> m_inertia, m_drag_factor;
  /// The inertia weight per vertex in mass units that m_y and m_inv_h2 were made with: the
  /// masses, or m_inertia with body drag (so the queries between steps read the last step's G).
  const Real* inertia_mass() const { return m_inertia_active ? m_inertia.data() : m_model->masses().data(); }
  void build_drag_weights();  ///< m_inertia, m_drag_factor for m_h (docs/method.md §1)
  std::vector<Plane<Real>> m_planes;  ///< the Model's, moved by set_plane
  std::vector<Plane<Real>> m_step_planes;  ///< m_planes as the last step used them (contact_list)
  std::vector<Vec3d> m_plane_start;   ///< each plane's point at the step's start (its shift)
  double m_time = 0.0;
  int m_sweeps = 0;
  int m_cheb_n = 0;
  double m_omega = 1.0;
  double m_prev_objective = 0.0;
  detail::StepFlags m_flags;                     ///< this step's flags and counters
  std::vector<detail::ChunkFlags> m_chunk_flags;  ///< one slot per chunk of a parallel loop
  Executor m_exec;                                ///< runs the parallel loops
  bool m_in_step = false;
  /// m_contacts ← the attached set when it can form a contact, else null.
  void sync_contacts() {
    m_contacts = m_contacts_attached && !m_contacts_attached->empty() ? m_contacts_attached : nullptr;
  }
  /// Energy guard (guard_initial_guess): the start energy of the last begun step.
  double m_guard_energy = 0.0;
  bool m_guard_energy_valid = false;
  Vec3d m_guard_gravity = Vec3d::zero();
  std::size_t m_guard_vertices = 0;
  bool m_targets_moved = false;  ///< this step moves a fixed vertex
  StepReport m_report;
};

// ---- implementation ---------------------------------------------------------------------

template <typename Real, typename Elements>
Solver<Real, Elements>::Solver(std::shared_ptr<const ModelType> model, const SolverSettings& settings)
    : m_model(std::move(model)), m_settings(settings) {
  if (!m_model) throw InvalidInput("Solver: null model");
  if (!m_model->finalized()) throw InvalidInput("Solver: call Model::finalize() first");
  (void)simd_level();  // a bad VBD_SIMD is reported here, not in the first sweep
  const Index n = m_model->num_vertices();
  m_cons = m_model->constraints();
  m_axis = m_model->constraint_axes();
  m_planes = m_model->planes();
  for (const auto& p : m_planes) m_plane_start.push_back(cast<double>(p.point));
  build_groups();
  m_x = m_model->rest_positions();
  m_v.assign(n, Vec3::zero());
  m_x_prev = m_x;
  m_v_prev = m_v;
  m_v_start = m_v;
  m_y = m_x;
  m_target = m_x;
  m_in_contact.assign(n, 0);
  m_max_lame_ratio = detail::max_lame_ratio(*m_model);
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::set_contacts(std::shared_ptr<ContactSet<Real>> contacts, int ccd_interval) {
  if (contacts && contacts->num_vertices() != m_model->num_vertices())
    throw InvalidInput("set_contacts: the contact set has " +
                       std::to_string(contacts->num_vertices()) + " vertices, the model " +
                       std::to_string(m_model->num_vertices()));
  if (contacts && m_model->has_tearing())
    throw InvalidInput("set_contacts: contacts and tearing cannot be combined yet");
  if (ccd_interval < 0)
    throw InvalidInput("set_contacts: ccd_interval = " + std::to_string(ccd_interval) +
                       ", expected >= 0 (0: DCD only)");
  m_contacts_attached = std::move(contacts);
  if (m_contacts_attached) m_contacts_attached->set_executor(m_exec);
  sync_contacts();
  m_ccd_interval = ccd_interval;
  m_bounded = false;  // a new set keeps its bound from the next step on
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::build_groups() {
  m_groups = detail::free_color_groups(*m_model, std::span<const VertexConstraint>(m_cons));
  m_num_free = 0;
  for (const auto& g : m_groups) m_num_free += Index(g.size());
  m_bodies = detail::rigid_free_bodies(*m_model, std::span<const VertexConstraint>(m_cons));
  m_body_of.assign(std::size_t(m_model->num_vertices()), -1);
  for (Index b = 0; b < m_bodies.num_bodies(); ++b)
    for (Index v : m_bodies.body(b)) m_body_of[std::size_t(v)] = b;
}

template <typename Real, typename Elements>
template <typename F>
double Solver<Real, Elements>::chunked_sum(std::size_t n, F&& term) const {
  // Chunks fixed by n (reduction_grain) summed in chunk order: the same bits for any thread
  // count.
  const std::size_t GRAIN = reduction_grain(n);
  const std::size_t chunks = (n + GRAIN - 1) / GRAIN;
  m_chunk_scratch.assign(chunks, 0.0);
  double* out = m_chunk_scratch.data();
  const SimdLevel level = simd_level();
  parallel_for(m_exec, n, GRAIN, [&](std::size_t b, std::size_t e) {
    double s = 0.0;
    detail::run_simd(level, [&] {
      for (std::size_t k = b; k < e; ++k) s += term(k);
    });
    out[b / GRAIN] = s;
  });
  double total = 0.0;
  for (double s : m_chunk_scratch) total += s;
  return total;
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::begin_step(double h) {
  start_step(h);
  move_targets(h);
  predict_inertial_target();
  make_initial_guess();
  guard_initial_guess();
  detect_contacts();
  // ‖∇G(x_init)‖ at the guess itself, with the step's contacts and before the corrections of
  // the guess (part of the solve). Detection runs on x^t, which the corrections do not move.
  measure_initial_residual();
  // with mesh contacts, a guess clamped onto its bound gets the new bound first, which sweep 0
  // would compute anyway: a vertex on its ball would block the correction (§13, §14)
  if (m_contacts && m_settings.rigid_correction_contacts) refresh_clamped_bounds();
  correct_rigid_modes(false);
  begin_coarse_correction(h);
  start_acceleration();
  m_in_step = true;
}

/// Step stage: check h and the settings, rebuild what changed constraints invalidate, reset
/// the step's report and flags, keep x^t and v^t (restored on failure).
template <typename Real, typename Elements>
void Solver<Real, Elements>::start_step(double h) {
  if (!(h > 0) || !std::isfinite(h))
    throw InvalidInput("step: time step h = " + std::to_string(h) + ", expected a finite value > 0");
  validate(m_settings);
  sync_contacts();
  if (m_groups_dirty) {
    build_groups();
    m_guard_energy_valid = false;  // the energy's terms changed
    m_groups_dirty = false;
    m_coarse_built_cells = 0;      // the coarse space follows the constraints
    m_coarse_age = -1;
  }
  m_h = Real(h);
  // With drag c the inertia weight is (1 + c h)/h² (docs/method.md §1, drag).
  m_drag = m_settings.drag > 0 ? Real(1) / (Real(1) + Real(m_settings.drag) * m_h) : Real(1);
  m_inv_h2 = m_settings.drag > 0 ? (Real(1) + Real(m_settings.drag) * m_h) / (m_h * m_h)
                                 : Real(1) / (m_h * m_h);
  if (!std::isfinite(double(m_inv_h2)) || !(m_inv_h2 > Real(0)))
    throw InvalidInput("step: time step h = " + std::to_string(h) +
                       " does not fit the solver's scalar type (1/h^2 overflows)");
  m_inertia_active = m_body_drag_on;
  if (m_inertia_active) {
    // Per-vertex weights instead (docs/method.md §1, "Drag per body").
    build_drag_weights();
    m_inv_h2 = Real(1) / (m_h * m_h);
  }
  m_report = StepReport{};
  m_rigid_at_sweep = -1;
  m_coarse_at_sweep = -1;
  m_coarse_ok = false;
  m_sweeps = 0;
  m_flags = detail::StepFlags{};
  m_x_prev = m_x;
  m_v_start = m_v;
}

/// Step stage: the kinematic groups' targets at t + h.
template <typename Real, typename Elements>
void Solver<Real, Elements>::move_targets(double h) {
  const auto& X = m_model->rest_positions();
  for (const auto& group : m_model->kinematic_groups())
    for (Index v : group.vertices)
      if (m_cons[v] == VertexConstraint::fixed)
        m_target[v] = cast<Real>(group.motion.at(cast<double>(X[v]), m_time + h));
}

/// x^t + h v^t + h² a_ext of vertex i, its displacement from x^t scaled by 1/(1 + c h) with
/// drag (docs/method.md §1), not yet projected onto the vertex's subspace.
template <typename Real, typename Elements>
typename Solver<Real, Elements>::Vec3 Solver<Real, Elements>::inertial_point(Index i) const {
  const Vec3 g = cast<Real>(m_settings.gravity);
  const Real h_r = m_h;
  const Vec3 xt = m_x_prev[i];
  if (m_settings.drag > 0 || m_inertia_active) {
    const Real drag_factor = m_inertia_active ? m_drag_factor[i] : m_drag;
    return xt + drag_factor * (h_r * m_v[i] + (h_r * h_r) * g);
  }
  return xt + h_r * m_v[i] + (h_r * h_r) * g;
}

/// Step stage: the inertial target y = x^t + h v^t + h² a_ext, projected onto each constrained
/// vertex's subspace (§4); fixed vertices at their targets (and whether one moves).
template <typename Real, typename Elements>
void Solver<Real, Elements>::predict_inertial_target() {
  const Index n = m_model->num_vertices();
  m_targets_moved = false;
  for (Index i = 0; i < n; ++i) {
    if (m_cons[i] == VertexConstraint::fixed) {
      for (int c = 0; c < 3; ++c)
        m_targets_moved = m_targets_moved || m_target[i][c] != m_x_prev[i][c];
      m_y[i] = m_target[i];
      continue;
    }
    const Vec3 xt = m_x_prev[i];
    m_y[i] = xt + project_to_subspace(i, inertial_point(i) - xt);
  }
}

/// Step stage: the initial guess x (§6), projected as y; fixed vertices at their targets.
template <typename Real, typename Elements>
void Solver<Real, Elements>::make_initial_guess() {
  const Index n = m_model->num_vertices();
  const Vec3 g = cast<Real>(m_settings.gravity);
  const Real g_norm = norm(g);
  const Vec3 g_dir = g_norm > Real(0) ? (Real(1) / g_norm) * g : Vec3::zero();
  const Real h_r = m_h;
  const bool drag = m_settings.drag > 0 || m_inertia_active;
  for (Index i = 0; i < n; ++i) {
    if (m_cons[i] == VertexConstraint::fixed) {
      m_x[i] = m_target[i];
      continue;
    }
    const Real drag_factor = m_inertia_active ? m_drag_factor[i] : m_drag;
    const Vec3 xt = m_x_prev[i];
    // With drag every displacement from x^t is scaled by 1/(1 + c h) (as y; so that a free
    // vertex's guess stays its exact update).
    Vec3 guess = xt;
    switch (m_settings.initialization) {
      case Initialization::previous_position: break;
      case Initialization::inertia: guess = xt + (drag ? drag_factor * (h_r * m_v[i]) : h_r * m_v[i]); break;
      case Initialization::inertial_target: guess = inertial_point(i); break;
      case Initialization::adaptive: {
        // Without history (the first step, a state set by the caller) v^t − v^{t−1} = 0 and
        // nothing is extrapolated; a free body's fall then comes from the rigid-mode
        // correction that follows (with a ContactSet only with rigid_correction_contacts).
        // (Taking a_ext in full there instead overshoots pinned bodies: a one-sweep clamped
        // beam at h = 1/30 gains 10 J in its first step.)
        Real s = Real(0);
        if (g_norm > Real(0)) {
          const Real a_t = dot((Real(1) / h_r) * (m_v[i] - m_v_prev[i]), g_dir);
          s = std::clamp(a_t / g_norm, Real(0), Real(1));
        }
        if (drag) guess = xt + drag_factor * (h_r * m_v[i] + (h_r * h_r * s) * g);
        else guess = xt + h_r * m_v[i] + (h_r * h_r * s) * g;
        break;
      }
    }
    m_x[i] = xt + project_to_subspace(i, guess - xt);
  }
}

/// Step stage: the coarse matrix (reassembled when due) and the correction of the guess (§16).
template <typename Real, typename Elements>
void Solver<Real, Elements>::begin_coarse_correction(double h) {
  if (!coarse_active()) return;
  // The coarse matrix is reused for coarse_reassembly_interval steps: it only preconditions
  // the correction, whose line search uses the current forces.
  if (m_coarse_age < 0 || m_coarse_age + 1 >= m_settings.coarse_reassembly_interval ||
      m_coarse_h != h || m_coarse_inv_h2 != double(m_inv_h2) || m_coarse_drag != m_settings.drag ||
      m_coarse_built_cells != m_settings.coarse_cells ||
      m_coarse.cell.size() != m_x.size())
    assemble_coarse();
  else
    ++m_coarse_age;
  m_coarse_ok = m_coarse_factored;
  correct_coarse(false);
}

/// Step stage: contact detection on x^t for the step (§5) with its displacement bound (§14).
template <typename Real, typename Elements>
void Solver<Real, Elements>::detect_contacts() {
  if (!m_contacts) {
    m_bounded = false;
    return;
  }
  const Index n = m_model->num_vertices();
  const auto& cons = m_cons;
  // The displacement bound follows the mean motion T of the initial guess (summed in
  // order; zero when some vertex is fixed), and its radius covers the largest deviation
  // from T.
  Vec3 T = Vec3::zero();
  Index n_free = 0;
  if (m_contacts->bounds_active()) {
    for (Index i = 0; i < n; ++i) {
      if (cons[i] == VertexConstraint::fixed) continue;
      T = T + (m_x[i] - m_x_prev[i]);
      ++n_free;
    }
    // Only a translation of every vertex keeps all distances: with fixed vertices (which
    // stay put or follow their targets) the anchors are not shifted.
    if (n_free == n && n > 0) {
      T = (Real(1) / Real(n_free)) * T;
    } else {
      T = Vec3::zero();
      n_free = 0;
    }
    Real dev2 = Real(0);
    for (Index i = 0; i < n; ++i) {
      if (cons[i] == VertexConstraint::fixed) continue;
      dev2 = std::max({dev2, squared_norm(m_x[i] - m_x_prev[i] - T),
                       squared_norm(m_y[i] - m_x_prev[i] - T)});
    }
    using std::sqrt;
    m_contacts->set_motion_hint(double(sqrt(dev2)));
  }
  m_contacts->detect_dcd(m_x_prev, m_h);  // DCD on x^t (docs/method.md §5); bound at x^t
  if (n_free > 0) m_contacts->shift_bound_anchor(T);
  m_bounded = m_contacts->bounds_active();
  m_flags.clamped = false;
  if (m_bounded) {
    // the initial guess within the bound around x^t (fixed vertices follow their targets)
    bool any = false;
    for (Index i = 0; i < n; ++i)
      if (cons[i] != VertexConstraint::fixed) any = m_contacts->clamp(i, m_x[i]) || any;
    m_flags.clamped = any;
  }
  m_contacts->snapshot(m_x);
}

/// Step stage: the Chebyshev history and the guard's G at the start of the sweeps (§7).
template <typename Real, typename Elements>
void Solver<Real, Elements>::start_acceleration() {
  if (!m_settings.chebyshev) return;
  m_cheb_n = 0;
  m_omega = 1.0;
  m_cheb_prev1 = m_x;
  m_cheb_prev2 = m_x;
  if (m_settings.chebyshev_guard) m_prev_objective = double(objective());
}

/// Energy guard on the adaptive initial guess (SolverSettings::initial_guess_energy_guard).
///
/// The adaptive guess x^t + h v^t + h² ã (docs/method.md §6; Chen et al. 2024, "initialization")
/// extrapolates the last step: its momentum h v^t and its acceleration, ã from
/// (v^t − v^{t−1})/h along a_ext. Both are read off the iterate the last step stopped at.
/// After few sweeps that iterate is far from the step's minimizer x*: one sweep undoes only a
/// part of the guess's own h² ã, so the next estimate largely echoes the ã that was added
/// (a^t ≈ (1 − κ) ã + κ a*, κ the fraction of the correction a sweep achieves), and the
/// estimate acts as a delayed integrator on the acceleration. Together with elastic forces that
/// enter at a fraction of their strength (the slow, bending modes are the ones a Gauss–Seidel
/// sweep resolves worst) the motion gains energy from step to step. Measured: a clamped beam at
/// h = 1/30 with 1 sweep per step goes from 0 J at rest to 8e3 J, and to 1e2 J with 5 sweeps;
/// a one-mode model x ← x_init + κ (x* − x_init) shows the same for any κ ≤ 0.5, while the
/// guesses x^t and x^t + h v^t stay bounded.
///
/// The rule: implicit Euler (docs/method.md §1) dissipates (for convex potentials its exact step ends
/// with at most the mechanical energy it starts with), so a step that ended with more
/// energy than it started with did not converge far enough for its velocity change to be read
/// as an acceleration, nor its velocity as momentum to extrapolate. The next step then starts
/// from x^t, which extrapolates nothing, instead of the adaptive guess. A converged step does
/// not trigger it (a rise within rounding does not count), so the default is unchanged where
/// steps converge.
///
/// Energy: E = Σ_free ½ m_i ‖v_i‖² − m_i a_ext·(x_i − X_i) + planes, + elastic energy of all
/// elements. Not with a ContactSet: its contact and collider energies are not measured at the
/// two instants the rule compares (the contacts are detected after the guess is chosen), and
/// counting them from the last step's set made a cloth draped on a sphere collider penetrate
/// it (ContactScenes.ClothDrapesOnASphereCollider); the guard is off there. E is measured at
/// x^t when a step begins: once with the fixed vertices where the last step left them (the
/// end energy of the last step) and once at their new targets (the start energy of this step,
/// for the next comparison: work done by moving fixed vertices does not count as a gain). Cost: one
/// pass of element energies (elements with a moved fixed vertex twice), O(#V) besides.
template <typename Real, typename Elements>
void Solver<Real, Elements>::guard_initial_guess() {
  if (!(m_settings.initialization == Initialization::adaptive &&
        m_settings.initial_guess_energy_guard && !m_contacts)) {
    m_guard_energy_valid = false;  // no guard this step: nothing to compare the next with
    return;
  }
  const auto& cons = m_cons;
  const auto& mass = m_model->masses();
  const auto& X = m_model->rest_positions();
  const Vec3 g = cast<Real>(m_settings.gravity);
  auto is_fixed = [&](Index v) { return cons[v] == VertexConstraint::fixed; };
  // Kinetic, gravity and plane terms of the free vertices at x^t, and the scale of their
  // magnitudes (for the rounding slack).
  double scale = 0.0;
  double e = chunked_sum(m_x_prev.size(), [&](std::size_t i) {
    if (is_fixed(Index(i))) return 0.0;
    const Vec3& x = m_x_prev[i];
    double d = 0.5 * double(mass[i]) * double(squared_norm(m_v[i]));
    const double u = -double(mass[i]) * double(dot(g, x - X[i]));
    for (const auto& p : m_planes) d += plane_penalty(double(p.k_c), double(plane_depth(p, x)));
    return d + u;
  });
  scale += chunked_sum(m_x_prev.size(), [&](std::size_t i) {
    if (is_fixed(Index(i))) return 0.0;
    return 0.5 * double(mass[i]) * double(squared_norm(m_v[i])) +
           std::abs(double(mass[i]) * double(dot(g, m_x_prev[i] - X[i])));
  });
  // Elastic energy with the fixed vertices at x^t (end of the last step) and the change from
  // moving them to their targets (m_x holds the targets; zero for elements without a moved
  // fixed vertex).
  double e_elastic = 0.0, e_driven = 0.0;
  std::apply(
      [&](const auto&... block) {
        (
            [&](const auto& b) {
              if (b.empty()) return;
              using E = typename std::remove_cvref_t<decltype(b)>::Type;
              e_elastic += chunked_sum(b.elements.size(), [&](std::size_t k) {
                const auto& el = b.elements[k];
                Vec3 xs[E::VERTICES];
                for (int q = 0; q < E::VERTICES; ++q) xs[q] = m_x_prev[el.v[q]];
                return double(E::energy(el, xs));
              });
              if (!m_targets_moved) return;
              e_driven += chunked_sum(b.elements.size(), [&](std::size_t k) {
                const auto& el = b.elements[k];
                Vec3 xs[E::VERTICES], xd[E::VERTICES];
                bool moved = false;
                for (int q = 0; q < E::VERTICES; ++q) {
                  const Index v = el.v[q];
                  xs[q] = m_x_prev[v];
                  xd[q] = is_fixed(v) ? m_x[v] : m_x_prev[v];
                  for (int c = 0; c < 3; ++c) moved = moved || xd[q][c] != xs[q][c];
                }
                return moved ? double(E::energy(el, xd)) - double(E::energy(el, xs)) : 0.0;
              });
            }(block),
            ...);
      },
      m_model->blocks());
  e += e_elastic;
  scale += e_elastic;
  // A rise within rounding of the energy's terms does not count.
  const double slack = 100.0 * double(std::numeric_limits<Real>::epsilon()) * scale;
  const Vec3d& gs = m_settings.gravity;
  const bool comparable = m_guard_energy_valid && m_guard_gravity[0] == gs[0] &&
                          m_guard_gravity[1] == gs[1] && m_guard_gravity[2] == gs[2] &&
                          m_guard_vertices == m_x.size();
  const bool gained = comparable && e > m_guard_energy + slack;
  m_guard_energy = e + e_driven;
  m_guard_energy_valid = true;
  m_guard_gravity = m_settings.gravity;
  m_guard_vertices = m_x.size();
  if (!gained) return;
  for (std::size_t i = 0; i < m_x.size(); ++i)
    if (!is_fixed(Index(i))) m_x[i] = m_x_prev[i];
  m_report.initial_guess_reset = true;
}

template <typename Real, typename Elements>
typename Solver<Real, Elements>::View Solver<Real, Elements>::kernel_view() {
  return read_view();
}

template <typename Real, typename Elements>
typename Solver<Real, Elements>::View Solver<Real, Elements>::read_view() const {
  View s;
  s.num_vertices = Index(m_x.size());
  s.mass = inertia_mass();  // the inertia weights (the masses without body drag)
  // Writable for kernel_view() (the sweep's updates); the const queries only read through it.
  s.x = const_cast<Vec3*>(m_x.data());
  s.x_t = m_x_prev.data();
  s.y = m_y.data();
  s.constraint = m_cons.data();
  s.axis = m_axis.data();
  s.planes = m_planes.data();
  s.num_planes = int(m_planes.size());
  s.h = m_h;
  s.inv_h = m_h > Real(0) ? Real(1) / m_h : Real(0);
  s.inv_h2 = m_inv_h2;
  s.blocks = m_model->block_views();
  return s;
}

template <typename Real, typename Elements>
kernel::UpdateParams<Real> Solver<Real, Elements>::update_params() const {
  kernel::UpdateParams<Real> p;
  // Below ~10 ulps of Real the 3×3 solve is noise anyway. With every element block
  // PSD-projected (and no mesh contacts) H_i ⪰ m_i/h² I: it is positive definite whenever the
  // vertex has mass, however badly conditioned, and only a non-finite or vanishing determinant
  // is a reason to skip.
  p.singular_epsilon = std::max(Real(m_settings.singular_epsilon),
                                Real(10) * std::numeric_limits<Real>::epsilon());
  p.definite_when_massive = m_settings.psd_projection && !m_contacts;
  p.line_search = m_settings.line_search;
  p.line_search_max_halvings = m_settings.line_search_max_halvings;
  return p;
}

/// The mesh contacts (contact_set.hpp) in the kernel's update: their forces and blocks, their
/// energy in the line search, and the displacement bound's clamp after a move.
template <typename Real, typename Elements>
struct Solver<Real, Elements>::ContactTerm {
  Solver* s;                  ///< the solver (contacts, iterate, bound)
  detail::ChunkFlags* flags;  ///< the chunk's flags (a clamp is recorded here)
  /// Adds the contacts' force and Hessian block of vertex i (x_i from the iterate, the others
  /// from the snapshot); whether a contact pushes or rubs on i.
  bool accumulate(Index i, const Vec3&, Vec3& f, Mat3& H) const {
    return s->m_contacts->accumulate(i, s->m_x, s->m_x_prev, f, H);
  }
  /// The contacts' part of G_i at x_i = xi (the line search's objective).
  Real energy(Index i, const Vec3& xi) const {
    return s->m_contacts->local_energy(i, xi, s->m_x_prev);
  }
  /// Clamps the updated xi to the displacement bound, when one is kept this step.
  void after_update(Index i, Vec3& xi) const {
    if (s->m_bounded && s->m_contacts->clamp(i, xi)) flags->clamped = true;
  }
};

template <typename Real, typename Elements>
template <bool PROJECT>
void Solver<Real, Elements>::accumulate_vertex(const View& s, Index i, Vec3& f, Mat3& H,
                                     bool& in_contact) const {
  in_contact = kernel::accumulate_vertex<PROJECT>(s, i, f, H);
  if (m_contacts)
    in_contact = m_contacts->accumulate(i, m_x[i], m_x, m_x_prev, f, H) || in_contact;
}

template <typename Real, typename Elements>
template <bool PROJECT, bool CONTACTS>
bool Solver<Real, Elements>::update_vertex_impl(const View& s, const kernel::UpdateParams<Real>& p, Index i,
                                      detail::ChunkFlags& flags) {
  bool contact = false;
  kernel::UpdateOutcome r;
  if constexpr (CONTACTS) {
    ContactTerm extra{this, &flags};
    r = kernel::update_vertex<PROJECT>(s, i, p, extra, contact);
  } else {
    kernel::NoExtra extra;
    r = kernel::update_vertex<PROJECT>(s, i, p, extra, contact);
  }
  m_in_contact[i] = contact ? 1 : 0;
  switch (r) {
    case kernel::UpdateOutcome::moved: return true;
    case kernel::UpdateOutcome::rejected: return false;
    case kernel::UpdateOutcome::singular: ++flags.skipped; return false;
    case kernel::UpdateOutcome::non_finite: break;
  }
  if (i < flags.bad_vertex) flags.bad_vertex = i;
  return false;
}

template <typename Real, typename Elements>
bool Solver<Real, Elements>::update_vertex(Index i) {
  if (i < 0 || i >= m_model->num_vertices())
    throw InvalidInput("update_vertex: vertex index " + std::to_string(i) + " out of range");
  if (m_cons[i] == VertexConstraint::fixed) return false;
  const View s = kernel_view();
  const auto p = update_params();
  detail::ChunkFlags flags;
  bool moved;
  // The instruction set of the sweep, so that this update is the sweep's (vbd/core/simd.hpp).
  detail::run_simd(simd_level(), [&] {
    if (m_contacts)
      moved = m_settings.psd_projection ? update_vertex_impl<true, true>(s, p, i, flags)
                                        : update_vertex_impl<false, true>(s, p, i, flags);
    else
      moved = m_settings.psd_projection ? update_vertex_impl<true, false>(s, p, i, flags)
                                        : update_vertex_impl<false, false>(s, p, i, flags);
  });
  m_flags.merge(flags);
  return moved;
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::vertex_system(Index i, Vec3& f, Mat3& H) const {
  if (i < 0 || i >= m_model->num_vertices())
    throw InvalidInput("vertex_system: vertex index " + std::to_string(i) + " out of range");
  bool contact = false;
  const View s = read_view();
  if (m_settings.psd_projection) accumulate_vertex<true>(s, i, f, H, contact);
  else accumulate_vertex<false>(s, i, f, H, contact);
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::set_iterate(std::span<const Vec3> x) {
  if (!m_in_step) throw InvalidInput("set_iterate: call begin_step first");
  if (x.size() != m_x.size())
    throw InvalidInput("set_iterate: " + std::to_string(x.size()) + " positions for " +
                       std::to_string(m_x.size()) + " vertices");
  const auto& cons = m_cons;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (cons[i] == VertexConstraint::fixed) continue;
    if (!all_finite(x[i]))
      throw InvalidInput("set_iterate: vertex " + std::to_string(i) + ": non-finite position");
    m_x[i] = x[i];
  }
}

template <typename Real, typename Elements>
typename Solver<Real, Elements>::Real Solver<Real, Elements>::local_objective(Index i, const Vec3& xi) const {
  Real g = kernel::local_objective(read_view(), i, xi);
  if (m_contacts) g += m_contacts->local_energy(i, xi, m_x_prev);
  return g;
}

template <typename Real, typename Elements>
typename Solver<Real, Elements>::Real Solver<Real, Elements>::objective() const {
  const Real* mass = inertia_mass();
  const auto& cons = m_cons;
  const Real half_inv_h2 = Real(0.5) * m_inv_h2;
  double total = chunked_sum(m_x.size(), [&](std::size_t i) {
    double g = 0.0;
    if (cons[i] != VertexConstraint::fixed)
      g = double(half_inv_h2 * mass[i] * squared_norm(m_x[i] - m_y[i]));
    for (const auto& p : m_planes) g += double(plane_energy(p, m_x[i], m_x_prev[i], m_h));
    return g;
  });
  std::apply(
      [&](const auto&... block) {
        (
            [&](const auto& b) {
              if (b.empty()) return;
              using E = typename std::remove_cvref_t<decltype(b)>::Type;
              total += chunked_sum(b.elements.size(), [&](std::size_t k) {
                const auto& e = b.elements[k];
                Vec3 xs[E::VERTICES];
                for (int q = 0; q < E::VERTICES; ++q) xs[q] = m_x[e.v[q]];
                return double(E::energy(e, xs));
              });
            }(block),
            ...);
      },
      m_model->blocks());
  if (m_contacts)
    total += double(m_contacts->energy(m_x)) + double(m_contacts->friction_energy(m_x, m_x_prev));
  return Real(total);
}

template <typename Real, typename Elements>
double Solver<Real, Elements>::residual_norm() const {
  const auto& cons = m_cons;
  const View view = read_view();
  // The sweep's form of the accumulation (projected or exact): f is the same force either
  // way, and the projected record loops skip what only the exact 3×3 block needs (a hinge's
  // full angle Hessian: with the exact form the two residual passes were 23 % of a
  // cloth_hang step, callgrind).
  const bool project = m_settings.psd_projection;
  const double s = chunked_sum(m_x.size(), [&](std::size_t i) {
    if (cons[i] == VertexConstraint::fixed) return 0.0;
    Vec3 f;
    Mat3 H;
    bool contact = false;
    if (project) accumulate_vertex<true>(view, Index(i), f, H, contact);
    else accumulate_vertex<false>(view, Index(i), f, H, contact);
    return double(squared_norm(project_to_subspace(Index(i), f)));
  });
  return std::sqrt(s);
}

template <typename Real, typename Elements>
std::string Solver<Real, Elements>::describe_non_finite(Index i) const {
  return detail::describe_non_finite(*m_model, m_x.data(), i);
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::restore_step_start() {
  m_x = m_x_prev;
  m_v = m_v_start;
  m_in_step = false;
}

template <typename Real, typename Elements>
bool Solver<Real, Elements>::sweep() {
  if (!m_in_step) throw InvalidInput("sweep: call begin_step first");
  update_contacts();
  if (!sweep_colors()) return false;
  ++m_sweeps;
  if (m_settings.chebyshev) accelerate();
  correct_low_modes();
  return true;
}

/// Sweep stage: the contacts of this sweep. CCD on the iterate every ccd_interval sweeps (else
/// a snapshot of x), a new displacement bound around x once a vertex was clamped to it, and
/// with rigid_correction_contacts the rigid correction due (§13): before the detection without a
/// bound, after the refresh with one.
template <typename Real, typename Elements>
void Solver<Real, Elements>::update_contacts() {
  if (!m_contacts) return;
  // The rigid correction due (§13; nothing unless rigid_correction_contacts): without a
  // displacement bound before the detection, so that CCD sees its motion; with one after the
  // bound's refresh, which keeps it safe (and a vertex clamped onto its ball does not block
  // it), then a new snapshot.
  if (!m_bounded) correct_rigid_before_sweep();
  if (m_ccd_interval > 0 && m_sweeps % m_ccd_interval == 0)
    m_contacts->detect_ccd(m_x_prev, m_x, m_h);  // CCD on the iterate (snapshots x)
  else
    m_contacts->snapshot(m_x);
  refresh_clamped_bounds();
  if (m_bounded && correct_rigid_before_sweep()) m_contacts->snapshot(m_x);
}

/// A new displacement bound around x once a vertex was clamped to it (§14).
template <typename Real, typename Elements>
void Solver<Real, Elements>::refresh_clamped_bounds() {
  if (m_bounded && m_flags.clamped) {
    m_contacts->refresh_bounds(m_x);
    m_flags.clamped = false;
  }
}

/// Sweep stage: the colors in sequence, the vertices of a color in parallel chunks, each one
/// kernel::update_vertex. False (and the step restored) when an update met a NaN or Inf.
template <typename Real, typename Elements>
bool Solver<Real, Elements>::sweep_colors() {
  const bool project = m_settings.psd_projection;
  const View view = kernel_view();
  const auto params = update_params();
  const bool contacts = m_contacts != nullptr;
  // One instruction set for the whole sweep, every chunk and thread (vbd/core/simd.hpp).
  const SimdLevel level = simd_level();
  const std::size_t workers = std::size_t(std::max(1, m_exec.concurrency()));
  const std::size_t min_chunk = std::size_t(std::max(1, m_settings.min_chunk_vertices));
  for (const auto& group : m_groups) {
    const Index* verts = group.data();
    const std::size_t grain = detail::sweep_grain(group.size(), workers, min_chunk);
    const std::size_t chunks = (group.size() + grain - 1) / grain;
    if (m_chunk_flags.size() < chunks) m_chunk_flags.resize(chunks);
    detail::ChunkFlags* slots = m_chunk_flags.data();
    parallel_for(m_exec, group.size(), grain, [&](std::size_t b, std::size_t e) {
      detail::ChunkFlags flags;
      detail::run_simd(level, [&] {
        if (contacts) {
          for (std::size_t k = b; k < e; ++k) {
            if (project) update_vertex_impl<true, true>(view, params, verts[k], flags);
            else update_vertex_impl<false, true>(view, params, verts[k], flags);
          }
        } else {
          for (std::size_t k = b; k < e; ++k) {
            if (project) update_vertex_impl<true, false>(view, params, verts[k], flags);
            else update_vertex_impl<false, false>(view, params, verts[k], flags);
          }
        }
      });
      slots[b / grain] = flags;
    }, /*balanced=*/true);
    for (std::size_t c = 0; c < chunks; ++c) m_flags.merge(slots[c]);
    if (m_contacts) m_contacts->snapshot(m_x, group);  // publish this color's positions
    if (m_flags.bad_vertex != std::numeric_limits<Index>::max()) {
      m_report.status = StepStatus::non_finite;
      m_report.message = describe_non_finite(m_flags.bad_vertex);
      m_report.iterations = m_sweeps;
      restore_step_start();
      return false;
    }
  }
  return true;
}

/// Sweep stage: Chebyshev extrapolation of the sweep's result (docs/method.md §7)
///   x^{(n)} = ω_n (x̄^{(n)} − x^{(n−2)}) + x^{(n−2)},
/// skipping fixed vertices and those in contact, with its guard on G.
template <typename Real, typename Elements>
void Solver<Real, Elements>::accelerate() {
  ++m_cheb_n;
  m_omega = detail::chebyshev_omega(m_cheb_n, m_settings.chebyshev_rho, m_omega);
  if (m_cheb_n >= 2) {
    if (m_settings.chebyshev_guard) m_cheb_xbar = m_x;
    const Real w = Real(m_omega);
    const auto& cons = m_cons;
    const std::size_t GRAIN = reduction_grain(m_x.size());
    const std::size_t chunks = (m_x.size() + GRAIN - 1) / GRAIN;
    if (m_chunk_flags.size() < chunks) m_chunk_flags.resize(chunks);
    detail::ChunkFlags* slots = m_chunk_flags.data();
    parallel_for(m_exec, m_x.size(), GRAIN, [&](std::size_t b, std::size_t e) {
      detail::ChunkFlags flags;
      for (std::size_t i = b; i < e; ++i) {
        if (cons[i] == VertexConstraint::fixed || m_in_contact[i]) continue;
        m_x[i] = w * (m_x[i] - m_cheb_prev2[i]) + m_cheb_prev2[i];
        if (m_bounded && m_contacts->clamp(Index(i), m_x[i])) flags.clamped = true;
      }
      slots[b / GRAIN] = flags;
    });
    for (std::size_t c = 0; c < chunks; ++c) m_flags.merge(slots[c]);
    if (m_settings.chebyshev_guard) {
      const double g = double(objective());
      // A relative slack of 1e-12 keeps rounding-level changes of G (late sweeps) from
      // counting as a rise.
      if (!(g <= m_prev_objective + 1e-12 * std::abs(m_prev_objective))) {
        // The extrapolation raised G: keep the plain sweep and restart the sequence.
        m_x = m_cheb_xbar;
        m_cheb_n = 1;
        m_omega = 1.0;
        ++m_report.chebyshev_restarts;
        m_prev_objective = double(objective());
      } else {
        m_prev_objective = g;
      }
    }
  } else if (m_settings.chebyshev_guard) {
    m_prev_objective = double(objective());
  }
  std::swap(m_cheb_prev2, m_cheb_prev1);  // x^{(n-2)} ← x^{(n-1)}
  m_cheb_prev1 = m_x;                     // x^{(n-1)} ← x^{(n)}
}

/// Sweep stage: the corrections of the slow modes at their intervals, the rigid modes of free
/// bodies (§13) and the coarse grid's fields (§16).
template <typename Real, typename Elements>
void Solver<Real, Elements>::correct_low_modes() {
  const int every = m_settings.rigid_correction_interval;
  if (!m_contacts && every > 0 && m_sweeps % every == 0) {
    const double dec = correct_rigid_modes(m_settings.chebyshev);
    m_rigid_at_sweep = m_sweeps;
    if (m_settings.chebyshev && m_settings.chebyshev_guard) m_prev_objective -= dec;
  }
  const int every_coarse = m_settings.coarse_correction_interval;
  if (m_coarse_ok && every_coarse > 0 && m_sweeps % every_coarse == 0) {
    correct_coarse(m_settings.chebyshev);
    if (m_settings.chebyshev && m_settings.chebyshev_guard) m_prev_objective = double(objective());
  }
}

/// Sweep stage with mesh contacts and rigid_correction_contacts: the rigid correction due after
/// the previous sweep (§13).
template <typename Real, typename Elements>
bool Solver<Real, Elements>::correct_rigid_before_sweep() {
  if (!m_settings.rigid_correction_contacts) return false;  // off with mesh contacts
  const int every = m_settings.rigid_correction_interval;
  if (every <= 0 || m_sweeps == 0 || m_sweeps % every != 0 || m_rigid_at_sweep == m_sweeps)
    return false;
  const double dec = correct_rigid_modes(m_settings.chebyshev);
  m_rigid_at_sweep = m_sweeps;
  if (m_settings.chebyshev && m_settings.chebyshev_guard) m_prev_objective -= dec;
  return dec > 0.0;
}

template <typename Real, typename Elements>
double Solver<Real, Elements>::correct_rigid_modes(bool history) {
  if (!m_settings.rigid_correction || m_settings.rigid_correction_iterations == 0) return 0.0;
  const Index nb = m_bodies.num_bodies();
  if (nb == 0) return 0.0;
  RigidStepView<Real> view;
  view.x = m_x.data();
  view.y = m_y.data();
  view.x_t = m_x_prev.data();
  view.mass = inertia_mass();  // weights of the inertia term; the reference point follows them
  view.planes = m_planes.data();
  view.num_planes = int(m_planes.size());
  view.inv_h2 = double(m_inv_h2);
  view.h = double(m_h);
  Vec3* hist[2] = {m_cheb_prev1.data(), m_cheb_prev2.data()};
  const std::span<Vec3* const> extra =
      history ? std::span<Vec3* const>(hist, 2) : std::span<Vec3* const>();
  const int iterations = m_settings.rigid_correction_iterations;
  if (m_contacts && !m_settings.rigid_correction_contacts) return 0.0;  // §13, "With mesh contacts"
  if (m_contacts) {
    // The bodies with their contacts and the displacement bound, one after the other in body
    // order (a contact may join two bodies), so any thread count gives the same bits.
    gather_body_contacts(*m_contacts, std::span<const Index>(m_body_of), nb,
                         m_body_contact_offsets, m_body_contacts);
    Vec3* const* ex = history ? hist : nullptr;
    double total = 0.0;
    for (Index b = 0; b < nb; ++b) {
      const auto body = m_bodies.body(b);
      const std::size_t t0 = std::size_t(m_body_contact_offsets[std::size_t(b)]);
      const std::size_t t1 = std::size_t(m_body_contact_offsets[std::size_t(b) + 1]);
      ContactRigidBody<Real> cb{view,
                                body.data(),
                                Index(body.size()),
                                b,
                                m_body_of.data(),
                                *m_contacts,
                                std::span<RigidContactTerm>(m_body_contacts.data() + t0, t1 - t0),
                                std::span<const Vec3>(m_x_prev),
                                m_bounded,
                                ex,
                                history ? 2 : 0};
      total += rigid_correct(cb, iterations);
    }
    return total;
  }
  m_body_scratch.assign(std::size_t(nb), 0.0);
  double* out = m_body_scratch.data();
  // Bodies are independent: each one's correction is the same whatever the thread count.
  parallel_for(m_exec, std::size_t(nb), 1, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      const auto body = m_bodies.body(Index(k));
      out[k] = rigid_correct_body(view, body.data(), Index(body.size()), iterations,
                                  [](Index, const Vec3&) { return true; }, extra);
    }
  });
  double total = 0.0;
  for (double d : m_body_scratch) total += d;
  return total;
}


template <typename Real, typename Elements>
void Solver<Real, Elements>::measure_initial_residual() {
  const auto& cons = m_cons;
  if (!(m_settings.report_residual || m_settings.residual_tolerance > 0)) return;
  m_report.initial_residual = residual_norm();
  const auto& mass = m_model->masses();
  const Real* inertia = inertia_mass();
  const Vec3 ga = cast<Real>(m_settings.gravity);
  double fg = 0.0;
  const double fi = chunked_sum(m_x.size(), [&](std::size_t i) {
    if (cons[i] == VertexConstraint::fixed) return 0.0;
    return double(squared_norm((inertia[i] * m_inv_h2) * (m_x[i] - m_y[i])));
  });
  fg = chunked_sum(m_x.size(), [&](std::size_t i) {
    if (cons[i] == VertexConstraint::fixed) return 0.0;
    return double(squared_norm(mass[i] * ga));
  });
  m_force_scale = std::sqrt(std::max(fi, fg));
}

template <typename Real, typename Elements>
bool Solver<Real, Elements>::check_progress() {
  m_report.iterations = m_sweeps;
  m_report.skipped_vertex_updates = m_flags.skipped;
  // the coarse correction resolves bending through the grid's fields, the sweeps only the rest
  // (bounds measured, docs/method.md §15)
  m_report.near_incompressible =
      m_max_lame_ratio > (m_coarse_ok ? 250.0 : 10.0) * double(std::max(1, m_sweeps));
  if (!detail::check_step_progress(m_report, m_settings, m_sweeps, m_num_free, m_flags.skipped,
                                   m_force_scale))
    return false;
  // A residual at its rounding floor has nothing left to remove: not a stall (a body at rest).
  // One more pass, only in a step that looks stalled.
  if (m_report.stalled && m_report.initial_residual <= residual_rounding_floor())
    m_report.stalled = false;
  return true;
}

template <typename Real, typename Elements>
double Solver<Real, Elements>::residual_rounding_floor() const {
  const View view = read_view();
  return std::sqrt(chunked_sum(
      m_x.size(), [&](std::size_t i) { return kernel::residual_rounding_term(view, Index(i)); }));
}

template <typename Real, typename Elements>
bool Solver<Real, Elements>::check_early_stop() {
  if (!(m_settings.residual_tolerance > 0)) return false;
  const int every = std::max(1, m_settings.residual_check_interval);
  if (m_sweeps % every != 0) return false;
  const double r0 = m_report.initial_residual;
  const double r = residual_norm();
  m_report.final_residual = r;
  m_report.relative_residual = r0 > 0 ? r / r0 : 0.0;
  return m_report.relative_residual < m_settings.residual_tolerance;
}

template <typename Real, typename Elements>
StepReport Solver<Real, Elements>::end_step() {
  if (!m_in_step) throw InvalidInput("end_step: call begin_step first");
  finish_corrections();
  measure_final_residual();
  if (!check_progress()) {
    restore_step_start();
    return m_report;
  }
  update_velocities();
  advance_time();
  tear();
  m_in_step = false;
  return m_report;
}

/// End stage: the rigid-mode (§13) and coarse (§16) corrections, unless the last sweep just ran
/// them.
template <typename Real, typename Elements>
void Solver<Real, Elements>::finish_corrections() {
  // with mesh contacts no correction follows the last sweep: no detection would see it (§13)
  if (!m_contacts && m_rigid_at_sweep != m_sweeps) correct_rigid_modes(false);
  if (m_coarse_ok && m_coarse_at_sweep != m_sweeps) correct_coarse(false);
}

/// End stage: the final and relative residual, when the settings report it (§15).
template <typename Real, typename Elements>
void Solver<Real, Elements>::measure_final_residual() {
  if (!m_settings.report_residual) return;
  const double r0 = m_report.initial_residual;
  m_report.final_residual = residual_norm();
  m_report.relative_residual = r0 > 0 ? m_report.final_residual / r0 : 0.0;
}

/// End stage: v^{t−1} ← v^t, v ← (x − x^t)/h, and the vertices in contact with a plane.
template <typename Real, typename Elements>
void Solver<Real, Elements>::update_velocities() {
  const Real inv_h = Real(1) / m_h;
  m_v_prev = m_v_start;
  Index contacts = 0;
  for (std::size_t i = 0; i < m_x.size(); ++i) {
    m_v[i] = inv_h * (m_x[i] - m_x_prev[i]);
    contacts += m_in_contact[i];
  }
  m_report.active_plane_contacts = contacts;
  m_report.contacts = m_contacts ? Index(m_contacts->size()) : 0;
}

/// End stage: moved planes at rest at t + h (their friction's shift back to zero), t ← t + h.
template <typename Real, typename Elements>
void Solver<Real, Elements>::advance_time() {
  m_step_planes.assign(m_planes.begin(), m_planes.end());  // as the step used them
  for (std::size_t k = 0; k < m_planes.size(); ++k) {
    m_planes[k].shift = Real(0);
    m_plane_start[k] = cast<double>(m_planes[k].point);
  }
  m_time += double(m_h);
}

template <typename Real, typename Elements>
StepReport Solver<Real, Elements>::step(double h) {
  begin_step(h);
  for (int n = 0; n < m_settings.iterations; ++n) {
    if (!sweep()) return m_report;
    if (check_early_stop()) break;
  }
  return end_step();
}

}  // namespace vbd

// Members of one concept each, in their own files: the coarse correction (docs/method.md §16),
// drag per body (§1), the run-time constraints and moving planes (§4), the state between
// steps with save / restore, and the tearing step (§8).
#include "vbd/solver/body_drag.hpp"
#include "vbd/solver/coarse_correction.hpp"
#include "vbd/solver/runtime_constraints.hpp"
#include "vbd/solver/solver_tearing.hpp"
#include "vbd/solver/state.hpp"

namespace vbd {

extern template class Model<float>;
extern template class Model<double>;
extern template class Solver<float>;
extern template class Solver<double>;

template <typename Real, typename Elements>
void Solver<Real, Elements>::set_body_contacts(Index body, bool enabled) {
  if (m_in_step) throw InvalidInput("set_body_contacts: not during a step (call it between steps)");
  if (!m_contacts_attached)
    throw InvalidInput("set_body_contacts: no ContactSet is attached (set_contacts)");
  if (body < 0 || body >= m_model->num_bodies())
    throw InvalidInput("set_body_contacts: body " + std::to_string(body) +
                       " out of range (the model has " + std::to_string(m_model->num_bodies()) +
                       ")");
  const auto& owner = m_model->body_of_vertex();
  std::vector<Index> pieces;
  for (Index v = 0; v < m_model->num_vertices(); ++v)
    if (owner[v] == body) pieces.push_back(m_contacts_attached->surface_body(v));
  std::sort(pieces.begin(), pieces.end());
  pieces.erase(std::unique(pieces.begin(), pieces.end()), pieces.end());
  for (Index b : pieces) m_contacts_attached->set_body_contacts(b, enabled);
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::set_world_box(Index first_plane, const Vec3d& lo, const Vec3d& hi) {
  if (first_plane < 0 || first_plane + 6 > Index(m_planes.size()))
    throw InvalidInput("set_world_box: planes " + std::to_string(first_plane) + ".." +
                       std::to_string(first_plane + 5) + " out of range (the solver has " +
                       std::to_string(m_planes.size()) + " planes)");
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(double(Real(lo[a]))) || !std::isfinite(double(Real(hi[a]))))
      throw InvalidInput("set_world_box: lo and hi must be finite in the scalar type (axis " +
                         std::to_string(a) + ")");
  for (int a = 0; a < 3; ++a)
    if (!(Real(hi[a]) > Real(lo[a])))
      throw InvalidInput("set_world_box: hi must exceed lo on every axis (axis " +
                         std::to_string(a) + ": lo " + std::to_string(lo[a]) + ", hi " +
                         std::to_string(hi[a]) + ")");
  // add_world_box's order: per axis a, the plane through lo with normal +e_a, then the one
  // through hi with normal −e_a.
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      const Vec3d n = cast<double>(m_planes[std::size_t(first_plane + 2 * a + side)].normal);
      for (int c = 0; c < 3; ++c)
        if (n[c] != (c == a ? (side == 0 ? 1.0 : -1.0) : 0.0))
          throw InvalidInput("set_world_box: plane " + std::to_string(first_plane + 2 * a + side) +
                             " is not face " + std::to_string(2 * a + side) +
                             " of a world box (Model::add_world_box)");
    }
  for (int a = 0; a < 3; ++a) {
    Vec3d n = Vec3d::zero();
    n[a] = 1.0;
    set_plane(first_plane + 2 * a, lo, n);
    n[a] = -1.0;
    set_plane(first_plane + 2 * a + 1, hi, n);
  }
}

}  // namespace vbd
