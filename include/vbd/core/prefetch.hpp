/// \file
/// Software prefetch hints for the sweep's record streams.
#pragma once

#include <cstddef>
#include <cstdint>

#include "vbd/core/macros.hpp"

namespace vbd::detail {

/// Software prefetch of the two cache lines starting `ahead` bytes past p. For streams of
/// vertex-centric records read in storage order: on meshes whose records far exceed the caches
/// the hardware prefetcher does not keep ahead of the sweep, which then spends most of its time
/// waiting on memory (measured in bench_vertex_update, 97K-vertex tet box). A prefetch never
/// faults, so the target may lie past the array; the address is formed as an integer, so no
/// out-of-range pointer arises.
template <std::size_t ahead>
VBD_HD VBD_FORCE_INLINE void prefetch_ahead(const void* p) {
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__CUDA_ARCH__)
  const std::uintptr_t a = reinterpret_cast<std::uintptr_t>(p) + ahead;
  __builtin_prefetch(reinterpret_cast<const void*>(a));
  __builtin_prefetch(reinterpret_cast<const void*>(a + 64));
#else
  (void)p;
#endif
}

/// Prefetch the `bytes` bytes that follow [p, p + bytes) — e.g. the next vertex's records
/// when a vertex's records are about as long as the next one's.
VBD_HD VBD_FORCE_INLINE void prefetch_following(const void* p, std::size_t bytes) {
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__CUDA_ARCH__)
  const std::uintptr_t a = reinterpret_cast<std::uintptr_t>(p) + bytes;
  for (std::size_t o = 0; o < bytes; o += 64)
    __builtin_prefetch(reinterpret_cast<const void*>(a + o));
#else
  (void)p;
  (void)bytes;
#endif
}

}  // namespace vbd::detail
