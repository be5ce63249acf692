/// \file
/// The free vertices a step moves (docs/method.md §9, §13): the color groups of the sweep
/// (free_color_groups) and the free bodies of the rigid-mode correction (rigid_free_bodies).
#pragma once

#include <span>
#include <tuple>
#include <type_traits>
#include <vector>

#include "vbd/solver/model.hpp"
#include "vbd/solver/rigid_correction.hpp"

namespace vbd {
namespace detail {

/// The free vertices of each color (colors without one left out), in the model's coloring order:
/// the sweep's groups.
template <typename Real, typename Elements>
std::vector<std::vector<Index>> free_color_groups(const Model<Real, Elements>& model,
                                                  std::span<const VertexConstraint> cons) {
  std::vector<std::vector<Index>> groups;
  const auto& col = model.coloring();
  for (int c = 0; c < col.num_colors(); ++c) {
    std::vector<Index> g;
    for (Index v : col.group(c))
      if (cons[v] != VertexConstraint::fixed) g.push_back(v);
    if (!g.empty()) groups.push_back(std::move(g));
  }
  return groups;
}

/// The free bodies of the rigid-mode correction (docs/method.md §13): connected components of free
/// vertices. A body with an element whose energy a rigid motion changes (a tether to the world,
/// say: energy/traits.hpp) is not free, since the correction leaves elements out.
template <typename Real, typename Elements>
BodyPartition rigid_free_bodies(const Model<Real, Elements>& model,
                                std::span<const VertexConstraint> cons) {
  std::vector<unsigned char> anchored;
  std::apply(
      [&](const auto&... block) {
        (
            [&](const auto& b) {
              using E = typename std::remove_cvref_t<decltype(b)>::Type;
              if constexpr (!rigid_invariant<E>()) {
                if (b.empty()) return;
                anchored.resize(cons.size(), 0);
                for (const auto& e : b.elements)
                  for (int q = 0; q < E::VERTICES; ++q) anchored[e.v[q]] = 1;
              }
            }(block),
            ...);
      },
      model.blocks());
  return free_bodies(
      model.vertex_graph(),
      [&](Index v) {
        return cons[v] == VertexConstraint::free && (anchored.empty() || !anchored[v]);
      },
      std::span<const Real>(model.masses()));
}

}  // namespace detail
}  // namespace vbd
