/// \file
/// Run-time choice of the instruction set of the solver's hot loops (docs/method.md §18).
///
/// A portable build compiles for the baseline x86-64 (SSE2), where the sweep's element loops
/// run two doubles or four floats at a time and without fused multiply-adds. On x86-64 Linux
/// with GCC the sweep is compiled a second time for AVX2 + FMA (the x86-64-v3 class:
/// Haswell and later, Zen and later), and each sweep takes that copy when the CPU has those
/// instructions. The copy is the same source with everything it calls inlined into it, so
/// the physics is written once.
///
/// The two copies round differently (fused multiply-adds, the order of the vector sums), so
/// their results agree closely but not bit for bit. Within one level a run is bit-identical
/// whatever the thread count. A program that must give the same bits on every machine (lock
/// step networking, regression baselines) selects SimdLevel::generic: `set_simd_level` or the
/// environment variable `VBD_SIMD=generic`.
#pragma once

#include <optional>
#include <string_view>

#include "vbd/config.hpp"
#include "vbd/core/macros.hpp"

/// \def VBD_HAVE_SIMD_DISPATCH
/// 1 where this compiler and target get the AVX2 copy of the sweep (x86-64 Linux with GCC, not
/// device code, and the CMake option VBD_SIMD_DISPATCH on), else 0. Not with Clang: its
/// `flatten` inlines one level of calls only, so its copy would still call the generic update.
#if VBD_SIMD_DISPATCH && defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__CUDACC__) && !defined(_WIN32)
#define VBD_HAVE_SIMD_DISPATCH 1
#else
#define VBD_HAVE_SIMD_DISPATCH 0
#endif

namespace vbd {

/// The instruction sets the hot loops can be run with.
enum class SimdLevel : unsigned char {
  generic,  ///< what the library was compiled for (baseline x86-64 in a portable build)
  avx2,     ///< AVX2 and FMA (x86-64-v3)
};

/// The name of a level: "generic" or "avx2".
const char* to_string(SimdLevel level) noexcept;
/// The level named `name` ("generic", "avx2"); empty for any other string.
std::optional<SimdLevel> parse_simd_level(std::string_view name) noexcept;
/// The best level both this build and this CPU support.
SimdLevel supported_simd_level() noexcept;
/// The level the solvers use now. At the first call it is taken from the environment variable
/// `VBD_SIMD` when set, else supported_simd_level(). Throws InvalidInput when `VBD_SIMD` names
/// no level, or one this build or CPU lacks (the message names the variable, its value and
/// what is accepted).
SimdLevel simd_level();
/// Makes every solver use `level` from its next sweep on. Throws InvalidInput when this build
/// or CPU lacks it. Thread-safe; the solvers read it once per sweep, per reduction and per
/// update_vertex call, never inside a parallel loop.
void set_simd_level(SimdLevel level);

/// Sets a level for its lifetime and restores the one before (a deterministic section, a
/// test). Throws as set_simd_level, and as simd_level() when `VBD_SIMD` is bad.
class ScopedSimdLevel {
 public:
  /// Makes `level` current (set_simd_level).
  explicit ScopedSimdLevel(SimdLevel level) : m_saved(simd_level()) { set_simd_level(level); }
  /// Restores the level that was current at construction.
  ~ScopedSimdLevel() { set_simd_level(m_saved); }
  ScopedSimdLevel(const ScopedSimdLevel&) = delete;
  ScopedSimdLevel& operator=(const ScopedSimdLevel&) = delete;

 private:
  SimdLevel m_saved;
};

namespace detail {

#if VBD_HAVE_SIMD_DISPATCH
/// Runs f() compiled for AVX2 + FMA, with every call inside it inlined (flatten) so that the
/// whole computation takes those instructions. Only called where the CPU has them.
template <typename F>
__attribute__((target("avx2,fma"), flatten)) void run_avx2(F& f) {
  f();
}
#endif

/// Runs f() with the instruction set `level`: the AVX2 copy where there is one and `level`
/// asks for it, else f() as compiled.
template <typename F>
VBD_FORCE_INLINE void run_simd(SimdLevel level, F&& f) {
#if VBD_HAVE_SIMD_DISPATCH
  if (level == SimdLevel::avx2) {
    run_avx2(f);
    return;
  }
#else
  (void)level;
#endif
  f();
}

}  // namespace detail
}  // namespace vbd
