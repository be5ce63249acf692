/// \file
/// The rigid-mode correction of a free body that a ContactSet touches (docs/method.md §13,
/// "With mesh contacts"): the body of rigid_correction.hpp plus the contacts in which some of
/// its vertices take part, and the displacement bound.
///
/// A contact's energy depends on its vertices through its gap s = Σ_q w_q x_q alone
/// (ContactSet::gap). Moving body B rigidly, x_q ← c + R (x_q − c) + t for the vertices q of B,
/// changes the gap by
///
///   δs = (R − I) ρ + W t,   W = Σ_{q∈B} w_q,   ρ = Σ_{q∈B} w_q (x_q − c),
///
/// exactly (s is linear in the positions), and to first order δs = K q with
/// K = [W I₃, −[ρ]×], q = (t, θ). So the contact adds Kᵀ ∇_s E_c to g_q and Kᵀ ∇²_s E_c K to
/// H_q: the contact's exact rigid-mode terms, cross terms between its vertices included. A
/// contact between two vertices of B itself has W = 0 (the weights sum to zero) and ρ = s, so
/// it adds almost nothing: a rigid motion does not change it, save for the rotation of its
/// lagged frame. Vertices outside B (other bodies, pinned vertices, colliders) stay where they
/// are. With a displacement bound, a motion that takes a vertex of B out of its ball is halved
/// like one that raises G, so the correction keeps the bound's guarantee.
///
/// CPU only (the ContactSet is a host object); the solver runs the bodies one after the other,
/// in body order, so a body sees its neighbours' corrections and the result does not depend
/// on the thread count.
#pragma once

#include <span>
#include <vector>

#include "vbd/contact/contact_set.hpp"
#include "vbd/solver/rigid_correction.hpp"

namespace vbd {

/// One contact of a body's correction: its index in ContactSet::contacts() and, at the current
/// iterate (refreshed by ContactRigidBody::system), its gap s, its start gap s^t, W and the
/// body's part Σ_{q∈B} w_q x_q of s.
struct RigidContactTerm {
  Index contact = 0;         ///< into ContactSet::contacts()
  double W = 0.0;            ///< Σ_{q∈B} w_q
  Vec3d s = Vec3d::zero();   ///< the gap at the iterate
  Vec3d st = Vec3d::zero();  ///< the gap at the step's start
  Vec3d sB = Vec3d::zero();  ///< Σ_{q∈B} w_q x_q
};

/// A free body with its contacts, for rigid_correct (the Body of rigid_correction.hpp):
/// SerialBody's sums plus the contact terms above, and the displacement bound in allowed().
template <typename Real>
struct ContactRigidBody {
  using Vec3 = Vec3T<Real>;  ///< a 3-vector of Real
  const RigidStepView<Real>& s;   ///< the step; s.x is the iterate the correction moves
  const Index* verts;             ///< the body's vertices
  Index n;                        ///< their number, > 0
  Index body;                     ///< the body's index (body_of's value for its vertices)
  const Index* body_of;           ///< per model vertex: its free body, or −1
  const ContactSet<Real>& cs;     ///< the contacts
  std::span<RigidContactTerm> terms;  ///< the body's contacts (contact set; the rest refreshed)
  std::span<const Vec3> x_t;      ///< x^t (#V), the friction's start
  bool bounded;                   ///< whether the displacement bound holds (cs.bounds())
  Vec3* const* extra;             ///< arrays moved along with x (an acceleration's history)
  int num_extra;                  ///< their number, >= 0

  /// The base body's `allow`: every place (the bound is checked in allowed() below).
  struct Anywhere {
    bool operator()(Index, const Vec3&) const { return true; }  ///< true
  };
  static constexpr Anywhere anywhere{};  ///< the base body's `allow`
  /// The body without its contacts (inertia, half spaces, the motion).
  SerialBody<Real, Anywhere> base() const { return {s, verts, n, anywhere, extra, num_extra}; }

  /// x of the body's first vertex, m.
  Vec3d first() const { return cast<double>(s.x[verts[0]]); }
  /// Mass and first moment about x0 (SerialBody::mass).
  RigidMass mass(const Vec3d& x0) const { return base().mass(x0); }

  /// The body's sums (inertia, half spaces) and its contacts' K-terms about c; refreshes the
  /// terms' gaps at the iterate.
  RigidSystem system(const Vec3d& c) {
    RigidSystem out = base().system(c);
    const auto list = cs.contacts();
    const std::span<const Vec3> x(s.x, x_t.size());
    for (RigidContactTerm& tm : terms) {
      const auto& ct = list[std::size_t(tm.contact)];
      tm.s = cs.gap(ct, x);
      tm.st = cs.start_gap(ct, x_t);
      tm.W = 0.0;
      tm.sB = Vec3d::zero();
      for (int q = 0; q < 4; ++q) {
        const Index v = ct.v[q];
        if (v < cs.num_vertices() && body_of[v] == body) {
          tm.W += double(ct.w[q]);
          tm.sB += double(ct.w[q]) * cast<double>(s.x[v]);
        }
      }
      Vec3d g = Vec3d::zero();
      Mat3d H = Mat3d::zero();
      cs.gap_derivatives(ct, tm.s, tm.st, g, H);
      const Vec3d rho = tm.sB - tm.W * c;
      // K = [W I, −X], X = [ρ]×: Kᵀg = (W g, ρ × g); KᵀHK = [[W²H, −W H X], [W X H, −X H X]]
      const Mat3d X = cross_matrix(rho);
      const Vec3d tq = cross(rho, g);
      const Mat3d XH = X * H, XHX = X * (H * X);
      for (int a = 0; a < 3; ++a) {
        out.g[a] += tm.W * g[a];
        out.g[3 + a] += tq[a];
      }
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b <= a; ++b) {
          double v;
          if (a < 3) v = tm.W * tm.W * H(a, b);
          else if (b < 3) v = tm.W * XH(a - 3, b);
          else v = -XHX(a - 3, b - 3);
          out.A[a * (a + 1) / 2 + b] += v;
        }
    }
    return out;
  }

  /// The body's part of G after the motion (c, R, t), contacts included (their gaps moved by
  /// (R − I) ρ + W t from the last system()).
  double energy(const Vec3d& c, const Mat3d& R, const Vec3d& t) const {
    double e = base().energy(c, R, t);
    const auto list = cs.contacts();
    for (const RigidContactTerm& tm : terms) {
      const Vec3d rho = tm.sB - tm.W * c;
      const Vec3d moved = tm.s + (R * rho - rho) + tm.W * t;
      e += cs.gap_energy(list[std::size_t(tm.contact)], moved, tm.st);
    }
    return e;
  }

  /// Whether every vertex of the body stays in its displacement bound after the motion.
  bool allowed(const Vec3d& c, const Mat3d& R, const Vec3d& t) const {
    const auto b = cs.bounds();
    const auto anchor = cs.bound_anchor();
    if (!bounded || b.empty()) return true;
    for (Index k = 0; k < n; ++k) {
      const Index i = verts[k];
      const Vec3d z = c + R * (cast<double>(s.x[i]) - c) + t;
      const double r = double(b[std::size_t(i)]);
      if (squared_norm(z - cast<double>(anchor[std::size_t(i)])) > r * r) return false;
    }
    return true;
  }

  /// Applies the motion (c, R, t) to the body's vertices and the extra arrays.
  void move(const Vec3d& c, const Mat3d& R, const Vec3d& t) const { base().move(c, R, t); }
};

/// The bodies' contacts: for each uncovered contact with a vertex in a free body, one term per
/// body it touches, grouped by body (offsets: #bodies + 1). Reuses the vectors' storage.
template <typename Real>
void gather_body_contacts(const ContactSet<Real>& cs, std::span<const Index> body_of,
                          Index num_bodies, std::vector<Index>& offsets,
                          std::vector<RigidContactTerm>& terms) {
  offsets.assign(std::size_t(num_bodies) + 1, 0);
  const auto list = cs.contacts();
  const Index nv = cs.num_vertices();
  auto bodies_of = [&](const Contact<Real>& c, Index out[4]) {
    int m = 0;
    for (int q = 0; q < 4; ++q) {
      const Index v = c.v[q];
      if (v >= nv || body_of[std::size_t(v)] < 0) continue;
      const Index b = body_of[std::size_t(v)];
      bool seen = false;
      for (int k = 0; k < m; ++k) seen = seen || out[k] == b;
      if (!seen) out[m++] = b;
    }
    return m;
  };
  Index bs[4];
  for (const auto& c : list) {
    if (c.covered) continue;
    const int m = bodies_of(c, bs);
    for (int k = 0; k < m; ++k) ++offsets[std::size_t(bs[k]) + 1];
  }
  for (std::size_t b = 0; b < std::size_t(num_bodies); ++b) offsets[b + 1] += offsets[b];
  terms.resize(std::size_t(offsets.back()));
  std::vector<Index>& fill = offsets;  // filled positions: offsets[b] moves to offsets[b + 1]
  for (std::size_t k = 0; k < list.size(); ++k) {
    if (list[k].covered) continue;
    const int m = bodies_of(list[k], bs);
    for (int j = 0; j < m; ++j) terms[std::size_t(fill[std::size_t(bs[j])]++)].contact = Index(k);
  }
  // offsets[b] now holds the end of body b: shift back to the starts
  for (std::size_t b = std::size_t(num_bodies); b > 0; --b) offsets[b] = offsets[b - 1];
  offsets[0] = 0;
}

}  // namespace vbd
