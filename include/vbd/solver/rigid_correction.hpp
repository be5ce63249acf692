/// \file
/// Rigid-mode correction of free bodies (docs/method.md, "Coarse correction of the rigid
/// modes").
///
/// A Gauss–Seidel sweep moves a vertex against its neighbours only, so the modes that move
/// a whole body (translation, rotation) are the slowest it resolves: a stiff cube at 20
/// sweeps falls and slides far too slowly. The correction minimizes G over the rigid motions
/// of each free body B (a connected component of the vertex graph with no fixed or
/// constrained vertex):
///
///   x_i ← c + R (x_i − c) + t,   i ∈ B,   c the body's centre of mass,
///
/// with Gauss–Newton steps on q = (t, θ) ∈ R⁶ (δx_i = J_i q, J_i = [I₃, −[x_i − c]×]):
///
///   g_q = Σ_i J_iᵀ ∇_i G,   H_q = Σ_i J_iᵀ ∇²_ii G J_i,   q = −H_q⁻¹ g_q,   R = exp([θ]×).
///
/// Elastic energies are invariant under rigid motions, so their terms cancel in g_q and
/// contribute nothing to the change of G: only the inertia m_i/(2h²)‖x_i − y_i‖² and the
/// half-space penalties (with their lagged friction) enter. The step is applied as a finite
/// rotation and accepted only when it lowers G (halving otherwise), so it is a descent step of
/// G like every vertex update; the solution of a step (∇G = 0) is left as it is. Free of
/// elastic work, one correction costs a few passes over the body's vertices.
///
/// The functions work on plain arrays (pointers and sizes) and the per-body ones are VBD_HD, so
/// a device backend runs the very same correction (one thread per body).
#pragma once

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "vbd/core/macros.hpp"
#include "vbd/core/types.hpp"
#include "vbd/math/small_matrix.hpp"
#include "vbd/solver/coloring.hpp"
#include "vbd/solver/plane.hpp"

namespace vbd {

/// Free bodies: vertices[offsets[b] .. offsets[b + 1]) are body b's, ascending.
struct BodyPartition {
  std::vector<Index> offsets{0};  ///< number of bodies + 1, offsets[0] = 0
  std::vector<Index> vertices;    ///< the bodies' vertices, body after body
  /// Number of bodies (0 for the default partition).
  Index num_bodies() const { return Index(offsets.size()) - 1; }
  /// Body b's vertices, ascending, 0 <= b < num_bodies(); a view into `vertices`.
  std::span<const Index> body(Index b) const {
    return {vertices.data() + offsets[b], std::size_t(offsets[b + 1] - offsets[b])};
  }
};

/// The connected components of `graph` in which every vertex is free (free_vertex(v)) and
/// whose total mass is positive.
template <typename IsFree, typename Real>
BodyPartition free_bodies(const Graph& graph, IsFree&& free_vertex, std::span<const Real> mass) {
  BodyPartition out;
  const Index n = graph.num_vertices();
  std::vector<Index> comp(std::size_t(n), -1), stack, members;
  for (Index s = 0; s < n; ++s) {
    if (comp[s] >= 0) continue;
    comp[s] = s;
    stack.assign(1, s);
    members.clear();
    bool all_free = true;
    double m = 0.0;
    while (!stack.empty()) {
      const Index v = stack.back();
      stack.pop_back();
      members.push_back(v);
      all_free = all_free && free_vertex(v);
      m += double(mass[v]);
      for (Index k = graph.offsets[v]; k < graph.offsets[v + 1]; ++k)
        if (comp[graph.adj[k]] < 0) {
          comp[graph.adj[k]] = s;
          stack.push_back(graph.adj[k]);
        }
    }
    if (!all_free || !(m > 0.0)) continue;
    std::sort(members.begin(), members.end());
    out.vertices.insert(out.vertices.end(), members.begin(), members.end());
    out.offsets.push_back(Index(out.vertices.size()));
  }
  return out;
}

/// What the correction reads of a step: x (#V, updated in place), the inertial target y, x^t
/// (friction), the inertia weights per vertex (the lumped masses, or SystemView::mass's weights
/// with drag per body), the half spaces, the inertia weight per unit mass (1/h², or
/// (1 + c h)/h² with drag c) and h.
template <typename Real>
struct RigidStepView {
  Vec3T<Real>* x = nullptr;             ///< current iterate per vertex, m; the correction moves it
  const Vec3T<Real>* y = nullptr;       ///< inertial target y per vertex, m
  const Vec3T<Real>* x_t = nullptr;     ///< x^t, the positions at the step's start, m
  const Real* mass = nullptr;           ///< inertia weight per vertex, kg (SystemView::mass)
  const Plane<Real>* planes = nullptr;  ///< the half spaces (`num_planes`)
  int num_planes = 0;                   ///< number of half spaces, >= 0
  double inv_h2 = 0.0;                  ///< inertia weight per unit mass, 1/s² (SystemView)
  double h = 0.0;                       ///< step size, s (friction's ε_v h)
};

namespace detail {

/// Solves the symmetric 6×6 system A z = b by an LDLᵀ factorization, A given by its lower
/// triangle packed row by row (A(i, j), j <= i, at i(i+1)/2 + j); a pivot below 1e-13 of the
/// largest diagonal entry marks a direction G does not see (a one-vertex body has no rotational
/// inertia): its component is set to zero.
VBD_HD inline void solve_sym6(const double* A, const double b[6], double z[6]) {
  using std::abs;
  auto at = [A](int i, int j) { return A[i * (i + 1) / 2 + j]; };
  double dmax = 0.0;
  for (int i = 0; i < 6; ++i) {
    const double a = abs(at(i, i));
    if (dmax < a) dmax = a;  // std::max, which device code lacks
  }
  double L[6][6] = {}, D[6] = {};
  bool skip[6] = {};
  for (int j = 0; j < 6; ++j) {
    double d = at(j, j);
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k] * D[k];
    skip[j] = !(d > 1e-13 * dmax);
    D[j] = skip[j] ? 0.0 : d;
    L[j][j] = 1.0;
    for (int i = j + 1; i < 6; ++i) {
      double s = at(i, j);
      for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k] * D[k];
      L[i][j] = skip[j] ? 0.0 : s / D[j];
    }
  }
  double w[6];
  for (int i = 0; i < 6; ++i) {
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= L[i][k] * w[k];
    w[i] = s;
  }
  for (int i = 0; i < 6; ++i) w[i] = skip[i] ? 0.0 : w[i] / D[i];
  for (int i = 5; i >= 0; --i) {
    double s = w[i];
    for (int k = i + 1; k < 6; ++k) s -= L[k][i] * z[k];
    z[i] = s;
  }
}

/// R = exp([θ]×) (Rodrigues), in double.
VBD_HD inline Mat3d rotation_of(const Vec3d& th) {
  using std::cos;
  using std::sin;
  const double a = norm(th);
  Mat3d R = Mat3d::identity();
  if (!(a > 0.0)) return R;
  const Vec3d k = (1.0 / a) * th;
  const Mat3d K = cross_matrix(k);
  const double s = sin(a), c1 = 1.0 - cos(a);
  for (int r = 0; r < 3; ++r)
    for (int q = 0; q < 3; ++q) {
      double kk = 0.0;
      for (int m = 0; m < 3; ++m) kk += K(r, m) * K(m, q);
      R(r, q) += s * K(r, q) + c1 * kk;
    }
  return R;
}

}  // namespace detail

// ---- the per-vertex terms ---------------------------------------------------------------------
// Every sum of the correction is over a body's vertices of one of these terms, taken in chunks of
// RIGID_CHUNK vertices (each summed in order, then the chunk sums in order): the serial
// correction below and a device backend's parallel one (a reduction per chunk) add the same
// numbers in the same order, so they agree bit for bit.

/// Vertices per chunk of every sum of the correction.
inline constexpr Index RIGID_CHUNK = 1024;

/// Mass and first moment about x0 of one vertex: {m, m (x − x0)}.
struct RigidMass {
  double m = 0.0;                ///< mass, kg
  Vec3d moment = Vec3d::zero();  ///< first moment about x0, kg·m
  /// Adds another term (a sum of terms about the same x0).
  VBD_HD RigidMass& operator+=(const RigidMass& o) {
    m += o.m;
    moment += o.moment;
    return *this;
  }
};

/// g_q = Σ J_iᵀ ∇_i G (6) and the lower triangle of H_q = Σ J_iᵀ ∇²_ii G J_i (21, packed as
/// solve_sym6 reads it).
struct RigidSystem {
  double g[6] = {};   ///< g_q: ∂G/∂t (0..2), then ∂G/∂θ about c (3..5)
  double A[21] = {};  ///< H_q's lower triangle, A(i, j), j <= i, at i(i+1)/2 + j
  /// Adds another term (about the same c).
  VBD_HD RigidSystem& operator+=(const RigidSystem& o) {
    for (int k = 0; k < 6; ++k) g[k] += o.g[k];
    for (int k = 0; k < 21; ++k) A[k] += o.A[k];
    return *this;
  }
};

/// Vertex i's mass and first moment about x0 (the sum over a body gives its centre of mass).
template <typename Real>
VBD_HD inline RigidMass rigid_mass_term(const RigidStepView<Real>& s, Index i, const Vec3d& x0) {
  RigidMass r;
  r.m = double(s.mass[i]);
  r.moment = r.m * (cast<double>(s.x[i]) - x0);
  return r;
}

/// Vertex i's part of the G that a rigid motion changes, with the vertex at
/// z = c + R (x_i − c) + t (x_i the current iterate): inertia, the half spaces, and their
/// friction with λ = k_c d lagged at x^t, as in the vertex update.
template <typename Real>
VBD_HD inline double rigid_energy_term(const RigidStepView<Real>& s, Index i, const Vec3d& c,
                                       const Mat3d& R, const Vec3d& t) {
  const Vec3d xi = cast<double>(s.x[i]);
  const Vec3d z = c + R * (xi - c) + t;
  double e = 0.5 * double(s.mass[i]) * s.inv_h2 * squared_norm(z - cast<double>(s.y[i]));
  const Vec3d xt = cast<double>(s.x_t[i]);
  for (int p = 0; p < s.num_planes; ++p) {
    const Plane<double> pl = plane_cast<double>(s.planes[p]);
    e += plane_penalty_energy(pl, z);
    e += plane_friction_energy(pl, z, xt, s.h);  // λ lagged at x^t
  }
  return e;
}

/// Vertex i's J_iᵀ ∇_i G and J_iᵀ ∇²_ii G J_i (lower triangle), J_i = [I₃, −[x_i − c]×].
template <typename Real>
VBD_HD inline RigidSystem rigid_system_term(const RigidStepView<Real>& s, Index i, const Vec3d& c) {
  const Vec3d xi = cast<double>(s.x[i]);
  const double mh = double(s.mass[i]) * s.inv_h2;
  // f = −∇_i G, the force, as the half-space module (plane.hpp) adds to it; the negations are
  // exact, so gi below is the gradient summed in the same order.
  Vec3d f = -(mh * (xi - cast<double>(s.y[i])));
  Mat3d Hi = mh * Mat3d::identity();
  const Vec3d xt = cast<double>(s.x_t[i]);
  for (int p = 0; p < s.num_planes; ++p) {
    const Plane<double> pl = plane_cast<double>(s.planes[p]);
    plane_penalty_force(pl, xi, f, Hi);
    // The friction's exact block (f1' along the sliding direction), not the vertex update's
    // PSD one: see plane_friction_force_exact.
    plane_friction_force_exact(pl, xi, xt, s.h, f, Hi);
  }
  const Vec3d gi = -f;
  const Vec3d r = xi - c;
  const Mat3d X = cross_matrix(r);
  const Vec3d tq = cross(r, gi);
  // J = [I, −X]: JᵀHJ = [[H, −HX], [XH, −XHX]]; its lower triangle
  const Mat3d XH = X * Hi, XHX = X * (Hi * X);
  RigidSystem out;
  for (int a = 0; a < 3; ++a) {
    out.g[a] = gi[a];
    out.g[3 + a] = tq[a];
  }
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b <= a; ++b) {
      double v;
      if (a < 3) v = Hi(a, b);
      else if (b < 3) v = XH(a - 3, b);
      else v = -XHX(a - 3, b - 3);
      out.A[a * (a + 1) / 2 + b] = v;
    }
  return out;
}

/// A rigid motion z = c + R (x − c) + t applied to arr[i].
template <typename Real>
VBD_HD inline void rigid_move(Vec3T<Real>* arr, Index i, const Vec3d& c, const Mat3d& R,
                              const Vec3d& t) {
  arr[i] = cast<Real>(c + R * (cast<double>(arr[i]) - c) + t);
}

// ---- the correction of one body -----------------------------------------------------------------
// The Gauss–Newton iteration, over a `Body` that provides the sums and the motion:
//   Vec3d first()                             x of the body's first vertex
//   RigidMass mass(x0)                        Σ rigid_mass_term          (chunked, in order)
//   RigidSystem system(c)                     Σ rigid_system_term
//   double energy(c, R, t)                    Σ rigid_energy_term
//   bool allowed(c, R, t)                     every vertex may move there
//   void move(c, R, t)                        applies the motion to x and the extra arrays
// SerialBody runs them in one thread (the CPU solver, and a device thread per small body); a
// device backend's parallel body launches them. Up to `iterations` accepted steps; returns the
// decrease of G (>= 0).
#if defined(__CUDACC__)
#pragma nv_exec_check_disable  // a host-only Body (a backend's launches) is fine on the host
#endif
/// Up to `iterations` accepted Gauss–Newton steps of the rigid motion of `body`, which provides
/// first, mass, system, energy, allowed and move as SerialBody does (docs/method.md §13).
/// Returns the decrease of G (>= 0).
template <typename Body>
VBD_HD double rigid_correct(Body& body, int iterations) {
  using std::abs;
  using std::isfinite;
  if (iterations <= 0) return 0.0;
  const Vec3d x0 = body.first();
  const RigidMass mass = body.mass(x0);
  if (!(mass.m > 0.0)) return 0.0;
  Vec3d c = x0 + (1.0 / mass.m) * mass.moment;
  double decrease = 0.0;
  const Mat3d I3 = Mat3d::identity();
  for (int it = 0; it < iterations; ++it) {
    const RigidSystem sys = body.system(c);
    double nb[6], q[6];
    for (int a = 0; a < 6; ++a) nb[a] = -sys.g[a];
    detail::solve_sym6(sys.A, nb, q);
    bool finite = true;
    for (double v : q) finite = finite && isfinite(v);
    if (!finite) break;
    const Vec3d t0{{q[0], q[1], q[2]}}, th0{{q[3], q[4], q[5]}};
    const double e0 = body.energy(c, I3, Vec3d::zero());
    // predicted decrease −½ gᵀq; stop once it is at the rounding level of G's part
    double pred = 0.0;
    for (int a = 0; a < 6; ++a) pred -= 0.5 * sys.g[a] * q[a];
    if (!(pred > 1e-14 * abs(e0))) break;
    bool accepted = false;
    for (double alpha = 1.0; alpha > 1.0 / 64.0; alpha *= 0.5) {
      const Mat3d R = detail::rotation_of(alpha * th0);
      const Vec3d t = alpha * t0;
      const double e1 = body.energy(c, R, t);
      if (!(e1 < e0)) continue;
      if (!body.allowed(c, R, t)) continue;
      body.move(c, R, t);
      c = c + t;  // the centre of mass moves with the body
      decrease += e0 - e1;
      accepted = true;
      break;
    }
    if (!accepted) break;
  }
  return decrease;
}

/// A body's sums in one thread: vertices verts[0..n), in chunks of RIGID_CHUNK.
template <typename Real, typename Allowed>
struct SerialBody {
  const RigidStepView<Real>& s;  ///< the step (referenced, must outlive the body)
  const Index* verts;            ///< the body's vertex indices
  Index n;                       ///< number of vertices, > 0
  const Allowed& allow;          ///< `allow(i, z)`: whether vertex i may move to z
  Vec3T<Real>* const* extra;  ///< num_extra arrays moved along with x
  int num_extra;              ///< number of `extra` arrays, >= 0

  /// Σ term(i) over the body's vertices i, in chunks of RIGID_CHUNK (each in order, then the
  /// chunk sums in order).
  template <typename T, typename Term>
  VBD_HD T chunked(const Term& term) const {
    T total{};
    for (Index b = 0; b < n; b += RIGID_CHUNK) {
      const Index e = b + RIGID_CHUNK < n ? b + RIGID_CHUNK : n;
      T part{};
      for (Index k = b; k < e; ++k) part += term(verts[k]);
      total += part;
    }
    return total;
  }
  /// x of the body's first vertex, m (the reference point of mass()).
  VBD_HD Vec3d first() const { return cast<double>(s.x[verts[0]]); }
  /// Σ rigid_mass_term about x0.
  VBD_HD RigidMass mass(const Vec3d& x0) const {
    return chunked<RigidMass>([&](Index i) { return rigid_mass_term(s, i, x0); });
  }
  /// Σ rigid_system_term about the centre of mass c.
  VBD_HD RigidSystem system(const Vec3d& c) const {
    return chunked<RigidSystem>([&](Index i) { return rigid_system_term(s, i, c); });
  }
  /// Σ rigid_energy_term after the motion (c, R, t), J.
  VBD_HD double energy(const Vec3d& c, const Mat3d& R, const Vec3d& t) const {
    return chunked<double>([&](Index i) { return rigid_energy_term(s, i, c, R, t); });
  }
  /// Whether `allow` accepts every vertex at its place after the motion (c, R, t).
  VBD_HD bool allowed(const Vec3d& c, const Mat3d& R, const Vec3d& t) const {
    for (Index k = 0; k < n; ++k) {
      const Index i = verts[k];
      if (!allow(i, cast<Real>(c + R * (cast<double>(s.x[i]) - c) + t))) return false;
    }
    return true;
  }
  /// Applies the motion (c, R, t) to the body's vertices in x and in the `extra` arrays.
  VBD_HD void move(const Vec3d& c, const Mat3d& R, const Vec3d& t) const {
    for (int a = -1; a < num_extra; ++a) {
      Vec3T<Real>* arr = a < 0 ? s.x : extra[a];
      for (Index k = 0; k < n; ++k) rigid_move(arr, verts[k], c, R, t);
    }
  }
};

/// The rigid-mode correction of one body (vertices verts[0..n)) in one thread. `allowed(i, z)`
/// says whether vertex i may move to z (a contact displacement bound; return true when there is
/// none); a step that moves a vertex where it may not is halved like one that raises G. Each
/// accepted motion is applied to x and to the `extra` position arrays (e.g. an acceleration's
/// history, so it sees no jump). Returns the decrease of G (>= 0).
template <typename Real, typename Allowed>
VBD_HD double rigid_correct_body(const RigidStepView<Real>& s, const Index* verts, Index n,
                                 int iterations, const Allowed& allowed,
                                 Vec3T<Real>* const* extra, int num_extra) {
  if (n <= 0 || iterations <= 0) return 0.0;
  SerialBody<Real, Allowed> body{s, verts, n, allowed, extra, num_extra};
  return rigid_correct(body, iterations);
}

/// Host form: the extra arrays as a span.
template <typename Real, typename Allowed>
double rigid_correct_body(const RigidStepView<Real>& s, const Index* verts, Index n,
                          int iterations, Allowed&& allowed,
                          std::span<Vec3T<Real>* const> extra = {}) {
  return rigid_correct_body(s, verts, n, iterations, allowed, extra.data(), int(extra.size()));
}

}  // namespace vbd
