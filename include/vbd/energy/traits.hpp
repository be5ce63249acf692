/// \file
/// Per-type traits of the element types (energy/concept.hpp), read where the library needs to
/// know more than an energy: which elements bound a body for mesh contacts, how nearly
/// incompressible a solid element is, whether the rigid-mode correction may leave it out, and
/// what tearing does with it. A type states them as optional static members; a type that
/// states none (a tether, a user-defined potential) is simply not part of any of these.
///
///   static constexpr SurfaceKind SURFACE       triangle: each element is a collidable surface
///                                              triangle (v[0], v[1], v[2]); tetrahedron: the
///                                              faces no other element of the kind shares are
///   static double lame_ratio(const Element&)   λ/μ of the material (StepReport's
///                                              near_incompressible flag, docs/method.md §15)
///   static constexpr bool RIGID_INVARIANT      the energy does not change under a rigid motion
///                                              of its vertices (every elastic energy): the
///                                              rigid-mode correction (§13) may then leave it
///                                              out. Unstated means false, the safe answer for
///                                              a potential anchored to the world: a body with
///                                              such an element gets no rigid correction.
///   static constexpr int SURFACE_ORDER         where the type's elements come among the types
///                                              of its SURFACE kind in collision_surface:
///                                              lower first, ties in list order; 0 unstated
///   static constexpr TearRole TEAR             what tearing (docs/method.md §8) does with the
///                                              elements: triangle: torn when over-stretched
///                                              (with the hooks below), and their vertices
///                                              split into fans; hinge: removed when a wing is
///                                              torn, moved with a wing on a split. Unstated
///                                              means none: never torn, never moved
///   static Real max_stretch_squared(const Element&, const Vec3* x)
///                                              TEAR = triangle: the square of the largest
///                                              principal stretch at x, compared with the
///                                              element's tear_stretch squared
///   static double rest_area(const Element&)    TEAR = triangle: the rest area, which shares a
///                                              split vertex's mass among its fans
#pragma once

#include <concepts>

namespace vbd {

/// What an element type's elements are of a body's collidable surface (the SURFACE trait):
/// nothing, one triangle each, or the unshared faces of the tetrahedra.
enum class SurfaceKind { none, triangle, tetrahedron };

/// E::SURFACE where E states it, else SurfaceKind::none.
template <typename E>
constexpr SurfaceKind surface_kind() {
  if constexpr (requires { E::SURFACE; }) return E::SURFACE;
  else return SurfaceKind::none;
}

/// E::SURFACE_ORDER where E states it, else 0.
template <typename E>
constexpr int surface_order() {
  if constexpr (requires { E::SURFACE_ORDER; }) return E::SURFACE_ORDER;
  else return 0;
}

/// What tearing does with an element type's elements (the TEAR trait): nothing, tear them as
/// triangles (v[0], v[1], v[2]), or treat them as hinges {v0, v1, v2, v3} whose wings are the
/// triangles (v0, v1, v2) and (v0, v1, v3).
enum class TearRole { none, triangle, hinge };

/// E::TEAR where E states it, else TearRole::none.
template <typename E>
constexpr TearRole tear_role() {
  if constexpr (requires { E::TEAR; }) return E::TEAR;
  else return TearRole::none;
}

/// A type tearing can tear (TEAR = triangle): three vertices and the two hooks of the file
/// comment.
template <typename E>
concept TearableTriangle =
    tear_role<E>() == TearRole::triangle && E::VERTICES == 3 &&
    requires(const typename E::Element& e, const typename E::Vec3* x) {
      { E::max_stretch_squared(e, x) } -> std::convertible_to<typename E::Real>;
      { E::rest_area(e) } -> std::convertible_to<double>;
    };

/// E::RIGID_INVARIANT where E states it, else false.
template <typename E>
constexpr bool rigid_invariant() {
  if constexpr (requires { E::RIGID_INVARIANT; }) return E::RIGID_INVARIANT;
  else return false;
}

/// E states lame_ratio(const Element&) (the file comment).
template <typename E>
concept HasLameRatio = requires(const typename E::Element& e) {
  { E::lame_ratio(e) };
};

}  // namespace vbd
