/// \file
/// The state between steps (docs/method.md §9): Solver::State and the definitions of
/// Solver::save_state, restore_state (the drag per body and the coarse matrix included),
/// set_positions and set_velocities. Included by
/// solver.hpp; the declarations are in the Solver class.
#pragma once

#include <string>
#include <vector>

#include "vbd/solver/body_drag.hpp"
#include "vbd/solver/solver.hpp"

namespace vbd {

/// Everything a step reads besides the Model, the settings and the ContactSet
/// (Solver::save_state): stepping from a restored state gives the same bits as stepping on from
/// the state when it was saved. The ContactSet is the caller's (set_contacts) and its colliders
/// are not in it: a caller that moves colliders (set_collider_pose, set_collider_transform,
/// set_collider_motion, set_collider_enabled) sets them again as they were when it restores.
template <typename Real, typename Elements>
struct Solver<Real, Elements>::State {
  /// Per vertex (#V): positions, velocities v^t and v^{t−1}, fixed vertices' targets and the
  /// line / plane constraint axes.
  ///@{
  std::vector<Vec3> x, v, v_prev, target, axis;
  ///@}
  std::vector<VertexConstraint> constraints;  ///< run-time constraints (#V)
  std::vector<Plane<Real>> planes;            ///< the half spaces, as moved by set_plane
  double time = 0.0;                          ///< simulated time, s
  double guard_energy = 0.0;                  ///< energy guard: last begun step's start, J
  bool guard_energy_valid = false;            ///< whether guard_energy may be compared
  Vec3d guard_gravity = Vec3d::zero();        ///< the gravity guard_energy was taken with
  std::size_t guard_vertices = 0;             ///< the vertex count it was taken with
  bool constraints_changed = false;  ///< constraints changed since the last step began
  std::vector<BodyDrag> body_drag;   ///< the drag per body (set_body_drag)
  /// The coarse correction's matrix as the next step finds it (docs/method.md §16): its grid,
  /// the coarse_cells it was built with, the Cholesky factor and whether it holds one, its age
  /// in steps (−1: reassemble) and the step size, inertia weight and drag it was made with.
  /// Kept so that with coarse_reassembly_interval > 1 a restored run reuses the same matrix.
  ///@{
  CoarseSpace coarse_space;
  int coarse_cells = 0;
  std::vector<double> coarse_factor;
  bool coarse_factored = false;
  int coarse_age = -1;
  double coarse_h = 0.0, coarse_inv_h2 = 0.0, coarse_drag = 0.0;
  ///@}
};

template <typename Real, typename Elements>
void Solver<Real, Elements>::set_positions(std::span<const Vec3> x) {
  m_coarse_age = -1;  // a teleported state: assemble the coarse matrix anew
  if (x.size() != m_x.size())
    throw InvalidInput("set_positions: " + std::to_string(x.size()) + " positions for " +
                       std::to_string(m_x.size()) + " vertices");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!all_finite(x[i]))
      throw InvalidInput("set_positions: vertex " + std::to_string(i) + ": non-finite position");
  m_x.assign(x.begin(), x.end());
  m_guard_energy_valid = false;  // a new state: no energy history for the guess guard
  const auto& cons = m_cons;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (cons[i] == VertexConstraint::fixed) m_target[i] = x[i];
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::set_velocities(std::span<const Vec3> v) {
  if (v.size() != m_v.size())
    throw InvalidInput("set_velocities: " + std::to_string(v.size()) + " velocities for " +
                       std::to_string(m_v.size()) + " vertices");
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!all_finite(v[i]))
      throw InvalidInput("set_velocities: vertex " + std::to_string(i) + ": non-finite velocity");
  m_v.assign(v.begin(), v.end());
  m_v_prev = m_v;
  m_guard_energy_valid = false;
}

template <typename Real, typename Elements>
typename Solver<Real, Elements>::State Solver<Real, Elements>::save_state() const {
  if (m_in_step) throw InvalidInput("save_state: not during a step (call it between steps)");
  State s;
  s.x = m_x;
  s.v = m_v;
  s.v_prev = m_v_prev;
  s.target = m_target;
  s.axis = m_axis;
  s.constraints = m_cons;
  s.planes = m_planes;
  s.time = m_time;
  s.guard_energy = m_guard_energy;
  s.guard_energy_valid = m_guard_energy_valid;
  s.guard_gravity = m_guard_gravity;
  s.guard_vertices = m_guard_vertices;
  s.constraints_changed = m_groups_dirty;
  s.body_drag = m_body_drag;
  s.coarse_space = m_coarse;
  s.coarse_cells = m_coarse_built_cells;
  s.coarse_factor = m_coarse_l;
  s.coarse_factored = m_coarse_factored;
  s.coarse_age = m_coarse_age;
  s.coarse_h = m_coarse_h;
  s.coarse_inv_h2 = m_coarse_inv_h2;
  s.coarse_drag = m_coarse_drag;
  return s;
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::restore_state(const State& s) {
  if (m_in_step) throw InvalidInput("restore_state: not during a step (call it between steps)");
  const std::size_t n = m_x.size();
  if (s.x.size() != n || s.v.size() != n || s.v_prev.size() != n || s.target.size() != n ||
      s.axis.size() != n || s.constraints.size() != n)
    throw InvalidInput("restore_state: the state has " + std::to_string(s.x.size()) +
                       " vertices, the solver " + std::to_string(n));
  if (s.planes.size() != m_planes.size())
    throw InvalidInput("restore_state: the state has " + std::to_string(s.planes.size()) +
                       " planes, the solver " + std::to_string(m_planes.size()));
  for (std::size_t i = 0; i < n; ++i)
    if (!all_finite(s.x[i]) || !all_finite(s.v[i]) || !all_finite(s.v_prev[i]) ||
        !all_finite(s.target[i]) || !all_finite(s.axis[i]))
      throw InvalidInput("restore_state: vertex " + std::to_string(i) + ": non-finite value");
  if (s.body_drag.size() > std::size_t(m_model->num_bodies()))
    throw InvalidInput("restore_state: the state has drag for " +
                       std::to_string(s.body_drag.size()) + " bodies, the model " +
                       std::to_string(m_model->num_bodies()));
  for (std::size_t b = 0; b < s.body_drag.size(); ++b)
    validate(s.body_drag[b], "restore_state: body " + std::to_string(b));
  for (std::size_t k = 0; k < s.planes.size(); ++k) {
    const Plane<Real>& p = s.planes[k];
    const double nn = double(dot(p.normal, p.normal));
    if (!all_finite(p.point) || !all_finite(p.normal) || !(std::abs(nn - 1.0) < 1e-3) ||
        !std::isfinite(double(p.shift)) || p.k_c != m_planes[k].k_c || p.mu_c != m_planes[k].mu_c ||
        p.eps_v != m_planes[k].eps_v)
      throw InvalidInput("restore_state: plane " + std::to_string(k) +
                         ": expected a finite point, a unit normal, a finite shift and this "
                         "solver's k_c, mu_c and eps_v");
  }
  if (s.coarse_factored) {
    const std::size_t nc = 3 * std::size_t(s.coarse_space.num_nodes);
    if (s.coarse_space.cell.size() != m_x.size() || s.coarse_factor.size() != nc * nc)
      throw InvalidInput("restore_state: the coarse correction's factor has " +
                         std::to_string(s.coarse_factor.size()) + " entries, expected " +
                         std::to_string(nc * nc) + " for " + std::to_string(nc / 3) +
                         " nodes over " + std::to_string(m_x.size()) + " vertices");
  }
  m_x = s.x;
  m_v = s.v;
  m_v_prev = s.v_prev;
  m_target = s.target;
  m_axis = s.axis;
  m_planes = s.planes;
  for (std::size_t k = 0; k < m_planes.size(); ++k)
    m_plane_start[k] = cast<double>(m_planes[k].point) -
                       double(m_planes[k].shift) * cast<double>(m_planes[k].normal);
  // The groups follow the saved constraints now; a change the saved state had not stepped yet
  // is still due at the next step (which then starts the guard and the coarse matrix anew).
  if (s.constraints_changed) {
    m_cons = s.constraints;
    m_groups_dirty = true;
  } else {
    if (m_groups_dirty || m_cons != s.constraints) {
      m_cons = s.constraints;
      build_groups();
    }
    m_groups_dirty = false;
  }
  m_time = s.time;
  m_guard_energy = s.guard_energy;
  m_guard_energy_valid = s.guard_energy_valid;
  m_guard_gravity = s.guard_gravity;
  m_guard_vertices = s.guard_vertices;
  m_body_drag = s.body_drag;
  m_body_drag_on = detail::any_body_drag(m_body_drag);
  m_coarse = s.coarse_space;
  m_coarse_built_cells = s.coarse_cells;
  m_coarse_l = s.coarse_factor;
  m_coarse_factored = s.coarse_factored;
  m_coarse_age = s.coarse_age;
  m_coarse_h = s.coarse_h;
  m_coarse_inv_h2 = s.coarse_inv_h2;
  m_coarse_drag = s.coarse_drag;
}

}  // namespace vbd
