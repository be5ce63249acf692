/// \file
/// The conservative displacement bound of the mesh contacts (docs/method.md §14): whether it is
/// active for a contact set, and its per-vertex radii, refreshed around the iterate. The
/// definitions of ContactSet::bounds_active and refresh_bounds; included by contact_set.hpp.
#pragma once

#include "vbd/contact/contact_set.hpp"

namespace vbd {

namespace detail {

/// The largest float ≤ v and the smallest float ≥ v (|v| below float's largest value).
inline float float_below(double v) {
  float f = float(v);
  if (double(f) > v) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}
inline float float_above(double v) {
  float f = float(v);
  if (double(f) < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

}  // namespace detail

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
Real ContactSet<Real>::witness_distance2(std::span<const Vec3> x, const IndexPair& w) const {
  constexpr Real none = std::numeric_limits<Real>::infinity();
  if (w[0] >= 0) {
    if (!allowed(m_vertex_owner[w[0]], m_tri_owner[w[1]])) return none;
    const Triangle& t = m_tris[w[1]];
    return point_triangle_squared_distance(x[w[0]], x[t[0]], x[t[1]], x[t[2]]);
  }
  const Index a = -1 - w[0];
  if (!allowed(m_edge_owner[a], m_edge_owner[w[1]])) return none;
  const Edge& ea = m_edges[a];
  const Edge& eb = m_edges[w[1]];
  return edge_edge_squared_distance(x[ea[0]], x[ea[1]], x[eb[0]], x[eb[1]]);
}

namespace detail {

/// The order of witnesses: vertex–triangle pairs (first index ≥ 0) before edge pairs, then
/// by the two indices.
inline bool witness_before(const IndexPair& a, const IndexPair& b) {
  const bool a_vt = a[0] >= 0, b_vt = b[0] >= 0;
  if (a_vt != b_vt) return a_vt;
  return a < b;
}

}  // namespace detail

template <typename Real>
void ContactSet<Real>::refresh_bounds(std::span<const Vec3> x) {
  check_positions(x, "refresh_bounds");
  // Incremental after a clamp (docs/method.md §14, "Incremental refresh"), when the last full
  // refresh left a pair list for the same radius and nothing changed the pairs since.
  bool any_clamped = false;
  for (char c : m_clamped)
    if (c) {
      any_clamped = true;
      break;
    }
  if (any_clamped && m_params.incremental_bound && m_inc_valid && !m_dirty &&
      m_bound.size() == std::size_t(m_nv) && m_inc_x.size() == std::size_t(m_nv) &&
      bound_radius_now() == m_inc_r && bounds_active()) {
    const auto t_start = std::chrono::steady_clock::now();
    const int why = refresh_bounds_incremental(x);
    const bool done = why == 0;
    m_detection_count.bound_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start)
            .count();
    if (why == 1) {
      // Most of the surface reached its bound: the lists of the next full refreshes would go
      // unused (docs/method.md §14, "Incremental refresh").
      m_inc_backoff = std::min(16, std::max(1, 2 * m_inc_backoff));
      m_inc_wait = m_inc_backoff;
    }
    if (done) {
      m_inc_backoff = 0;
      ++m_detection_count.bound_incremental;
      std::fill(m_clamped.begin(), m_clamped.end(), char(0));
      return;
    }
    ++m_detection_count.bound_fallbacks;
  }
  refresh_bounds_full(x);
}

template <typename Real>
void ContactSet<Real>::refresh_bounds_full(std::span<const Vec3> x) {
  m_inc_valid = false;
  if (!bounds_active()) {
    m_bound.clear();
    m_bound_x.clear();
    m_clamped.clear();
    return;
  }
  if (m_dirty) rebuild_topology();
  const auto t_start = std::chrono::steady_clock::now();
  struct AddTime {  // on every return below
    double& total;
    std::chrono::steady_clock::time_point start;
    ~AddTime() {
      total += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                   .count();
    }
  } add_time{m_detection_count.bound_ms, t_start};
  const double r = bound_radius_now();
  const Real gamma = Real(m_params.gamma_p);
  m_bound_x.assign(x.begin(), x.end());
  m_bound.assign(std::size_t(m_nv), std::numeric_limits<Real>::infinity());
  // the clamp flags only where an incremental refresh reads them (clamp() writes none when empty)
  if (m_params.incremental_bound) m_clamped.assign(std::size_t(m_nv), 0);
  else m_clamped.clear();
  // With the incremental refresh, this refresh also lists the pairs L it may need (§14,
  // "Incremental refresh"): every box is inflated by a further ρ/2 (its largest vertex
  // radius; a power of two times ρ, exact, see below).
  const bool incremental = m_params.incremental_bound && m_inc_wait == 0;
  if (m_inc_wait > 0) --m_inc_wait;
  const Real cap = gamma * Real(r);
  // A body with contacts disabled forms no pair: nothing bounds its motion.
  for (Index v : m_vd) m_bound[v] = body_contacts(m_vertex_owner[v]) ? cap : std::numeric_limits<Real>::infinity();

  // Search radius ρ_u ≤ r of every surface vertex: the distance to its nearest probe triangle
  // it can collide with (a real pair of u, so b_u ≤ γ ρ_u), r without one. A pair matters
  // for a bound only when it is closer than the largest ρ of its vertices: the bounds are
  // those of a search with radius r (see "displacement bound" at the top of the file).
  using std::sqrt;
  m_rho.resize(std::size_t(m_nv));
  // ρ_u is also at most the distance at x of u's witness: the pair that set b_u at the last
  // refresh (a pair of u that can collide, so the argument above holds for it). Where u is in
  // contact that is far below r, and so are the boxes of the search below.
  // Only a probe closer than r, and closer than the nearest so far, changes ρ_u: a triangle
  // whose box is farther (with a relative slack far above the rounding of either distance)
  // is skipped before its distance is computed.
  if (m_witness.size() != std::size_t(m_nv)) m_witness.assign(std::size_t(m_nv), NO_WITNESS);
  const Real r2 = Real(r) * Real(r);
  m_probe_count.assign((m_vd.size() + 1023) / 1024, 0);
  parallel_for(m_exec, m_vd.size(), 1024, [&](std::size_t b, std::size_t e) {
    std::size_t computed = 0;
    for (std::size_t k = b; k < e; ++k) {
      const Index u = m_vd[k];
      const Vec3& p = x[u];
      Real d2min = r2;
      IndexPair best = NO_WITNESS;
      const IndexPair w = m_witness[u];
      if (w[1] >= 0) {
        ++computed;
        const Real d2 = witness_distance2(x, w);
        if (d2 < d2min) {
          d2min = d2;
          best = w;
        }
      }
      for (Index j = m_probe_first[u]; j < m_probe_first[u + 1]; ++j) {
        const Index t = m_probe[j];
        if (!allowed(m_vertex_owner[u], m_tri_owner[t])) continue;
        const Triangle& tri = m_tris[t];
        const Vec3& a = x[tri[0]];
        const Vec3& bb = x[tri[1]];
        const Vec3& c = x[tri[2]];
        Real gap2 = Real(0);
        for (int d = 0; d < 3; ++d) {
          const Real lo = std::min(a[d], std::min(bb[d], c[d]));
          const Real hi = std::max(a[d], std::max(bb[d], c[d]));
          const Real g = std::max(lo - p[d], p[d] - hi);
          if (g > Real(0)) gap2 += g * g;
        }
        if (!(gap2 < d2min * Real(1.0 + 1e-6))) continue;
        ++computed;
        const Real d2 = point_triangle_squared_distance(p, a, bb, c);
        if (d2 < d2min || (d2 == d2min && best[1] >= 0 &&
                           detail::witness_before(IndexPair{u, t}, best))) {
          d2min = d2;
          best = {u, t};
        }
      }
      const Real rho = best[1] >= 0 ? sqrt(d2min) : Real(r);
      const Real bu = gamma * rho;
      if (bu < cap) m_bound[u] = bu;  // the same value as that pair's below
      m_rho[u] = std::min(Real(r), rho);
      m_witness[u] = bu < cap ? best : NO_WITNESS;
    }
    m_probe_count[b / 1024] = computed;
  });
  for (std::size_t c : m_probe_count) m_detection_count.bound_distances += c;

  // Boxes at x of primitives with largest vertex radius ρ, inflated by max(ρ − c, c) for a
  // common c ≥ 0 (plus the relative rounding margin of the contact boxes): the inflations of
  // two boxes sum to at least the larger ρ of the two, so a pair closer than the largest ρ of
  // its vertices overlaps. c = half the mean ρ: about ρ / 2 on each side where ρ is uniform.
  double rho_sum = 0.0;
  for (Index u : m_vd) rho_sum += double(m_rho[u]);
  const double c_half = m_vd.empty() ? 0.0 : 0.5 * rho_sum / double(m_vd.size());
  // The vertices of primitive k of set s (0: surface vertices, 1: triangles, 2: edges).
  auto verts_of = [this](int s, std::size_t k, Index* vs) {
    if (s == 0) {
      vs[0] = m_vd[k];
      return 1;
    }
    if (s == 1) {
      const Triangle& t = m_tris[k];
      vs[0] = t[0];
      vs[1] = t[1];
      vs[2] = t[2];
      return 3;
    }
    vs[0] = m_edges[k][0];
    vs[1] = m_edges[k][1];
    return 2;
  };
  const std::size_t set_size[3] = {m_vd.size(), std::size_t(m_ntd), std::size_t(m_ned)};
  // Every product below is by a power of two, hence exact: a compiler that fuses a multiply
  // and an add gives the same bits, so the boxes of a search and those of a refresh that
  // filters kept pairs (two copies of this code) agree wherever it is inlined.
  auto bound_box = [&](int s, std::size_t k) {
    Index vs[3];
    const int nvs = verts_of(s, k, vs);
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
    const double m = std::max(rho - c_half, c_half) + (incremental ? 0.5 * rho : 0.0);
    const double inflate = m + m * 0x1p-29;  // (1 + 1.9e-9) m
    for (int d = 0; d < 3; ++d) {
      box.lo[d] -= inflate + 0x1p-40 * std::abs(box.lo[d]);
      box.hi[d] += inflate + 0x1p-40 * std::abs(box.hi[d]);
    }
    return box;
  };

  // Kept pairs (see "candidate reuse" at the top of the file, and docs/method.md §14): a
  // search grows every box by the margin g = candidate_margin · 2c (the mean ρ) and keeps the
  // pairs of the grown boxes. While every box at x lies inside its grown one, the pairs of
  // overlapping boxes are among the kept ones, and the exact overlap test on the kept list
  // finds exactly them. The grown boxes are stored in float, rounded outwards, and the search
  // is given those same values, so the containment test compares the values the kept pairs
  // came from.
  const double grow = m_params.candidate_margin * 2.0 * c_half;
  // The boxes at x of the three sets, one after the other in m_boxes.
  const std::size_t set_first[3] = {0, set_size[0], set_size[0] + set_size[1]};
  m_boxes.resize(set_first[2] + set_size[2]);
  Aabb* boxes = m_boxes.data();
  auto contained = [&]() {
    if (!m_bkeep_valid) return false;
    for (int s = 0; s < 3; ++s)
      if (m_bkeep_box[s].size() != set_size[s]) return false;
    // Each chunk stops at its first box outside and writes its own flag, reduced after the
    // set's loop: what is visited and the answer depend on the sizes alone, not on the
    // threads' timing.
    constexpr std::size_t grain = 4096;
    for (int s = 0; s < 3; ++s) {
      const BoxF* kept = m_bkeep_box[s].data();
      Aabb* out = boxes + set_first[s];
      m_chunk_ok.assign((set_size[s] + grain - 1) / grain, 1);
      parallel_for(m_exec, set_size[s], grain, [&](std::size_t b, std::size_t e) {
        char inside = 1;
        for (std::size_t k = b; k < e && inside; ++k) {
          const Aabb now = bound_box(s, k);
          out[k] = now;
          for (int d = 0; d < 3; ++d)
            if (!(now.lo[d] >= double(kept[k].lo[d]) && now.hi[d] <= double(kept[k].hi[d]))) {
              inside = 0;
              break;
            }
        }
        m_chunk_ok[b / grain] = inside;
      });
      if (std::find(m_chunk_ok.begin(), m_chunk_ok.end(), char(0)) != m_chunk_ok.end())
        return false;
    }
    return true;
  };
  // Growing is possible when every grown coordinate stays below 1e28 in magnitude (a broad
  // phase may clamp coordinates at 1e30, where its pairs could differ from the exact test).
  auto can_keep = [&]() {
    if (!(grow > 0) || !std::isfinite(grow)) return false;
    double far = 0.0;
    for (Index u : m_vd)
      for (int d = 0; d < 3; ++d) far = std::max(far, std::abs(double(x[u][d])));
    return far + 2.0 * r + grow < 1e28;
  };
  const bool reuse = grow > 0 && contained();
  ++(reuse ? m_detection_count.bound_reuses : m_detection_count.bound_searches);
  if (reuse) {
    ++m_bkeep_uses;
  } else {
    // Back-off: a kept list that served fewer than two refreshes cost a longer search and a
    // longer filter for little; the next 1, 2, 4, ... 32 searches that could keep pairs then
    // keep nothing. (A list dropped by a setter is not judged.) Either way the bounds are the
    // same bits.
    if (m_bkeep_valid) {
      if (m_bkeep_uses < 2) {
        m_bkeep_backoff = std::min(32, std::max(1, 2 * m_bkeep_backoff));
        m_bkeep_wait = m_bkeep_backoff;
      } else {
        m_bkeep_backoff = 0;
      }
    }
    m_bkeep_valid = false;
    bool keep = can_keep();
    if (keep && m_bkeep_wait > 0) {
      --m_bkeep_wait;
      keep = false;
    }
    m_bkeep_uses = 0;
    for (int s = 0; s < 3; ++s) {
      // With keep, the broad phase gets the grown boxes (as doubles, the float values) from
      // `out`, which then receives the boxes at x for the filter below.
      Aabb* out = boxes + set_first[s];
      if (keep) m_bkeep_box[s].resize(set_size[s]);
      BoxF* kept = m_bkeep_box[s].data();
      parallel_for(m_exec, set_size[s], 1024, [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k) {
          out[k] = bound_box(s, k);
          if (!keep) continue;
          for (int d = 0; d < 3; ++d) {
            kept[k].lo[d] = detail::float_below(out[k].lo[d] - grow);
            kept[k].hi[d] = detail::float_above(out[k].hi[d] + grow);
            out[k].lo[d] = double(kept[k].lo[d]);
            out[k].hi[d] = double(kept[k].hi[d]);
          }
        }
      });
      m_bbp[s]->set_boxes(std::span<const Aabb>(out, set_size[s]));
      if (keep)
        parallel_for(m_exec, set_size[s], 1024, [&](std::size_t b, std::size_t e) {
          for (std::size_t k = b; k < e; ++k) out[k] = bound_box(s, k);
        });
    }
    // the pairs that can collide: no shared vertex, allowed owners
    auto keep_vt = [&](std::vector<IndexPair>& out) {
      out.clear();
      for (const auto& pr : m_pairs) {
        const Index p = m_vd[pr[0]];
        const Triangle& t = m_tris[pr[1]];
        if (p == t[0] || p == t[1] || p == t[2]) continue;
        if (!allowed(m_vertex_owner[p], m_tri_owner[pr[1]])) continue;
        out.push_back(pr);
      }
    };
    auto keep_ee = [&](std::vector<IndexPair>& out) {
      out.clear();
      for (const auto& pr : m_pairs) {
        const Edge& ea = m_edges[pr[0]];
        const Edge& eb = m_edges[pr[1]];
        if (ea[0] == eb[0] || ea[0] == eb[1] || ea[1] == eb[0] || ea[1] == eb[1]) continue;
        if (!allowed(m_edge_owner[pr[0]], m_edge_owner[pr[1]])) continue;
        out.push_back(pr);  // i < j (BroadPhase::self_pairs)
      }
    };
    m_pairs.clear();
    m_bbp[0]->pairs_with(*m_bbp[1], m_pairs);
    keep_vt(keep ? m_bkeep_vt : m_bound_vt);
    m_pairs.clear();
    m_bbp[2]->self_pairs(m_pairs);
    keep_ee(keep ? m_bkeep_ee : m_bound_ee);
    m_bkeep_valid = keep;
  }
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
  // The reach of the list L (§14, "Incremental refresh"): max ρ + (ρ_A + ρ_B) / 2, ρ_A and
  // ρ_B the largest radius on each side (a, b: side A's vertices, n_a of them, then B's).
  auto list_reach2 = [&](const Index* v, int na) {
    const Real ra = na == 1 ? m_rho[v[0]] : std::max(m_rho[v[0]], m_rho[v[1]]);
    const Real rb = na == 1 ? std::max(m_rho[v[1]], std::max(m_rho[v[2]], m_rho[v[3]]))
                            : std::max(m_rho[v[2]], m_rho[v[3]]);
    const Real m = std::max(ra, rb) + Real(0.5) * (ra + rb);
    return m * m * Real(1.0 + 1e-6);
  };
  if (incremental) {
    m_inc_vt.clear();
    m_inc_ee.clear();
  }
  // The pairs that can lower a bound, in parallel flags and a serial compaction: with kept
  // pairs, those whose boxes at x overlap (the pairs a search at x gives, in another order,
  // which the minima below do not depend on), and of those, or of the search's pairs, the
  // ones whose vertices' boxes are closer than their largest ρ. m_bound_vt then holds
  // (vertex, triangle) pairs.
  auto select = [&](const std::vector<IndexPair>& in, bool vt, std::vector<IndexPair>& out) {
    const bool filter = m_bkeep_valid;
    const Aabb* ba = boxes + set_first[vt ? 0 : 2];
    const Aabb* bb = boxes + set_first[vt ? 1 : 2];
    m_keep_flag.resize(in.size());
    char* flag = m_keep_flag.data();
    parallel_for(m_exec, in.size(), 4096, [&](std::size_t b, std::size_t e) {
      for (std::size_t k = b; k < e; ++k) {
        const IndexPair& pr = in[k];
        // bit 0: near (its distance is computed), bit 1: in the list L (near ones are)
        char f = 0;
        if (!filter || overlaps(ba[pr[0]], bb[pr[1]])) {
          Index v[4];
          if (vt) {
            const Triangle& t = m_tris[pr[1]];
            v[0] = m_vd[pr[0]];
            v[1] = t[0];
            v[2] = t[1];
            v[3] = t[2];
          } else {
            v[0] = m_edges[pr[0]][0];
            v[1] = m_edges[pr[0]][1];
            v[2] = m_edges[pr[1]][0];
            v[3] = m_edges[pr[1]][1];
          }
          const int na = vt ? 1 : 2;
          const Real g2 = box_gap2(v, na, v + na, 4 - na);
          if (g2 < reach2(v[0], v[1], v[2], v[3])) f = 3;
          else if (incremental && g2 < list_reach2(v, na)) f = 2;
        }
        flag[k] = f;
      }
    });
    if (incremental) {
      std::vector<IndexPair>& list = vt ? m_inc_vt : m_inc_ee;
      for (std::size_t k = 0; k < in.size(); ++k)
        if (flag[k] & 2) list.push_back(vt ? IndexPair{m_vd[in[k][0]], in[k][1]} : in[k]);
    }
    std::size_t n = 0;
    for (std::size_t k = 0; k < in.size(); ++k) n += std::size_t(flag[k] & 1);
    if (&in != &out) out.resize(n);
    std::size_t j = 0;
    for (std::size_t k = 0; k < in.size(); ++k)
      if (flag[k] & 1) out[j++] = vt ? IndexPair{m_vd[in[k][0]], in[k][1]} : in[k];
    out.resize(n);
  };
  select(m_bkeep_valid ? m_bkeep_vt : m_bound_vt, true, m_bound_vt);
  select(m_bkeep_valid ? m_bkeep_ee : m_bound_ee, false, m_bound_ee);
  // distances in parallel (pure functions of the pair), then a serial min: the result does
  // not depend on the pair order or the thread count
  m_bound_dvt.resize(m_bound_vt.size());
  m_bound_dee.resize(m_bound_ee.size());
  m_detection_count.bound_distances += m_bound_vt.size() + m_bound_ee.size();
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
  // Each vertex's witness: of the pairs that give its bound, the first in a fixed order (its
  // vertex-triangle pairs before its edge pairs, then by index), so that it depends on the
  // pair set and not on the order a broad phase or a kept list gives the pairs in.
  auto lower = [&](Index v, Real b, const IndexPair& w) {
    if (b < m_bound[v] || (b == m_bound[v] && detail::witness_before(w, m_witness[v]))) {
      m_bound[v] = b;
      m_witness[v] = w;
    }
  };
  for (std::size_t k = 0; k < m_bound_vt.size(); ++k) {
    const Real b = gamma * sqrt(m_bound_dvt[k]);
    if (!(b < cap)) continue;
    const Triangle& t = m_tris[m_bound_vt[k][1]];
    const IndexPair& w = m_bound_vt[k];
    lower(w[0], b, w);
    lower(t[0], b, w);
    lower(t[1], b, w);
    lower(t[2], b, w);
  }
  for (std::size_t k = 0; k < m_bound_ee.size(); ++k) {
    const Real b = gamma * sqrt(m_bound_dee[k]);
    if (!(b < cap)) continue;
    const Edge& ea = m_edges[m_bound_ee[k][0]];
    const Edge& eb = m_edges[m_bound_ee[k][1]];
    const IndexPair w{-1 - m_bound_ee[k][0], m_bound_ee[k][1]};
    lower(ea[0], b, w);
    lower(ea[1], b, w);
    lower(eb[0], b, w);
    lower(eb[1], b, w);
  }
  if (!incremental) return;
  // The list L by vertex (CSR) for the incremental refreshes, and X, the positions it is for.
  const std::size_t nvt = m_inc_vt.size(), nl = nvt + m_inc_ee.size();
  m_ilist_first.assign(std::size_t(m_nv) + 1, 0);
  for (std::size_t id = 0; id < nl; ++id) {
    Index v[4];
    incremental_pair_vertices(std::size_t(id), v);
    for (Index q : v) ++m_ilist_first[std::size_t(q) + 1];
  }
  for (Index u = 0; u < m_nv; ++u) m_ilist_first[u + 1] += m_ilist_first[u];
  m_ilist.resize(4 * nl);
  m_inc_work.assign(m_ilist_first.begin(), m_ilist_first.end() - 1);  // fill positions
  for (std::size_t id = 0; id < nl; ++id) {
    Index v[4];
    incremental_pair_vertices(std::size_t(id), v);
    for (Index q : v) m_ilist[std::size_t(m_inc_work[q]++)] = Index(id);
  }
  m_inc_seen.assign(nl, 0);
  m_inc_stamp = 0;
  m_inc_x.assign(x.begin(), x.end());
  m_inc_r = r;
  m_inc_valid = true;
}

template <typename Real>
void ContactSet<Real>::incremental_pair_vertices(std::size_t id, Index v[4]) const {
  const std::size_t nvt = m_inc_vt.size();
  if (id < nvt) {
    const IndexPair& pr = m_inc_vt[id];
    const Triangle& t = m_tris[pr[1]];
    v[0] = pr[0];
    v[1] = t[0];
    v[2] = t[1];
    v[3] = t[2];
  } else {
    const IndexPair& pr = m_inc_ee[id - nvt];
    v[0] = m_edges[pr[0]][0];
    v[1] = m_edges[pr[0]][1];
    v[2] = m_edges[pr[1]][0];
    v[3] = m_edges[pr[1]][1];
  }
}

template <typename Real>
int ContactSet<Real>::refresh_bounds_incremental(std::span<const Vec3> x) {
  // docs/method.md §14, "Incremental refresh". Invariant kept for every pair P that can
  // collide: max_{v∈A} b_v + max_{v∈B} b_v ≤ 2 γ d_P(x^det), the distance of P with each
  // vertex at its own anchor, and ‖x_v − x^det_v‖ ≤ b_v for every vertex.
  using std::sqrt;
  const Real gamma = Real(m_params.gamma_p);
  const std::size_t nvt = m_inc_vt.size();
  // Round 0: the clamped vertices and any vertex outside its ball (moved by the caller
  // without clamp, e.g. a fixed vertex following its target).
  m_inc_pending.clear();
  for (Index v : m_vd) {
    const Real b = m_bound[v];
    if (!(b < std::numeric_limits<Real>::infinity())) continue;  // unbounded
    if (m_clamped[v] || squared_norm(x[v] - m_bound_x[v]) > b * b) m_inc_pending.push_back(v);
  }
  // Re-anchoring most of the surface costs about what the full refresh costs, and the full
  // one also renews the list L.
  if (2 * m_inc_pending.size() > m_vd.size()) return 1;
  m_inc_in_r.assign(std::size_t(m_nv), 0);
  m_inc_mark.assign(std::size_t(m_nv), 0);
  const auto& rho = m_rho;
  for (int round = 0; !m_inc_pending.empty(); ++round) {
    if (round == 16) return 3;
    // Re-anchor this round's vertices at x, each with the cap γ ρ_v(X) of the full refresh
    // (valid for every pair outside L while the anchor stays within ρ_v(X)/2 of X).
    for (Index v : m_inc_pending) {
      const Real g = Real(0.5) * rho[v];
      if (squared_norm(x[v] - m_inc_x[v]) > g * g) return 2;  // beyond L's reach
      m_bound_x[v] = x[v];
      m_bound[v] = gamma * rho[v];
      m_inc_in_r[v] = 1;
    }
    m_detection_count.bound_reanchored += m_inc_pending.size();
    // The pairs of L with a vertex re-anchored in this round, each once.
    if (++m_inc_stamp == 0) {
      std::fill(m_inc_seen.begin(), m_inc_seen.end(), 0u);
      m_inc_stamp = 1;
    }
    m_inc_work.clear();
    for (Index v : m_inc_pending)
      for (Index j = m_ilist_first[v]; j < m_ilist_first[v + 1]; ++j) {
        const Index id = m_ilist[j];
        if (m_inc_seen[id] == m_inc_stamp) continue;
        m_inc_seen[id] = m_inc_stamp;
        m_inc_work.push_back(id);
      }
    // Distances at the anchors (pure functions of the pair, in parallel); a pair whose
    // boxes are farther than its largest bound / γ (with a relative slack far above
    // rounding) cannot lower a bound and gets +∞.
    const std::size_t nw = m_inc_work.size();
    m_inc_d2.resize(nw);
    m_probe_count.assign((nw + 511) / 512, 0);
    const Vec3* a = m_bound_x.data();
    parallel_for(m_exec, nw, 512, [&](std::size_t b, std::size_t e) {
      std::size_t computed = 0;
      for (std::size_t k = b; k < e; ++k) {
        Index v[4];
        const Index id = m_inc_work[k];
        incremental_pair_vertices(std::size_t(id), v);
        const int na = std::size_t(id) < nvt ? 1 : 2;
        Real bmax = Real(0);
        for (Index q : v) bmax = std::max(bmax, m_bound[q]);
        Real g2 = Real(0);
        for (int d = 0; d < 3; ++d) {
          Real alo = a[v[0]][d], ahi = alo, blo = a[v[na]][d], bhi = blo;
          for (int q = 1; q < na; ++q) {
            alo = std::min(alo, a[v[q]][d]);
            ahi = std::max(ahi, a[v[q]][d]);
          }
          for (int q = na + 1; q < 4; ++q) {
            blo = std::min(blo, a[v[q]][d]);
            bhi = std::max(bhi, a[v[q]][d]);
          }
          const Real gap = std::max(blo - ahi, alo - bhi);
          if (gap > Real(0)) g2 += gap * gap;
        }
        if (!(gamma * gamma * g2 < bmax * bmax * Real(1.0 + 1e-6))) {
          m_inc_d2[k] = std::numeric_limits<Real>::infinity();
          continue;
        }
        ++computed;
        m_inc_d2[k] = na == 1 ? point_triangle_squared_distance(a[v[0]], a[v[1]], a[v[2]], a[v[3]])
                              : edge_edge_squared_distance(a[v[0]], a[v[1]], a[v[2]], a[v[3]]);
      }
      m_probe_count[b / 512] = computed;
    });
    for (std::size_t c : m_probe_count) m_detection_count.bound_distances += c;
    // Serial min over the pairs (order-independent values). A vertex not re-anchored whose
    // bound shrank below its distance from its anchor is re-anchored in the next round.
    m_inc_lowered.clear();
    for (std::size_t k = 0; k < nw; ++k) {
      if (!(m_inc_d2[k] < std::numeric_limits<Real>::infinity())) continue;
      const Real b = gamma * sqrt(m_inc_d2[k]);
      Index v[4];
      incremental_pair_vertices(std::size_t(m_inc_work[k]), v);
      for (Index q : v)
        if (b < m_bound[q]) {
          m_bound[q] = b;
          if (!m_inc_in_r[q] && !m_inc_mark[q]) {
            m_inc_mark[q] = 1;
            m_inc_lowered.push_back(q);
          }
        }
    }
    m_inc_pending.clear();
    for (Index q : m_inc_lowered) {
      m_inc_mark[q] = 0;
      if (squared_norm(x[q] - m_bound_x[q]) > m_bound[q] * m_bound[q]) m_inc_pending.push_back(q);
    }
  }
  return 0;
}

}  // namespace vbd
