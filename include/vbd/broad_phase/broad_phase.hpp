/// \file
/// Broad phase: which axis-aligned boxes of a set overlap each other, or overlap the boxes of
/// a second set. The contact module (vbd/contact/contact_set.hpp) keeps one BroadPhase per
/// primitive set (vertices, edges, triangles of the deformable surface and of the colliders)
/// and asks it for candidate pairs; the exact tests follow in the narrow phase.
///
/// This is the library's own interface: no third-party type appears here. Implementations:
///   brute_force      all pairs, O(n m): the reference for tests
///   sweep_and_prune  sort on x, sweep the overlapping x-intervals: no dependency, the default
///                    when vbd is built without FCL
///   fcl              FCL's DynamicAABBTreeCollisionManager<double> (src/broad_phase_fcl.cpp,
///                    only with VBD_WITH_FCL): a dynamic AABB tree, refitted (not rebuilt) when
///                    the boxes move and their count stays the same
/// All give the same pair sets (tests/contact/test_broad_phase.cpp); the order of the pairs
/// they append is unspecified, so callers that need determinism sort them.
///
/// A coarse virtual interface: one call per detection and set, never per pair.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "vbd/core/types.hpp"

namespace vbd {

/// Closed axis-aligned box [lo, hi]: boxes that touch overlap (FCL's convention too). A box
/// with a non-finite coordinate is stored as empty and overlaps nothing.
struct Aabb {
  /// Lower and upper corners, m (lo ≤ hi per axis for a non-empty box).
  ///@{
  Vec3d lo, hi;
  ///@}
};

/// Whether the closed boxes share a point (touching counts). Expects finite boxes with lo ≤ hi
/// or the empty box [+inf, −inf], which overlaps nothing (a NaN coordinate reads as overlap).
inline bool overlaps(const Aabb& a, const Aabb& b) {
  for (int k = 0; k < 3; ++k)
    if (a.lo[k] > b.hi[k] || b.lo[k] > a.hi[k]) return false;
  return true;
}

/// A candidate pair of primitive indices: (i, j) into one set, or into two sets.
using IndexPair = std::array<Index, 2>;

/// A broad-phase implementation (see the top of this file).
enum class BroadPhaseKind : std::uint8_t {
  automatic,        ///< fcl when vbd was built with VBD_WITH_FCL, sweep_and_prune otherwise
  brute_force,      ///< every pair tested: O(n m)
  sweep_and_prune,  ///< sorted on lo.x, then a sweep: O(n log n + pairs overlapping in x)
  fcl,              ///< FCL dynamic AABB tree (VBD_WITH_FCL only)
};

/// The enumerator's name: "automatic", "brute_force", "sweep_and_prune" or "fcl"
/// ("unknown" for any other value).
const char* to_string(BroadPhaseKind kind);

/// The candidate pairs of one primitive set: boxes set once per detection, then queried
/// against themselves or another set of the same kind. Made by make_broad_phase.
class BroadPhase {
 public:
  virtual ~BroadPhase() = default;

  /// The implementation (never `automatic`).
  virtual BroadPhaseKind kind() const = 0;

  /// Sets the boxes (#boxes; box i is primitive i). With as many boxes as the previous call
  /// the structure is updated in place (FCL: refit and incremental rebalance); otherwise it
  /// is rebuilt.
  virtual void set_boxes(std::span<const Aabb> boxes) = 0;
  /// Number of boxes of the last set_boxes call (0 before any).
  virtual std::size_t size() const = 0;

  /// Appends (i, j), i < j, for every pair of overlapping boxes of this set.
  virtual void self_pairs(std::vector<IndexPair>& out) const = 0;

  /// Appends (i, j) for every box i of this set that overlaps box j of `other`. `other` must
  /// be of the same kind() (InvalidInput otherwise); it may be this object.
  virtual void pairs_with(const BroadPhase& other, std::vector<IndexPair>& out) const = 0;
};

/// Whether `kind` can be made in this build (fcl needs VBD_WITH_FCL; automatic always can).
bool broad_phase_available(BroadPhaseKind kind);

/// A new, empty broad phase. Throws InvalidInput for a kind this build lacks.
std::unique_ptr<BroadPhase> make_broad_phase(BroadPhaseKind kind = BroadPhaseKind::automatic);

}  // namespace vbd
