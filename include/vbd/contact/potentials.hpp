/// \file
/// The contact potentials (docs/method.md §5): the penalty ½ k_c d² of each contact and its
/// lagged friction (contact/friction.hpp), as the vertex update's forces and blocks, the line
/// search's local energy and the whole set's energies. The definitions of ContactSet::snapshot,
/// accumulate, local_energy, energy, friction_energy and friction_force; included by
/// contact_set.hpp.
#pragma once

#include "vbd/contact/contact_set.hpp"

namespace vbd {

template <typename Real>
void ContactSet<Real>::snapshot(std::span<const Vec3> x) {
  check_positions(x, "ContactSet::snapshot");
  if (m_snap.size() != std::size_t(m_nv)) m_snap.assign(std::size_t(m_nv), Vec3::zero());
  for (Index v : m_contact_vertices) m_snap[v] = x[v];
}

template <typename Real>
void ContactSet<Real>::snapshot(std::span<const Vec3> x, std::span<const Index> vertices) {
  check_positions(x, "ContactSet::snapshot");
  if (m_contacts.empty()) return;
  if (m_snap.size() != std::size_t(m_nv)) m_snap.assign(std::size_t(m_nv), Vec3::zero());
  for (Index v : vertices) m_snap[v] = x[v];
}

template <typename Real>
bool ContactSet<Real>::accumulate(Index i, const Vec3& xi, std::span<const Vec3> x_others,
                                  std::span<const Vec3> x_t, Vec3& f, Mat3& H) const {
  bool active = false;
  const Real k_c = m_k_c;
  const bool friction = m_mu_c > Real(0);
  for (const Incidence inc : incident(i)) {
    const ContactType& c = m_contacts[inc.contact];
    const int k = int(inc.local);
    Vec3 xs[4];
    for (int q = 0; q < 4; ++q) xs[q] = q == k ? xi : position(c.v[q], x_others);
    Vec3 gap = Vec3::zero();
    for (int q = 0; q < 4; ++q) gap += c.w[q] * xs[q];
    const Real d = c.thickness - dot(c.n, gap);
    const Real wk = c.w[k];
    if (d > Real(0)) {
      active = true;
      f += (k_c * d * wk) * c.n;
      add_outer(H, k_c * wk * wk, c.n, c.n);
    }
    if (friction && c.lambda > Real(0)) {
      active = true;
      Vec3 dx = Vec3::zero();
      for (int q = 0; q < 4; ++q) dx += c.w[q] * (xs[q] - start_position(c.v[q], x_t));
      const Real u1 = dot(c.t1, dx), u2 = dot(c.t2, dx);
      const Real s = std::sqrt(u1 * u1 + u2 * u2);
      const Real g = m_mu_c * c.lambda * friction_f1_over_s(s, m_eps_vh);
      f -= (g * wk) * (u1 * c.t1 + u2 * c.t2);
      add_outer(H, g * wk * wk, c.t1, c.t1);
      add_outer(H, g * wk * wk, c.t2, c.t2);
    }
  }
  return active;
}

template <typename Real>
Real ContactSet<Real>::local_energy(Index i, const Vec3& xi, std::span<const Vec3> x_others,
                                    std::span<const Vec3> x_t) const {
  Real e = Real(0);
  const bool friction = m_mu_c > Real(0);
  for (const Incidence inc : incident(i)) {
    const ContactType& c = m_contacts[inc.contact];
    const int k = int(inc.local);
    Vec3 xs[4];
    for (int q = 0; q < 4; ++q) xs[q] = q == k ? xi : position(c.v[q], x_others);
    Vec3 gap = Vec3::zero();
    for (int q = 0; q < 4; ++q) gap += c.w[q] * xs[q];
    const Real d = c.thickness - dot(c.n, gap);
    if (d > Real(0)) e += Real(0.5) * m_k_c * d * d;
    if (friction && c.lambda > Real(0)) {
      Vec3 dx = Vec3::zero();
      for (int q = 0; q < 4; ++q) dx += c.w[q] * (xs[q] - start_position(c.v[q], x_t));
      const Real u1 = dot(c.t1, dx), u2 = dot(c.t2, dx);
      e += m_mu_c * c.lambda * friction_f0(std::sqrt(u1 * u1 + u2 * u2), m_eps_vh);
    }
  }
  return e;
}

template <typename Real>
Real ContactSet<Real>::energy(std::span<const Vec3> x) const {
  check_positions(x, "ContactSet::energy");
  double e = 0.0;
  for (const ContactType& c : m_contacts) {
    if (c.covered) continue;
    Vec3 gap = Vec3::zero();
    for (int q = 0; q < 4; ++q) gap += c.w[q] * position(c.v[q], x);
    const Real d = c.thickness - dot(c.n, gap);
    if (d > Real(0)) e += 0.5 * double(m_k_c) * double(d) * double(d);
  }
  return Real(e);
}

template <typename Real>
Real ContactSet<Real>::friction_energy(std::span<const Vec3> x, std::span<const Vec3> x_t) const {
  if (!(m_mu_c > Real(0))) return Real(0);
  check_positions(x, "ContactSet::friction_energy");
  check_positions(x_t, "ContactSet::friction_energy");
  double e = 0.0;
  for (const ContactType& c : m_contacts) {
    if (c.covered || !(c.lambda > Real(0))) continue;
    Vec3 dx = Vec3::zero();
    for (int q = 0; q < 4; ++q)
      dx += c.w[q] * (position(c.v[q], x) - start_position(c.v[q], x_t));
    const Real u1 = dot(c.t1, dx), u2 = dot(c.t2, dx);
    e += double(m_mu_c * c.lambda *
                friction_f0(std::sqrt(u1 * u1 + u2 * u2), m_eps_vh));
  }
  return Real(e);
}

template <typename Real>
auto ContactSet<Real>::friction_force(const ContactType& c, std::span<const Vec3> x,
                                      std::span<const Vec3> x_t) const -> Vec3 {
  if (!(m_mu_c > Real(0)) || !(c.lambda > Real(0))) return Vec3::zero();
  check_positions(x, "ContactSet::friction_force");
  check_positions(x_t, "ContactSet::friction_force");
  Vec3 dx = Vec3::zero();
  for (int q = 0; q < 4; ++q) dx += c.w[q] * (position(c.v[q], x) - start_position(c.v[q], x_t));
  const Real u1 = dot(c.t1, dx), u2 = dot(c.t2, dx);
  const Real g = m_mu_c * c.lambda * friction_f1_over_s(std::sqrt(u1 * u1 + u2 * u2), m_eps_vh);
  return (-g) * (u1 * c.t1 + u2 * c.t2);
}

template <typename Real>
Vec3d ContactSet<Real>::gap(const ContactType& c, std::span<const Vec3> x) const {
  Vec3d s = Vec3d::zero();
  for (int q = 0; q < 4; ++q) s += double(c.w[q]) * cast<double>(position(c.v[q], x));
  return s;
}

template <typename Real>
Vec3d ContactSet<Real>::start_gap(const ContactType& c, std::span<const Vec3> x_t) const {
  Vec3d s = Vec3d::zero();
  for (int q = 0; q < 4; ++q) s += double(c.w[q]) * cast<double>(start_position(c.v[q], x_t));
  return s;
}

template <typename Real>
double ContactSet<Real>::gap_energy(const ContactType& c, const Vec3d& s, const Vec3d& s_t) const {
  const Vec3d n = cast<double>(c.n);
  const double d = double(c.thickness) - dot(n, s);
  double e = d > 0.0 ? 0.5 * double(m_k_c) * d * d : 0.0;
  if (m_mu_c > Real(0) && c.lambda > Real(0)) {
    const Vec3d ds = s - s_t;
    const double u1 = dot(cast<double>(c.t1), ds), u2 = dot(cast<double>(c.t2), ds);
    e += double(m_mu_c) * double(c.lambda) *
         friction_f0(std::sqrt(u1 * u1 + u2 * u2), double(m_eps_vh));
  }
  return e;
}

template <typename Real>
void ContactSet<Real>::gap_derivatives(const ContactType& c, const Vec3d& s, const Vec3d& s_t,
                                       Vec3d& g, Mat3d& H) const {
  const Vec3d n = cast<double>(c.n);
  const double d = double(c.thickness) - dot(n, s);
  if (d > 0.0) {
    g -= (double(m_k_c) * d) * n;
    add_outer(H, double(m_k_c), n, n);
  }
  if (!(m_mu_c > Real(0) && c.lambda > Real(0))) return;
  const Vec3d t1 = cast<double>(c.t1), t2 = cast<double>(c.t2);
  const Vec3d ds = s - s_t;
  const double u1 = dot(t1, ds), u2 = dot(t2, ds);
  const double len = std::sqrt(u1 * u1 + u2 * u2), eh = double(m_eps_vh);
  const double ml = double(m_mu_c) * double(c.lambda);
  const double f1s = friction_f1_over_s(len, eh);
  const Vec3d u = u1 * t1 + u2 * t2;
  g += (ml * f1s) * u;
  // the tangent plane's projector t1 t1ᵀ + t2 t2ᵀ, less ûûᵀ, at f₁/s; ûûᵀ at f₁' (isotropic
  // 2/ε at rest)
  add_outer(H, ml * f1s, t1, t1);
  add_outer(H, ml * f1s, t2, t2);
  if (len > 0.0) {
    const Vec3d uh = (1.0 / len) * u;
    add_outer(H, ml * (friction_f1_prime(len, eh) - f1s), uh, uh);
  }
}

}  // namespace vbd
