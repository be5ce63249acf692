/// \file
/// Contact detection (docs/method.md §5): the broad phase over the collision surfaces and the
/// colliders, the vertex–triangle and edge–edge narrow phase (DCD on x^t, CCD on the motion to
/// the iterate), the sorted candidate pairs and the per-vertex contact incidence. The
/// definitions of ContactSet::detect and its helpers; included by contact_set.hpp.
#pragma once

#include "vbd/contact/contact_set.hpp"

namespace vbd {

namespace detail {


/// Contact frame of a vertex–triangle pair at positions p, a, b, c with closest point r:
/// weights and normal (see the top of contact_set.hpp). False when there is no normal (a degenerate
/// triangle touching p).
template <typename Real>
inline bool vertex_triangle_frame(const Vec3T<Real>& p, const Vec3T<Real>& a,
                                  const Vec3T<Real>& b, const Vec3T<Real>& c,
                                  const PointTriangleClosest<Real>& r, Real w[4], Vec3T<Real>& n) {
  using std::sqrt;
  w[0] = Real(1);
  w[1] = -r.bary[0];
  w[2] = -r.bary[1];
  w[3] = -r.bary[2];
  const Vec3T<Real> nt = cross(b - a, c - a);
  const Real nt2 = squared_norm(nt);
  const Vec3T<Real> diff = p - r.point;
  if (r.region == triangle_region::FACE && nt2 > Real(0)) {
    // The face normal, on the vertex's side (exact, unlike diff/‖diff‖ near the plane).
    const Real s = dot(diff, nt) < Real(0) ? Real(-1) : Real(1);
    n = (s / sqrt(nt2)) * nt;
    return true;
  }
  const Real d2 = squared_norm(diff);
  if (d2 > Real(0)) {
    n = (Real(1) / sqrt(d2)) * diff;
    return true;
  }
  if (nt2 > Real(0)) {
    n = (Real(1) / sqrt(nt2)) * nt;
    return true;
  }
  return false;
}

/// Contact frame of an edge–edge pair at positions p0, p1, q0, q1 with closest points r. False
/// when there is no normal (intersecting parallel or point-like edges).
template <typename Real>
inline bool edge_edge_frame(const Vec3T<Real>& p0, const Vec3T<Real>& p1, const Vec3T<Real>& q0,
                            const Vec3T<Real>& q1, const EdgeEdgeClosest<Real>& r, Real w[4],
                            Vec3T<Real>& n) {
  using std::sqrt;
  w[0] = Real(1) - r.s;
  w[1] = r.s;
  w[2] = r.t - Real(1);
  w[3] = -r.t;
  const Vec3T<Real> diff = r.pa - r.pb;
  const Real d2 = squared_norm(diff);
  if (d2 > Real(0)) {
    n = (Real(1) / sqrt(d2)) * diff;
    return true;
  }
  const Vec3T<Real> c = cross(p1 - p0, q1 - q0);
  const Real c2 = squared_norm(c);
  if (c2 > Real(0)) {
    n = (Real(1) / sqrt(c2)) * c;
    return true;
  }
  return false;
}

template <typename Real>
inline void tangent_basis(const Vec3T<Real>& n, Vec3T<Real>& t1, Vec3T<Real>& t2) {
  using std::abs;
  const Vec3T<Real> helper =
      abs(n[0]) < Real(0.9) ? Vec3T<Real>{{1, 0, 0}} : Vec3T<Real>{{0, 1, 0}};
  t1 = cross(n, helper);
  t1 = (Real(1) / norm(t1)) * t1;
  t2 = cross(n, t1);
}

/// Inflates a primitive's box by its thickness r plus 2^-40 (about 9.1e-13) of each
/// coordinate's magnitude (the rounding of the narrow phase). The product by a power of two
/// is exact (above the subnormal range), so the result is the same whether or not a compiler
/// fuses the multiply-add: the broad phase's boxes and the filter of kept candidates (see
/// "candidate reuse" in contact_set.hpp) are the same bits wherever it is inlined.
inline void inflate_primitive_box(Aabb& box, double r) {
  constexpr double rel = 0x1p-40;
  for (int d = 0; d < 3; ++d) {
    box.lo[d] -= r + rel * std::abs(box.lo[d]);
    box.hi[d] += r + rel * std::abs(box.hi[d]);
  }
}

}  // namespace detail

template <typename Real>
template <bool CCD>
void ContactSet<Real>::detect(std::span<const Vec3> x_t, std::span<const Vec3> x, Real h) {
  if (!(h > Real(0)) || !std::isfinite(double(h)))
    throw InvalidInput("contact detection: time step h = " + std::to_string(double(h)) +
                       ", expected a finite value > 0");
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  const Clock::time_point t_start = Clock::now();
  clear();
  if (m_dirty) rebuild_topology();
  m_stats.ccd = CCD;
  if (empty()) return;
  refresh_thickness();
  m_eps_vh = Real(m_params.eps_v) * h;

  // ---- boxes ----
  // Start (x^t, colliders at t) and end (x, colliders at t + h) positions; DCD uses the start.
  auto p0 = [&](Index u) { return start_position(u, x_t); };
  auto p1 = [&](Index u) { return CCD ? position(u, x) : start_position(u, x_t); };
  // The box of a primitive with vertices vs[0..nvs): its vertices' motion boxes, each grown
  // by `grow` (0, or the candidate margin), inflated by the primitive's thickness plus a
  // relative margin for the rounding of the narrow phase. The filter of kept candidates
  // builds the same values (exact_box below) from the vertices' motion boxes.
  auto primitive_box = [&](const Index* vs, int nvs, double grow) {
    Aabb box{cast<double>(p0(vs[0])), cast<double>(p0(vs[0]))};
    for (int q = 0; q < nvs; ++q) {
      const Vec3d a = cast<double>(p0(vs[q]));
      const Vec3d c = cast<double>(p1(vs[q]));
      for (int d = 0; d < 3; ++d) {
        box.lo[d] = std::min(box.lo[d], std::min(a[d], c[d]) - grow);
        box.hi[d] = std::max(box.hi[d], std::max(a[d], c[d]) + grow);
      }
    }
    detail::inflate_primitive_box(box, double(m_tau[vs[0]]));
    return box;
  };
  auto set_boxes = [&](Set s, std::size_t count, auto&& verts_of, double grow) {
    m_boxes.resize(count);
    Aabb* out = m_boxes.data();
    parallel_for(m_exec, count, 1024, [&](std::size_t b, std::size_t e) {
      for (std::size_t k = b; k < e; ++k) {
        Index vs[3];
        const int nvs = verts_of(k, vs);
        out[k] = primitive_box(vs, nvs, grow);
      }
    });
    m_bp[s]->set_boxes(m_boxes);
  };
  auto vertex_of = [](const std::vector<Index>& list) {
    return [l = &list](std::size_t k, Index* vs) {
      vs[0] = (*l)[k];
      return 1;
    };
  };
  auto triangle_of = [&](Index first) {
    return [this, first](std::size_t k, Index* vs) {
      const Triangle& t = m_tris[first + Index(k)];
      vs[0] = t[0];
      vs[1] = t[1];
      vs[2] = t[2];
      return 3;
    };
  };
  auto edge_of = [&](Index first) {
    return [this, first](std::size_t k, Index* vs) {
      const Edge& e = m_edges[first + Index(k)];
      vs[0] = e[0];
      vs[1] = e[1];
      return 2;
    };
  };
  const Index ntc = Index(m_tris.size()) - m_ntd;
  const Index nec = Index(m_edges.size()) - m_ned;
  const bool deformable_pairs =
      m_params.self_contact || (m_params.body_contact && m_num_surface_bodies > 1);
  // First stage: one box per deformable body and per collider (see "broad phase" at the
  // top of the file); when no body can reach a collider, no collider box set is touched, and
  // when besides no deformable pair can form, nothing else is done.
  const bool collider_pairs = ntc > 0 && colliders_in_reach<CCD>(x_t, x);
  if (!deformable_pairs && !collider_pairs) {
    m_stats.total_ms = ms(t_start, Clock::now());
    return;
  }
  const Clock::time_point t_boxes = Clock::now();

  // ---- candidate pairs, filtered and sorted ----
  // Kept candidates (see "candidate reuse" at the top of the file): when every vertex's
  // motion box lies inside the one the kept list was built from, the pairs of overlapping
  // boxes are among the kept ones, and the filter below finds exactly them.
  // The motion box of surface vertex u: [min(p0, p1), max(p0, p1)], NaN on an axis where a
  // position is not finite (so that it is neither inside a kept box nor kept).
  auto motion_box = [&](Index u) {
    const Vec3d a = cast<double>(p0(u));
    const Vec3d c = cast<double>(p1(u));
    Aabb b;
    for (int d = 0; d < 3; ++d) {
      const bool finite = std::isfinite(a[d]) && std::isfinite(c[d]);
      b.lo[d] = finite ? std::min(a[d], c[d]) : std::numeric_limits<double>::quiet_NaN();
      b.hi[d] = finite ? std::max(a[d], c[d]) : std::numeric_limits<double>::quiet_NaN();
    }
    return b;
  };
  // The vertices whose boxes the kept list covers: the deformable surface's, then the
  // colliders' when the list has collider pairs (a disabled collider's vertices are left
  // out: it is in no pair, and enabling it drops the kept list).
  auto keep_count = [&](bool colliders) { return m_vd.size() + (colliders ? m_vc.size() : 0); };
  auto keep_vertex = [&](std::size_t k) {
    return k < m_vd.size() ? m_vd[k] : m_vc[k - m_vd.size()];
  };
  auto disabled_collider_vertex = [&](Index u) {
    return u >= m_nv && !m_colliders[std::size_t(-1 - m_vertex_owner[u])].enabled;
  };
  // The margin: candidate_margin times the largest contact distance of a pair (twice the
  // largest thickness of a surface or enabled collider vertex).
  double tau_max = 0.0;
  for (Index u : m_vd) tau_max = std::max(tau_max, double(m_tau[u]));
  for (Index u : m_vc)
    if (!disabled_collider_vertex(u)) tau_max = std::max(tau_max, double(m_tau[u]));
  const double margin = m_params.candidate_margin * 2.0 * tau_max;
  // The motion boxes of every vertex a kept list may cover (the filter reads them too).
  if (margin > 0) {
    const std::size_t n = keep_count(true);
    m_now_box.resize(n);
    parallel_for(m_exec, n, 4096, [&](std::size_t b, std::size_t e) {
      for (std::size_t k = b; k < e; ++k) m_now_box[k] = motion_box(keep_vertex(k));
    });
  }
  // Whether every vertex's motion box lies inside its kept box shrunk by a slack s: s covers,
  // many times over, the rounding by which primitive_box of a contained motion box could
  // reach past the kept primitive box, so that each primitive box is inside its kept one.
  auto kept_candidates_cover = [&]() {
    if (!m_keep_valid || m_keep_margin != margin || (collider_pairs && !m_keep_colliders))
      return false;
    const std::size_t n = keep_count(m_keep_colliders);
    if (m_keep_box.size() != n) return false;
    // Each chunk stops at its first box outside and writes its own flag, reduced after the
    // loop: what is visited and the answer depend on n alone, not on the threads' timing.
    constexpr std::size_t grain = 4096;
    m_chunk_ok.assign((n + grain - 1) / grain, 1);
    parallel_for(m_exec, n, grain, [&](std::size_t b, std::size_t e) {
      char inside = 1;
      for (std::size_t k = b; k < e && inside; ++k) {
        const Index u = keep_vertex(k);
        if (disabled_collider_vertex(u)) continue;
        const Aabb& now = m_now_box[k];
        const Aabb& kept = m_keep_box[k];
        for (int d = 0; d < 3; ++d) {
          const double s = 1e-9 * (std::abs(kept.lo[d]) + std::abs(kept.hi[d]) + m_keep_tau);
          if (!(now.lo[d] >= kept.lo[d] + s && now.hi[d] <= kept.hi[d] - s)) {
            inside = 0;
            break;
          }
        }
      }
      m_chunk_ok[b / grain] = inside;
    });
    return std::find(m_chunk_ok.begin(), m_chunk_ok.end(), char(0)) == m_chunk_ok.end();
  };
  // Stores the motion boxes grown by the margin, which the next detections are checked
  // against; false (nothing to keep) when a box is not finite or reaches 1e29 in magnitude.
  auto keep_motion_boxes = [&]() {
    const std::size_t n = keep_count(collider_pairs);
    m_keep_box.resize(n);
    constexpr std::size_t grain = 4096;  // a flag per chunk, reduced after the loop
    m_chunk_ok.assign((n + grain - 1) / grain, 1);
    parallel_for(m_exec, n, grain, [&](std::size_t b, std::size_t e) {
      char ok = 1;
      for (std::size_t k = b; k < e; ++k) {
        Aabb box = m_now_box[k];
        const bool checked = !disabled_collider_vertex(keep_vertex(k));  // as in the check
        for (int d = 0; d < 3; ++d) {
          box.lo[d] -= margin;
          box.hi[d] += margin;
          if (checked && !(std::abs(box.lo[d]) < 1e29 && std::abs(box.hi[d]) < 1e29)) ok = 0;
        }
        m_keep_box[k] = box;
      }
      m_chunk_ok[b / grain] = ok;
    });
    m_keep_tau = tau_max;
    return std::find(m_chunk_ok.begin(), m_chunk_ok.end(), char(0)) == m_chunk_ok.end() &&
           std::isfinite(margin);
  };
  const bool reuse = margin > 0 && kept_candidates_cover();
  m_stats.candidates_reused = reuse;
  ++(reuse ? m_detection_count.reuses : m_detection_count.searches);
  Clock::time_point t_broad = t_boxes;
  if (!reuse) {
    // Keep this list for later detections only when every motion box is finite and far from
    // the range where a broad phase clamps coordinates (there its pairs may differ from the
    // exact box test of the filter): otherwise the boxes are the exact ones, as without reuse.
    m_keep_valid = false;
    const double grow = margin > 0 && keep_motion_boxes() ? margin : 0.0;
    set_boxes(VD, m_vd.size(), vertex_of(m_vd), grow);
    set_boxes(TD, std::size_t(m_ntd), triangle_of(0), grow);
    set_boxes(ED, std::size_t(m_ned), edge_of(0), grow);
    if (collider_pairs) {
      set_boxes(VC, m_vc.size(), vertex_of(m_vc), grow);
      set_boxes(TC, std::size_t(ntc), triangle_of(m_ntd), grow);
      set_boxes(EC, std::size_t(nec), edge_of(m_ned), grow);
    }
    t_broad = Clock::now();
    m_stats.boxes_ms = ms(t_boxes, t_broad);  // (includes the broad phase's refit)

    m_cand_vt.clear();
    m_cand_ee.clear();
    auto add_vt = [&](Index p, Index t) {
      const Triangle& tri = m_tris[t];
      if (p == tri[0] || p == tri[1] || p == tri[2]) return;
      if (!allowed(m_vertex_owner[p], m_tri_owner[t])) return;
      m_cand_vt.push_back({p, t});
    };
    auto add_ee = [&](Index a, Index b) {
      const Edge& ea = m_edges[a];
      const Edge& eb = m_edges[b];
      if (ea[0] == eb[0] || ea[0] == eb[1] || ea[1] == eb[0] || ea[1] == eb[1]) return;
      if (!allowed(m_edge_owner[a], m_edge_owner[b])) return;
      m_cand_ee.push_back(a < b ? IndexPair{a, b} : IndexPair{b, a});
    };
    if (deformable_pairs) {
      m_pairs.clear();
      m_bp[VD]->pairs_with(*m_bp[TD], m_pairs);
      for (const auto& pr : m_pairs) add_vt(m_vd[pr[0]], pr[1]);
      m_pairs.clear();
      m_bp[ED]->self_pairs(m_pairs);
      for (const auto& pr : m_pairs) add_ee(pr[0], pr[1]);
    }
    if (collider_pairs) {
      m_pairs.clear();
      m_bp[VD]->pairs_with(*m_bp[TC], m_pairs);
      for (const auto& pr : m_pairs) add_vt(m_vd[pr[0]], m_ntd + pr[1]);
      m_pairs.clear();
      m_bp[VC]->pairs_with(*m_bp[TD], m_pairs);
      for (const auto& pr : m_pairs) add_vt(m_vc[pr[0]], pr[1]);
      m_pairs.clear();
      m_bp[ED]->pairs_with(*m_bp[EC], m_pairs);
      for (const auto& pr : m_pairs) add_ee(pr[0], m_ned + pr[1]);
    }
    sort_pairs(m_cand_vt, m_nv + Index(m_col_x0.size()));
    sort_pairs(m_cand_ee, Index(m_edges.size()));
    if (grow > 0) {
      m_keep_vt.swap(m_cand_vt);
      m_keep_ee.swap(m_cand_ee);
      m_keep_valid = true;
      m_keep_colliders = collider_pairs;
      m_keep_margin = margin;
    }
  }
  if (m_keep_valid) {
    // The filter: the kept pairs whose exact boxes overlap, in the kept (sorted) order; with
    // collider_pairs false the collider pairs are left out, as the broad phase leaves them.
    auto filter = [&](const std::vector<IndexPair>& kept, std::vector<IndexPair>& out,
                      ContactKind kind) {
      m_keep_flag.resize(kept.size());
      char* flag = m_keep_flag.data();
      // A primitive's exact box from its vertices' motion boxes: the box primitive_box(vs,
      // nvs, 0) gives (the same minima and maxima, the same inflation), read from m_now_box.
      auto exact_box = [&](const Index* vs, int nvs) {
        Aabb box = m_now_box[std::size_t(m_keep_slot[vs[0]])];
        for (int q = 1; q < nvs; ++q) {
          const Aabb& o = m_now_box[std::size_t(m_keep_slot[vs[q]])];
          for (int d = 0; d < 3; ++d) {
            box.lo[d] = std::min(box.lo[d], o.lo[d]);
            box.hi[d] = std::max(box.hi[d], o.hi[d]);
          }
        }
        detail::inflate_primitive_box(box, double(m_tau[vs[0]]));
        return box;
      };
      parallel_for(m_exec, kept.size(), 4096, [&](std::size_t b, std::size_t e) {
        // The list is sorted by its first primitive: its box is made once per run.
        Index first = -1;
        Aabb ba{};
        for (std::size_t k = b; k < e; ++k) {
          const IndexPair& pr = kept[k];
          bool with_collider;
          if (kind == ContactKind::vertex_triangle) {
            with_collider = pr[0] >= m_nv || pr[1] >= m_ntd;
          } else {
            with_collider = pr[1] >= m_ned;
          }
          if (!collider_pairs && with_collider) {
            flag[k] = 0;  // the broad phase would not have been asked for it
            continue;
          }
          Aabb bb;
          if (kind == ContactKind::vertex_triangle) {
            if (pr[0] != first) ba = exact_box(&pr[0], 1);
            bb = exact_box(m_tris[pr[1]].data(), 3);
          } else {
            if (pr[0] != first) ba = exact_box(m_edges[pr[0]].data(), 2);
            bb = exact_box(m_edges[pr[1]].data(), 2);
          }
          first = pr[0];
          flag[k] = overlaps(ba, bb) ? 1 : 0;
        }
      });
      out.clear();
      for (std::size_t k = 0; k < kept.size(); ++k)
        if (flag[k]) out.push_back(kept[k]);
    };
    filter(m_keep_vt, m_cand_vt, ContactKind::vertex_triangle);
    filter(m_keep_ee, m_cand_ee, ContactKind::edge_edge);
  }
  m_stats.kept_vt_candidates = m_keep_valid ? m_keep_vt.size() : 0;
  m_stats.kept_ee_candidates = m_keep_valid ? m_keep_ee.size() : 0;
  const Clock::time_point t_narrow = Clock::now();
  m_stats.broad_phase_ms = ms(t_broad, t_narrow);  // (with reuse: the filter)
  m_stats.vt_candidates = m_cand_vt.size();
  m_stats.ee_candidates = m_cand_ee.size();

  // ---- narrow phase, in fixed chunks concatenated in order ----
  const Real k_c = m_k_c;
  const bool friction = m_mu_c > Real(0);
  const Real s_ccd = Real(m_params.ccd_s);
  const int max_it = m_params.ccd_max_iterations;
  constexpr std::size_t GRAIN = 512;
  // Builds the contact of one pair with vertices vs (VT: p, a, b, c; EE: p0, p1, q0, q1).
  auto narrow = [&](ContactKind kind, const IndexPair& pr, const Index vs[4], ChunkOut& out) {
    const Real tau = m_tau[vs[0]] + m_tau[vs[2]];
    Vec3 a[4], b[4];
    for (int q = 0; q < 4; ++q) {
      a[q] = p0(vs[q]);
      b[q] = p1(vs[q]);
    }
    Real toi = Real(0);
    if constexpr (CCD) {
      const CcdResult<Real> r =
          kind == ContactKind::vertex_triangle
              ? point_triangle_ccd(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3], tau, s_ccd,
                                   Real(1), max_it)
              : edge_edge_ccd(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3], tau, s_ccd,
                              Real(1), max_it);
      if (!r.hit) return;
      if (r.capped) ++out.capped;
      toi = r.toi;
    }
    // The frame at the toi configuration (x^t for DCD and for toi = 0); for DCD the closest
    // points decide the contact too.
    Vec3 f[4];
    for (int q = 0; q < 4; ++q) f[q] = toi > Real(0) ? a[q] + toi * (b[q] - a[q]) : a[q];
    ContactType c{};
    bool ok;
    if (kind == ContactKind::vertex_triangle) {
      const PointTriangleClosest<Real> r = point_triangle_closest(f[0], f[1], f[2], f[3]);
      if (!CCD && !(r.squared_distance < tau * tau)) return;
      ok = detail::vertex_triangle_frame(f[0], f[1], f[2], f[3], r, c.w, c.n);
    } else {
      const EdgeEdgeClosest<Real> r = edge_edge_closest(f[0], f[1], f[2], f[3]);
      if (!CCD && !(r.squared_distance < tau * tau)) return;
      ok = detail::edge_edge_frame(f[0], f[1], f[2], f[3], r, c.w, c.n);
    }
    if (!ok || !all_finite(c.n)) return;
    c.kind = kind;
    c.primitive[0] = pr[0];
    c.primitive[1] = pr[1];
    for (int q = 0; q < 4; ++q) c.v[q] = vs[q];
    c.thickness = tau;
    c.toi = toi;
    c.covered = false;
    c.lambda = Real(0);
    c.t1 = Vec3::zero();
    c.t2 = Vec3::zero();
    if (friction) {
      // λ lagged at the step's start x^t for DCD and CCD alike (the iterate's depth is a
      // guess's, not a force: an initial guess or a rigid correction that moves into the
      // contact band before the sweeps push it out would give friction thousands of times
      // the weight it carries), with d clamped to [0, τ]. A pair that closes during the step
      // gets its friction from the next step on (docs/method.md §5).
      Vec3 gap = Vec3::zero();
      for (int q = 0; q < 4; ++q) gap += c.w[q] * a[q];
      const Real d = std::min(tau, tau - dot(c.n, gap));
      c.lambda = d > Real(0) ? k_c * d : Real(0);
      detail::tangent_basis(c.n, c.t1, c.t2);
    }
    out.contacts.push_back(c);
  };
  auto run = [&](const std::vector<IndexPair>& cand, ContactKind kind) {
    const std::size_t chunks = (cand.size() + GRAIN - 1) / GRAIN;
    if (m_chunks.size() < chunks) m_chunks.resize(chunks);
    for (std::size_t k = 0; k < chunks; ++k) {
      m_chunks[k].contacts.clear();
      m_chunks[k].capped = 0;
    }
    ChunkOut* outs = m_chunks.data();
    parallel_for(m_exec, cand.size(), GRAIN, [&](std::size_t b, std::size_t e) {
      ChunkOut& out = outs[b / GRAIN];
      for (std::size_t k = b; k < e; ++k) {
        const IndexPair& pr = cand[k];
        Index vs[4];
        if (kind == ContactKind::vertex_triangle) {
          const Triangle& t = m_tris[pr[1]];
          vs[0] = pr[0];
          vs[1] = t[0];
          vs[2] = t[1];
          vs[3] = t[2];
        } else {
          const Edge& ea = m_edges[pr[0]];
          const Edge& eb = m_edges[pr[1]];
          vs[0] = ea[0];
          vs[1] = ea[1];
          vs[2] = eb[0];
          vs[3] = eb[1];
        }
        narrow(kind, pr, vs, out);
      }
    });
    std::size_t total = 0;
    for (std::size_t k = 0; k < chunks; ++k) total += outs[k].contacts.size();
    m_contacts.reserve(m_contacts.size() + total);
    for (std::size_t k = 0; k < chunks; ++k) {
      m_contacts.insert(m_contacts.end(), outs[k].contacts.begin(), outs[k].contacts.end());
      m_stats.ccd_capped += outs[k].capped;
    }
    return total;
  };
  m_stats.vt_contacts = run(m_cand_vt, ContactKind::vertex_triangle);
  m_stats.ee_contacts = run(m_cand_ee, ContactKind::edge_edge);

  // ---- pairs covered by a closer pair of the list (see the top of the file) ----
  const std::size_t nvt = m_stats.vt_contacts;
  // Whether (p, t) is a VT contact of the list (VT contacts are sorted by vertex, triangle).
  auto listed = [&](Index p, Index t) {
    const auto it = std::lower_bound(
        m_contacts.begin(), m_contacts.begin() + std::ptrdiff_t(nvt), std::pair<Index, Index>{p, t},
        [](const ContactType& c, const std::pair<Index, Index>& k) {
          return c.v[0] != k.first ? c.v[0] < k.first : c.primitive[1] < k.second;
        });
    return it != m_contacts.begin() + std::ptrdiff_t(nvt) && it->v[0] == p &&
           it->primitive[1] == t;
  };
  auto at = [&](Index u, Real toi) {
    const Vec3 a = p0(u);
    return toi > Real(0) ? a + toi * (p1(u) - a) : a;
  };
  auto contains = [&](Index t, Index u) {
    const Triangle& tri = m_tris[t];
    return tri[0] == u || tri[1] == u || tri[2] == u;
  };
  // A triangle adjacent to edge (e0, e1), without vertex p, whose pair with p is listed.
  auto edge_covers = [&](Index e0, Index e1, Index p) {
    for (Index k = m_ring_first[e0]; k < m_ring_first[e0 + 1]; ++k) {
      const Index t = m_ring[k];
      if (contains(t, e1) && !contains(t, p) && listed(p, t)) return true;
    }
    return false;
  };
  parallel_for(m_exec, m_contacts.size(), GRAIN, [&](std::size_t b, std::size_t e) {
    for (std::size_t ci = b; ci < e; ++ci) {
      ContactType& c = m_contacts[ci];
      if (c.kind == ContactKind::vertex_triangle) {
        const Index p = c.v[0];
        const Vec3 xp = at(p, c.toi);
        const PointTriangleClosest<Real> r =
            point_triangle_closest(xp, at(c.v[1], c.toi), at(c.v[2], c.toi), at(c.v[3], c.toi));
        if (r.region == triangle_region::FACE) continue;
        const Real limit = r.squared_distance * (Real(1) - Real(64) * detail::Epsilon<Real>::value);
        for (int q = 0; q < 3 && !c.covered; ++q) {
          if (!(r.bary[q] > Real(0))) continue;
          const Index corner = c.v[1 + q];
          for (Index k = m_ring_first[corner]; k < m_ring_first[corner + 1]; ++k) {
            const Index t = m_ring[k];
            if (t == c.primitive[1] || contains(t, p)) continue;
            const Triangle& tri = m_tris[t];
            const Real d2 = point_triangle_squared_distance(xp, at(tri[0], c.toi),
                                                            at(tri[1], c.toi), at(tri[2], c.toi));
            if (d2 < limit && listed(p, t)) {
              c.covered = true;
              break;
            }
          }
        }
      } else {
        const EdgeEdgeClosest<Real> r = edge_edge_closest(
            at(c.v[0], c.toi), at(c.v[1], c.toi), at(c.v[2], c.toi), at(c.v[3], c.toi));
        // (p, the other edge): an endpoint of one edge against the other edge
        const bool s0 = r.s == Real(0), s1 = r.s == Real(1);
        const bool t0 = r.t == Real(0), t1 = r.t == Real(1);
        if (r.parallel) {
          c.covered = edge_covers(c.v[2], c.v[3], c.v[0]) || edge_covers(c.v[2], c.v[3], c.v[1]) ||
                      edge_covers(c.v[0], c.v[1], c.v[2]) || edge_covers(c.v[0], c.v[1], c.v[3]);
        } else if (s0 || s1) {
          c.covered = edge_covers(c.v[2], c.v[3], c.v[s0 ? 0 : 1]);
        } else if (t0 || t1) {
          c.covered = edge_covers(c.v[0], c.v[1], c.v[t0 ? 2 : 3]);
        } else {
          // Interior closest points: an edge–face proximity when one edge's closest point is
          // strictly closer to a face adjacent to the other edge than to that edge, covered
          // when an endpoint of the first edge has a listed VT pair at most this far.
          const Real d2 = r.squared_distance;
          const Real limit = d2 * (Real(1) - Real(64) * detail::Epsilon<Real>::value);
          auto face_closer = [&](const Vec3& x, Index e0, Index e1) {
            for (Index k = m_ring_first[e0]; k < m_ring_first[e0 + 1]; ++k) {
              const Index t = m_ring[k];
              if (!contains(t, e1)) continue;
              const Triangle& tri = m_tris[t];
              if (point_triangle_squared_distance(x, at(tri[0], c.toi), at(tri[1], c.toi),
                                                  at(tri[2], c.toi)) < limit)
                return true;
            }
            return false;
          };
          auto endpoint_held = [&](Index p) {
            const Vec3 xp = at(p, c.toi);
            auto it = std::lower_bound(
                m_contacts.begin(), m_contacts.begin() + std::ptrdiff_t(nvt), p,
                [](const ContactType& cc, Index key) { return cc.v[0] < key; });
            for (; it != m_contacts.begin() + std::ptrdiff_t(nvt) && it->v[0] == p; ++it) {
              const Triangle& tri = m_tris[it->primitive[1]];
              if (point_triangle_squared_distance(xp, at(tri[0], c.toi), at(tri[1], c.toi),
                                                  at(tri[2], c.toi)) <= d2)
                return true;
            }
            return false;
          };
          c.covered = (face_closer(r.pa, c.v[2], c.v[3]) &&
                       (endpoint_held(c.v[0]) || endpoint_held(c.v[1]))) ||
                      (face_closer(r.pb, c.v[0], c.v[1]) &&
                       (endpoint_held(c.v[2]) || endpoint_held(c.v[3])));
        }
      }
    }
  });
  for (const auto& c : m_contacts) {
    m_stats.covered += c.covered ? 1 : 0;
    m_stats.friction_contacts += !c.covered && c.lambda > Real(0) ? 1 : 0;
  }
  build_incidence();
  const Clock::time_point t_end = Clock::now();
  m_stats.narrow_phase_ms = ms(t_narrow, t_end);
  m_stats.total_ms = ms(t_start, t_end);
}

template <typename Real>
template <bool CCD>
bool ContactSet<Real>::colliders_in_reach(std::span<const Vec3> x_t, std::span<const Vec3> x) {
  // Each primitive box of detect() lies inside the box of its body's (collider's) vertices
  // over the motion inflated by the same thickness, plus a relative margin that exceeds the
  // primitive box's (2^-40 < 1e-12 of a coordinate no larger in magnitude than the body box's
  // largest) and the rounding of the inflation. So two primitive boxes overlap only if
  // these boxes overlap: no box overlap, no candidate pair.
  constexpr double inf = std::numeric_limits<double>::infinity();
  auto grow = [](Aabb& b, const Vec3d& a) {
    for (int d = 0; d < 3; ++d) {  // a NaN coordinate is left out, as detect() drops its box
      b.lo[d] = std::min(b.lo[d], a[d]);
      b.hi[d] = std::max(b.hi[d], a[d]);
    }
  };
  auto inflate = [](Aabb& b, double tau) {
    if (!(b.lo[0] <= b.hi[0])) return;  // empty: overlaps nothing
    for (int d = 0; d < 3; ++d) {
      const double m = std::max(std::abs(b.lo[d]), std::abs(b.hi[d]));
      const double r = tau * (1.0 + 1e-14) + 2e-12 * m;
      b.lo[d] -= r;
      b.hi[d] += r;
    }
  };
  const Aabb none{{{inf, inf, inf}}, {{-inf, -inf, -inf}}};
  m_body_box.assign(std::size_t(m_num_surface_bodies), none);
  m_body_reach.assign(std::size_t(m_num_surface_bodies), 0.0);
  for (std::size_t k = 0; k < m_vd.size(); ++k) {
    const Index v = m_vd[k];
    const Index s = m_vd_slot[k];
    grow(m_body_box[s], cast<double>(x_t[v]));
    if constexpr (CCD) grow(m_body_box[s], cast<double>(x[v]));
    m_body_reach[s] = std::max(m_body_reach[s], double(m_tau[v]));
  }
  for (Index s = 0; s < m_num_surface_bodies; ++s) inflate(m_body_box[s], m_body_reach[s]);
  for (const Collider& c : m_colliders) {
    if (c.triangles.empty() || c.num_vertices == 0 || !c.enabled) continue;
    Aabb box = none;
    for (Index k = c.vertex_offset; k < c.vertex_offset + c.num_vertices; ++k) {
      grow(box, cast<double>(m_col_x0[k]));
      if constexpr (CCD) grow(box, cast<double>(m_col_x1[k]));
    }
    inflate(box, double(m_tau[m_nv + c.vertex_offset]));
    for (const Aabb& b : m_body_box)
      if (overlaps(box, b)) return true;
  }
  return false;
}

template <typename Real>
void ContactSet<Real>::sort_pairs(std::vector<IndexPair>& pairs, Index num_keys) {
  // Counting sort on the first index (linear), then the short runs of equal first index on
  // the second: lexicographic order, whatever order the broad phase produced.
  m_sort_count.assign(std::size_t(num_keys) + 1, 0);
  for (const auto& p : pairs) ++m_sort_count[p[0] + 1];
  for (Index k = 0; k < num_keys; ++k) m_sort_count[k + 1] += m_sort_count[k];
  m_sort_tmp.resize(pairs.size());
  for (const auto& p : pairs) m_sort_tmp[m_sort_count[p[0]]++] = p;
  // m_sort_count[k] is now the end of run k
  Index begin = 0;
  for (Index k = 0; k < num_keys; ++k) {
    const Index end = m_sort_count[k];
    if (end - begin > 1)
      std::sort(m_sort_tmp.begin() + begin, m_sort_tmp.begin() + end,
                [](const IndexPair& a, const IndexPair& b) { return a[1] < b[1]; });
    begin = end;
  }
  pairs.swap(m_sort_tmp);
}

template <typename Real>
void ContactSet<Real>::build_incidence() {
  // One pass over the contacts into (vertex, contact, local) triples, then a counting sort by
  // vertex: each vertex's entries in contact order.
  m_inc_tmp.clear();
  m_referenced.assign(std::size_t(m_nv), 0);
  for (std::size_t ci = 0; ci < m_contacts.size(); ++ci) {
    const auto& c = m_contacts[ci];
    if (c.covered) continue;
    for (int q = 0; q < 4; ++q)
      if (c.v[q] < m_nv) {
        m_referenced[c.v[q]] = 1;
        if (c.w[q] != Real(0)) m_inc_tmp.push_back({c.v[q], Index(ci), Index(q)});
      }
  }
  m_inc_first.assign(std::size_t(m_nv) + 1, 0);
  for (const auto& e : m_inc_tmp) ++m_inc_first[e[0] + 1];
  for (Index v = 0; v < m_nv; ++v) m_inc_first[v + 1] += m_inc_first[v];
  m_inc.resize(m_inc_tmp.size());
  m_sort_count.assign(m_inc_first.begin(), m_inc_first.end() - 1);
  for (const auto& e : m_inc_tmp) m_inc[m_sort_count[e[0]]++] = {e[1], e[2]};
  m_contact_vertices.clear();
  for (Index v = 0; v < m_nv; ++v)
    if (m_referenced[v]) m_contact_vertices.push_back(v);
}

template <typename Real>
void ContactSet<Real>::detect_dcd(std::span<const Vec3> x_t, Real h) {
  check_positions(x_t, "detect_dcd");
  detect<false>(x_t, x_t, h);
  snapshot(x_t);
  refresh_bounds_full(x_t);  // every bound at x^t (§14), never the incremental refresh
}

template <typename Real>
void ContactSet<Real>::detect_ccd(std::span<const Vec3> x_t, std::span<const Vec3> x, Real h) {
  check_positions(x_t, "detect_ccd");
  check_positions(x, "detect_ccd");
  detect<true>(x_t, x, h);
  snapshot(x);
}

}  // namespace vbd
