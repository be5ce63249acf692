/// \file
/// Portability macros shared by host and device code.
#pragma once

/// \def VBD_HD
/// Marks a function for host and device: `__host__ __device__` under nvcc, empty otherwise.
#if defined(__CUDACC__)
#define VBD_HD __host__ __device__
#else
#define VBD_HD
#endif

/// \def VBD_FORCE_INLINE
/// `inline` that GCC and Clang are told to honour (always_inline); plain `inline` elsewhere.
#if defined(__GNUC__) || defined(__clang__)
#define VBD_FORCE_INLINE inline __attribute__((always_inline))
#else
#define VBD_FORCE_INLINE inline
#endif

/// \def VBD_NOINLINE
/// Keeps a cold path (the optional line search) out of the hot function that calls it, so that
/// its code does not crowd the sweep's registers (the sweep's AVX2 copy inlines every call it
/// can, vbd/core/simd.hpp): `__noinline__` under nvcc, noinline for GCC and Clang.
#if defined(__CUDACC__)
#define VBD_NOINLINE __noinline__
#elif defined(__GNUC__) || defined(__clang__)
#define VBD_NOINLINE __attribute__((noinline))
#else
#define VBD_NOINLINE
#endif

/// \def VBD_PRAGMA_SIMD
/// A pragma for the loop that follows, such as `VBD_PRAGMA_SIMD("omp simd reduction(+ : s)")`:
/// active where OpenMP (-fopenmp) or its SIMD subset (-fopenmp-simd, VBD_OPENMP_SIMD: the vbd
/// target adds both to its own sources for GCC and Clang) is on, and never in CUDA device code.
#if (defined(_OPENMP) || defined(VBD_OPENMP_SIMD)) && !defined(__CUDA_ARCH__)
#define VBD_PRAGMA_SIMD(text) _Pragma(text)
#else
#define VBD_PRAGMA_SIMD(text)
#endif
