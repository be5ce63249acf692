/// \file
/// Per-type traits of the element types (energy/concept.hpp), read where the library needs to
/// know more than an energy: which elements bound a body for mesh contacts, and how nearly
/// incompressible a solid element is. A type states them as optional static members; a type
/// that states none (a tether, a user-defined potential) is simply not part of either.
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
#pragma once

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
