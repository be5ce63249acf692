/// \file
/// What an engine reads of a simulation between steps: mechanical energy, momentum, bounding
/// boxes (whole model or one body, Model::bodies()) and the list of contacts with their
/// forces. Free functions over a model and the positions and velocities, so that they work on
/// Solver's state (no copy) and on a downloaded device state alike; Solver has members that
/// call them with its own state, planes and contacts.
///
/// Definitions (docs/method.md §19; the terms of §1 and §5):
///   kinetic   ½ Σ m_i ‖v_i‖²
///   elastic   Σ_e E_e(x) over the elements (membranes, bending, springs, tets, user types)
///   gravity   −Σ m_i a_ext · x_i (zero at the origin)
///   planes    Σ_i Σ_k ½ k_c max(0, (p_k − x_i)·n_k)²
///   contact   Σ_c ½ k_c d_c² over the uncovered mesh contacts, d_c = max(0, τ_c − n_c·(x_a − x_b))
/// Friction and damping are dissipative and have no energy. Fixed vertices count with their
/// mass and their velocity (the motion of their last step). For one body, an element or a
/// contact counts when one of its vertices is the body's (a contact between two bodies counts
/// in both), the planes' terms of its vertices only.
#pragma once

#include <array>
#include <limits>
#include <span>
#include <vector>

#include "vbd/contact/contact_set.hpp"
#include "vbd/solver/model.hpp"
#include "vbd/solver/plane.hpp"

namespace vbd {

/// The `body` argument of the queries that selects the whole model instead of one body.
inline constexpr Index all_bodies = -1;

/// Mechanical energy of the model or one body (mechanical_energy()), in the terms defined at
/// the top of this file.
struct MechanicalEnergy {
  /// One term each, J.
  ///@{
  double kinetic = 0.0, elastic = 0.0, gravity = 0.0, planes = 0.0, contact = 0.0;
  ///@}
  /// The sum of the five terms, J.
  double total() const { return kinetic + elastic + gravity + planes + contact; }
};

/// Mass and momentum of the model or one body (momentum()).
struct Momentum {
  double mass = 0.0;       ///< Σ m_i, kg
  Vec3d center_of_mass{};  ///< the origin for a massless set
  Vec3d linear{};          ///< Σ m_i v_i, kg·m/s
  Vec3d angular{};         ///< Σ m_i (x_i − c) × v_i about the center of mass c, kg·m²/s
  /// The angular momentum about another point p.
  Vec3d angular_about(const Vec3d& p) const { return angular + cross(center_of_mass - p, linear); }
};

/// Axis-aligned box of a set of vertices (bounding_box()), m.
struct BoundingBox {
  /// Lower corner, m.
  Vec3d lo{{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
            std::numeric_limits<double>::infinity()}};
  /// Upper corner, m.
  Vec3d hi{{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
            -std::numeric_limits<double>::infinity()}};
  /// True for a box of no vertex (the default, lo = +∞ and hi = −∞).
  bool empty() const { return !(lo[0] <= hi[0]); }
};

/// One contact as the step left it (docs/method.md §5): a mesh contact of a ContactSet or a
/// vertex inside a half space.
struct ContactInfo {
  /// VT (vertex–triangle), EE (edge–edge) or plane (a vertex inside a half space)
  ContactKind kind = ContactKind::vertex_triangle;
  /// VT: p, a, b, c; EE: p0, p1, q0, q1 (Contact::v: model vertices below the model's
  /// vertex count, collider vertices above it); plane: the vertex, then −1, −1, −1.
  std::array<Index, 4> vertices{};
  /// The two sides' body (Model::bodies()) or −1 − collider id: VT vertex then triangle, EE
  /// first edge then second; plane: the vertex's body, then the half space's index
  /// (Solver::planes()).
  std::array<Index, 2> owners{};
  Vec3d normal{};            ///< unit, from the second side towards the first (plane: its normal)
  double distance = 0.0;     ///< n · (x_a − x_b), m (plane: n · (x − p), negative inside)
  double penetration = 0.0;  ///< max(0, τ − distance), m: how far inside the contact distance τ
  double force = 0.0;        ///< k_c · penetration, N: the normal force on the first side (along n)
  /// The lagged friction force on the first side, N, tangential (docs/method.md §5): zero
  /// without friction, or when the query had no step start positions x^t.
  Vec3d friction{};
};

namespace detail {

template <typename Real, typename Elements>
bool in_body(const Model<Real, Elements>& model, Index v, Index body) {
  return body == all_bodies || (v < model.num_vertices() && model.body_of_vertex()[v] == body);
}

template <typename Real, typename Elements>
void check_body(const Model<Real, Elements>& model, Index body, std::size_t x_size,
                std::size_t v_size, const char* what) {
  if (body != all_bodies && (body < 0 || body >= model.num_bodies()))
    throw InvalidInput(std::string(what) + ": body " + std::to_string(body) +
                       " out of range (the model has " + std::to_string(model.num_bodies()) + ")");
  const std::size_t n = std::size_t(model.num_vertices());
  if (x_size != n || (v_size != n && v_size != std::size_t(-1)))
    throw InvalidInput(std::string(what) + ": positions/velocities for " +
                       std::to_string(x_size) + " vertices, the model has " + std::to_string(n));
}

template <typename Real>
Index contact_owner(const ContactSet<Real>& cs, std::span<const Index> body_of_vertex, Index u) {
  return u < cs.num_vertices() ? body_of_vertex[u] : -1 - cs.collider_of_vertex(u);
}

template <typename Real>
Vec3T<Real> contact_position(const ContactSet<Real>& cs, std::span<const Vec3T<Real>> x, Index u) {
  if (u < cs.num_vertices()) return x[u];
  const Index id = cs.collider_of_vertex(u);
  return cs.collider_positions(id)[u - cs.collider_vertex_offset(id)];
}

}  // namespace detail

/// The contacts of `contacts` at x (#num_vertices), uncovered ones only, into `out` (cleared;
/// reuse it across frames to avoid allocations). With the step's start positions x_t
/// (#num_vertices, or empty) each contact's friction force is filled in too.
template <typename Real, typename Elements>
void contact_infos(const Model<Real, Elements>& model, const ContactSet<Real>& contacts,
                   std::span<const Vec3T<Real>> x, std::vector<ContactInfo>& out,
                   std::span<const Vec3T<Real>> x_t = {}) {
  detail::check_body(model, all_bodies, x.size(), std::size_t(-1), "contact_infos");
  if (!x_t.empty()) detail::check_body(model, all_bodies, x_t.size(), std::size_t(-1), "contact_infos");
  if (contacts.num_vertices() != model.num_vertices())
    throw InvalidInput("contact_infos: the contact set has " + std::to_string(contacts.num_vertices()) +
                       " model vertices, the model " + std::to_string(model.num_vertices()));
  out.clear();
  const double k_c = contacts.params().k_c;
  const auto& body = model.body_of_vertex();
  for (const auto& c : contacts.contacts()) {
    if (c.covered) continue;
    ContactInfo info;
    info.kind = c.kind;
    Vec3T<Real> gap = Vec3T<Real>::zero();
    for (int q = 0; q < 4; ++q) {
      info.vertices[q] = c.v[q];
      gap += c.w[q] * detail::contact_position(contacts, x, c.v[q]);
    }
    // VT: side one is the vertex p, side two the triangle (a); EE: p0 and q0.
    info.owners[0] = detail::contact_owner(contacts, std::span<const Index>(body), c.v[0]);
    info.owners[1] = detail::contact_owner(contacts, std::span<const Index>(body),
                                           c.kind == ContactKind::vertex_triangle ? c.v[1] : c.v[2]);
    info.normal = cast<double>(c.n);
    info.distance = double(dot(c.n, gap));
    info.penetration = std::max(0.0, double(c.thickness) - info.distance);
    info.force = k_c * info.penetration;
    if (!x_t.empty()) info.friction = cast<double>(contacts.friction_force(c, x, x_t));
    out.push_back(info);
  }
}

/// Appends to `out` one ContactInfo per vertex inside a half space of `planes` at x
/// (#num_vertices), with its normal force k_c d and, given the step's start positions x_t
/// (#num_vertices, or empty), the lagged friction the vertex update applied (docs/method.md §5):
/// −μ_c k_c d(x^t) f₁(‖u‖)/‖u‖ u, u the tangential motion from x^t.
template <typename Real, typename Elements>
void plane_contact_infos(const Model<Real, Elements>& model, std::span<const Plane<Real>> planes,
                         std::span<const Vec3T<Real>> x, std::span<const Vec3T<Real>> x_t,
                         Real h, std::vector<ContactInfo>& out) {
  detail::check_body(model, all_bodies, x.size(), std::size_t(-1), "plane_contact_infos");
  if (!x_t.empty())
    detail::check_body(model, all_bodies, x_t.size(), std::size_t(-1), "plane_contact_infos");
  const auto& body = model.body_of_vertex();
  for (std::size_t k = 0; k < planes.size(); ++k) {
    const Plane<Real>& p = planes[k];
    for (Index i = 0; i < model.num_vertices(); ++i) {
      const Real d = plane_depth(p, x[i]);
      if (!(d > Real(0))) continue;
      ContactInfo info;
      info.kind = ContactKind::plane;
      info.vertices = {i, -1, -1, -1};
      info.owners = {body[i], Index(k)};
      info.normal = cast<double>(p.normal);
      info.distance = -double(d);
      info.penetration = double(d);
      info.force = double(p.k_c) * double(d);
      if (!x_t.empty() && h > Real(0)) {
        Vec3T<Real> u;
        const Real c = plane_friction(p, x[i], x_t[i], h, u);
        if (c != Real(0)) info.friction = cast<double>((-c) * u);
      }
      out.push_back(info);
    }
  }
}

/// Mechanical energy of the model (or one body) at x, v (#num_vertices each) with gravity
/// a_ext, half spaces `planes` and optional mesh contacts (their energy at x, colliders at
/// t + h).
template <typename Real, typename Elements>
MechanicalEnergy mechanical_energy(const Model<Real, Elements>& model, std::span<const Vec3T<Real>> x,
                                   std::span<const Vec3T<Real>> v, const Vec3d& gravity,
                                   std::span<const Plane<Real>> planes,
                                   const ContactSet<Real>* contacts = nullptr,
                                   Index body = all_bodies) {
  detail::check_body(model, body, x.size(), v.size(), "mechanical_energy");
  MechanicalEnergy e;
  const auto& m = model.masses();
  for (Index i = 0; i < model.num_vertices(); ++i) {
    if (!detail::in_body(model, i, body)) continue;
    const Vec3d xi = cast<double>(x[i]);
    e.kinetic += 0.5 * double(m[i]) * squared_norm(cast<double>(v[i]));
    e.gravity -= double(m[i]) * dot(gravity, xi);
    for (const auto& p : planes) e.planes += plane_penalty_energy(plane_cast<double>(p), xi);
  }
  std::apply(
      [&](const auto&... block) {
        (
            [&](const auto& b) {
              using E = typename std::remove_cvref_t<decltype(b)>::Type;
              for (const auto& el : b.elements) {
                bool mine = body == all_bodies;
                Vec3T<Real> xs[E::VERTICES];
                for (int q = 0; q < E::VERTICES; ++q) {
                  xs[q] = x[el.v[q]];
                  mine = mine || detail::in_body(model, el.v[q], body);
                }
                if (mine) e.elastic += double(E::energy(el, xs));
              }
            }(block),
            ...);
      },
      model.blocks());
  if (contacts && !contacts->empty() && contacts->num_vertices() == model.num_vertices()) {
    const double k_c = contacts->params().k_c;
    for (const auto& c : contacts->contacts()) {
      if (c.covered) continue;
      bool mine = body == all_bodies;
      Vec3T<Real> gap = Vec3T<Real>::zero();
      for (int q = 0; q < 4; ++q) {
        gap += c.w[q] * detail::contact_position(*contacts, x, c.v[q]);
        mine = mine || detail::in_body(model, c.v[q], body);
      }
      const double d = double(c.thickness) - double(dot(c.n, gap));
      if (mine && d > 0) e.contact += 0.5 * k_c * d * d;
    }
  }
  return e;
}

/// Mass, center of mass, linear and angular momentum of the model (or one body).
template <typename Real, typename Elements>
Momentum momentum(const Model<Real, Elements>& model, std::span<const Vec3T<Real>> x,
                  std::span<const Vec3T<Real>> v, Index body = all_bodies) {
  detail::check_body(model, body, x.size(), v.size(), "momentum");
  Momentum p;
  const auto& m = model.masses();
  Vec3d mx{};
  for (Index i = 0; i < model.num_vertices(); ++i) {
    if (!detail::in_body(model, i, body)) continue;
    const double mi = double(m[i]);
    p.mass += mi;
    mx += mi * cast<double>(x[i]);
    p.linear += mi * cast<double>(v[i]);
  }
  if (p.mass > 0) p.center_of_mass = (1.0 / p.mass) * mx;
  for (Index i = 0; i < model.num_vertices(); ++i) {
    if (!detail::in_body(model, i, body)) continue;
    p.angular += double(m[i]) * cross(cast<double>(x[i]) - p.center_of_mass, cast<double>(v[i]));
  }
  return p;
}

/// The axis-aligned box of the model's (or one body's) vertices at x; empty() for none.
template <typename Real, typename Elements>
BoundingBox bounding_box(const Model<Real, Elements>& model, std::span<const Vec3T<Real>> x,
                         Index body = all_bodies) {
  detail::check_body(model, body, x.size(), std::size_t(-1), "bounding_box");
  BoundingBox b;
  for (Index i = 0; i < model.num_vertices(); ++i) {
    if (!detail::in_body(model, i, body)) continue;
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = std::min(b.lo[k], double(x[i][k]));
      b.hi[k] = std::max(b.hi[k], double(x[i][k]));
    }
  }
  return b;
}

}  // namespace vbd
