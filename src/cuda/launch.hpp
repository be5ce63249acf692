// The device backend's launch layer: every buffer, copy and loop of CudaSolver goes through
// here, so the same sources run on the CUDA device system (nvcc) and on Thrust's OpenMP
// system (a host compiler with THRUST_DEVICE_SYSTEM=THRUST_DEVICE_SYSTEM_OMP, as CI builds it).
//
//   Buffer<T>        a device array; grows only when asked (counted: device_allocations())
//   launch(n, f)     f(i) for i in [0, n), in parallel: thrust::for_each over a counting range
//   ChunkedSum       Σ terms[k] in chunks of vbd::reduction_grain(n) summed in order, the chunks
//                    summed in order on the host: the CPU Solver's chunked_sum, so sums agree
//                    bit for bit
//   Partials<T>      the same shape for any (term, merge); chunks of 1024 unless told (the
//                    rigid sums', RIGID_CHUNK)
//   atomic_*         the few order-independent flags a launch raises (min and add of integers)
//
// On CUDA the launches do not wait (thrust::cuda::par_nosync): work queues on the default stream
// and the host waits only where it reads a result back (a download, a reduction's partials).
//
// Reductions use preallocated chunk buffers rather than thrust::reduce, whose temporary storage
// would be a device allocation per call.
#pragma once

#include <thrust/copy.h>
#include <thrust/device_vector.h>
#include <thrust/execution_policy.h>
#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>

#if THRUST_DEVICE_SYSTEM == THRUST_DEVICE_SYSTEM_CUDA
#include <thrust/system/cuda/execution_policy.h>
#endif

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "vbd/core/macros.hpp"
#include "vbd/core/parallel.hpp"
#include "vbd/core/types.hpp"

namespace vbd::cuda::detail {

#if THRUST_DEVICE_SYSTEM == THRUST_DEVICE_SYSTEM_CUDA
inline auto policy() { return thrust::cuda::par_nosync; }
#else
inline auto policy() { return thrust::device; }
#endif

inline long long& allocation_counter() {
  static long long n = 0;
  return n;
}

template <typename T>
class Buffer {
 public:
  std::size_t size() const { return m_v.size(); }
  std::size_t bytes() const { return m_v.capacity() * sizeof(T); }
  T* data() { return thrust::raw_pointer_cast(m_v.data()); }
  const T* data() const { return thrust::raw_pointer_cast(m_v.data()); }
  // Sizes the buffer (contents unspecified when it grows); a new allocation is counted.
  void resize(std::size_t n) {
    if (n > m_v.capacity()) ++allocation_counter();
    m_v.resize(n);
  }
  // Host → device, resizing to the host array.
  void assign(std::span<const T> h) {
    resize(h.size());
    if (!h.empty()) thrust::copy(h.begin(), h.end(), m_v.begin());
  }
  void assign(const std::vector<T>& h) { assign(std::span<const T>(h)); }
  // Host → device into the buffer as it is (h.size() == size()).
  void upload(std::span<const T> h) {
    if (!h.empty()) thrust::copy(h.begin(), h.end(), m_v.begin());
  }
  void upload(const std::vector<T>& h) { upload(std::span<const T>(h)); }
  // One element each way, as a one-element copy (not through thrust::device_reference, whose
  // assignment binds a null execution policy: undefined behaviour that UBSan reports).
  void upload_one(std::size_t i, const T& value) {
    thrust::copy(&value, &value + 1, m_v.begin() + std::ptrdiff_t(i));
  }
  // Device → host, the first out.size() entries.
  void download(std::span<T> out) const {
    if (!out.empty()) thrust::copy(m_v.begin(), m_v.begin() + std::ptrdiff_t(out.size()), out.begin());
  }
  void download(std::vector<T>& out) const { download(std::span<T>(out)); }
  void download_one(std::size_t i, T& out) const {
    thrust::copy(m_v.begin() + std::ptrdiff_t(i), m_v.begin() + std::ptrdiff_t(i) + 1, &out);
  }
  // Device → device (resizing to o's size).
  void copy_from(const Buffer& o) {
    resize(o.size());
    if (o.size() > 0) thrust::copy(policy(), o.m_v.begin(), o.m_v.end(), m_v.begin());
  }
  void swap(Buffer& o) noexcept { m_v.swap(o.m_v); }
  friend void swap(Buffer& a, Buffer& b) noexcept { a.swap(b); }

 private:
  thrust::device_vector<T> m_v;
};

// f(i) for every i in [0, n), in parallel (queued on CUDA, done on return elsewhere).
template <typename F>
void launch(Index n, const F& f) {
  if (n <= 0) return;
  thrust::for_each(policy(), thrust::counting_iterator<Index>(0),
                   thrust::counting_iterator<Index>(n), f);
}

// Integer flags raised from inside a launch; the result does not depend on the order.
using Flag = unsigned long long;
VBD_HD inline Flag atomic_load(const Flag* p) {
#if defined(__CUDA_ARCH__)
  return *reinterpret_cast<const volatile Flag*>(p);
#else
  return std::atomic_ref<Flag>(*const_cast<Flag*>(p)).load(std::memory_order_relaxed);
#endif
}
VBD_HD inline void atomic_min(Flag* p, Flag v) {
#if defined(__CUDA_ARCH__)
  atomicMin(p, v);
#else
  std::atomic_ref<Flag> a(*p);
  Flag cur = a.load(std::memory_order_relaxed);
  while (v < cur && !a.compare_exchange_weak(cur, v, std::memory_order_relaxed)) {
  }
#endif
}
VBD_HD inline void atomic_add(Flag* p, Flag v) {
#if defined(__CUDA_ARCH__)
  atomicAdd(p, v);
#else
  std::atomic_ref<Flag>(*p).fetch_add(v, std::memory_order_relaxed);
#endif
}

// The rigid sums' grain (RIGID_CHUNK); the chunked sums take vbd::reduction_grain(n), which
// is at most this.
constexpr Index CHUNK = 1024;

template <typename T, typename Term, typename Merge>
struct ChunkReduceF {
  Term term;
  Merge merge;
  T init;
  Index n;
  Index grain;
  T* out;
  VBD_HD void operator()(Index c) const {
    const Index b = c * grain, e = b + grain < n ? b + grain : n;
    T s = init;
    for (Index k = b; k < e; ++k) s = merge(s, term(k));
    out[c] = s;
  }
};

// Per-chunk partial results of type T, preallocated for up to `max_terms` terms.
template <typename T>
class Partials {
 public:
  void reserve(std::size_t max_terms) {
    // reduction_grain gives at most 16 chunks below 16,384 terms, n / CHUNK from there on.
    const std::size_t chunks = std::max<std::size_t>(16, (max_terms + CHUNK - 1) / CHUNK);
    m_dev.resize(chunks > 0 ? chunks : 1);
    m_host.resize(m_dev.size());
  }
  std::size_t bytes() const { return m_dev.bytes(); }
  // merge over k in [0, n) of term(k): in chunks of `grain` (each from init, in order), then
  // the chunks in order on the host.
  template <typename Term, typename Merge>
  T reduce(Index n, const Term& term, const Merge& merge, T init, Index grain = CHUNK) {
    if (n <= 0) return init;
    if (grain < 1) grain = 1;
    const Index chunks = (n + grain - 1) / grain;
    if (std::size_t(chunks) > m_dev.size()) {
      m_dev.resize(std::size_t(chunks));
      m_host.resize(std::size_t(chunks));
    }
    launch(chunks, ChunkReduceF<T, Term, Merge>{term, merge, init, n, grain, m_dev.data()});
    m_dev.download(std::span<T>(m_host.data(), std::size_t(chunks)));
    T total = init;
    for (Index c = 0; c < chunks; ++c) total = merge(total, m_host[std::size_t(c)]);
    return total;
  }

 private:
  Buffer<T> m_dev;
  std::vector<T> m_host;
};

struct ReadDouble {
  const double* a;
  VBD_HD double operator()(Index k) const { return a[k]; }
};
struct Plus {
  template <typename T>
  VBD_HD T operator()(const T& a, const T& b) const { return a + b; }
};
struct ReadByte {
  const unsigned char* a;
  VBD_HD long long operator()(Index k) const { return a[k]; }
};

// Σ terms[0..n) as Solver::chunked_sum adds them.
class ChunkedSum {
 public:
  void reserve(std::size_t max_terms) { m_p.reserve(max_terms); }
  std::size_t bytes() const { return m_p.bytes(); }
  double operator()(const double* terms, Index n) {
    return m_p.reduce(n, ReadDouble{terms}, Plus{}, 0.0, Index(vbd::reduction_grain(std::size_t(n))));
  }

 private:
  Partials<double> m_p;
};

}  // namespace vbd::cuda::detail
