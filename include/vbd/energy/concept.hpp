/// \file
/// The compile-time interface every force element satisfies.
///
/// A force element type E is a struct of static functions over E::Element, a POD record holding
/// the element's vertex indices, its precomputed rest data and its material parameters. The
/// solver gathers the element's vertex positions into a local array `x` (E::VERTICES entries)
/// and calls, per incident vertex:
///
///   E::accumulate<PROJECT>(e, x, i, f, H)   adds −∂E/∂x_i to f and ∂²E/∂x_i² to H
///                                           (PROJECT: the block made PSD, analytically where
///                                           the element allows it)
///
/// and, for line search, error measurement and reference solvers:
///
///   E::energy(e, x)                         the element's energy
///   E::gradient(e, x, g)                    g[k] = ∂E/∂x_k, k < VERTICES
///   E::hessian_block(e, x, i, j, Hij)       Hij = ∂²E/∂x_i∂x_j (3×3)
///   E::damping(e, x, i, d, Kd, Kii)         Kd = Σ_j K⁺_ij d_j and Kii = K⁺_ii, where K⁺ is
///                                           a PSD part of the element Hessian that vanishes on
///                                           rigid translations (Rayleigh damping, docs/method.md §3:
///                                           PSD so damping never injects energy, translation
///                                           free so a rigid fall is not slowed)
///
/// Optionally, a vertex-centric form the sweep prefers (model.hpp: HasVertexLocal): a record
/// E::Local per (vertex, incident element) with the rest data that vertex needs, built once by
/// E::make_local(e, i), and E::accumulate_local<PROJECT>(local, x_i, x, f, H) adding the same
/// block as accumulate() (H a SymMat3T) from the global positions x. The model stores the
/// records contiguously in sweep order. Its DAMPED form, accumulate_local<PROJECT, true>(...,
/// damp), adds the damping terms too (records.hpp: RecordDamping, accumulate_records).
///
/// Nothing here is virtual or allocates; all of it is VBD_HD so the CUDA backend can share it.
#pragma once

#include <concepts>

#include "vbd/core/types.hpp"

namespace vbd {

/// The required part of the interface above, checked at compile time.
template <typename E>
concept ForceElement = requires(const typename E::Element& e, const Vec3T<typename E::Real>* x,
                                Vec3T<typename E::Real>* g, Vec3T<typename E::Real>& f,
                                Mat3T<typename E::Real>& H) {
  { E::VERTICES } -> std::convertible_to<int>;
  { E::NAME } -> std::convertible_to<const char*>;
  { E::energy(e, x) } -> std::same_as<typename E::Real>;
  { E::gradient(e, x, g) };
  { E::hessian_block(e, x, 0, 0, H) };
  { E::damping(e, x, 0, x, f, H) };
  { E::template accumulate<false>(e, x, 0, f, H) };
  { E::template accumulate<true>(e, x, 0, f, H) };
  { e.v[0] } -> std::convertible_to<Index>;
  { e.k_d } -> std::convertible_to<typename E::Real>;
};

}  // namespace vbd
