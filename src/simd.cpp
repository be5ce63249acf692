// The run-time choice of the hot loops' instruction set (vbd/core/simd.hpp).
#include "vbd/core/simd.hpp"

#include <atomic>
#include <cstdlib>
#include <string>

#include "vbd/core/error.hpp"

namespace vbd {

const char* to_string(SimdLevel level) noexcept {
  switch (level) {
    case SimdLevel::generic: return "generic";
    case SimdLevel::avx2: return "avx2";
  }
  return "unknown";
}

std::optional<SimdLevel> parse_simd_level(std::string_view name) noexcept {
  if (name == "generic") return SimdLevel::generic;
  if (name == "avx2") return SimdLevel::avx2;
  return std::nullopt;
}

SimdLevel supported_simd_level() noexcept {
#if VBD_HAVE_SIMD_DISPATCH
  // libgcc's (and compiler-rt's) CPU model also checks that the OS saves the AVX registers.
  static const bool avx2 = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  if (avx2) return SimdLevel::avx2;
#endif
  return SimdLevel::generic;
}

namespace {

std::string unsupported(SimdLevel level) {
  std::string why = std::string(to_string(level)) + " is not available: ";
#if VBD_HAVE_SIMD_DISPATCH
  why += "this CPU lacks AVX2 or FMA";
#else
  why += "this build has no AVX2 copy of the sweep (VBD_SIMD_DISPATCH off, or not x86-64 "
         "Linux with GCC)";
#endif
  return why + "; supported: generic";
}

bool supported(SimdLevel level) { return int(level) <= int(supported_simd_level()); }

SimdLevel from_environment() {
  const char* env = std::getenv("VBD_SIMD");
  if (!env || !*env) return supported_simd_level();
  const auto level = parse_simd_level(env);
  if (!level)
    throw InvalidInput(std::string("VBD_SIMD=") + env + ": expected generic or avx2");
  if (!supported(*level))
    throw InvalidInput(std::string("VBD_SIMD=") + env + ": " + unsupported(*level));
  return *level;
}

// −1 until the first simd_level() or set_simd_level().
std::atomic<int> g_level{-1};

}  // namespace

SimdLevel simd_level() {
  int v = g_level.load(std::memory_order_relaxed);
  if (v < 0) {
    // Racing first calls compute the same value; the first store wins.
    int expected = -1;
    g_level.compare_exchange_strong(expected, int(from_environment()));
    v = g_level.load(std::memory_order_relaxed);
  }
  return SimdLevel(v);
}

void set_simd_level(SimdLevel level) {
  if (!supported(level)) throw InvalidInput("set_simd_level: " + unsupported(level));
  g_level.store(int(level), std::memory_order_relaxed);
}

}  // namespace vbd
