/// \file
/// The collision mesh of a ContactSet: its setup (parameters, the simulated surface, each
/// body's thickness and contact switch), the colliders and their motion over a step, and the
/// topology derived from them (edges, the thickness of every primitive, which pairs may touch).
/// The definitions of those ContactSet members; included by contact_set.hpp.
#pragma once

#include "vbd/contact/contact_set.hpp"

namespace vbd {

namespace detail {

inline void check_triangle(const std::array<Index, 3>& t, Index nv, const std::string& what) {
  for (int k = 0; k < 3; ++k)
    if (t[k] < 0 || t[k] >= nv)
      throw InvalidInput(what + ": vertex index " + std::to_string(t[k]) + " out of range [0, " +
                         std::to_string(nv) + ")");
  if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
    throw InvalidInput(what + ": repeated vertex (degenerate triangle)");
}

/// Unique edges (min, max) of triangles, sorted.
inline std::vector<std::array<Index, 2>> unique_edges(std::span<const std::array<Index, 3>> tris,
                                                      Index offset) {
  std::vector<std::array<Index, 2>> e;
  e.reserve(tris.size() * 3);
  for (const auto& t : tris)
    for (int k = 0; k < 3; ++k) {
      const Index a = t[k] + offset, b = t[(k + 1) % 3] + offset;
      e.push_back(a < b ? std::array<Index, 2>{a, b} : std::array<Index, 2>{b, a});
    }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  return e;
}

}  // namespace detail

template <typename Real>
ContactSet<Real>::ContactSet(BroadPhaseKind broad_phase) {
  for (auto& bp : m_bp) bp = make_broad_phase(broad_phase);
  for (auto& bp : m_bbp) bp = make_broad_phase(broad_phase);
  m_inc_first.assign(1, 0);
  set_params(ContactParams{});
}

template <typename Real>
void ContactSet<Real>::set_params(const ContactParams& p) {
  auto bad = [](const char* name, double v, const char* expected) {
    throw InvalidInput(std::string("ContactParams: ") + name + " = " + std::to_string(v) +
                       ", expected " + expected);
  };
  if (!std::isfinite(p.k_c) || !(p.k_c > 0)) bad("k_c", p.k_c, "a finite value > 0");
  if (!std::isfinite(p.mu_c) || p.mu_c < 0) bad("mu_c", p.mu_c, "a finite value >= 0");
  if (!std::isfinite(p.eps_v) || !(p.eps_v > 0)) bad("eps_v", p.eps_v, "a finite value > 0");
  if (!std::isfinite(p.d_hat) || p.d_hat < 0) bad("d_hat", p.d_hat, "a finite value >= 0");
  if (!(p.ccd_s > 0 && p.ccd_s < 1)) bad("ccd_s", p.ccd_s, "a value in (0, 1)");
  if (p.ccd_max_iterations < 1) bad("ccd_max_iterations", p.ccd_max_iterations, ">= 1");
  if (!(p.gamma_p >= 0 && p.gamma_p < 0.5)) bad("gamma_p", p.gamma_p, "a value in [0, 0.5)");
  if (!std::isfinite(p.bound_radius) || p.bound_radius < 0)
    bad("bound_radius", p.bound_radius, "a finite value >= 0");
  if (!std::isfinite(p.candidate_margin) || p.candidate_margin < 0)
    bad("candidate_margin", p.candidate_margin, "a finite value >= 0");
  m_params = p;
  m_keep_valid = false;
  m_bkeep_valid = false;
  m_inc_valid = false;  // the pair filter or γ_p may differ: the next refresh is full
  m_k_c = Real(p.k_c);
  m_mu_c = Real(p.mu_c);
}

template <typename Real>
void ContactSet<Real>::set_surface(Index num_vertices, std::span<const Triangle> triangles,
                                   std::span<const Index> body_of_vertex) {
  if (num_vertices < 0)
    throw InvalidInput("set_surface: num_vertices = " + std::to_string(num_vertices));
  if (body_of_vertex.size() != std::size_t(num_vertices))
    throw InvalidInput("set_surface: " + std::to_string(body_of_vertex.size()) +
                       " body indices for " + std::to_string(num_vertices) + " vertices");
  for (std::size_t v = 0; v < body_of_vertex.size(); ++v)
    if (body_of_vertex[v] < 0)
      throw InvalidInput("set_surface: vertex " + std::to_string(v) + ": body " +
                         std::to_string(body_of_vertex[v]) + ", expected >= 0");
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const std::string what = "set_surface: triangle " + std::to_string(t);
    detail::check_triangle(triangles[t], num_vertices, what);
    const Index b = body_of_vertex[triangles[t][0]];
    if (body_of_vertex[triangles[t][1]] != b || body_of_vertex[triangles[t][2]] != b)
      throw InvalidInput(what + ": its vertices belong to different bodies");
  }
  // Collider vertices follow the model's in Contact::v: renumbering them is all it takes.
  m_nv = num_vertices;
  m_body.assign(body_of_vertex.begin(), body_of_vertex.end());
  m_surface.assign(triangles.begin(), triangles.end());
  m_dirty = true;
  clear();
  m_bound.clear();
  m_bound_x.clear();
}

template <typename Real>
void ContactSet<Real>::set_thickness(Index body, double thickness) {
  if (body < 0) throw InvalidInput("set_thickness: body " + std::to_string(body));
  if (!std::isfinite(thickness) || thickness < 0)
    throw InvalidInput("set_thickness: body " + std::to_string(body) + ": thickness " +
                       std::to_string(thickness) + ", expected a finite value >= 0");
  if (std::size_t(body) >= m_body_tau.size()) m_body_tau.resize(std::size_t(body) + 1, -1.0);
  m_body_tau[body] = thickness;
  m_keep_valid = false;
  // (the displacement bound depends on none of it: its kept pairs stay)
}

template <typename Real>
void ContactSet<Real>::set_body_contacts(Index body, bool enabled) {
  if (body < 0) throw InvalidInput("set_body_contacts: body " + std::to_string(body) + ", expected >= 0");
  // The ids are those of set_surface: none is above the vertex count.
  if (body > m_nv)
    throw InvalidInput("set_body_contacts: body " + std::to_string(body) + ", expected at most " +
                       std::to_string(m_nv) + " (the surface's vertex count)");
  if (std::size_t(body) >= m_body_off.size()) {
    if (enabled) return;
    m_body_off.resize(std::size_t(body) + 1, 0);
  }
  m_body_off[std::size_t(body)] = enabled ? 0 : 1;
  m_keep_valid = false;
  m_bkeep_valid = false;
  m_inc_valid = false;
}

template <typename Real>
Index ContactSet<Real>::add_collider(const std::vector<Vec3d>& vertices,
                                     const std::vector<Triangle>& triangles) {
  const std::string what = "add_collider " + std::to_string(m_colliders.size());
  for (std::size_t k = 0; k < vertices.size(); ++k)
    if (!all_finite(vertices[k]))
      throw InvalidInput(what + ": vertex " + std::to_string(k) + ": non-finite position");
  for (std::size_t t = 0; t < triangles.size(); ++t)
    detail::check_triangle(triangles[t], Index(vertices.size()),
                           what + ": triangle " + std::to_string(t));
  Collider c;
  c.vertex_offset = Index(m_col_x0.size());
  c.num_vertices = Index(vertices.size());
  c.triangles = triangles;
  c.local = vertices;
  for (const auto& v : vertices) {
    m_col_x0.push_back(cast<Real>(v));
    m_col_x1.push_back(cast<Real>(v));
  }
  m_colliders.push_back(std::move(c));
  m_dirty = true;
  return Index(m_colliders.size() - 1);
}

template <typename Real>
void ContactSet<Real>::check_collider(Index id, const char* what) const {
  if (id < 0 || id >= num_colliders())
    throw InvalidInput(std::string(what) + ": collider " + std::to_string(id) +
                       " out of range [0, " + std::to_string(num_colliders()) + ")");
  if (m_colliders[std::size_t(id)].removed)
    throw InvalidInput(std::string(what) + ": collider " + std::to_string(id) +
                       " was removed (remove_collider)");
}

template <typename Real>
void ContactSet<Real>::remove_collider(Index id) {
  check_collider(id, "remove_collider");
  Collider& c = m_colliders[std::size_t(id)];
  const auto first = std::ptrdiff_t(c.vertex_offset), count = std::ptrdiff_t(c.num_vertices);
  m_col_x0.erase(m_col_x0.begin() + first, m_col_x0.begin() + first + count);
  m_col_x1.erase(m_col_x1.begin() + first, m_col_x1.begin() + first + count);
  for (Collider& o : m_colliders)
    if (o.vertex_offset > c.vertex_offset) o.vertex_offset -= c.num_vertices;
  c.num_vertices = 0;
  c.triangles = {};
  c.local = {};
  c.enabled = false;
  c.removed = true;
  // The contacts and every kept pair name collider vertices by number: all of it goes.
  clear();
  m_dirty = true;
}

template <typename Real>
bool ContactSet<Real>::collider_removed(Index id) const {
  if (id < 0 || id >= num_colliders())
    throw InvalidInput("collider_removed: collider " + std::to_string(id) + " out of range [0, " +
                       std::to_string(num_colliders()) + ")");
  return m_colliders[std::size_t(id)].removed;
}

template <typename Real>
void ContactSet<Real>::set_collider_pose(Index id, std::span<const Vec3d> x_start,
                                         std::span<const Vec3d> x_end) {
  check_collider(id, "set_collider_pose");
  const Collider& c = m_colliders[id];
  if (x_start.size() != std::size_t(c.num_vertices) || x_end.size() != std::size_t(c.num_vertices))
    throw InvalidInput("set_collider_pose: collider " + std::to_string(id) + " has " +
                       std::to_string(c.num_vertices) + " vertices, got " +
                       std::to_string(x_start.size()) + " and " + std::to_string(x_end.size()));
  for (Index k = 0; k < c.num_vertices; ++k) {
    if (!all_finite(x_start[k]) || !all_finite(x_end[k]))
      throw InvalidInput("set_collider_pose: collider " + std::to_string(id) + ": vertex " +
                         std::to_string(k) + ": non-finite position");
    m_col_x0[c.vertex_offset + k] = cast<Real>(x_start[k]);
    m_col_x1[c.vertex_offset + k] = cast<Real>(x_end[k]);
  }
}

template <typename Real>
void ContactSet<Real>::set_collider_transform(Index id, const Pose& at_start, const Pose& at_end) {
  check_collider(id, "set_collider_transform");
  const std::string what = "set_collider_transform: collider " + std::to_string(id);
  validate(at_start, what + ": the pose at t");
  validate(at_end, what + ": the pose at t + h");
  const Collider& c = m_colliders[id];
  for (Index k = 0; k < c.num_vertices; ++k) {
    const Vec3d a = at_start.apply(c.local[k]), b = at_end.apply(c.local[k]);
    if (!all_finite(cast<Real>(a)) || !all_finite(cast<Real>(b)))
      throw InvalidInput(what + ": vertex " + std::to_string(k) +
                         " leaves the range of the scalar type");
    m_col_x0[c.vertex_offset + k] = cast<Real>(a);
    m_col_x1[c.vertex_offset + k] = cast<Real>(b);
  }
}

template <typename Real>
void ContactSet<Real>::set_collider_motion(Index id, const Pose& pose, const Vec3d& linear_velocity,
                                           const Vec3d& angular_velocity, double h) {
  if (!all_finite(linear_velocity) || !all_finite(angular_velocity) || !std::isfinite(h) || h < 0)
    throw InvalidInput("set_collider_motion: collider " + std::to_string(id) +
                       ": velocities must be finite and h finite and >= 0");
  set_collider_transform(id, pose, pose.advanced(linear_velocity, angular_velocity, h));
}

template <typename Real>
void ContactSet<Real>::set_collider_enabled(Index id, bool enabled) {
  check_collider(id, "set_collider_enabled");
  m_colliders[id].enabled = enabled;
  m_keep_valid = false;
  // (the displacement bound depends on none of it: its kept pairs stay)
}

template <typename Real>
bool ContactSet<Real>::collider_enabled(Index id) const {
  check_collider(id, "collider_enabled");
  return m_colliders[id].enabled;
}

template <typename Real>
auto ContactSet<Real>::collider_positions(Index id) const -> std::span<const Vec3> {
  check_collider(id, "collider_positions");
  const Collider& c = m_colliders[id];
  return {m_col_x1.data() + c.vertex_offset, std::size_t(c.num_vertices)};
}

template <typename Real>
Index ContactSet<Real>::collider_of_vertex(Index u) const {
  if (u < 0) throw InvalidInput("collider_of_vertex: vertex " + std::to_string(u) + " out of range");
  if (u < m_nv) return -1;
  const Index k = u - m_nv;
  for (std::size_t id = 0; id < m_colliders.size(); ++id) {
    const Collider& c = m_colliders[id];
    if (k >= c.vertex_offset && k < c.vertex_offset + c.num_vertices) return Index(id);
  }
  throw InvalidInput("collider_of_vertex: vertex " + std::to_string(u) + " out of range");
}

template <typename Real>
void ContactSet<Real>::set_collider_thickness(Index id, double thickness) {
  check_collider(id, "set_collider_thickness");
  if (!std::isfinite(thickness) || thickness < 0)
    throw InvalidInput("set_collider_thickness: collider " + std::to_string(id) + ": thickness " +
                       std::to_string(thickness) + ", expected a finite value >= 0");
  m_colliders[id].thickness = thickness;
  m_keep_valid = false;
  // (the displacement bound depends on none of it: its kept pairs stay)
}

template <typename Real>
Index ContactSet<Real>::collider_vertex_offset(Index id) const {
  check_collider(id, "collider_vertex_offset");
  return m_nv + m_colliders[id].vertex_offset;
}

template <typename Real>
bool ContactSet<Real>::empty() const {
  if (m_surface.empty()) return true;
  bool any_collider_triangle = false;
  for (const auto& c : m_colliders) any_collider_triangle |= !c.triangles.empty();
  if (any_collider_triangle) return false;
  if (m_params.self_contact) return false;
  if (m_params.body_contact) {
    // two bodies with triangles?
    const Index b0 = m_body[m_surface[0][0]];
    for (const auto& t : m_surface)
      if (m_body[t[0]] != b0) return false;
  }
  return true;
}

template <typename Real>
void ContactSet<Real>::rebuild_topology() {
  const Index ncv = Index(m_col_x0.size());
  m_tris.assign(m_surface.begin(), m_surface.end());
  m_tri_owner.clear();
  for (const auto& t : m_surface) m_tri_owner.push_back(m_body[t[0]]);
  m_ntd = Index(m_tris.size());
  m_edges = detail::unique_edges(m_surface, 0);
  m_edge_owner.clear();
  for (const auto& e : m_edges) m_edge_owner.push_back(m_body[e[0]]);
  m_ned = Index(m_edges.size());
  m_vertex_owner.assign(std::size_t(m_nv + ncv), 0);
  for (Index v = 0; v < m_nv; ++v) m_vertex_owner[v] = m_body[v];
  std::vector<char> used(std::size_t(m_nv + ncv), 0);
  for (const auto& t : m_surface)
    for (Index v : t) used[v] = 1;
  for (std::size_t id = 0; id < m_colliders.size(); ++id) {
    const Collider& c = m_colliders[id];
    const Index off = m_nv + c.vertex_offset;
    const Index owner = -1 - Index(id);
    for (Index k = 0; k < c.num_vertices; ++k) m_vertex_owner[off + k] = owner;
    for (const auto& t : c.triangles) {
      m_tris.push_back({t[0] + off, t[1] + off, t[2] + off});
      m_tri_owner.push_back(owner);
      for (Index v : t) used[v + off] = 1;
    }
    for (const auto& e : detail::unique_edges(c.triangles, off)) {
      m_edges.push_back(e);
      m_edge_owner.push_back(owner);
    }
  }
  m_ring_first.assign(std::size_t(m_nv + ncv) + 1, 0);
  for (const auto& t : m_tris)
    for (Index v : t) ++m_ring_first[v + 1];
  for (Index u = 0; u < m_nv + ncv; ++u) m_ring_first[u + 1] += m_ring_first[u];
  m_ring.resize(m_tris.size() * 3);
  {
    std::vector<Index> fill(m_ring_first.begin(), m_ring_first.end() - 1);
    for (std::size_t t = 0; t < m_tris.size(); ++t)
      for (Index v : m_tris[t]) m_ring[fill[v]++] = Index(t);
  }
  m_vd.clear();
  m_vc.clear();
  for (Index u = 0; u < m_nv + ncv; ++u)
    if (used[u]) (u < m_nv ? m_vd : m_vc).push_back(u);
  // Probe triangles of each deformable vertex u (refresh_bounds): the triangles across the
  // opposite edge of each triangle of u's ring that do not contain u (a flat surface's nearest
  // primitives that u can collide with).
  m_probe_first.assign(std::size_t(m_nv) + 1, 0);
  m_probe.clear();
  {
    std::vector<Index> mine;
    for (Index u = 0; u < m_nv; ++u) {
      mine.clear();
      for (Index k = m_ring_first[u]; k < m_ring_first[u + 1]; ++k) {
        const Triangle& t = m_tris[m_ring[k]];
        for (int q = 0; q < 3; ++q) {
          const Index a = t[q], b = t[(q + 1) % 3];
          if (a == u || b == u) continue;
          for (Index j = m_ring_first[a]; j < m_ring_first[a + 1]; ++j) {
            const Triangle& o = m_tris[m_ring[j]];
            const bool has_b = o[0] == b || o[1] == b || o[2] == b;
            const bool has_u = o[0] == u || o[1] == u || o[2] == u;
            if (has_b && !has_u) mine.push_back(m_ring[j]);
          }
        }
      }
      std::sort(mine.begin(), mine.end());
      mine.erase(std::unique(mine.begin(), mine.end()), mine.end());
      m_probe.insert(m_probe.end(), mine.begin(), mine.end());
      m_probe_first[u + 1] = Index(m_probe.size());
    }
  }
  m_num_surface_bodies = 0;
  {
    std::vector<Index> bodies;
    for (Index v : m_vd) bodies.push_back(m_body[v]);
    std::sort(bodies.begin(), bodies.end());
    bodies.erase(std::unique(bodies.begin(), bodies.end()), bodies.end());
    m_num_surface_bodies = Index(bodies.size());
    m_vd_slot.resize(m_vd.size());
    for (std::size_t k = 0; k < m_vd.size(); ++k)
      m_vd_slot[k] =
          Index(std::lower_bound(bodies.begin(), bodies.end(), m_body[m_vd[k]]) - bodies.begin());
    m_body_box.resize(bodies.size());
    m_body_reach.resize(bodies.size());
  }
  m_snap.assign(std::size_t(m_nv), Vec3::zero());
  m_keep_slot.assign(std::size_t(m_nv + ncv), -1);
  for (std::size_t k = 0; k < m_vd.size(); ++k) m_keep_slot[m_vd[k]] = Index(k);
  for (std::size_t k = 0; k < m_vc.size(); ++k) m_keep_slot[m_vc[k]] = Index(m_vd.size() + k);
  m_keep_valid = false;
  m_bkeep_valid = false;
  m_inc_valid = false;
  m_witness.clear();
  m_dirty = false;
}

template <typename Real>
void ContactSet<Real>::refresh_thickness() {
  const double def = 0.5 * m_params.d_hat;
  m_tau.resize(m_vertex_owner.size());
  for (std::size_t u = 0; u < m_vertex_owner.size(); ++u) {
    const Index o = m_vertex_owner[u];
    double t = def;
    if (o >= 0) {
      if (std::size_t(o) < m_body_tau.size() && m_body_tau[o] >= 0) t = m_body_tau[o];
    } else if (m_colliders[-1 - o].thickness >= 0) {
      t = m_colliders[-1 - o].thickness;
    }
    m_tau[u] = Real(t);
  }
}

template <typename Real>
bool ContactSet<Real>::allowed(Index a, Index b) const {
  if (a < 0 && b < 0) return false;  // collider–collider
  if ((a >= 0 && !body_contacts(a)) || (b >= 0 && !body_contacts(b))) return false;
  if (a < 0) return m_colliders[-1 - a].enabled;  // deformable–collider
  if (b < 0) return m_colliders[-1 - b].enabled;
  return a == b ? m_params.self_contact : m_params.body_contact;
}

template <typename Real>
void ContactSet<Real>::check_positions(std::span<const Vec3> x, const char* what) const {
  if (x.size() != std::size_t(m_nv))
    throw InvalidInput(std::string(what) + ": " + std::to_string(x.size()) + " positions for " +
                       std::to_string(m_nv) + " vertices");
}

template <typename Real>
void ContactSet<Real>::clear() {
  m_contacts.clear();
  m_inc.clear();
  m_inc_first.assign(std::size_t(m_nv) + 1, 0);
  m_contact_vertices.clear();
  m_stats = ContactStats{};
}

}  // namespace vbd
