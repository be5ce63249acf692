/// \file
/// The surface of a model (docs/method.md §5, and §1 "Drag per body" for its areas): the
/// collidable triangles and bodies for ContactSet::set_surface (collision_surface), one body's
/// triangles (body_surface) and each vertex's share of the area (surface_vertex_areas).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <span>
#include <tuple>
#include <type_traits>
#include <vector>

#include "vbd/solver/model.hpp"
#include "vbd/solver/queries.hpp"

namespace vbd {

/// The collidable surface of a model for ContactSet::set_surface: every element of the types
/// whose SURFACE trait is triangle (the membranes) and every boundary face of the elements of
/// the types whose SURFACE is tetrahedron (faces used by one tet, outward), types taken by
/// SURFACE_ORDER (energy/traits.hpp), and a body id per vertex (connected components of the
/// vertex graph).
template <typename Real, typename Elements>
void collision_surface(const Model<Real, Elements>& model, std::vector<std::array<Index, 3>>& triangles,
                       std::vector<Index>& body_of_vertex) {
  // The element types' SURFACE traits (energy/traits.hpp): triangles as they are, then the
  // boundary faces of all tetrahedra together.
  triangles.clear();
  TetMesh tets;
  tets.X.assign(std::size_t(model.num_vertices()), Vec3d::zero());
  auto gather = [&](const auto& b) {
    using E = typename std::remove_cvref_t<decltype(b)>::Type;
    if constexpr (surface_kind<E>() == SurfaceKind::triangle) {
      static_assert(E::VERTICES == 3, "a triangle surface element has 3 vertices");
      for (const auto& e : b.elements) triangles.push_back({e.v[0], e.v[1], e.v[2]});
    } else if constexpr (surface_kind<E>() == SurfaceKind::tetrahedron) {
      static_assert(E::VERTICES == 4, "a tetrahedron surface element has 4 vertices");
      for (const auto& e : b.elements) tets.tets.push_back({e.v[0], e.v[1], e.v[2], e.v[3]});
    }
  };
  // The types by their SURFACE_ORDER, ties in list order (the face order, and so the
  // contacts' order, follows it).
  std::apply(
      [&](const auto&... block) {
        std::array<int, sizeof...(block)> orders{
            surface_order<typename std::remove_cvref_t<decltype(block)>::Type>()...};
        std::sort(orders.begin(), orders.end());
        for (std::size_t k = 0; k < orders.size(); ++k) {
          if (k > 0 && orders[k] == orders[k - 1]) continue;
          (
              [&](const auto& b) {
                using E = typename std::remove_cvref_t<decltype(b)>::Type;
                if (surface_order<E>() == orders[k]) gather(b);
              }(block),
              ...);
        }
      },
      model.blocks());
  for (const auto& t : boundary_triangles(tets)) triangles.push_back(t);
  const Graph& g = model.vertex_graph();
  body_of_vertex.assign(std::size_t(model.num_vertices()), -1);
  Index bodies = 0;
  std::vector<Index> stack;
  for (Index s = 0; s < model.num_vertices(); ++s) {
    if (body_of_vertex[s] >= 0) continue;
    body_of_vertex[s] = bodies;
    stack.assign(1, s);
    while (!stack.empty()) {
      const Index v = stack.back();
      stack.pop_back();
      for (Index k = g.offsets[v]; k < g.offsets[v + 1]; ++k)
        if (body_of_vertex[g.adj[k]] < 0) {
          body_of_vertex[g.adj[k]] = bodies;
          stack.push_back(g.adj[k]);
        }
    }
    ++bodies;
  }
}

/// The surface of one body (Model::bodies()), or of the whole model for all_bodies: the
/// triangles of collision_surface() whose first vertex is the body's, in the same order
/// (model numbering; a triangle's vertices always share a body). Throws InvalidInput for a
/// body out of range.
template <typename Real, typename Elements>
std::vector<std::array<Index, 3>> body_surface(const Model<Real, Elements>& model,
                                               Index body = all_bodies) {
  detail::check_body(model, body, std::size_t(model.num_vertices()), std::size_t(-1),
                     "body_surface");
  std::vector<std::array<Index, 3>> all, out;
  std::vector<Index> components;
  collision_surface(model, all, components);
  if (body == all_bodies) return all;
  for (const auto& t : all)
    if (model.body_of_vertex()[t[0]] == body) out.push_back(t);
  return out;
}

/// Each vertex's share of the surface area at positions x (#num_vertices), m²: a third of
/// the area of every collision_surface() triangle at it, 0 for an interior or isolated
/// vertex. A cloth triangle counts once (one side). Throws InvalidInput for a wrong size.
template <typename Real, typename Elements>
std::vector<double> surface_vertex_areas(const Model<Real, Elements>& model,
                                         std::span<const Vec3T<Real>> x) {
  detail::check_body(model, all_bodies, x.size(), std::size_t(-1), "surface_vertex_areas");
  std::vector<double> area(x.size(), 0.0);
  for (const auto& t : body_surface(model)) {
    const Vec3d a = cast<double>(x[t[0]]), b = cast<double>(x[t[1]]), c = cast<double>(x[t[2]]);
    const double third = norm(cross(b - a, c - a)) / 6.0;
    for (int k = 0; k < 3; ++k) area[std::size_t(t[k])] += third;
  }
  return area;
}

}  // namespace vbd
