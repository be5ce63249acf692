/// \file
/// The tearing step of the Solver (docs/method.md §8): the definition of Solver::tear, the last
/// stage of end_step, which (for a model with tearing) runs Model::tear (tearing.hpp) on a
/// private copy of the model and grows the state with the split vertices. Included by
/// solver.hpp; the declaration is in the Solver class.
#pragma once

#include <memory>
#include <span>

#include "vbd/solver/solver.hpp"

namespace vbd {

template <typename Real, typename Elements>
void Solver<Real, Elements>::tear() {
  if constexpr (!ModelType::can_tear) {
    return;
  } else {
    if (!m_model->has_tearing()) return;
    if (!m_owned_model) {
      // Copy on write: the shared rest data stays untouched for other solvers.
      m_owned_model = std::make_shared<ModelType>(*m_model);
      m_model = m_owned_model;
    }
    // tear() reads the positions only before its first split; the split callback then grows
    // the state (m_x included), so no copy of the positions is needed.
    const auto r = m_owned_model->tear(std::span<const Vec3>(m_x), [&](Index v, Index) {
      m_x.push_back(m_x[v]);
      m_v.push_back(m_v[v]);
      m_x_prev.push_back(m_x_prev[v]);
      m_v_prev.push_back(m_v_prev[v]);
      m_v_start.push_back(m_v_start[v]);
      m_y.push_back(m_y[v]);
      m_target.push_back(m_target[v]);
      m_in_contact.push_back(m_in_contact[v]);
      m_cons.push_back(m_cons[v]);
      m_axis.push_back(m_axis[v]);
    });
    m_report.torn_elements = r.torn_elements;
    m_report.split_vertices = r.new_vertices;
    if (r.new_vertices > 0 || r.torn_elements > 0) build_groups();
    // the split vertices' weights (and everyone's share of the surface, which the split changed)
    if (m_inertia_active && (r.new_vertices > 0 || r.torn_elements > 0)) {
      m_surface_area.clear();
      build_drag_weights();
    }
  }
}

}  // namespace vbd
