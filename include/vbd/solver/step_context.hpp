/// \file
/// The step context of the Solver's parallel loops (docs/method.md §9, "Threads"): the flags
/// each chunk of a loop records (ChunkFlags), the step's merge of them (StepFlags), and the
/// chunk sizing of a color's sweep (sweep_grain).
#pragma once

#include <algorithm>
#include <cstddef>
#include <limits>

#include "vbd/core/types.hpp"

namespace vbd {
namespace detail {

/// What the vertex updates of one chunk of a parallel loop found. Each chunk writes its own
/// slot and the slots are merged in chunk order after the loop: no atomics, and the same
/// counts for any executor.
struct alignas(64) ChunkFlags {
  Index bad_vertex = std::numeric_limits<Index>::max();  // lowest vertex with a non-finite update
  long long skipped = 0;                                 // singular updates skipped
  bool clamped = false;                                  // a vertex was clamped to the bound
};

/// Vertices per chunk of a color of n vertices swept by `workers` threads, chunks of at least
/// `min_chunk` vertices (SolverSettings::min_chunk_vertices). One thread: the color is one
/// chunk. Otherwise at most 8 chunks a worker, handed out to the threads one at a time (a
/// balanced loop, parallel.hpp): a color can hold a cheap body's vertices and a costly one's.
/// Chunks only split the work: a vertex's update is the same whatever the chunking.
inline std::size_t sweep_grain(std::size_t n, std::size_t workers, std::size_t min_chunk) {
  if (n == 0) return 1;
  if (workers <= 1) return n;
  const std::size_t chunks = std::min(8 * workers, std::max<std::size_t>(1, n / min_chunk));
  return (n + chunks - 1) / chunks;
}

/// The step context: the flags and counters of the current step (merged from the chunks).
struct StepFlags {
  Index bad_vertex = std::numeric_limits<Index>::max();
  long long skipped = 0;
  bool clamped = false;  ///< a vertex was clamped since the displacement bound's last refresh
  void merge(const ChunkFlags& c) {
    if (c.bad_vertex < bad_vertex) bad_vertex = c.bad_vertex;
    skipped += c.skipped;
    clamped = clamped || c.clamped;
  }
};

}  // namespace detail
}  // namespace vbd
