/// \file
/// The conservative displacement bound of the mesh contacts (docs/method.md §14): whether it is
/// active for a contact set, and its per-vertex radii, refreshed around the iterate. The
/// definitions of ContactSet::bounds_active and refresh_bounds; included by contact_set.hpp.
#pragma once

#include "vbd/contact/contact_set.hpp"

namespace vbd {

template <typename Real>
bool ContactSet<Real>::bounds_active() const {
  if (!(m_params.gamma_p > 0) || m_surface.empty()) return false;
  const double r = m_params.bound_radius > 0 ? m_params.bound_radius : 8.0 * m_params.d_hat;
  if (!(r > 0)) return false;
  if (m_params.self_contact) return true;
  if (!m_params.body_contact) return false;
  const Index b0 = m_body[m_surface[0][0]];
  for (const auto& t : m_surface)
    if (m_body[t[0]] != b0) return true;
  return false;
}

template <typename Real>
void ContactSet<Real>::refresh_bounds(std::span<const Vec3> x) {
  check_positions(x, "refresh_bounds");
  if (!bounds_active()) {
    m_bound.clear();
    m_bound_x.clear();
    return;
  }
  if (m_dirty) rebuild_topology();
  const double r = bound_radius_now();
  const Real gamma = Real(m_params.gamma_p);
  m_bound_x.assign(x.begin(), x.end());
  m_bound.assign(std::size_t(m_nv), std::numeric_limits<Real>::infinity());
  const Real cap = gamma * Real(r);
  // A body with contacts disabled forms no pair: nothing bounds its motion.
  for (Index v : m_vd) m_bound[v] = body_contacts(m_vertex_owner[v]) ? cap : std::numeric_limits<Real>::infinity();

  // Search radius ρ_u ≤ r of every surface vertex: the distance to its nearest probe triangle
  // it can collide with (a real pair of u, so b_u ≤ γ ρ_u), r without one. A pair matters
  // for a bound only when it is closer than the largest ρ of its vertices: the bounds are
  // those of a search with radius r (see "displacement bound" at the top of the file).
  using std::sqrt;
  m_rho.resize(std::size_t(m_nv));
  parallel_for(m_exec, m_vd.size(), 1024, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      const Index u = m_vd[k];
      Real d2min = std::numeric_limits<Real>::infinity();
      for (Index j = m_probe_first[u]; j < m_probe_first[u + 1]; ++j) {
        const Index t = m_probe[j];
        if (!allowed(m_vertex_owner[u], m_tri_owner[t])) continue;
        const Triangle& tri = m_tris[t];
        d2min = std::min(d2min, point_triangle_squared_distance(x[u], x[tri[0]], x[tri[1]],
                                                                 x[tri[2]]));
      }
      const Real b = gamma * sqrt(d2min);
      if (b < cap) m_bound[u] = b;  // the same value as that pair's below
      m_rho[u] = std::min(Real(r), sqrt(d2min));
    }
  });

  // Boxes at x of primitives with largest vertex radius ρ, inflated by max(ρ − c, c) for a
  // common c ≥ 0 (plus the relative rounding margin of the contact boxes): the inflations of
  // two boxes sum to at least the larger ρ of the two, so a pair closer than the largest ρ of
  // its vertices overlaps. c = half the mean ρ: about ρ / 2 on each side where ρ is uniform.
  double rho_sum = 0.0;
  for (Index u : m_vd) rho_sum += double(m_rho[u]);
  const double c_half = m_vd.empty() ? 0.0 : 0.5 * rho_sum / double(m_vd.size());
  auto set_boxes = [&](BroadPhase& bp, std::size_t count, auto&& verts_of) {
    m_boxes.resize(count);
    Aabb* out = m_boxes.data();
    parallel_for(m_exec, count, 1024, [&](std::size_t b, std::size_t e) {
      for (std::size_t k = b; k < e; ++k) {
        Index vs[3];
        const int nvs = verts_of(k, vs);
        const Vec3d a0 = cast<double>(x[vs[0]]);
        Aabb box{a0, a0};
        double rho = double(m_rho[vs[0]]);
        for (int q = 1; q < nvs; ++q) {
          const Vec3d a = cast<double>(x[vs[q]]);
          for (int d = 0; d < 3; ++d) {
            box.lo[d] = std::min(box.lo[d], a[d]);
            box.hi[d] = std::max(box.hi[d], a[d]);
          }
          rho = std::max(rho, double(m_rho[vs[q]]));
        }
        const double inflate = std::max(rho - c_half, c_half) * (1.0 + 1e-9);
        for (int d = 0; d < 3; ++d) {
          box.lo[d] -= inflate + 1e-12 * std::abs(box.lo[d]);
          box.hi[d] += inflate + 1e-12 * std::abs(box.hi[d]);
        }
        out[k] = box;
      }
    });
    bp.set_boxes(m_boxes);
  };
  set_boxes(*m_bbp[0], m_vd.size(), [this](std::size_t k, Index* vs) {
    vs[0] = m_vd[k];
    return 1;
  });
  set_boxes(*m_bbp[1], std::size_t(m_ntd), [this](std::size_t k, Index* vs) {
    const Triangle& t = m_tris[k];
    vs[0] = t[0];
    vs[1] = t[1];
    vs[2] = t[2];
    return 3;
  });
  set_boxes(*m_bbp[2], std::size_t(m_ned), [this](std::size_t k, Index* vs) {
    vs[0] = m_edges[k][0];
    vs[1] = m_edges[k][1];
    return 2;
  });
  m_bound_vt.clear();
  m_bound_ee.clear();
  // A pair whose (uninflated) boxes are the largest ρ of its vertices or more apart in the
  // Euclidean sense is at least that far: skipped (with a relative slack far above rounding).
  auto box_gap2 = [&](const Index* a, int na, const Index* b, int nb) {
    Real g2 = Real(0);
    for (int d = 0; d < 3; ++d) {
      Real alo = x[a[0]][d], ahi = alo, blo = x[b[0]][d], bhi = blo;
      for (int q = 1; q < na; ++q) {
        alo = std::min(alo, x[a[q]][d]);
        ahi = std::max(ahi, x[a[q]][d]);
      }
      for (int q = 1; q < nb; ++q) {
        blo = std::min(blo, x[b[q]][d]);
        bhi = std::max(bhi, x[b[q]][d]);
      }
      const Real gap = std::max(blo - ahi, alo - bhi);
      if (gap > Real(0)) g2 += gap * gap;
    }
    return g2;
  };
  auto reach2 = [&](Index a, Index b, Index c, Index d) {
    const Real m = std::max(std::max(m_rho[a], m_rho[b]), std::max(m_rho[c], m_rho[d]));
    return m * m * Real(1.0 + 1e-6);
  };
  m_pairs.clear();
  m_bbp[0]->pairs_with(*m_bbp[1], m_pairs);
  for (const auto& pr : m_pairs) {
    const Index p = m_vd[pr[0]];
    const Triangle& t = m_tris[pr[1]];
    if (p == t[0] || p == t[1] || p == t[2]) continue;
    if (!allowed(m_vertex_owner[p], m_tri_owner[pr[1]])) continue;
    if (!(box_gap2(&p, 1, t.data(), 3) < reach2(p, t[0], t[1], t[2]))) continue;
    m_bound_vt.push_back({p, pr[1]});
  }
  m_pairs.clear();
  m_bbp[2]->self_pairs(m_pairs);
  for (const auto& pr : m_pairs) {
    const Edge& ea = m_edges[pr[0]];
    const Edge& eb = m_edges[pr[1]];
    if (ea[0] == eb[0] || ea[0] == eb[1] || ea[1] == eb[0] || ea[1] == eb[1]) continue;
    if (!allowed(m_edge_owner[pr[0]], m_edge_owner[pr[1]])) continue;
    if (!(box_gap2(ea.data(), 2, eb.data(), 2) < reach2(ea[0], ea[1], eb[0], eb[1]))) continue;
    m_bound_ee.push_back(pr);
  }
  // distances in parallel (pure functions of the pair), then a serial min: the result does
  // not depend on the pair order or the thread count
  m_bound_dvt.resize(m_bound_vt.size());
  m_bound_dee.resize(m_bound_ee.size());
  parallel_for(m_exec, m_bound_vt.size(), 512, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      const Triangle& t = m_tris[m_bound_vt[k][1]];
      m_bound_dvt[k] = point_triangle_squared_distance(x[m_bound_vt[k][0]], x[t[0]], x[t[1]],
                                                       x[t[2]]);
    }
  });
  parallel_for(m_exec, m_bound_ee.size(), 512, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      const Edge& ea = m_edges[m_bound_ee[k][0]];
      const Edge& eb = m_edges[m_bound_ee[k][1]];
      m_bound_dee[k] = edge_edge_squared_distance(x[ea[0]], x[ea[1]], x[eb[0]], x[eb[1]]);
    }
  });
  auto lower = [&](Index v, Real b) {
    if (b < m_bound[v]) m_bound[v] = b;
  };
  for (std::size_t k = 0; k < m_bound_vt.size(); ++k) {
    const Real b = gamma * sqrt(m_bound_dvt[k]);
    if (!(b < cap)) continue;
    const Triangle& t = m_tris[m_bound_vt[k][1]];
    lower(m_bound_vt[k][0], b);
    lower(t[0], b);
    lower(t[1], b);
    lower(t[2], b);
  }
  for (std::size_t k = 0; k < m_bound_ee.size(); ++k) {
    const Real b = gamma * sqrt(m_bound_dee[k]);
    if (!(b < cap)) continue;
    const Edge& ea = m_edges[m_bound_ee[k][0]];
    const Edge& eb = m_edges[m_bound_ee[k][1]];
    lower(ea[0], b);
    lower(ea[1], b);
    lower(eb[0], b);
    lower(eb[1], b);
  }
}

}  // namespace vbd
