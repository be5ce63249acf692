#include "vbd/core/parallel.hpp"

#include "vbd/config.hpp"
#include "vbd/core/error.hpp"

#if VBD_WITH_OPENMP
#include <omp.h>
#endif

namespace vbd {

Executor Executor::callback(Run run, void* user, int concurrency) {
  if (!run) throw InvalidInput("Executor::callback: null run function");
  if (concurrency < 1)
    throw InvalidInput("Executor::callback: concurrency " + std::to_string(concurrency) +
                       ", expected >= 1");
  Executor e;
  e.m_kind = Kind::callback;
  e.m_run = run;
  e.m_user = user;
  e.m_concurrency = concurrency;
  return e;
}

int Executor::concurrency() const {
  switch (m_kind) {
    case Kind::openmp: return max_threads();
    case Kind::serial: return 1;
    case Kind::callback: return m_concurrency;
  }
  return 1;
}

void Executor::run(std::size_t count, Task task, void* ctx, bool balanced) const {
  if (count == 0) return;
  switch (m_kind) {
    case Kind::callback:
      if (count > 1) {
        m_run(m_user, count, task, ctx);
        return;
      }
      break;
    case Kind::openmp:
#if VBD_WITH_OPENMP
      if (count > 1 && omp_get_max_threads() > 1 && !omp_in_parallel()) {
        const long long nc = static_cast<long long>(count);
        if (balanced) {
#pragma omp parallel for schedule(dynamic, 1)
          for (long long c = 0; c < nc; ++c) task(ctx, static_cast<std::size_t>(c));
        } else {
#pragma omp parallel for schedule(static)
          for (long long c = 0; c < nc; ++c) task(ctx, static_cast<std::size_t>(c));
        }
        return;
      }
#endif
      break;
    case Kind::serial: break;
  }
  for (std::size_t c = 0; c < count; ++c) task(ctx, c);
}

namespace {
struct Chunked {
  ChunkFn fn;
  void* ctx;
  std::size_t n, grain;
};
}  // namespace

void parallel_for_chunks(const Executor& ex, std::size_t n, std::size_t grain, ChunkFn fn,
                         void* ctx, bool balanced) {
  if (n == 0) return;
  if (grain == 0) grain = 1;
  const std::size_t chunks = (n + grain - 1) / grain;
  Chunked c{fn, ctx, n, grain};
  ex.run(
      chunks,
      [](void* p, std::size_t k) {
        const Chunked& c = *static_cast<const Chunked*>(p);
        const std::size_t b = k * c.grain;
        const std::size_t e = b + c.grain < c.n ? b + c.grain : c.n;
        c.fn(c.ctx, b, e);
      },
      &c, balanced);
}

int max_threads() {
#if VBD_WITH_OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

void set_num_threads(int n) {
#if VBD_WITH_OPENMP
  if (n > 0) omp_set_num_threads(n);
#else
  (void)n;
#endif
}

}  // namespace vbd
