/// \file
/// Solver settings and the per-step report. Plain aggregates with defaults:
///   vbd::SolverSettings s; s.iterations = 20; s.chebyshev = true;
#pragma once

#include <cstdint>
#include <string>

#include "vbd/core/error.hpp"
#include "vbd/core/types.hpp"

namespace vbd {

/// Initial guess of x^{t+1} (docs/method.md §6).
enum class Initialization : std::uint8_t {
  previous_position,  ///< (a) x = x^t
  inertia,            ///< (b) x = x^t + h v^t
  inertial_target,    ///< (c) x = y = x^t + h v^t + h² a_ext
  adaptive,           ///< (d) x = x^t + h v^t + h² ã, ã from last step's acceleration (default)
};

/// How a Solver steps: sweeps and early stop, initial guess, accelerations, low-mode
/// corrections and numerical safeguards. Read at every step (Solver::settings() may change
/// them between steps); validate() checks the ranges.
struct SolverSettings {
  /// Gauss–Seidel sweeps per step (an upper bound when residual_tolerance > 0).
  int iterations = 20;
  /// Stop early once ‖∇G(x)‖ / ‖∇G(x_init)‖ drops below this (0: always run `iterations`).
  double residual_tolerance = 0.0;
  /// With a tolerance, the residual is measured every this many sweeps (each check costs
  /// about one sweep without the 3×3 solves).
  int residual_check_interval = 1;
  /// Measure the relative residual of the final state for the step report (costs two
  /// residual passes per step: one at x_init, one at the end).
  bool report_residual = true;

  Vec3d gravity{{0.0, -9.81, 0.0}};  ///< external acceleration a_ext, m/s²
  /// Drag c (1/s, >= 0): a force −c m_i v_i on every vertex, i.e. mass-proportional (air)
  /// damping, which is also the "global velocity damping" of game engines (a free vertex's
  /// velocity decays as v ← v / (1 + c h) per step). It damps rigid motion too, unlike the
  /// elements' Rayleigh damping k_d. Taken implicitly, at v = (x − x^t)/h, it is exact in
  /// implicit Euler: the inertia term becomes (1 + c h) m_i / (2h²) ‖x_i − y_i'‖² with
  /// y_i' = x^t_i + (y_i − x^t_i)/(1 + c h) (docs/method.md §1), so it costs nothing per
  /// vertex update. 0 (the default) leaves every result as without it, bit for bit.
  double drag = 0.0;
  /// Initial guess of x^{t+1} (docs/method.md §6).
  Initialization initialization = Initialization::adaptive;
  /// Energy guard on the adaptive guess: a step begins at x^t instead when the last step
  /// ended with more mechanical energy (kinetic + elastic + gravity + planes; work of moving
  /// fixed vertices excluded) than it started with. The exact implicit Euler
  /// step (docs/method.md §1) dissipates for convex energies, so it is an unconverged step that gains
  /// energy, and its velocity change is then no acceleration to extrapolate: measured, a
  /// clamped beam at h = 1/30 with 1 sweep per step gains 8e3 J from rest without the guard,
  /// none with it; runs to a residual tolerance fired it on 0–6 % of the steps and needed no
  /// more sweeps than without it. Costs one pass of element energies per step (0.3–0.6 of a sweep on a 10K-vertex tet box, see
  /// bench_initial_guess). Only used with Initialization::adaptive and without a
  /// ContactSet (Solver::set_contacts); see Solver::guard_initial_guess.
  bool initial_guess_energy_guard = true;

  /// Project each element's 3×3 contribution to H_i onto the PSD cone (analytic where the
  /// element allows it, an eigenvalue clamp otherwise, skipped for blocks already PSD). On by
  /// default: VBD only needs H_i invertible (docs/method.md §2), but an indefinite block turns the local
  /// Newton step uphill, and StVK membranes in compression and bent hinges make cloth blow up
  /// without it (measured: a draped 8×8 cloth at h = 1/20 reaches 15 m/s and a residual of
  /// 3e9 N unprojected, and settles unprojected never). Stable Neo-Hookean diagonal blocks are
  /// PSD by construction, so for them it costs nothing.
  bool psd_projection = true;
  /// Per-vertex backtracking line search: accept x_i + αΔx_i only if G_i decreases
  /// (α halved up to line_search_max_halvings times, then the vertex stays put).
  bool line_search = false;
  /// Halvings of α the line search tries before it keeps the vertex where it is, in [0, 64].
  int line_search_max_halvings = 8;

  /// Chebyshev semi-iterative acceleration across sweeps (docs/method.md §7).
  bool chebyshev = false;
  double chebyshev_rho = 0.95;  ///< estimated spectral radius, in (0, 1)
  /// Evaluate G after each extrapolated sweep and undo the extrapolation (restarting ω)
  /// when G rose. Costs one energy evaluation per sweep.
  bool chebyshev_guard = true;

  /// Rigid-mode correction of each free body (a connected component without fixed or
  /// constrained vertices; docs/method.md, "Coarse correction of the rigid modes"): the best
  /// rigid translation and rotation of the body, by Gauss–Newton steps on G restricted to them,
  /// after the initial guess, every rigid_correction_interval sweeps and before the step's
  /// velocities are taken. Gauss–Seidel sweeps resolve these modes slowest of all: without it a
  /// stiff cube at 20 sweeps falls about 10 % short in a second and slides several times too
  /// slowly. Each correction is a descent step of G (accepted only when G falls), costs a few
  /// passes over the body's vertices and no element work; a converged step is left as it is.
  /// With mesh contacts it runs only with rigid_correction_contacts (below).
  bool rigid_correction = true;
  int rigid_correction_interval = 5;    ///< sweeps between corrections (0: only guess and end; guess only with mesh contacts)
  int rigid_correction_iterations = 3;  ///< Gauss–Newton steps per correction, at most
  /// With mesh contacts (a ContactSet): whether the rigid correction runs, with the contacts'
  /// exact rigid-mode terms and the displacement bound (docs/method.md §13, "With mesh
  /// contacts"). On, a stiff cube falls and a block slides down a collider incline as exact
  /// implicit Euler (within 0.5 % of g (sin θ − μ cos θ) at 20 sweeps, against 95–105 % too
  /// slow without it, and a free fall 26–99.8 % short), but bodies resting on each other or on
  /// a collider mesh do not settle: a cloth on a collider and a light cube on a heavy one keep
  /// vertices moving at 0.15–0.18 m/s (0.003–0.006 m/s without it). Off by default for that.
  bool rigid_correction_contacts = false;

  /// Two-level (coarse) correction of the long-wavelength deformation (docs/method.md §16): a
  /// Newton step on G restricted to the trilinear displacement fields of a coarse grid laid
  /// over the rest shape (coarse_cells cells along its longest side), after the initial
  /// guess, every coarse_correction_interval sweeps and before the step's velocities are
  /// taken. The coarse matrix is assembled from the element Hessians at the guess, every
  /// coarse_reassembly_interval steps. Gauss–Seidel sweeps move a pinned body's bending
  /// slowly: without it a clamped soft beam at 20 sweeps falls at a fifth of implicit Euler's speed at first and its tip
  /// is 0.37 m off after a second, with it 0.1 mm. Skipped with contacts (a ContactSet or a
  /// half-space) and tearing. Off by default for now: it costs 1.4–1.6× the step on the
  /// built-in pinned scenes (beam, cloth_hang, cloth_twist; instructions, docs/method.md §16).
  bool coarse_correction = false;
  int coarse_cells = 4;                 ///< in [1, 16]
  int coarse_correction_interval = 10;  ///< sweeps between corrections (0: only guess and end)
  /// Steps a coarse matrix is used for (>= 1): measured on a clamped beam (E = 1e6), 2 leaves
  /// its tip 0.26 mm off implicit Euler, 4 leaves it 4.2 mm off, 1 0.09 mm (docs/method.md §16).
  int coarse_reassembly_interval = 1;

  /// A vertex is skipped in a sweep when H_i is numerically singular:
  /// |det H_i| <= singular_epsilon · ‖H_i‖_F · ‖adj H_i‖_F (≈ |λ_min|/|λ_max| <= ε). The
  /// solver never uses less than 10 ulps of its scalar type.
  double singular_epsilon = 1e-12;

  /// A step is reported as stalled (StepReport::stalled) when its final relative residual is
  /// above this ratio (the sweeps removed almost nothing: a stiff free body that does not
  /// move ends at about 1). In (0, 1].
  double stall_ratio = 0.99;

  /// Fewest vertices in one chunk of a color's sweep when several threads share the color
  /// (>= 1; a color's last chunk, or a smaller color, holds fewer). Each chunk is one task:
  /// smaller chunks let a small mesh (a color of a few dozen vertices) use every thread, at the
  /// cost of one task and one synchronisation per chunk. With one thread a color is one
  /// chunk. Never changes a result.
  int min_chunk_vertices = 16;
};

/// Throws InvalidInput naming the first setting out of its range (and what was expected):
/// iterations >= 0, residual_tolerance in [0, 1), residual_check_interval >= 1, finite gravity,
/// drag in [0, 1e6],
/// line_search_max_halvings in [0, 64], chebyshev_rho in (0, 1), singular_epsilon in
/// [0, 1e-2], stall_ratio in (0, 1], rigid_correction_interval >= 0,
/// rigid_correction_iterations in [0, 100], coarse_cells in [1, 16],
/// coarse_correction_interval >= 0, coarse_reassembly_interval >= 1, min_chunk_vertices >= 1.
/// Solver::begin_step calls it, so a setting changed
/// between steps is checked too. `where` prefixes the message (e.g. a scene file's key path).
void validate(const SolverSettings& s, const std::string& where = "SolverSettings");

/// Drag of one body (Solver::set_body_drag), on top of SolverSettings::drag, with the same
/// implicit, exact form (docs/method.md §1, "Drag per body"). A vertex i of the body feels
///   f_i = −(c m_i + γ A_i) v_i,   v_i = (x_i − x_i^t)/h,
/// A_i its share of the surface area at rest (surface_vertex_areas()). The first term is the
/// mass-proportional drag of SolverSettings::drag, for one body; the second is a linear drag
/// per unit area of surface (air on a sheet or on a solid's skin, Stokes-like: linear in v and
/// the same in every direction), which a solid's interior vertices do not feel: a large body
/// falls faster than a small one of the same material, since its mass grows faster than its
/// surface. Both stay a minimization, so they cost nothing per vertex update.
struct BodyDrag {
  double rate = 0.0;  ///< c, 1/s, in [0, 1e6]: a force −c m_i v_i (added to SolverSettings::drag)
  double area = 0.0;  ///< γ, kg/(m²·s) = N·s/m³, in [0, 1e9]: a force −γ A_i v_i
  bool operator==(const BodyDrag&) const = default;  ///< both coefficients equal
};

/// Throws InvalidInput naming `where` (e.g. "set_body_drag: body 2") unless rate is in
/// [0, 1e6] and area in [0, 1e9], both finite.
void validate(const BodyDrag& d, const std::string& where);

/// Outcome of a step (StepReport::status, docs/method.md §15).
enum class StepStatus : std::uint8_t {
  ok,           ///< the step ran and its result was kept (see also the report's warnings)
  non_finite,   ///< a NaN or Inf appeared; the state was restored to the start of the step
  no_progress,  ///< every free vertex update of the step was skipped (H_i numerically
                ///< singular everywhere, e.g. overflowing stiffness), or the step's final
                ///< residual is not finite: nothing was solved, the state was restored to the
                ///< start of the step
};

/// Name of a status for messages ("ok", "non_finite", "no_progress").
inline const char* to_string(StepStatus s) {
  switch (s) {
    case StepStatus::ok: return "ok";
    case StepStatus::non_finite: return "non_finite";
    case StepStatus::no_progress: return "no_progress";
  }
  return "unknown";
}

/// What a step did (Solver::step, Solver::end_step; docs/method.md §15): its status, the sweeps
/// and residuals, the contacts and topology changes, and two warnings (stalled,
/// near_incompressible) that keep the state.
struct StepReport {
  /// ok, or why the step failed (its state is then restored to the start of the step).
  StepStatus status = StepStatus::ok;
  int iterations = 0;                ///< sweeps done
  double initial_residual = 0.0;     ///< ‖∇G(x_init)‖ (absolute, N), when measured
  double final_residual = -1.0;      ///< ‖∇G(x)‖ at the end (absolute, N); -1 when not measured
  double relative_residual = -1.0;   ///< ‖∇G(x)‖/‖∇G(x_init)‖ at the end; -1 when not measured
  int chebyshev_restarts = 0;        ///< times the guard undid an extrapolation
  bool initial_guess_reset = false;  ///< the energy guard started the step from x^t
  Index active_plane_contacts = 0;   ///< vertices pressing on a plane at the end of the step
  long long skipped_vertex_updates = 0;  ///< vertex updates skipped for a singular H_i
  Index contacts = 0;                ///< vertex–triangle / edge–edge contacts held at the end
  Index torn_elements = 0;           ///< membrane triangles torn at the end of the step
  Index split_vertices = 0;          ///< vertices added by splits (the model grew by this)
  /// The step ran but its residual did not fall: the final relative residual is above
  /// SolverSettings::stall_ratio while the initial residual was significant (above 1e-6 of the
  /// step's force scale, and above the residual that rounding the positions alone makes,
  /// Solver::residual_rounding_floor: a body at rest is not stalled). The state is kept (a warning, not a failure):
  /// the result is the initial guess plus whatever little the sweeps achieved, so the motion
  /// is not implicit Euler's. Only measured when the residual is (report_residual or a
  /// residual_tolerance).
  bool stalled = false;
  /// The model holds tetrahedra more nearly incompressible than the step's sweeps resolve:
  /// λ/μ (Solver::max_lame_ratio) above 250 × the sweeps done when the coarse correction ran
  /// in the step, 10 × without it. A vertex update cannot move a vertex without changing the
  /// volume of its tets, so the sweeps resolve a volume-preserving deformation (bending of a
  /// ν ≈ 0.5 body) far slower than a compressible one: the body ends stiffer than its material
  /// while the residual looks converged (measured on a clamped beam, docs/method.md §15: it
  /// settles to 97–100 % of the converged sag up to the bound, 12 % at ν = 0.4999999 and 20
  /// sweeps). A warning: the state is kept.
  bool near_incompressible = false;
  std::string message;               ///< non_finite / no_progress: what failed, where
  /// Whether status is StepStatus::ok (the warnings `stalled` and `near_incompressible` aside).
  bool ok() const { return status == StepStatus::ok; }
};

}  // namespace vbd
