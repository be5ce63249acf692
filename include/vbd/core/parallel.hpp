/// \file
/// The one place the library's parallel loops go through: an Executor runs a loop's chunks.
///
/// A loop over [0, n) is split into chunks of `grain` items. A sum's chunks depend on n alone
/// (reduction_grain), never on the executor or the number of threads, and per-chunk partial
/// results are combined in chunk order, so every executor gives the same bits. The executors:
///   Executor::openmp()    OpenMP threads (the default; serial in a build without OpenMP)
///   Executor::serial()    the calling thread, chunk after chunk
///   Executor::callback()  a host engine's task system: it is handed the number of chunks and a
///                         function to call for each, and returns when all have run
/// The call costs one indirect call per chunk, never per element. The OpenMP pragmas live in
/// src/parallel.cpp.
#pragma once

#include <cstddef>
#include <type_traits>
#include <utility>

namespace vbd {

/// Runs the chunks of a loop: on OpenMP threads, on the calling thread, or through a host
/// engine's task system (see the top of this file). Cheap to copy; a callback executor keeps
/// `user` as a plain pointer, which the caller keeps valid while the executor is in use.
class Executor {
 public:
  /// Runs chunk k of a loop.
  using Task = void (*)(void* ctx, std::size_t chunk);
  /// A task system: must call task(ctx, k) exactly once for every k in [0, count), in any order
  /// and on any of its threads, and return when all of those calls have returned.
  using Run = void (*)(void* user, std::size_t count, Task task, void* ctx);

  /// Which executor: openmp(), serial() or callback().
  enum class Kind : unsigned char { openmp, serial, callback };

  Executor() = default;  ///< OpenMP
  /// OpenMP threads, the default. Serial in a build without OpenMP, with one OpenMP thread,
  /// and when called inside an OpenMP parallel region.
  static Executor openmp() { return Executor(); }
  /// The calling thread, chunk after chunk in order.
  static Executor serial() {
    Executor e;
    e.m_kind = Kind::serial;
    return e;
  }
  /// `concurrency`: how many chunks the task system runs at once (>= 1). It sizes the chunks
  /// of the vertex sweeps (more, smaller chunks for more workers) and never changes a result.
  static Executor callback(Run run, void* user, int concurrency);

  /// Which executor this is.
  Kind kind() const { return m_kind; }
  /// Workers that run chunks at once: OpenMP's thread count, 1, or the callback's concurrency.
  int concurrency() const;
  /// Runs task(ctx, k) for every k in [0, count) and returns when all are done. `balanced`:
  /// the chunks may cost very different times (a color holding a cheap and a costly body), so
  /// OpenMP hands them out one at a time to whichever thread is free, instead of in equal
  /// contiguous shares; either way every chunk runs once, and no result depends on which
  /// thread ran it.
  void run(std::size_t count, Task task, void* ctx, bool balanced = false) const;

 private:
  Kind m_kind = Kind::openmp;
  Run m_run = nullptr;
  void* m_user = nullptr;
  int m_concurrency = 1;
};

/// One chunk of a loop: processes items [begin, end); ctx is the caller's state.
using ChunkFn = void (*)(void* ctx, std::size_t begin, std::size_t end);
/// Calls fn(ctx, begin, end) over [0, n) split in chunks of at most `grain` items, through ex.
/// A grain of 0 counts as 1. Returns when every chunk is done.
/// `balanced` as in Executor::run.
void parallel_for_chunks(const Executor& ex, std::size_t n, std::size_t grain, ChunkFn fn,
                         void* ctx, bool balanced = false);

/// The same for a callable: body(begin, end) for each chunk, run concurrently on distinct
/// chunks (so body must be safe to call from several threads at once); body is not copied.
/// `balanced` as in Executor::run.
template <typename Body>
void parallel_for(const Executor& ex, std::size_t n, std::size_t grain, Body&& body,
                  bool balanced = false) {
  using B = std::remove_reference_t<Body>;
  parallel_for_chunks(
      ex, n, grain,
      [](void* ctx, std::size_t b, std::size_t e) { (*static_cast<B*>(ctx))(b, e); },
      const_cast<void*>(static_cast<const void*>(&body)), balanced);
}
/// The same on OpenMP (code without an executor of its own).
template <typename Body>
void parallel_for(std::size_t n, std::size_t grain, Body&& body) {
  parallel_for(Executor(), n, grain, std::forward<Body>(body));
}

/// Items per chunk of a sum over n items: the solver's chunked sums (residual, energies) and
/// the device backend's reductions of the same quantities. 1024 from 16,384 items on; from 256
/// to 16,384, n/16 rounded up (at least 64), so that a small mesh's sums still split over the
/// threads; below 256 one chunk (a parallel loop would cost more than such a sum). It depends
/// on n alone: the same chunks, so the same bits, for every executor and thread count.
constexpr std::size_t reduction_grain(std::size_t n) {
  constexpr std::size_t big = 1024, parts = 16, least = 64, serial_below = 256;
  if (n >= big * parts) return big;
  if (n < serial_below) return n > 0 ? n : 1;
  const std::size_t g = (n + parts - 1) / parts;
  return g < least ? least : g;
}

/// Number of worker threads OpenMP uses (1 without OpenMP).
int max_threads();
/// Sets the number of OpenMP worker threads (ignored for n < 1 and without OpenMP).
void set_num_threads(int n);

}  // namespace vbd
