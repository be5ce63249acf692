// Measurements shared by the stress scenes: finiteness of the state, the shape error of a tet
// body against its rest shape, and the mechanical energy of a scene.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "fixtures/scenes.hpp"

namespace vbd::stress {

inline SolidMaterial material(double E, double nu, double k_d = 0.0) {
  SolidMaterial m;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  m.damping = k_d;
  return m;
}

// Worst relative edge-length error and the extreme det F over the stable Neo-Hookean tets: a
// body recovered to its rest shape (up to a rigid motion) has edge error near zero and det F
// near 1.
struct ShapeError {
  double edge = 0;
  double min_det = std::numeric_limits<double>::max();
  double max_det = std::numeric_limits<double>::lowest();
};

inline ShapeError shape_error(const Solver<double>& s) {
  ShapeError out;
  const auto& X = s.model().rest_positions();
  const auto x = s.positions();
  using E = StableNeoHookeanTet<double>;
  for (const auto& e : s.model().block<E>().elements) {
    Vec3d xs[4];
    for (int k = 0; k < 4; ++k) xs[k] = x[e.v[k]];
    const double J = determinant(detail::deformation_gradient(e.Dm_inv, xs));
    out.min_det = std::min(out.min_det, J);
    out.max_det = std::max(out.max_det, J);
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) {
        const double L = norm(X[e.v[a]] - X[e.v[b]]);
        out.edge = std::max(out.edge, std::abs(norm(x[e.v[a]] - x[e.v[b]]) - L) / L);
      }
  }
  return out;
}

inline bool all_finite_state(const Solver<double>& s) {
  for (const auto& p : s.positions())
    if (!all_finite(p)) return false;
  for (const auto& v : s.velocities())
    if (!all_finite(v)) return false;
  return true;
}

inline double max_speed(const Solver<double>& s) {
  double v_max = 0;
  for (const auto& v : s.velocities()) v_max = std::max(v_max, norm(v));
  return v_max;
}

// Mechanical energy of the current state: elastic + kinetic + gravitational (zero at the
// rest positions) + the plane penalties. Implicit Euler only dissipates it (docs/method.md §1), so a
// stress scene's energy must stay below its start value (plus the work a scripted pin does).
inline double mechanical_energy(const Solver<double>& s) {
  const auto& m = s.model();
  const auto x = s.positions();
  const auto v = s.velocities();
  const auto& X = m.rest_positions();
  const Vec3d g = s.settings().gravity;
  double e = m.elastic_energy(x);
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (m.constraints()[i] == VertexConstraint::fixed) continue;
    const double mass = m.masses()[i];
    e += 0.5 * mass * squared_norm(v[i]) - mass * dot(g, x[i] - X[i]);
    for (const auto& p : m.planes()) {
      const double d = dot(p.point - x[i], p.normal);
      if (d > 0) e += 0.5 * p.k_c * d * d;
    }
  }
  return e;
}

}  // namespace vbd::stress
