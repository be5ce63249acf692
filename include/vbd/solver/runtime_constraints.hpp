/// \file
/// The run-time constraints and moving half spaces (docs/method.md §4): the definitions of
/// Solver::set_kinematic_target, fix_vertex, release_vertex, constrain_to_line,
/// constrain_to_plane and set_plane. Included by solver.hpp; the declarations are in the
/// Solver class.
#pragma once

#include <cmath>
#include <string>

#include "vbd/solver/solver.hpp"

namespace vbd {

template <typename Real, typename Elements>
void Solver<Real, Elements>::set_kinematic_target(Index v, const Vec3& x) {
  if (v < 0 || v >= m_model->num_vertices())
    throw InvalidInput("set_kinematic_target: vertex index " + std::to_string(v) +
                       " out of range [0, " + std::to_string(m_model->num_vertices()) + ")");
  if (m_cons[v] != VertexConstraint::fixed)
    throw InvalidInput("set_kinematic_target: vertex " + std::to_string(v) +
                       " is not fixed (call fix_vertex first)");
  if (!all_finite(x))
    throw InvalidInput("set_kinematic_target: vertex " + std::to_string(v) + ": non-finite target");
  m_target[v] = x;
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::fix_vertex(Index v) {
  if (v >= 0 && v < m_model->num_vertices()) fix_vertex(v, m_x[std::size_t(v)]);
  else fix_vertex(v, Vec3::zero());  // throws with the range
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::fix_vertex(Index v, const Vec3& target) {
  if (m_in_step) throw InvalidInput("fix_vertex: not during a step (call it between steps)");
  if (v < 0 || v >= m_model->num_vertices())
    throw InvalidInput("fix_vertex: vertex index " + std::to_string(v) + " out of range [0, " +
                       std::to_string(m_model->num_vertices()) + ")");
  if (!all_finite(target))
    throw InvalidInput("fix_vertex: vertex " + std::to_string(v) + ": non-finite target");
  if (m_cons[v] != VertexConstraint::fixed) m_groups_dirty = true;
  m_cons[v] = VertexConstraint::fixed;
  m_target[v] = target;
  m_in_contact[v] = 0;  // a fixed vertex is never updated, so never flagged again
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::release_vertex(Index v) {
  if (m_in_step) throw InvalidInput("release_vertex: not during a step (call it between steps)");
  if (v < 0 || v >= m_model->num_vertices())
    throw InvalidInput("release_vertex: vertex index " + std::to_string(v) + " out of range [0, " +
                       std::to_string(m_model->num_vertices()) + ")");
  if (m_cons[v] != VertexConstraint::free) m_groups_dirty = true;
  m_cons[v] = VertexConstraint::free;
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::constrain(Index v, const Vec3d& axis, VertexConstraint kind, const char* what,
                             const char* axis_name) {
  if (m_in_step)
    throw InvalidInput(std::string(what) + ": not during a step (call it between steps)");
  if (v < 0 || v >= m_model->num_vertices())
    throw InvalidInput(std::string(what) + ": vertex index " + std::to_string(v) + " out of range");
  const double n = norm(axis);
  if (!(n > 0) || !std::isfinite(n))
    throw InvalidInput(std::string(what) + ": vertex " + std::to_string(v) + ": " + axis_name +
                       " must be finite and non-zero");
  m_cons[v] = kind;
  m_axis[v] = cast<Real>((1.0 / n) * axis);
  m_groups_dirty = true;
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::constrain_to_line(Index v, const Vec3d& direction) {
  constrain(v, direction, VertexConstraint::line, "constrain_to_line", "direction");
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::constrain_to_plane(Index v, const Vec3d& normal) {
  constrain(v, normal, VertexConstraint::plane, "constrain_to_plane", "normal");
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::set_plane(Index k, const Vec3d& point, const Vec3d& normal) {
  if (m_in_step) throw InvalidInput("set_plane: not during a step (call it between steps)");
  if (k < 0 || std::size_t(k) >= m_planes.size())
    throw InvalidInput("set_plane: plane " + std::to_string(k) + " out of range (the model has " +
                       std::to_string(m_planes.size()) + ")");
  const std::string what = "set_plane: plane " + std::to_string(k);
  const double n = norm(normal);
  if (!all_finite(point) || !all_finite(cast<Real>(point)))
    throw InvalidInput(what + ": non-finite point (or out of the scalar type's range)");
  if (!(n > 0) || !std::isfinite(n)) throw InvalidInput(what + ": normal must be finite and non-zero");
  m_planes[k].point = cast<Real>(point);
  m_planes[k].normal = cast<Real>((1.0 / n) * normal);
  // the motion along the normal since the step's start, for the lagged friction force
  m_planes[k].shift = Real(dot(point - m_plane_start[k], (1.0 / n) * normal));
  // Moving a plane does work on what it touches: the energy guard's comparison of this step
  // with the last would count it as a gain (as for moved fixed vertices), so it skips one.
  m_guard_energy_valid = false;
}

}  // namespace vbd
