/// \file
/// The small vertex-level types the model, the solver and the vertex kernel share: a vertex's
/// run-time constraint, an entry of the vertex → element incidence, and which element types
/// carry vertex-centric records. Plain data only, usable in host and device code.
#pragma once

#include <cstdint>

#include "vbd/core/types.hpp"

namespace vbd {

/// A vertex's constraint (docs/method.md §4): the Model's, then run-time state of the Solver.
/// `axis` is the vertex's unit line direction or plane normal (constraint_axes()).
enum class VertexConstraint : std::uint8_t {
  free,   ///< updated by the solver
  fixed,  ///< pinned or kinematic: never updated, follows set_kinematic_target
  line,   ///< moves along `axis` only (docs/method.md §4, bilateral linear subspace)
  plane,  ///< moves in the plane orthogonal to `axis` only
};

/// One entry of the vertex → element incidence of an ElementBlock: an element the vertex is in.
struct Incidence {
  Index element;  ///< index into the block's elements
  Index local;    ///< which of the element's vertices this vertex is
};

/// A half-open range [begin, end) of indices (a vertex's records in a block).
struct IndexRange {
  Index begin;  ///< first index of the range
  Index end;    ///< one past the last index (begin == end: empty)
};

/// Element types with a vertex-centric form (E::Local records, E::make_local and
/// E::accumulate_local, see neo_hookean_tet.hpp) that the sweep uses when it can.
template <typename E>
concept HasVertexLocal = requires { typename E::Local; };

namespace detail {
template <typename E>
struct LocalRecordOf {
  using type = Incidence;  ///< unused placeholder for types without a vertex-centric form
};
template <HasVertexLocal E>
struct LocalRecordOf<E> {
  using type = typename E::Local;
};
}  // namespace detail

}  // namespace vbd
