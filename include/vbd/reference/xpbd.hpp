/// \file
/// XPBD: the constraint-based method users pick instead of VBD, on the same Model and the same
/// step size (Macklin, Müller, Chentanez, "XPBD: position-based simulation of compliant
/// constrained dynamics", MIG 2016).
///
/// API (mirrors Solver)
///   XpbdSolver<Real> s(model, XpbdSettings{iterations, substeps, gravity});
///   s.step(h) → StepReport;  s.positions(), s.velocities(), s.set_positions(x),
///   s.set_velocities(v), s.set_kinematic_target(i, x), s.time()
///   pieces of one substep: begin_step(h_sub), iterate() × n, end_step()
///   constraint_counts(): what the model became
///   tet_stability_number(h): how many substeps stiff tets need (see "Stability" below)
///
/// Each substep of length h_s = h / substeps: predict x̃ = x^n + h_s v^n + h_s² g, set λ = 0,
/// then `iterations` Gauss–Seidel passes over every constraint in a fixed order (distance
/// constraints, tets, hinges, then the planes), each constraint j updating
///   Δλ_j = (−C_j − α̃_j λ_j − γ_j ∇C_j·(x − x^n)) / ((1 + γ_j) Σ_i w_i ‖∇_i C_j‖² + α̃_j)
///   x_i += w_i ∇_i C_j Δλ_j,       α̃ = α / h_s²,  γ = k_d / h_s,  w_i = 1/m_i
/// (Macklin et al. 2016, Eqs. 18 and 26; with damping β = k_d/α, which is the element's
/// stiffness-proportional Rayleigh damping for the constraint energy ½ C²/α, γ = α̃ h_s² β/h_s
/// reduces to k_d/h_s). Then v = (x − x^n)/h_s. One pass is serial and deterministic.
///
/// Elements as constraints (energy ½ C²/α each, so with one substep and iterations → ∞ the
/// result is a stationary point of the step's G for that energy):
///   spring            C = ‖x_a − x_b‖ − L, α = 1/k: the same energy as the Spring element,
///                     so XPBD then converges to the same x* as the Newton reference.
///   tet (either model) the stable Neo-Hookean constraints of Macklin & Müller, "A
///                     constraint-based formulation of stable Neo-Hookean materials", MIG 2021:
///                     deviatoric C_D = ‖F‖_F with α_D = 1/(V μ), hydrostatic C_H = det F − γ,
///                     γ = 1 + μ/λ, α_H = 1/(V λ), solved together per tet (one 2×2 system,
///                     which keeps the rest shape exactly at rest; solved one after the other
///                     they fight every iteration). Energy μ/2 ‖F‖² + λ/2 (J − γ)²: expanding
///                     at F = I + ε gives μ‖ε‖² + (λ − μ)/2 (tr ε)² + const, so μ = μ_L and
///                     λ = λ_L + μ_L match the small-strain response of the user's (E, ν), the
///                     same target the solver's elements are fitted to. The large-strain
///                     response differs from the VBD tets (no log term; StVK tets become
///                     Neo-Hookean): a different energy, as in practice.
///   membrane (cloth)  distance constraints on the triangle edges (XPBD cloth as practised),
///                     stiffness k_e = Σ_{T ∋ e} Y A_T / L_e² with Y = 4μ(λ+μ)/(λ+2μ) the
///                     membrane's 2D Young's modulus (N/m): an equilateral triangulation then
///                     has the membrane's Young's modulus (a triangular spring lattice has
///                     Y = 2k/√3 and ν = 1/3, and k_e = √3/2 Y for an interior edge), but
///                     always ν = 1/3 and no area preservation beyond that. Edge damping: the
///                     largest k_d of the edge's triangles.
///   dihedral hinge    C = θ − θ₀ (wrapped into (−π, π]), α = 1/(2 k̄): the same energy as
///                     DihedralBending; degenerate hinges are skipped.
/// Fixed (pinned, kinematic) vertices have w = 0 and follow their targets; line / plane
/// vertices use the projected gradients P ∇_i C (a restricted inverse mass w P). Planes:
/// penetrating vertices are projected back to the plane after each pass, with the
/// position-based static / kinetic friction of Macklin, Müller, Chentanez, Kim, "Unified
/// particle physics for real-time applications", SIGGRAPH 2014, §6.1 (μ_s = μ_k = μ_c, on the
/// tangential motion of the substep).
///
/// Stability of the tet constraints (measured). At rest the deviatoric and hydrostatic
/// multipliers are large and opposite (λ_D = −√3 V μ h_s², λ_H = +V μ h_s²): each tet pushes its
/// vertices by about n_s = h_s² V μ max_k w_k ‖g_k‖² element sizes one way and back, and a
/// Gauss–Seidel pass amplifies any misalignment of the two pushes from tet to tet once n_s is
/// a few units. Measured on a resting 2×2×2-cell cube (E = 1e6, ν = 0.45, h = 0.01, 20 passes,
/// 5 steps): n_s = 21 (1 substep) drifts by 14 % of its size, n_s = 5.2 (2 substeps) by 11 %,
/// n_s = 2.3 (3 substeps) by 4e-9 of it, n_s = 1.3 (4 substeps) not at all (1e-16 m).
/// n_s ~ (c h_s / ℓ)² with c = √(μ/ρ) the shear wave speed: stiff tets need substeps (Macklin &
/// Müller run this formulation with many small substeps). tet_stability_number(h) gives the
/// largest n_s for a step h; substeps = ⌈√n_s(h, 1 substep)⌉ keeps it below 1.
///
/// Accuracy. XPBD's update assumes the primal residual M(x − x̃) − ∇Cᵀλ stays zero (Macklin et
/// al. 2016, Eq. 11 onwards), which holds only while the constraint gradients do not rotate
/// between passes: with rotating gradients its fixed point is close to, not at, the step's
/// minimizer (measured on a swinging spring chain: 1e-4 relative position error after 3000
/// passes; a chain moving along its axis reaches x* to rounding). The large rest multipliers of
/// the tet constraints make this bias visible in static states too: a bar stretched by 1 %
/// (E = 2e4, ν = 0.3, h = 1/30) contracts laterally by an effective ν of 0.19 at 5 substeps
/// (n_s ≈ 1), 0.294 at 20 and 0.298 at 40, where the VBD elements (Newton) give 0.300.
///
/// Not representable (InvalidInput): a free vertex of mass 0 (w = ∞), tearing. Contacts between
/// meshes (ContactSet) are not part of the Model and are not handled here.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "vbd/solver/model.hpp"
#include "vbd/solver/settings.hpp"

namespace vbd {

/// Settings of XpbdSolver; iterations, substeps and gravity are read at every step.
struct XpbdSettings {
  int iterations = 20;  ///< Gauss–Seidel passes over all constraints per substep (>= 0)
  int substeps = 1;     ///< substeps per step (>= 1); each of length h / substeps
  Vec3d gravity{{0.0, -9.81, 0.0}};  ///< external acceleration, m/s²
  bool bending = true;  ///< dihedral hinges as bending constraints (false: drop them); read
                        ///< once, by the constructor
};

/// What the model's elements became.
struct XpbdConstraintCounts {
  Index springs = 0;         ///< distance constraints from springs
  Index membrane_edges = 0;  ///< distance constraints from membrane triangle edges
  Index tets = 0;            ///< tets (a deviatoric + a hydrostatic constraint each)
  Index hinges = 0;          ///< bending constraints
};

/// XPBD on a finalized Model (see the top of this file), with the stepping interface of Solver.
/// RealT: float or double.
template <typename RealT>
class XpbdSolver {
 public:
  using Real = RealT;              ///< scalar type
  using Vec3 = Vec3T<Real>;        ///< position / velocity vector
  using Mat3 = Mat3T<Real>;        ///< 3×3 matrix
  using ModelType = Model<Real>;   ///< the model type (default element lists)

  /// Shares `model` and builds the constraints from its elements; starts at the rest
  /// positions with zero velocities, time 0. Throws InvalidInput for a null or unfinalized
  /// model, tearing, an element type without constraint form, a free vertex of mass 0 or
  /// invalid settings.
  explicit XpbdSolver(std::shared_ptr<const ModelType> model, const XpbdSettings& settings = {});
  /// Takes `model` by value (moved into a shared model); as above.
  explicit XpbdSolver(ModelType model, const XpbdSettings& settings = {})
      : XpbdSolver(std::make_shared<const ModelType>(std::move(model)), settings) {}

  // ---- state (as in Solver) -------------------------------------------------------------
  /// The model this solver runs (shared, immutable).
  const ModelType& model() const { return *m_model; }
  /// The settings, changeable between steps (XpbdSettings::bending has no effect after the
  /// constructor).
  ///@{
  XpbdSettings& settings() { return m_settings; }
  const XpbdSettings& settings() const { return m_settings; }
  ///@}
  /// Current positions (#V), m; during a substep, the iterate.
  std::span<const Vec3> positions() const { return m_x; }
  /// Current velocities (#V), m/s: (x − x^n)/h_s after a substep, or as set.
  std::span<const Vec3> velocities() const { return m_v; }
  /// All positions (#V); fixed vertices take them as their targets too.
  void set_positions(std::span<const Vec3> x);
  /// All velocities (#V), m/s; fixed vertices ignore theirs. Throws InvalidInput for a wrong
  /// count or a non-finite value.
  void set_velocities(std::span<const Vec3> v);
  /// Target a fixed vertex reaches at the next substep and keeps (kinematic groups: their
  /// motion instead).
  void set_kinematic_target(Index v, const Vec3& x);
  /// Simulated time, s: the sum of the steps (and substeps) taken.
  double time() const { return m_time; }
  /// What the model's elements became, fixed at construction.
  XpbdConstraintCounts constraint_counts() const { return m_counts; }
  /// max over tets of n_s = (h/substeps)² V μ max_k w_k ‖g_k‖² for a step h (see the header
  /// comment: the passes are stable at rest below about 1); 0 without tets.
  double tet_stability_number(double h) const;

  // ---- stepping -------------------------------------------------------------------------
  /// `substeps` substeps of h / substeps, `iterations` passes each. On a non-finite value the
  /// state is restored to the start of the step and the report says which vertex.
  /// iterations in the report: passes done in total (substeps × iterations when ok).
  StepReport step(double h);

  /// One substep of length h: begin_step(h), then iterate() as often as wanted, then
  /// end_step(). iterate() returns false when a position became non-finite (the state is then
  /// restored to the substep's start and end_step() must not be called).
  void begin_step(double h);
  /// One pass: every constraint once, then the planes; false on a non-finite position (see
  /// above). Throws InvalidInput outside begin_step / end_step.
  bool iterate();
  /// Ends the substep: v = (x − x^n)/h, time advanced by h. The report has the passes done and
  /// the number of vertices that touched a plane. Throws InvalidInput without a begun substep.
  StepReport end_step();
  /// Predicted positions x̃ (#V) of the current substep, m.
  std::span<const Vec3> inertial_target() const { return m_y; }
  /// Positions x^n (#V) at the start of the current substep, m.
  std::span<const Vec3> step_start_positions() const { return m_x_prev; }

 private:
  struct Distance {
    Index a, b;
    Real rest, alpha, k_d;
  };
  struct Tet {
    Index v[4];
    Mat3 Dm_inv;
    Real alpha_d, alpha_h, gamma, k_d;
  };
  struct Hinge {
    Index v[4];
    Real rest, alpha, k_d;
  };

  void build();
  Vec3 project(Index i, const Vec3& d) const;
  void solve_distance(const Distance& c, Real& lambda);
  void solve_tet(const Tet& c, Real& lambda_d, Real& lambda_h);
  void solve_hinge(const Hinge& c, Real& lambda);
  void solve_planes();

  std::shared_ptr<const ModelType> m_model;
  XpbdSettings m_settings;
  std::vector<Distance> m_dist;
  std::vector<Tet> m_tets;
  std::vector<Hinge> m_hinges;
  std::vector<Real> m_lambda_dist, m_lambda_tet, m_lambda_hinge;  ///< tets: 2 each
  std::vector<Real> m_w;  ///< inverse masses (0: fixed)
  XpbdConstraintCounts m_counts;

  std::vector<Vec3> m_x, m_v, m_x_prev, m_v_start, m_y, m_target;
  std::vector<Vec3> m_x_step, m_v_step;  ///< start of step() (restored on failure)
  std::vector<unsigned char> m_in_contact;
  Real m_h = Real(0);
  double m_time = 0.0;
  int m_passes = 0;
  bool m_in_step = false;
  StepReport m_report;
};

// ---- implementation ---------------------------------------------------------------------

template <typename Real>
XpbdSolver<Real>::XpbdSolver(std::shared_ptr<const ModelType> model, const XpbdSettings& settings)
    : m_model(std::move(model)), m_settings(settings) {
  if (!m_model) throw InvalidInput("XpbdSolver: null model");
  if (!m_model->finalized()) throw InvalidInput("XpbdSolver: call Model::finalize() first");
  if (m_model->has_tearing())
    throw InvalidInput("XpbdSolver: tearing membranes are not supported (tear_stretch must be 0)");
  const Index n = m_model->num_vertices();
  const auto& cons = m_model->constraints();
  m_w.assign(n, Real(0));
  for (Index i = 0; i < n; ++i) {
    if (cons[i] == VertexConstraint::fixed) continue;
    const Real m = m_model->masses()[i];
    if (!(m > Real(0)))
      throw InvalidInput("XpbdSolver: vertex " + std::to_string(i) +
                         " is free with mass 0; XPBD needs m > 0 (or fix the vertex)");
    m_w[i] = Real(1) / m;
  }
  build();
  m_x = m_model->rest_positions();
  m_v.assign(n, Vec3::zero());
  m_x_prev = m_x;
  m_v_start = m_v;
  m_y = m_x;
  m_target = m_x;
  m_in_contact.assign(n, 0);
}

template <typename Real>
void XpbdSolver<Real>::build() {
  const auto& S = m_settings;
  if (S.iterations < 0)
    throw InvalidInput("XpbdSettings: iterations = " + std::to_string(S.iterations) +
                       ", expected >= 0");
  if (S.substeps < 1)
    throw InvalidInput("XpbdSettings: substeps = " + std::to_string(S.substeps) +
                       ", expected >= 1");
  if (!all_finite(S.gravity)) throw InvalidInput("XpbdSettings: non-finite gravity");
  const ModelType& M = *m_model;
  // Every element type of the model must have a constraint form here.
  std::apply(
      [&](const auto&... b) {
        (
            [&](const auto& block) {
              using E = typename std::remove_cvref_t<decltype(block)>::Type;
              constexpr bool known =
                  std::is_same_v<E, Spring<Real>> || std::is_same_v<E, StVKTet<Real>> ||
                  std::is_same_v<E, StableNeoHookeanTet<Real>> ||
                  std::is_same_v<E, StVKMembrane<Real>> ||
                  std::is_same_v<E, NeoHookeanMembrane<Real>> ||
                  std::is_same_v<E, DihedralBending<Real>>;
              if (!known && !block.empty())
                throw InvalidInput(std::string("XpbdSolver: ") + E::NAME + " elements (" +
                                   std::to_string(block.elements.size()) +
                                   ") have no constraint form in XPBD");
            }(b),
            ...);
      },
      M.blocks());

  for (const auto& e : M.template block<Spring<Real>>().elements)
    m_dist.push_back({e.v[0], e.v[1], e.rest_length, Real(1) / e.k, e.k_d});
  m_counts.springs = Index(m_dist.size());

  // Membrane edges: stiffness summed over the triangles sharing the edge (sorted map: a
  // fixed, deterministic order).
  struct EdgeData {
    double k = 0.0, k_d = 0.0;
  };
  std::map<std::pair<Index, Index>, EdgeData> edges;
  auto add_membranes = [&](const auto& block) {
    const auto& X = M.rest_positions();
    for (const auto& e : block.elements) {
      const double mu = double(e.mu), la = double(e.lambda);
      const double Y = 4.0 * mu * (la + mu) / (la + 2.0 * mu);
      const double A = double(e.area);
      if (!(A > 0.0) || !(Y > 0.0)) continue;  // degenerate triangle: inert element
      for (int k = 0; k < 3; ++k) {
        Index a = e.v[k], b = e.v[(k + 1) % 3];
        if (a > b) std::swap(a, b);
        const double L2 = double(squared_norm(X[a] - X[b]));
        if (!(L2 > 0.0)) continue;
        auto& d = edges[{a, b}];
        d.k += Y * A / L2;
        d.k_d = std::max(d.k_d, double(e.k_d));
      }
    }
  };
  add_membranes(M.template block<StVKMembrane<Real>>());
  add_membranes(M.template block<NeoHookeanMembrane<Real>>());
  for (const auto& [ab, d] : edges) {
    const Real L = norm(M.rest_positions()[ab.first] - M.rest_positions()[ab.second]);
    m_dist.push_back({ab.first, ab.second, L, Real(1.0 / d.k), Real(d.k_d)});
  }
  m_counts.membrane_edges = Index(edges.size());

  // Tets: small-strain Lamé parameters of the element, then μ = μ_L, λ = λ_L + μ_L.
  auto add_tet = [&](const auto& e, double mu_L, double lambda_L) {
    const double mu = mu_L, la = lambda_L + mu_L, V = double(e.volume);
    Tet t{};
    for (int k = 0; k < 4; ++k) t.v[k] = e.v[k];
    t.Dm_inv = e.Dm_inv;
    t.alpha_d = Real(1.0 / (V * mu));
    t.alpha_h = Real(1.0 / (V * la));
    t.gamma = Real(1.0 + mu / la);
    t.k_d = e.k_d;
    m_tets.push_back(t);
  };
  for (const auto& e : M.template block<StableNeoHookeanTet<Real>>().elements) {
    // Undo Smith et al.'s re-fit (μ = 4/3 μ_L, λ = λ_L + 5/6 μ_L).
    const double mu_L = 0.75 * double(e.mu);
    add_tet(e, mu_L, double(e.lambda) - 5.0 / 6.0 * mu_L);
  }
  for (const auto& e : M.template block<StVKTet<Real>>().elements)
    add_tet(e, double(e.mu), double(e.lambda));
  m_counts.tets = Index(m_tets.size());

  if (S.bending)
    for (const auto& e : M.template block<DihedralBending<Real>>().elements)
      if (e.stiffness > Real(0))
        m_hinges.push_back({{e.v[0], e.v[1], e.v[2], e.v[3]},
                            e.rest_angle,
                            Real(1) / (Real(2) * e.stiffness),
                            e.k_d});
  m_counts.hinges = Index(m_hinges.size());

  m_lambda_dist.assign(m_dist.size(), Real(0));
  m_lambda_tet.assign(2 * m_tets.size(), Real(0));
  m_lambda_hinge.assign(m_hinges.size(), Real(0));
}

template <typename Real>
double XpbdSolver<Real>::tet_stability_number(double h) const {
  const double hs = h / std::max(1, m_settings.substeps);
  double worst = 0.0;
  for (const Tet& t : m_tets) {
    double wg = 0.0;
    for (int k = 0; k < 4; ++k)
      wg = std::max(wg, double(m_w[t.v[k]]) *
                            double(squared_norm(detail::shape_gradient(t.Dm_inv, k))));
    worst = std::max(worst, hs * hs * wg / double(t.alpha_d));  // 1/α_D = V μ
  }
  return worst;
}

template <typename Real>
void XpbdSolver<Real>::set_positions(std::span<const Vec3> x) {
  if (x.size() != m_x.size())
    throw InvalidInput("XpbdSolver::set_positions: " + std::to_string(x.size()) +
                       " positions for " + std::to_string(m_x.size()) + " vertices");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!all_finite(x[i]))
      throw InvalidInput("XpbdSolver::set_positions: vertex " + std::to_string(i) +
                         ": non-finite position");
  m_x.assign(x.begin(), x.end());
  const auto& cons = m_model->constraints();
  for (std::size_t i = 0; i < x.size(); ++i)
    if (cons[i] == VertexConstraint::fixed) m_target[i] = x[i];
}

template <typename Real>
void XpbdSolver<Real>::set_velocities(std::span<const Vec3> v) {
  if (v.size() != m_v.size())
    throw InvalidInput("XpbdSolver::set_velocities: " + std::to_string(v.size()) +
                       " velocities for " + std::to_string(m_v.size()) + " vertices");
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!all_finite(v[i]))
      throw InvalidInput("XpbdSolver::set_velocities: vertex " + std::to_string(i) +
                         ": non-finite velocity");
  m_v.assign(v.begin(), v.end());
}

template <typename Real>
void XpbdSolver<Real>::set_kinematic_target(Index v, const Vec3& x) {
  if (v < 0 || v >= m_model->num_vertices())
    throw InvalidInput("XpbdSolver::set_kinematic_target: vertex index " + std::to_string(v) +
                       " out of range [0, " + std::to_string(m_model->num_vertices()) + ")");
  if (m_model->constraints()[v] != VertexConstraint::fixed)
    throw InvalidInput("XpbdSolver::set_kinematic_target: vertex " + std::to_string(v) +
                       " is not fixed (call Model::fix_vertex first)");
  if (!all_finite(x))
    throw InvalidInput("XpbdSolver::set_kinematic_target: vertex " + std::to_string(v) +
                       ": non-finite target");
  m_target[v] = x;
}

template <typename Real>
typename XpbdSolver<Real>::Vec3 XpbdSolver<Real>::project(Index i, const Vec3& d) const {
  const Vec3& a = m_model->constraint_axes()[i];
  switch (m_model->constraints()[i]) {
    case VertexConstraint::line: return dot(a, d) * a;
    case VertexConstraint::plane: return d - dot(a, d) * a;
    case VertexConstraint::fixed: return Vec3::zero();
    default: return d;
  }
}

template <typename Real>
void XpbdSolver<Real>::begin_step(double h) {
  if (!(h > 0) || !std::isfinite(h))
    throw InvalidInput("XpbdSolver: time step h = " + std::to_string(h) +
                       ", expected a finite value > 0");
  m_h = Real(h);
  m_report = StepReport{};
  m_passes = 0;
  m_x_prev = m_x;
  m_v_start = m_v;
  const auto& cons = m_model->constraints();
  if (!m_model->kinematic_groups().empty()) {
    const auto& X = m_model->rest_positions();
    for (const auto& group : m_model->kinematic_groups())
      for (Index v : group.vertices)
        m_target[v] = cast<Real>(group.motion.at(cast<double>(X[v]), m_time + h));
  }
  const Vec3 g = cast<Real>(m_settings.gravity);
  for (Index i = 0; i < m_model->num_vertices(); ++i) {
    if (cons[i] == VertexConstraint::fixed) {
      m_x[i] = m_y[i] = m_target[i];
      continue;
    }
    m_y[i] = m_x_prev[i] + project(i, m_h * m_v[i] + (m_h * m_h) * g);
    m_x[i] = m_y[i];
    m_in_contact[i] = 0;
  }
  std::fill(m_lambda_dist.begin(), m_lambda_dist.end(), Real(0));
  std::fill(m_lambda_tet.begin(), m_lambda_tet.end(), Real(0));
  std::fill(m_lambda_hinge.begin(), m_lambda_hinge.end(), Real(0));
  m_in_step = true;
}

template <typename Real>
void XpbdSolver<Real>::solve_distance(const Distance& c, Real& lambda) {
  const Vec3 d = m_x[c.a] - m_x[c.b];
  const Real l = norm(d);
  if (!(l > Real(0))) return;  // coincident ends: no direction
  const Vec3 n = (Real(1) / l) * d;
  const Vec3 ga = project(c.a, n), gb = project(c.b, -n);
  const Real wa = m_w[c.a], wb = m_w[c.b];
  const Real at = c.alpha / (m_h * m_h);
  const Real gamma = c.k_d / m_h;
  const Real denom = (Real(1) + gamma) * (wa * squared_norm(ga) + wb * squared_norm(gb)) + at;
  if (!(denom > Real(0)) || (wa == Real(0) && wb == Real(0))) return;
  Real rhs = -(l - c.rest) - at * lambda;
  if (gamma > Real(0))
    rhs -= gamma * (dot(ga, m_x[c.a] - m_x_prev[c.a]) + dot(gb, m_x[c.b] - m_x_prev[c.b]));
  const Real dl = rhs / denom;
  lambda += dl;
  m_x[c.a] += (wa * dl) * ga;
  m_x[c.b] += (wb * dl) * gb;
}

template <typename Real>
void XpbdSolver<Real>::solve_tet(const Tet& c, Real& lambda_d, Real& lambda_h) {
  using std::sqrt;
  Vec3 xs[4];
  for (int k = 0; k < 4; ++k) xs[k] = m_x[c.v[k]];
  const Mat3 F = detail::deformation_gradient(c.Dm_inv, xs);
  const Real fn = sqrt(frobenius_dot(F, F));
  if (!(fn > Real(0))) return;  // collapsed to a point: no direction
  const Real C_d = fn;
  const Real C_h = determinant(F) - c.gamma;
  const Mat3 dCd = (Real(1) / fn) * F;  // ∂C_D/∂F
  const Mat3 dCh = cofactor(F);         // ∂C_H/∂F
  Vec3 gd[4], gh[4];
  Real w[4];
  Real a00 = 0, a01 = 0, a11 = 0, vd = 0, vh = 0;
  for (int k = 0; k < 4; ++k) {
    const Index i = c.v[k];
    const Vec3 s = detail::shape_gradient(c.Dm_inv, k);
    gd[k] = project(i, dCd * s);
    gh[k] = project(i, dCh * s);
    w[k] = m_w[i];
    a00 += w[k] * squared_norm(gd[k]);
    a01 += w[k] * dot(gd[k], gh[k]);
    a11 += w[k] * squared_norm(gh[k]);
    if (c.k_d > Real(0)) {
      const Vec3 u = xs[k] - m_x_prev[i];
      vd += dot(gd[k], u);
      vh += dot(gh[k], u);
    }
  }
  if (w[0] == Real(0) && w[1] == Real(0) && w[2] == Real(0) && w[3] == Real(0)) return;
  const Real h2 = m_h * m_h;
  const Real atd = c.alpha_d / h2, ath = c.alpha_h / h2;
  const Real gamma = c.k_d / m_h;
  // (1 + γ) J W Jᵀ + diag(α̃) [Δλ_D, Δλ_H] = −C − α̃ λ − γ J (x − x^n)
  const Real s = Real(1) + gamma;
  const Real A00 = s * a00 + atd, A01 = s * a01, A11 = s * a11 + ath;
  const Real b0 = -C_d - atd * lambda_d - gamma * vd;
  const Real b1 = -C_h - ath * lambda_h - gamma * vh;
  const Real det = A00 * A11 - A01 * A01;
  if (!(det > Real(0))) return;
  const Real dld = (A11 * b0 - A01 * b1) / det;
  const Real dlh = (A00 * b1 - A01 * b0) / det;
  lambda_d += dld;
  lambda_h += dlh;
  for (int k = 0; k < 4; ++k)
    if (w[k] > Real(0)) m_x[c.v[k]] += w[k] * (dld * gd[k] + dlh * gh[k]);
}

template <typename Real>
void XpbdSolver<Real>::solve_hinge(const Hinge& c, Real& lambda) {
  using B = DihedralBending<Real>;
  Vec3 xs[4];
  for (int k = 0; k < 4; ++k) xs[k] = m_x[c.v[k]];
  typename B::Geometry g;
  if (!B::geometry(xs, g)) return;  // degenerate hinge: switched off, as in the element
  Real C = g.theta - c.rest;
  if (C > B::PI) C -= Real(2) * B::PI;
  else if (C <= -B::PI) C += Real(2) * B::PI;
  Vec3 gr[4];
  Real sum = 0, v = 0;
  for (int k = 0; k < 4; ++k) {
    gr[k] = project(c.v[k], B::angle_gradient(g, k));
    sum += m_w[c.v[k]] * squared_norm(gr[k]);
    if (c.k_d > Real(0)) v += dot(gr[k], xs[k] - m_x_prev[c.v[k]]);
  }
  const Real at = c.alpha / (m_h * m_h);
  const Real gamma = c.k_d / m_h;
  const Real denom = (Real(1) + gamma) * sum + at;
  if (!(sum > Real(0)) || !(denom > Real(0))) return;
  const Real dl = (-C - at * lambda - gamma * v) / denom;
  lambda += dl;
  for (int k = 0; k < 4; ++k) m_x[c.v[k]] += (m_w[c.v[k]] * dl) * gr[k];
}

template <typename Real>
void XpbdSolver<Real>::solve_planes() {
  const auto& planes = m_model->planes();
  if (planes.empty()) return;
  const auto& cons = m_model->constraints();
  for (Index i = 0; i < m_model->num_vertices(); ++i) {
    if (cons[i] == VertexConstraint::fixed) continue;
    for (const auto& p : planes) {
      const Real d = dot(p.point - m_x[i], p.normal);
      if (!(d > Real(0))) continue;
      m_in_contact[i] = 1;
      m_x[i] += project(i, d * p.normal);
      if (p.mu_c > Real(0)) {
        // Static / kinetic friction on the substep's tangential motion (Macklin et al. 2014).
        const Vec3 dx = m_x[i] - m_x_prev[i];
        const Vec3 t = dx - dot(dx, p.normal) * p.normal;
        const Real lt = norm(t);
        const Real limit = p.mu_c * d;
        if (lt > Real(0)) {
          const Real f = lt < limit ? Real(1) : limit / lt;
          m_x[i] -= project(i, f * t);
        }
      }
    }
  }
}

template <typename Real>
bool XpbdSolver<Real>::iterate() {
  if (!m_in_step) throw InvalidInput("XpbdSolver::iterate: call begin_step first");
  for (std::size_t k = 0; k < m_dist.size(); ++k) solve_distance(m_dist[k], m_lambda_dist[k]);
  for (std::size_t k = 0; k < m_tets.size(); ++k)
    solve_tet(m_tets[k], m_lambda_tet[2 * k], m_lambda_tet[2 * k + 1]);
  for (std::size_t k = 0; k < m_hinges.size(); ++k) solve_hinge(m_hinges[k], m_lambda_hinge[k]);
  solve_planes();
  ++m_passes;
  for (std::size_t i = 0; i < m_x.size(); ++i)
    if (!all_finite(m_x[i])) {
      m_report.status = StepStatus::non_finite;
      m_report.message = "XPBD: non-finite position at vertex " + std::to_string(i) +
                         " after pass " + std::to_string(m_passes);
      m_report.iterations = m_passes;
      m_x = m_x_prev;
      m_v = m_v_start;
      m_in_step = false;
      return false;
    }
  return true;
}

template <typename Real>
StepReport XpbdSolver<Real>::end_step() {
  if (!m_in_step) throw InvalidInput("XpbdSolver::end_step: call begin_step first");
  const Real inv_h = Real(1) / m_h;
  Index contacts = 0;
  for (std::size_t i = 0; i < m_x.size(); ++i) {
    m_v[i] = inv_h * (m_x[i] - m_x_prev[i]);
    contacts += m_in_contact[i];
  }
  m_report.iterations = m_passes;
  m_report.active_plane_contacts = contacts;
  m_time += double(m_h);
  m_in_step = false;
  return m_report;
}

template <typename Real>
StepReport XpbdSolver<Real>::step(double h) {
  if (!(h > 0) || !std::isfinite(h))
    throw InvalidInput("XpbdSolver: time step h = " + std::to_string(h) +
                       ", expected a finite value > 0");
  const int n = m_settings.substeps;
  if (n < 1)
    throw InvalidInput("XpbdSettings: substeps = " + std::to_string(n) + ", expected >= 1");
  if (m_settings.iterations < 0)
    throw InvalidInput("XpbdSettings: iterations = " + std::to_string(m_settings.iterations) +
                       ", expected >= 0");
  m_x_step = m_x;
  m_v_step = m_v;
  const double t0 = m_time;
  StepReport total;
  for (int s = 0; s < n; ++s) {
    begin_step(h / n);
    for (int k = 0; k < m_settings.iterations; ++k)
      if (!iterate()) {
        total = m_report;
        total.iterations += s * m_settings.iterations;
        m_x = m_x_step;
        m_v = m_v_step;
        m_time = t0;
        return total;
      }
    const StepReport r = end_step();
    total.iterations += r.iterations;
    total.active_plane_contacts = r.active_plane_contacts;
  }
  m_time = t0 + h;  // no drift from summing h / n
  return total;
}

}  // namespace vbd
