/// \file
/// Drag per body (docs/method.md §1, "Drag per body"): the inertia weights it gives each
/// vertex (detail::drag_inertia), the per-body table's checks shared with the device backend,
/// and the definitions of Solver::set_body_drag, body_drag and build_drag_weights. Included by
/// solver.hpp; the declarations are in the Solver class.
#pragma once

#include <algorithm>
#include <span>
#include <string>
#include <vector>

#include "vbd/solver/solver.hpp"
#include "vbd/solver/surface.hpp"

namespace vbd {

namespace detail {

/// The inertia of the drag per body (docs/method.md §1, "Drag per body"): for vertex i of body
/// b, weight[i] = w_i = m_i (1 + (c + c_b) h) + γ_b A_i h, in kg (the inertia term is
/// w_i/(2h²)‖x_i − y_i'‖²), and factor[i] = m_i / w_i, which scales y_i's displacement from
/// x^t (1 for w_i = 0). c = SolverSettings::drag; a body past body_drag's end has none.
template <typename Real>
void drag_inertia(std::span<const Real> mass, std::span<const double> area,
                  std::span<const Index> body_of_vertex, std::span<const BodyDrag> body_drag,
                  double drag, double h, std::vector<Real>& weight, std::vector<Real>& factor) {
  const std::size_t n = mass.size();
  weight.resize(n);
  factor.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t b = std::size_t(body_of_vertex[i]);
    const BodyDrag d = b < body_drag.size() ? body_drag[b] : BodyDrag{};
    const double m = double(mass[i]);
    const double w = m * (1.0 + (drag + d.rate) * h) + d.area * area[i] * h;
    weight[i] = Real(w);
    factor[i] = w > 0 ? Real(m / w) : Real(1);
  }
}

/// Solver::set_body_drag's and body_drag's checks and bookkeeping, shared with the device
/// backend: `table` grows to the model's body count. set_body_drag_entry throws InvalidInput
/// for a body out of range or a bad value (naming the body) and returns whether the entry
/// changed.
template <typename Model>
void check_body_index(const Model& model, Index body, const char* what) {
  if (body < 0 || body >= model.num_bodies())
    throw InvalidInput(std::string(what) + ": body " + std::to_string(body) +
                       " out of range (the model has " + std::to_string(model.num_bodies()) + ")");
}
template <typename Model>
bool set_body_drag_entry(const Model& model, std::vector<BodyDrag>& table, Index body,
                         const BodyDrag& drag) {
  check_body_index(model, body, "set_body_drag");
  validate(drag, "set_body_drag: body " + std::to_string(body) + " (" +
                     model.bodies()[std::size_t(body)].name + ")");
  table.resize(std::size_t(model.num_bodies()));
  if (table[std::size_t(body)] == drag) return false;
  table[std::size_t(body)] = drag;
  return true;
}
/// Whether some body of `table` has drag.
inline bool any_body_drag(const std::vector<BodyDrag>& table) {
  return std::any_of(table.begin(), table.end(),
                     [](const BodyDrag& d) { return d.rate > 0 || d.area > 0; });
}
/// The entry of `body` (checked), zero when never set.
template <typename Model>
BodyDrag body_drag_entry(const Model& model, const std::vector<BodyDrag>& table, Index body) {
  check_body_index(model, body, "body_drag");
  return std::size_t(body) < table.size() ? table[std::size_t(body)] : BodyDrag{};
}

}  // namespace detail

template <typename Real, typename Elements>
void Solver<Real, Elements>::set_body_drag(Index body, const BodyDrag& drag) {
  if (m_in_step) throw InvalidInput("set_body_drag: not during a step (call it between steps)");
  if (!detail::set_body_drag_entry(*m_model, m_body_drag, body, drag)) return;
  m_body_drag_on = detail::any_body_drag(m_body_drag);
  m_coarse_age = -1;  // the coarse matrix holds the inertia weights
}

template <typename Real, typename Elements>
BodyDrag Solver<Real, Elements>::body_drag(Index body) const {
  return detail::body_drag_entry(*m_model, m_body_drag, body);
}

template <typename Real, typename Elements>
void Solver<Real, Elements>::build_drag_weights() {
  // The areas are those of the model's rest shape, taken again when tearing added vertices.
  const auto& mass = m_model->masses();
  if (m_surface_area.size() != mass.size())
    m_surface_area = surface_vertex_areas(*m_model, std::span<const Vec3>(m_model->rest_positions()));
  detail::drag_inertia(std::span<const Real>(mass), std::span<const double>(m_surface_area),
                       std::span<const Index>(m_model->body_of_vertex()),
                       std::span<const BodyDrag>(m_body_drag), m_settings.drag, double(m_h),
                       m_inertia, m_drag_factor);
}

}  // namespace vbd
