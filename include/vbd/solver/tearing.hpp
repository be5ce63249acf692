/// \file
/// Tearing (docs/method.md §8): the definitions of Model::has_tearing, Model::tear and the
/// topology edits it makes (remove an element, move an incidence entry, duplicate a vertex).
/// Included by model.hpp; the declarations are in the Model class.
///
/// Tearing removes over-stretched triangles (and the hinges that lose a wing) and splits
/// vertices whose remaining triangles fall into several fans; a duplicate inherits its
/// original's color, so the coloring stays valid without recoloring. Which types are the
/// triangles and which the hinges is their TEAR trait (energy/traits.hpp): the element list
/// is walked in order, no type is named.
#pragma once

#include <cstddef>
#include <tuple>
#include <utility>

#include "vbd/energy/traits.hpp"
#include "vbd/solver/model.hpp"

namespace vbd {

namespace detail {
/// Calls f(block) for the block at position `which` of blocks (a std::tuple).
template <typename Blocks, typename F>
void with_block(Blocks& blocks, int which, F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    ((int(I) == which ? void(f(std::get<I>(blocks))) : void()), ...);
  }(std::make_index_sequence<std::tuple_size_v<std::remove_const_t<Blocks>>>{});
}
}  // namespace detail

template <typename Real, typename Elements>
bool Model<Real, Elements>::has_tearing() const {
  if constexpr (!can_tear) {
    return false;
  } else {
    auto any = [](const auto& b) {
      using E = typename std::remove_cvref_t<decltype(b)>::Type;
      if constexpr (tear_role<E>() == TearRole::triangle) {
        for (auto t : b.tear_stretch)
          if (t > 0) return true;
      }
      return false;
    };
    return std::apply([&](const auto&... b) { return (any(b) || ...); }, m_blocks);
  }
}

/// Swap-remove of element idx: its entries leave its vertices' ranges, the last element moves
/// into its slot and its entries are renumbered.
template <typename Real, typename Elements>
template <typename B>
void Model<Real, Elements>::remove_element(B& b, Index idx) {
  using E = typename B::Type;
  auto drop = [&](Index v, Index element) {
    for (Index k = b.first[v]; k < b.last[v]; ++k)
      if (b.entries[k].element == element) {
        b.entries[k] = b.entries[b.last[v] - 1];
        --b.last[v];
        return;
      }
  };
  for (int q = 0; q < E::VERTICES; ++q) drop(b.elements[idx].v[q], idx);
  const Index back = Index(b.elements.size() - 1);
  if (idx != back) {
    b.elements[idx] = b.elements[back];
    if (!b.tear_stretch.empty()) b.tear_stretch[idx] = b.tear_stretch[back];
    for (int q = 0; q < E::VERTICES; ++q) {
      const Index v = b.elements[idx].v[q];
      for (Index k = b.first[v]; k < b.last[v]; ++k)
        if (b.entries[k].element == back) b.entries[k].element = idx;
    }
  }
  b.elements.pop_back();
  if (!b.tear_stretch.empty()) b.tear_stretch.pop_back();
}

/// Moves element's entry from vertex `from` to vertex `to` (whose range must be the last in
/// the entries array, so it can grow in place) and relabels the element.
template <typename Real, typename Elements>
template <typename B>
void Model<Real, Elements>::move_entry(B& b, Index from, Index to, Index element) {
  using E = typename B::Type;
  for (Index k = b.first[from]; k < b.last[from]; ++k)
    if (b.entries[k].element == element) {
      const Incidence inc = b.entries[k];
      b.entries[k] = b.entries[b.last[from] - 1];
      --b.last[from];
      if (b.last[to] != Index(b.entries.size())) {
        // Relocate `to`'s range to the end so it can grow.
        const Index n = b.last[to] - b.first[to];
        const Index start = Index(b.entries.size());
        for (Index j = 0; j < n; ++j) b.entries.push_back(b.entries[b.first[to] + j]);
        b.first[to] = start;
        b.last[to] = start + n;
      }
      b.entries.push_back(inc);
      ++b.last[to];
      for (int q = 0; q < E::VERTICES; ++q)
        if (b.elements[element].v[q] == from) b.elements[element].v[q] = to;
      return;
    }
}

template <typename Real, typename Elements>
Index Model<Real, Elements>::duplicate_vertex(Index v, double mass_share) {
  const Index d = num_vertices();
  m_X.push_back(m_X[v]);
  m_mass.push_back(Real(double(m_mass[v]) * mass_share));
  m_vertex_body.push_back(m_vertex_body[v]);
  m_mass[v] = Real(double(m_mass[v]) * (1.0 - mass_share));
  m_constraint.push_back(m_constraint[v]);
  m_axis.push_back(m_axis[v]);
  for (auto& g : m_groups)
    if (std::find(g.vertices.begin(), g.vertices.end(), v) != g.vertices.end())
      g.vertices.push_back(d);
  std::apply(
      [&](auto&... b) {
        ((b.first.push_back(Index(b.entries.size())), b.last.push_back(Index(b.entries.size()))), ...);
      },
      m_blocks);
  m_coloring.color.push_back(m_coloring.color[v]);
  return d;
}

template <typename Real, typename Elements>
template <typename OnSplit>
typename Model<Real, Elements>::TearResult Model<Real, Elements>::tear(std::span<const Vec3> x, OnSplit&& on_split) {
  TearResult out;
  if (!m_finalized) throw InvalidInput("tear: the model is not finalized");
  std::vector<Index> touched;
  // Triangles (as sorted vertex triples) removed, to find the hinges that used them.
  std::vector<std::array<Index, 3>> removed;
  // The triangle types (TEAR = triangle), in list order.
  auto tear_block = [&](auto& b) {
    using E = typename std::remove_reference_t<decltype(b)>::Type;
    if constexpr (tear_role<E>() == TearRole::triangle) {
      static_assert(TearableTriangle<E>,
                    "TEAR = triangle needs 3 vertices, max_stretch_squared and rest_area");
      if (b.tear_stretch.empty()) return;
      std::vector<Index> doomed;
      for (Index el = 0; el < Index(b.elements.size()); ++el) {
        const Real limit = b.tear_stretch[el];
        if (!(limit > 0)) continue;
        const auto& e = b.elements[el];
        const Vec3 xs[3] = {x[e.v[0]], x[e.v[1]], x[e.v[2]]};
        const Real lmax = E::max_stretch_squared(e, xs);
        if (lmax > limit * limit) doomed.push_back(el);
      }
      for (auto it = doomed.rbegin(); it != doomed.rend(); ++it) {
        std::array<Index, 3> t{b.elements[*it].v[0], b.elements[*it].v[1], b.elements[*it].v[2]};
        for (Index v : t) touched.push_back(v);
        std::sort(t.begin(), t.end());
        removed.push_back(t);
        remove_element(b, *it);
        ++out.torn_elements;
      }
    }
  };
  std::apply([&](auto&... b) { (tear_block(b), ...); }, m_blocks);
  if (out.torn_elements == 0) return out;

  auto sorted3 = [](Index a, Index b, Index c) {
    std::array<Index, 3> t{a, b, c};
    std::sort(t.begin(), t.end());
    return t;
  };
  // Hinges (TEAR = hinge) that lost a triangle.
  std::sort(removed.begin(), removed.end());
  auto drop_hinges = [&](auto& hinges) {
    using E = typename std::remove_reference_t<decltype(hinges)>::Type;
    if constexpr (tear_role<E>() == TearRole::hinge) {
      static_assert(E::VERTICES == 4, "TEAR = hinge needs 4 vertices {v0, v1, v2, v3}");
      if (hinges.empty()) return;
      std::vector<Index> dead;
      for (const auto& t : removed)
        for (const Incidence inc : hinges.incident(t[0])) {
          const auto& h = hinges.elements[inc.element].v;
          if (sorted3(h[0], h[1], h[2]) == t || sorted3(h[0], h[1], h[3]) == t)
            dead.push_back(inc.element);
        }
      std::sort(dead.begin(), dead.end());
      dead.erase(std::unique(dead.begin(), dead.end()), dead.end());
      for (auto it = dead.rbegin(); it != dead.rend(); ++it) remove_element(hinges, *it);
      out.removed_hinges += Index(dead.size());
    }
  };
  std::apply([&](auto&... b) { (drop_hinges(b), ...); }, m_blocks);

  // Split vertices whose remaining triangles form several fans.
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  struct Tri {
    int block;  // the block's position in Elements
    Index element;
    Index v[3];
    double area;
  };
  for (Index v : touched) {
    std::vector<Tri> tris;
    auto gather = [&](auto& b, int which) {
      using E = typename std::remove_reference_t<decltype(b)>::Type;
      if constexpr (tear_role<E>() == TearRole::triangle) {
        for (const Incidence inc : b.incident(v)) {
          const auto& e = b.elements[inc.element];
          tris.push_back({which, inc.element, {e.v[0], e.v[1], e.v[2]}, E::rest_area(e)});
        }
      }
    };
    int which = 0;  // the block's position in Elements (the comma fold runs left to right)
    std::apply([&](auto&... b) { (gather(b, which++), ...); }, m_blocks);
    std::sort(tris.begin(), tris.end(), [](const Tri& p, const Tri& q) {
      return p.block != q.block ? p.block < q.block : p.element < q.element;
    });
    // Union–find over the fan: triangles sharing an edge through v are connected.
    std::vector<int> parent(tris.size());
    for (std::size_t k = 0; k < tris.size(); ++k) parent[k] = int(k);
    auto find = [&](int k) {
      while (parent[k] != k) k = parent[k] = parent[parent[k]];
      return k;
    };
    for (std::size_t p = 0; p < tris.size(); ++p)
      for (std::size_t q = p + 1; q < tris.size(); ++q) {
        int shared = 0;
        for (Index a : tris[p].v)
          for (Index b : tris[q].v) shared += (a == b && a != v);
        if (shared > 0) parent[find(int(p))] = find(int(q));
      }
    std::vector<int> comp(tris.size());
    std::vector<int> roots;
    for (std::size_t k = 0; k < tris.size(); ++k) {
      const int r = find(int(k));
      auto it = std::find(roots.begin(), roots.end(), r);
      comp[k] = int(it - roots.begin());
      if (it == roots.end()) roots.push_back(r);
    }
    if (roots.size() <= 1) continue;
    double total_area = 0;
    for (const auto& t : tris) total_area += t.area;
    for (int c = 1; c < int(roots.size()); ++c) {
      double area = 0;
      for (std::size_t k = 0; k < tris.size(); ++k)
        if (comp[k] == c) area += tris[k].area;
      // Share of what v still holds: the fans left after this one keep theirs.
      double remaining = 0;
      for (std::size_t k = 0; k < tris.size(); ++k)
        if (comp[k] == 0 || comp[k] >= c) remaining += tris[k].area;
      const double share = remaining > 0 ? area / remaining : 0.0;
      const Index d = duplicate_vertex(v, share);
      ++out.new_vertices;
      on_split(v, d);
      for (std::size_t k = 0; k < tris.size(); ++k) {
        if (comp[k] != c) continue;
        detail::with_block(m_blocks, tris[k].block, [&](auto& b) {
          using E = typename std::remove_reference_t<decltype(b)>::Type;
          if constexpr (tear_role<E>() == TearRole::triangle) move_entry(b, v, d, tris[k].element);
        });
      }
      // Hinges at v follow the triangle of theirs that contains v.
      auto move_hinges = [&](auto& hinges) {
        using E = typename std::remove_reference_t<decltype(hinges)>::Type;
        if constexpr (tear_role<E>() == TearRole::hinge) {
          if (hinges.empty()) return;
          std::vector<Index> moving;
          for (const Incidence inc : hinges.incident(v)) {
            const auto& h = hinges.elements[inc.element].v;
            const std::array<Index, 3> t1 = sorted3(h[0], h[1], h[2]), t2 = sorted3(h[0], h[1], h[3]);
            for (std::size_t k = 0; k < tris.size(); ++k) {
              if (comp[k] != c) continue;
              const auto tk = sorted3(tris[k].v[0], tris[k].v[1], tris[k].v[2]);
              if (tk == t1 || tk == t2) {
                moving.push_back(inc.element);
                break;
              }
            }
          }
          for (Index el : moving) move_entry(hinges, v, d, el);
        }
      };
      std::apply([&](auto&... b) { (move_hinges(b), ...); }, m_blocks);
      for (std::size_t k = 0; k < tris.size(); ++k)
        if (comp[k] == c)
          for (Index& q : tris[k].v)
            if (q == v) q = d;
    }
    (void)total_area;
  }
  // The coloring's groups and the graph follow the new vertices.
  {
    const int nc = m_coloring.num_colors();
    std::vector<Index> count(std::size_t(nc) + 1, 0);
    for (auto c : m_coloring.color) ++count[c + 1];
    for (int c = 0; c < nc; ++c) count[c + 1] += count[c];
    m_coloring.offsets = count;
    m_coloring.vertices.assign(m_coloring.color.size(), 0);
    for (Index i = 0; i < num_vertices(); ++i) m_coloring.vertices[count[m_coloring.color[i]]++] = i;
  }
  m_graph = build_vertex_graph();
  // The vertex-centric records follow the edited elements and the grown coloring.
  std::apply([&](auto&... block) { (build_local(block), ...); }, m_blocks);
  return out;
}

}  // namespace vbd
