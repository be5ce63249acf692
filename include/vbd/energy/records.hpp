/// \file
/// What the vertex-centric records (E::Local, see concept.hpp) share: the view of the step
/// that their damped form reads, and the loop over one vertex's records.
///
/// Rayleigh damping, stiffness proportional (Baraff & Witkin, "Large steps in cloth
/// simulation", SIGGRAPH 1998, §2.4; Chen et al., "Vertex Block Descent", ACM TOG 43(4), 2024,
/// §3.4), with each element's PSD, translation-free damping matrix K⁺ (concept.hpp):
///   f_i −= (k_d/h) Σ_j K⁺_ij (x_j − x_j^t),   H_i += (k_d/h) K⁺_ii.
/// A damped record evaluates the same two terms as E::damping() from the record's rest data,
/// the current positions x and the step's start positions x^t.
#pragma once

#include "vbd/core/macros.hpp"
#include "vbd/core/types.hpp"
#include "vbd/math/small_matrix.hpp"

namespace vbd {

/// Read-only view of what a damped record needs besides the record and the positions x.
/// An undamped call ignores it (the default-constructed view).
template <typename Real>
struct RecordDamping {
  const Vec3T<Real>* x_t = nullptr;  ///< x^t, the step's start positions (#V)
  const Real* k_d = nullptr;         ///< k_d of each record of the call, in record order (s)
  Vec3T<Real> dxi{};                 ///< x_i − x_i^t of the vertex the records belong to
  Real inv_h = Real(0);              ///< 1/h
};

/// Adds the blocks of n records of one vertex (position xi) to f and H: one call of
/// E::accumulate_local_all where the type has that loop, else one E::accumulate_local per
/// record. DAMPED adds the records' damping terms (damp.k_d[k] for record k).
template <typename E, bool PROJECT, bool DAMPED>
VBD_HD VBD_FORCE_INLINE void accumulate_records(const typename E::Local* rec, Index n,
                                                const Vec3T<typename E::Real>& xi,
                                                const Vec3T<typename E::Real>* x,
                                                Vec3T<typename E::Real>& f,
                                                SymMat3T<typename E::Real>& H,
                                                const RecordDamping<typename E::Real>& damp) {
  if constexpr (requires { E::template accumulate_local_all<PROJECT, DAMPED>(rec, n, xi, x, f,
                                                                            H, damp); }) {
    E::template accumulate_local_all<PROJECT, DAMPED>(rec, n, xi, x, f, H, damp);
  } else {
    RecordDamping<typename E::Real> one = damp;
    for (Index k = 0; k < n; ++k) {
      if constexpr (DAMPED) one.k_d = damp.k_d + k;
      E::template accumulate_local<PROJECT, DAMPED>(rec[k], xi, x, f, H, one);
    }
  }
}

}  // namespace vbd
