// CudaSolver's implementation, written once for both device systems (include/vbd/cuda/solver.hpp):
// cuda_solver.cu compiles it with nvcc (CUDA), cuda_solver_omp.cpp with the host compiler on
// Thrust's OpenMP system. Every loop goes through the launch layer (launch.hpp); every
// per-vertex and per-element computation is a VBD_HD function shared with the CPU solver, and
// each stage below mirrors the Solver stage of the same name (solver.hpp), in the same order.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "launch.hpp"
#include "vbd/cuda/solver.hpp"
#include "vbd/solver/rigid_correction.hpp"
#include "vbd/solver/solver.hpp"  // detail::describe_non_finite, free_bodies
#include "vbd/solver/vertex_kernel.hpp"

namespace vbd::cuda {

namespace detail {

// One element type's rest data on the device, and its kernel view (ElementBlock::view).
template <typename E>
struct DeviceBlock {
  using Type = E;
  using Real = typename E::Real;
  using Local = typename vbd::detail::LocalRecordOf<E>::type;
  Buffer<typename E::Element> elements;
  Buffer<Index> first, last;
  Buffer<Incidence> entries;
  Buffer<Local> local;
  Buffer<IndexRange> local_range;
  Buffer<Real> local_k_d;
  bool local_k_d_uniform = false;  // ElementBlock::local_k_d_uniform

  void upload(const ElementBlock<E>& b) {
    elements.assign(b.elements);
    first.assign(b.first);
    last.assign(b.last);
    entries.assign(b.entries);
    if constexpr (HasVertexLocal<E>) {
      local.assign(b.local);
      local_range.assign(b.local_range);
      local_k_d.assign(b.local_k_d);
      local_k_d_uniform = b.local_k_d_uniform;
    }
  }
  kernel::BlockView<E> view() const {
    kernel::BlockView<E> v;
    v.elements = elements.data();
    v.num_elements = Index(elements.size());
    v.first = first.data();
    v.last = last.data();
    v.entries = entries.data();
    if constexpr (HasVertexLocal<E>) {
      if (local.size() > 0) {
        v.local = local.data();
        v.local_range = local_range.data();
        v.local_k_d = local_k_d.size() > 0 ? local_k_d.data() : nullptr;
        v.local_k_d_uniform = local_k_d_uniform;
      }
    }
    return v;
  }
  std::size_t bytes() const {
    return elements.bytes() + first.bytes() + last.bytes() + entries.bytes() + local.bytes() +
           local_range.bytes() + local_k_d.bytes();
  }
};

template <typename Tuple>
struct DeviceBlocksOf;
template <typename... E>
struct DeviceBlocksOf<std::tuple<E...>> {
  using type = std::tuple<DeviceBlock<E>...>;
};

// ---- the functors each stage launches (one index each) ------------------------------------

// Solver::predict_inertial_target and make_initial_guess, per vertex. moved[i]: a fixed
// vertex's target differs from x^t.
template <typename Real>
struct PredictF {
  using Vec3 = Vec3T<Real>;
  Vec3* x;
  Vec3* y;
  const Vec3* x_prev;
  const Vec3* v;
  const Vec3* v_prev;
  const Vec3* target;
  const VertexConstraint* cons;
  const Vec3* axis;
  unsigned char* moved;
  Vec3 g, g_dir;
  Real g_norm, h;
  Real drag;       // 1/(1 + c h) with SolverSettings::drag c > 0 (as Solver::predict_inertial_target)
  bool has_drag;
  const Real* factor;  // per-vertex drag factors instead of `drag` (body drag), or null
  Initialization init;
  VBD_HD void operator()(Index i) const {
    if (cons[i] == VertexConstraint::fixed) {
      bool m = false;
      for (int c = 0; c < 3; ++c) m = m || target[i][c] != x_prev[i][c];
      moved[i] = m ? 1 : 0;
      x[i] = target[i];
      y[i] = target[i];
      return;
    }
    moved[i] = 0;
    const Vec3 xt = x_prev[i];
    const Real drag = factor ? factor[i] : this->drag;
    const Vec3 yi = has_drag ? xt + drag * (h * v[i] + (h * h) * g) : xt + h * v[i] + (h * h) * g;
    Vec3 guess = xt;
    switch (init) {
      case Initialization::previous_position: break;
      case Initialization::inertia: guess = xt + (has_drag ? drag * (h * v[i]) : h * v[i]); break;
      case Initialization::inertial_target: guess = yi; break;
      case Initialization::adaptive: {
        Real s = Real(0);
        if (g_norm > Real(0)) {
          const Real a_t = dot((Real(1) / h) * (v[i] - v_prev[i]), g_dir);
          const Real r = a_t / g_norm;
          s = r < Real(0) ? Real(0) : (Real(1) < r ? Real(1) : r);  // std::clamp(r, 0, 1)
        }
        if (has_drag) guess = xt + drag * (h * v[i] + (h * h * s) * g);
        else guess = xt + h * v[i] + (h * h * s) * g;
        break;
      }
    }
    x[i] = xt + kernel::project_to_subspace(cons[i], axis[i], guess - xt);
    y[i] = xt + kernel::project_to_subspace(cons[i], axis[i], yi - xt);
  }
};

// Solver::guard_initial_guess, the vertex terms: kinetic + gravity + planes (scale = false) or
// the magnitudes for the rounding slack (scale = true).
template <typename Real>
struct GuardVertexF {
  using Vec3 = Vec3T<Real>;
  const Vec3* x_prev;
  const Vec3* v;
  const Vec3* X;
  const Real* mass;
  const VertexConstraint* cons;
  const Plane<Real>* planes;
  int num_planes;
  Vec3 g;
  bool scale;
  double* out;
  VBD_HD void operator()(Index i) const {
    using std::abs;
    if (cons[i] == VertexConstraint::fixed) {
      out[i] = 0.0;
      return;
    }
    const Vec3& x = x_prev[i];
    if (scale) {
      out[i] = 0.5 * double(mass[i]) * double(squared_norm(v[i])) +
               abs(double(mass[i]) * double(dot(g, x - X[i])));
      return;
    }
    double d = 0.5 * double(mass[i]) * double(squared_norm(v[i]));
    const double u = -double(mass[i]) * double(dot(g, x - X[i]));
    for (int k = 0; k < num_planes; ++k)
      d += plane_penalty(double(planes[k].k_c), double(plane_depth(planes[k], x)));
    out[i] = d + u;
  }
};

// Element energies at x (Solver::objective, the guard's elastic part) or, with `driven`, the
// change from moving the fixed vertices from x_prev to their targets in x.
template <typename E>
struct ElementEnergyF {
  using Real = typename E::Real;
  using Vec3 = Vec3T<Real>;
  const typename E::Element* elements;
  const Vec3* x;
  const Vec3* x_prev;
  const VertexConstraint* cons;
  bool driven;
  double* out;
  VBD_HD void operator()(Index k) const {
    const auto& el = elements[k];
    Vec3 xs[E::VERTICES];
    if (!driven) {
      for (int q = 0; q < E::VERTICES; ++q) xs[q] = x[el.v[q]];
      out[k] = double(E::energy(el, xs));
      return;
    }
    Vec3 xd[E::VERTICES];
    bool moved = false;
    for (int q = 0; q < E::VERTICES; ++q) {
      const Index v = el.v[q];
      xs[q] = x_prev[v];
      xd[q] = cons[v] == VertexConstraint::fixed ? x[v] : x_prev[v];
      for (int c = 0; c < 3; ++c) moved = moved || xd[q][c] != xs[q][c];
    }
    out[k] = moved ? double(E::energy(el, xd)) - double(E::energy(el, xs)) : 0.0;
  }
};

// Solver::objective, the vertex terms.
template <typename Real>
struct ObjectiveVertexF {
  using Vec3 = Vec3T<Real>;
  const Vec3* x;
  const Vec3* y;
  const Vec3* x_prev;
  const Real* mass;
  const VertexConstraint* cons;
  const Plane<Real>* planes;
  int num_planes;
  Real half_inv_h2, h;
  double* out;
  VBD_HD void operator()(Index i) const {
    double g = 0.0;
    if (cons[i] != VertexConstraint::fixed)
      g = double(half_inv_h2 * mass[i] * squared_norm(x[i] - y[i]));
    for (int k = 0; k < num_planes; ++k) g += double(plane_energy(planes[k], x[i], x_prev[i], h));
    out[i] = g;
  }
};

// Solver::residual_norm's terms ‖P_i f_i‖², and measure_initial_residual's force scale terms.
// The sweep's form of the accumulation (`project`: SolverSettings::psd_projection), as the
// CPU solver's residual_norm.
template <typename Real, typename View>
struct ResidualF {
  View s;
  double* out;
  bool project;
  VBD_HD void operator()(Index i) const {
    if (s.constraint[i] == VertexConstraint::fixed) {
      out[i] = 0.0;
      return;
    }
    Vec3T<Real> f;
    Mat3T<Real> H;
    if (project) kernel::accumulate_vertex<true>(s, i, f, H);
    else kernel::accumulate_vertex<false>(s, i, f, H);
    out[i] = double(squared_norm(kernel::project_to_subspace(s.constraint[i], s.axis[i], f)));
  }
};

// The squares of the rounding floor of the residual (kernel::residual_rounding_term).
template <typename Real, typename View>
struct RoundingFloorF {
  View s;
  double* out;
  VBD_HD void operator()(Index i) const { out[i] = kernel::residual_rounding_term(s, i); }
};

template <typename Real>
struct ForceScaleF {
  using Vec3 = Vec3T<Real>;
  const Vec3* x;
  const Vec3* y;
  const Real* mass;
  const VertexConstraint* cons;
  Real inv_h2;
  Vec3 ga;
  bool gravity;  // the m a_ext term instead of the inertial one
  double* out;
  VBD_HD void operator()(Index i) const {
    if (cons[i] == VertexConstraint::fixed) {
      out[i] = 0.0;
      return;
    }
    out[i] = gravity ? double(squared_norm(mass[i] * ga))
                     : double(squared_norm((mass[i] * inv_h2) * (x[i] - y[i])));
  }
};

static_assert(CHUNK == RIGID_CHUNK, "the rigid sums must be chunked as SerialBody chunks them");

// What a sweep's updates found (the CPU's ChunkFlags), raised from inside the launches so the
// host reads them once per sweep: singular updates, and the first failing color with its lowest
// non-finite vertex as one key, (color << 32) | vertex, kept by an atomic min.
struct SweepFlags {
  Flag bad_key;
  Flag skipped;
};
constexpr Flag NO_BAD = ~Flag(0);

struct ResetSweepFlagsF {
  SweepFlags* f;
  VBD_HD void operator()(Index) const {
    f->bad_key = NO_BAD;
    f->skipped = 0;
  }
};

// The sweep: one kernel::update_vertex per vertex of a color. Once a color met a non-finite
// update the later colors do nothing (the CPU stops there and restores the step; the state at
// that point is what the message describes).
template <bool PROJECT, typename Real, typename View>
struct UpdateF {
  View s;
  kernel::UpdateParams<Real> p;
  const Index* verts;
  unsigned char* in_contact;
  SweepFlags* flags;
  Flag color;
  VBD_HD void operator()(Index k) const {
    if ((atomic_load(&flags->bad_key) >> 32) < color) return;
    const Index i = verts[k];
    kernel::NoExtra extra;
    bool contact = false;
    const kernel::UpdateOutcome r = kernel::update_vertex<PROJECT>(s, i, p, extra, contact);
    in_contact[i] = contact ? 1 : 0;
    if (r == kernel::UpdateOutcome::singular) atomic_add(&flags->skipped, 1);
    else if (r == kernel::UpdateOutcome::non_finite)
      atomic_min(&flags->bad_key, (color << 32) | Flag(std::uint32_t(i)));
  }
};

// Solver::accelerate's extrapolation.
template <typename Real>
struct ChebyshevF {
  using Vec3 = Vec3T<Real>;
  Vec3* x;
  const Vec3* prev2;
  const VertexConstraint* cons;
  const unsigned char* in_contact;
  Real w;
  VBD_HD void operator()(Index i) const {
    if (cons[i] == VertexConstraint::fixed || in_contact[i]) return;
    x[i] = w * (x[i] - prev2[i]) + prev2[i];
  }
};

// Free vertices back to x^t (the energy guard's reset).
template <typename Real>
struct ResetFreeF {
  Vec3T<Real>* x;
  const Vec3T<Real>* x_prev;
  const VertexConstraint* cons;
  VBD_HD void operator()(Index i) const {
    if (cons[i] != VertexConstraint::fixed) x[i] = x_prev[i];
  }
};

template <typename Real>
struct AnyPosition {
  VBD_HD bool operator()(Index, const Vec3T<Real>&) const { return true; }
};

// Solver::correct_rigid_modes for the bodies of at most `max_serial` vertices: one thread per
// body, rigid_correct_body (the larger ones are left to ParallelBody).
template <typename Real>
struct RigidF {
  RigidStepView<Real> s;
  const Index* offsets;
  const Index* vertices;
  int iterations;
  Vec3T<Real>* hist1;
  Vec3T<Real>* hist2;
  int num_extra;
  Index max_serial;
  double* out;
  VBD_HD void operator()(Index b) const {
    const Index n = offsets[b + 1] - offsets[b];
    if (n > max_serial) {
      out[b] = 0.0;
      return;
    }
    Vec3T<Real>* extra[2] = {hist1, hist2};
    out[b] = rigid_correct_body(s, vertices + offsets[b], n, iterations, AnyPosition<Real>{}, extra,
                                num_extra);
  }
};

// The per-vertex terms of the rigid correction over one body's vertices (rigid_correction.hpp).
template <typename Real>
struct RigidMassF {
  RigidStepView<Real> s;
  const Index* verts;
  Vec3d x0;
  VBD_HD RigidMass operator()(Index k) const { return rigid_mass_term(s, verts[k], x0); }
};
template <typename Real>
struct RigidSystemF {
  RigidStepView<Real> s;
  const Index* verts;
  Vec3d c;
  VBD_HD RigidSystem operator()(Index k) const { return rigid_system_term(s, verts[k], c); }
};
template <typename Real>
struct RigidEnergyF {
  RigidStepView<Real> s;
  const Index* verts;
  Vec3d c, t;
  Mat3d R;
  VBD_HD double operator()(Index k) const { return rigid_energy_term(s, verts[k], c, R, t); }
};
template <typename Real>
struct RigidMoveF {
  Vec3T<Real>* arr[3];
  int num_arrays;
  const Index* verts;
  Vec3d c, t;
  Mat3d R;
  VBD_HD void operator()(Index k) const {
    for (int a = 0; a < num_arrays; ++a) rigid_move(arr[a], verts[k], c, R, t);
  }
};
struct AddAssign {
  template <typename T>
  VBD_HD T operator()(T a, const T& b) const {
    a += b;
    return a;
  }
};

// A large body's correction (rigid_correct's Body): every sum a chunked device reduction in the
// order SerialBody adds, every motion a launch; the same bits as one thread would give.
template <typename Real>
struct ParallelBody {
  RigidStepView<Real> s;
  const Index* verts;  // device
  Index n;
  Index first_vertex;  // host copy of verts[0]
  const Buffer<Vec3T<Real>>* x;
  Vec3T<Real>* extra[2];
  int num_extra;
  Partials<RigidMass>* mass_sums;
  Partials<RigidSystem>* system_sums;
  Partials<double>* energy_sums;

  Vec3d first() const {
    Vec3T<Real> v;
    x->download_one(std::size_t(first_vertex), v);
    return cast<double>(v);
  }
  RigidMass mass(const Vec3d& x0) {
    return mass_sums->reduce(n, RigidMassF<Real>{s, verts, x0}, AddAssign{}, RigidMass{});
  }
  RigidSystem system(const Vec3d& c) {
    return system_sums->reduce(n, RigidSystemF<Real>{s, verts, c}, AddAssign{}, RigidSystem{});
  }
  double energy(const Vec3d& c, const Mat3d& R, const Vec3d& t) {
    return energy_sums->reduce(n, RigidEnergyF<Real>{s, verts, c, t, R}, Plus{}, 0.0);
  }
  bool allowed(const Vec3d&, const Mat3d&, const Vec3d&) const { return true; }
  void move(const Vec3d& c, const Mat3d& R, const Vec3d& t) {
    RigidMoveF<Real> f{{s.x, extra[0], extra[1]}, 1 + num_extra, verts, c, t, R};
    launch(n, f);
  }
};

template <typename Real>
struct VelocityF {
  using Vec3 = Vec3T<Real>;
  Vec3* v;
  const Vec3* x;
  const Vec3* x_prev;
  Real inv_h;
  VBD_HD void operator()(Index i) const { v[i] = inv_h * (x[i] - x_prev[i]); }
};

template <typename T>
struct ScatterF {
  T* dst;
  const Index* idx;
  const T* val;
  VBD_HD void operator()(Index k) const { dst[idx[k]] = val[k]; }
};


}  // namespace detail

// ---- the solver --------------------------------------------------------------------------------

template <typename Real>
struct CudaSolver<Real>::Impl {
  using Elements = ElementTypes<Real>;
  using View = typename vbd::detail::SystemViewOf<Real, Elements>::type;
  using Blocks = typename detail::DeviceBlocksOf<Elements>::type;

  std::shared_ptr<const ModelType> model;
  SolverSettings settings;
  double max_lame_ratio = 0.0;

  // rest data
  detail::Buffer<Real> mass;
  // drag per body (Solver::set_body_drag): the inertia weights and drag factors of
  // vbd::detail::drag_inertia, for the step size and global drag they were made with
  std::vector<BodyDrag> h_body_drag;
  bool body_drag_on = false, body_drag_dirty = false;
  bool inertia_active = false;  // y and inv_h2 of the current/last step use `inertia`
  std::vector<double> h_surface_area;
  detail::Buffer<Real> inertia, drag_factor;
  double inertia_h = 0.0, inertia_drag = 0.0;
  const Real* inertia_mass() const { return inertia_active ? inertia.data() : mass.data(); }
  detail::Buffer<Vec3> X;
  detail::Buffer<Plane<Real>> planes;
  Blocks blocks;
  // run-time state (device) and its host mirrors where the host edits it between steps
  detail::Buffer<Vec3> x, v, x_prev, v_prev, v_start, y, target;
  detail::Buffer<VertexConstraint> cons;
  detail::Buffer<Vec3> axis;
  detail::Buffer<unsigned char> in_contact, moved;
  std::vector<VertexConstraint> h_cons;
  std::vector<Vec3> h_axis, h_target;
  bool groups_dirty = false;  // constraints changed: rebuild the color groups and bodies
  // colors of free vertices, bodies
  std::vector<Index> group_offsets{0};
  detail::Buffer<Index> group_vertices;
  Index num_free = 0;
  BodyPartition bodies;
  detail::Buffer<Index> body_offsets, body_vertices;
  detail::Buffer<double> body_out;
  std::vector<double> h_body_out;
  // kinematic groups: the fixed vertices they drive, their targets at t + h
  std::vector<Index> h_kin_idx;
  std::vector<Vec3> h_kin_val;
  detail::Buffer<Index> kin_idx;
  detail::Buffer<Vec3> kin_val;
  // Chebyshev history
  detail::Buffer<Vec3> cheb_prev1, cheb_prev2, cheb_xbar;
  // sums
  detail::Buffer<double> terms;
  detail::ChunkedSum sum;
  detail::Partials<long long> counts;
  detail::Buffer<detail::SweepFlags> sweep_flags;  // one
  detail::Partials<RigidMass> rigid_mass_sums;
  detail::Partials<RigidSystem> rigid_system_sums;
  detail::Partials<double> rigid_energy_sums;
  // Bodies above this many vertices are corrected by parallel reductions, the others one thread
  // each (the same bits either way: rigid_correction.hpp).
  static constexpr Index RIGID_SERIAL_MAX = 4 * RIGID_CHUNK;

  Real h = Real(0), inv_h2 = Real(0), drag = Real(1);  // as Solver's m_h, m_inv_h2, m_drag
  double time = 0.0;
  int sweeps = 0;
  int cheb_n = 0;
  double omega = 1.0;
  double prev_objective = 0.0;
  int rigid_at_sweep = -1;
  double force_scale = 0.0;
  long long skipped = 0;
  bool targets_moved = false;
  bool in_step = false;
  std::vector<Plane<Real>> h_planes;  // host copy of `planes` (set_plane)
  std::vector<Vec3d> h_plane_start;   // each plane's point at the step's start (Solver's m_plane_start)
  double guard_energy = 0.0;
  bool guard_energy_valid = false;
  Vec3d guard_gravity = Vec3d::zero();
  std::size_t guard_vertices = 0;
  StepReport report;

  Impl(std::shared_ptr<const ModelType> m, const SolverSettings& s)
      : model(std::move(m)), settings(s) {
    if (!model) throw InvalidInput("CudaSolver: null model");
    if (!model->finalized()) throw InvalidInput("CudaSolver: call Model::finalize() first");
    if (model->has_tearing())
      throw InvalidInput("CudaSolver: the model has tearable elements; tearing is not supported "
                         "by the device backend yet (use vbd::Solver)");
    if (!device_available())
      throw InvalidInput(std::string("CudaSolver: no device to run on (") + device_system() +
                         " build; no CUDA device found)");
    const Index n = model->num_vertices();
    mass.assign(model->masses());
    X.assign(model->rest_positions());
    h_planes = model->planes();
    for (const auto& p : h_planes) h_plane_start.push_back(cast<double>(p.point));
    planes.assign(h_planes);
    std::apply([&](auto&... b) { (upload_block(b), ...); }, blocks);
    h_cons = model->constraints();
    h_axis = model->constraint_axes();
    h_target = model->rest_positions();
    cons.assign(h_cons);
    axis.assign(h_axis);
    target.assign(h_target);
    x.assign(model->rest_positions());
    x_prev.assign(model->rest_positions());
    y.assign(model->rest_positions());
    std::vector<Vec3> zero(std::size_t(n), Vec3::zero());
    v.assign(zero);
    v_prev.assign(zero);
    v_start.assign(zero);
    std::vector<unsigned char> zb(std::size_t(n), 0);
    in_contact.assign(zb);
    moved.assign(zb);
    std::size_t max_terms = std::size_t(n);
    std::apply(
        [&](const auto&... b) {
          ((max_terms = std::max(max_terms, b.elements.size())), ...);
        },
        model->blocks());
    terms.resize(max_terms);
    sum.reserve(max_terms);
    counts.reserve(std::size_t(n));
    sweep_flags.resize(1);
    rigid_mass_sums.reserve(std::size_t(n));
    rigid_system_sums.reserve(std::size_t(n));
    rigid_energy_sums.reserve(std::size_t(n));
    if (settings.chebyshev) reserve_chebyshev();
    max_lame_ratio = vbd::detail::max_lame_ratio(*model);
    // Each driven vertex once (a vertex in two groups takes the last group's motion, as on the
    // CPU; one writer per target).
    for (const auto& g : model->kinematic_groups())
      for (Index vtx : g.vertices) h_kin_idx.push_back(vtx);
    std::sort(h_kin_idx.begin(), h_kin_idx.end());
    h_kin_idx.erase(std::unique(h_kin_idx.begin(), h_kin_idx.end()), h_kin_idx.end());
    h_kin_val.resize(h_kin_idx.size());
    kin_idx.assign(h_kin_idx);
    kin_val.resize(h_kin_idx.size());
    build_groups();
  }

  template <typename E>
  void upload_block(detail::DeviceBlock<E>& b) {
    b.upload(model->template block<E>());
  }

  void reserve_chebyshev() {
    const std::size_t n = x.size();
    cheb_prev1.resize(n);
    cheb_prev2.resize(n);
    cheb_xbar.resize(n);
  }

  View view() {
    View s;
    s.num_vertices = Index(x.size());
    s.mass = inertia_mass();
    s.x = x.data();
    s.x_t = x_prev.data();
    s.y = y.data();
    s.constraint = cons.data();
    s.axis = axis.data();
    s.planes = planes.data();
    s.num_planes = int(planes.size());
    s.h = h;
    s.inv_h = h > Real(0) ? Real(1) / h : Real(0);
    s.inv_h2 = inv_h2;
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      ((kernel::get<int(I)>(s.blocks) = std::get<I>(blocks).view()), ...);
    }(std::make_index_sequence<std::tuple_size_v<Blocks>>{});
    return s;
  }

  Index n() const { return Index(x.size()); }

  // Solver::build_groups: the free vertices of each color (flattened), the free bodies.
  void build_groups() {
    const std::span<const VertexConstraint> c(h_cons);
    std::vector<Index> flat;
    group_offsets.assign(1, 0);
    for (const auto& g : vbd::detail::free_color_groups(*model, c)) {
      flat.insert(flat.end(), g.begin(), g.end());
      group_offsets.push_back(Index(flat.size()));
    }
    num_free = Index(flat.size());
    group_vertices.assign(flat);
    bodies = vbd::detail::rigid_free_bodies(*model, c);
    body_offsets.assign(bodies.offsets);
    body_vertices.assign(bodies.vertices);
    body_out.resize(std::size_t(bodies.num_bodies()));
    h_body_out.resize(std::size_t(bodies.num_bodies()));
  }

  double total(Index num) { return sum(terms.data(), num); }
  long long count(const unsigned char* a) {
    return counts.reduce(n(), detail::ReadByte{a}, detail::Plus{}, 0LL);
  }

  // Σ over the elements of every block of ElementEnergyF's terms, block by block.
  // acc += Σ over the elements of every block of ElementEnergyF's terms, block by block (each
  // block's sum added on its own, as Solver::objective and guard_initial_guess add them).
  void add_element_energies(const Vec3* xs, bool driven, double& acc) {
    std::apply(
        [&](auto&... b) {
          (
              [&](auto& blk) {
                using E = typename std::remove_cvref_t<decltype(blk)>::Type;
                const Index ne = Index(blk.elements.size());
                if (ne == 0) return;
                detail::launch(ne, detail::ElementEnergyF<E>{blk.elements.data(), xs,
                                                             x_prev.data(), cons.data(), driven,
                                                             terms.data()});
                acc += total(ne);
              }(b),
              ...);
        },
        blocks);
  }

  // ---- stages --------------------------------------------------------------------------------

  void start_step(double hh) {
    if (!(hh > 0) || !std::isfinite(hh))
      throw InvalidInput("step: time step h = " + std::to_string(hh) +
                         ", expected a finite value > 0");
    validate(settings);
    if (settings.coarse_correction)
      throw InvalidInput("CudaSolver: coarse_correction is not supported by the device backend "
                         "yet (set it to false, or use vbd::Solver)");
    if (groups_dirty) {
      build_groups();
      guard_energy_valid = false;
      groups_dirty = false;
    }
    h = Real(hh);
    drag = settings.drag > 0 ? Real(1) / (Real(1) + Real(settings.drag) * h) : Real(1);
    inv_h2 = settings.drag > 0 ? (Real(1) + Real(settings.drag) * h) / (h * h) : Real(1) / (h * h);
    if (!std::isfinite(double(inv_h2)) || !(inv_h2 > Real(0)))
      throw InvalidInput("step: time step h = " + std::to_string(hh) +
                         " does not fit the solver's scalar type (1/h^2 overflows)");
    inertia_active = body_drag_on;
    if (inertia_active) {
      // as Solver::start_step; made on the host, uploaded when h, the drag or a body's changed
      if (body_drag_dirty || inertia_h != hh || inertia_drag != settings.drag) {
        if (h_surface_area.empty())
          h_surface_area = surface_vertex_areas(*model, std::span<const Vec3>(model->rest_positions()));
        std::vector<Real> w, f;
        vbd::detail::drag_inertia(std::span<const Real>(model->masses()),
                                  std::span<const double>(h_surface_area),
                                  std::span<const Index>(model->body_of_vertex()),
                                  std::span<const BodyDrag>(h_body_drag), settings.drag, hh, w, f);
        inertia.assign(w);
        drag_factor.assign(f);
        inertia_h = hh;
        inertia_drag = settings.drag;
        body_drag_dirty = false;
      }
      inv_h2 = Real(1) / (h * h);
    }
    if (settings.chebyshev && cheb_prev1.size() != x.size()) reserve_chebyshev();
    report = StepReport{};
    rigid_at_sweep = -1;
    sweeps = 0;
    skipped = 0;
    x_prev.copy_from(x);
    v_start.copy_from(v);
    in_step = true;  // x^t and v^t kept: a failure from here on restores them
  }

  void move_targets(double hh) {
    if (h_kin_idx.empty()) return;
    const auto& Xh = model->rest_positions();
    for (const auto& group : model->kinematic_groups())
      for (Index vtx : group.vertices)
        if (h_cons[vtx] == VertexConstraint::fixed)
          h_target[vtx] = cast<Real>(group.motion.at(cast<double>(Xh[vtx]), time + hh));
    for (std::size_t k = 0; k < h_kin_idx.size(); ++k) h_kin_val[k] = h_target[h_kin_idx[k]];
    kin_val.upload(h_kin_val);
    detail::launch(Index(h_kin_idx.size()),
                   detail::ScatterF<Vec3>{target.data(), kin_idx.data(), kin_val.data()});
  }

  void predict() {
    const Vec3 g = cast<Real>(settings.gravity);
    const Real g_norm = norm(g);
    const Vec3 g_dir = g_norm > Real(0) ? (Real(1) / g_norm) * g : Vec3::zero();
    detail::launch(n(), detail::PredictF<Real>{x.data(), y.data(), x_prev.data(), v.data(),
                                               v_prev.data(), target.data(), cons.data(),
                                               axis.data(), moved.data(), g, g_dir, g_norm, h,
                                               drag, settings.drag > 0 || inertia_active,
                                               inertia_active ? drag_factor.data() : nullptr,
                                               settings.initialization});
    targets_moved = count(moved.data()) > 0;
  }

  void guard_initial_guess() {
    const Vec3 g = cast<Real>(settings.gravity);
    detail::GuardVertexF<Real> f{x_prev.data(), v.data(), X.data(), mass.data(), cons.data(),
                                 planes.data(), int(planes.size()), g, false, terms.data()};
    detail::launch(n(), f);
    double e = total(n());
    f.scale = true;
    detail::launch(n(), f);
    double scale = total(n());
    double e_elastic = 0.0, e_driven = 0.0;
    add_element_energies(x_prev.data(), false, e_elastic);
    if (targets_moved) add_element_energies(x.data(), true, e_driven);
    e += e_elastic;
    scale += e_elastic;
    const double slack = 100.0 * double(std::numeric_limits<Real>::epsilon()) * scale;
    const Vec3d& gs = settings.gravity;
    const bool comparable = guard_energy_valid && guard_gravity[0] == gs[0] &&
                            guard_gravity[1] == gs[1] && guard_gravity[2] == gs[2] &&
                            guard_vertices == x.size();
    const bool gained = comparable && e > guard_energy + slack;
    guard_energy = e + e_driven;
    guard_energy_valid = true;
    guard_gravity = settings.gravity;
    guard_vertices = x.size();
    if (!gained) return;
    // free vertices back to x^t (fixed ones stay at their targets)
    detail::launch(n(), detail::ResetFreeF<Real>{x.data(), x_prev.data(), cons.data()});
    report.initial_guess_reset = true;
  }

  double objective() {
    detail::launch(n(), detail::ObjectiveVertexF<Real>{x.data(), y.data(), x_prev.data(),
                                                       inertia_mass(), cons.data(), planes.data(),
                                                       int(planes.size()), Real(0.5) * inv_h2,
                                                       h, terms.data()});
    double t = total(n());
    add_element_energies(x.data(), false, t);
    return double(Real(t));
  }

  double residual_norm() {
    detail::launch(n(), detail::ResidualF<Real, View>{view(), terms.data(), settings.psd_projection});
    return std::sqrt(total(n()));
  }

  void measure_initial_residual() {
    if (!(settings.report_residual || settings.residual_tolerance > 0)) return;
    report.initial_residual = residual_norm();
    const Vec3 ga = cast<Real>(settings.gravity);
    detail::ForceScaleF<Real> f{x.data(), y.data(), inertia_mass(), cons.data(), inv_h2, ga, false,
                                terms.data()};
    detail::launch(n(), f);
    const double fi = total(n());
    f.mass = mass.data();  // gravity's scale: the masses themselves
    f.gravity = true;
    detail::launch(n(), f);
    const double fg = total(n());
    force_scale = std::sqrt(std::max(fi, fg));
  }

  double correct_rigid_modes(bool history) {
    if (!settings.rigid_correction || settings.rigid_correction_iterations == 0) return 0.0;
    const Index nb = bodies.num_bodies();
    if (nb == 0) return 0.0;
    RigidStepView<Real> rv;
    rv.x = x.data();
    rv.y = y.data();
    rv.x_t = x_prev.data();
    rv.mass = inertia_mass();  // as Solver: the inertia term's weights
    rv.planes = planes.data();
    rv.num_planes = int(planes.size());
    rv.inv_h2 = double(inv_h2);
    rv.h = double(h);
    // Small bodies one thread each, in one launch; each large one by parallel reductions (a
    // single thread would walk all its vertices a dozen times per correction).
    Vec3* h1 = history ? cheb_prev1.data() : nullptr;
    Vec3* h2 = history ? cheb_prev2.data() : nullptr;
    detail::launch(nb, detail::RigidF<Real>{rv, body_offsets.data(), body_vertices.data(),
                                            settings.rigid_correction_iterations, h1, h2,
                                            history ? 2 : 0, RIGID_SERIAL_MAX, body_out.data()});
    body_out.download(h_body_out);
    for (Index b = 0; b < nb; ++b) {
      const Index first = bodies.offsets[std::size_t(b)];
      const Index count = bodies.offsets[std::size_t(b) + 1] - first;
      if (count <= RIGID_SERIAL_MAX) continue;
      detail::ParallelBody<Real> body{rv, body_vertices.data() + first, count,
                                      bodies.vertices[std::size_t(first)], &x, {h1, h2},
                                      history ? 2 : 0, &rigid_mass_sums, &rigid_system_sums,
                                      &rigid_energy_sums};
      h_body_out[std::size_t(b)] = rigid_correct(body, settings.rigid_correction_iterations);
    }
    double t = 0.0;
    for (double d : h_body_out) t += d;  // in body order, as Solver::correct_rigid_modes
    return t;
  }

  void start_acceleration() {
    if (!settings.chebyshev) return;
    cheb_n = 0;
    omega = 1.0;
    cheb_prev1.copy_from(x);
    cheb_prev2.copy_from(x);
    if (settings.chebyshev_guard) prev_objective = objective();
  }

  void begin_step(double hh) {
    start_step(hh);
    move_targets(hh);
    predict();
    if (settings.initialization == Initialization::adaptive && settings.initial_guess_energy_guard)
      guard_initial_guess();
    else
      guard_energy_valid = false;
    measure_initial_residual();
    correct_rigid_modes(false);
    start_acceleration();
  }

  void restore_step_start() {
    x.copy_from(x_prev);
    v.copy_from(v_start);
    in_step = false;
  }

  bool sweep_colors() {
    const View s = view();
    kernel::UpdateParams<Real> p;
    p.singular_epsilon = std::max(Real(settings.singular_epsilon),
                                  Real(10) * std::numeric_limits<Real>::epsilon());
    p.definite_when_massive = settings.psd_projection;
    p.line_search = settings.line_search;
    p.line_search_max_halvings = settings.line_search_max_halvings;
    detail::SweepFlags* f = sweep_flags.data();
    detail::launch(1, detail::ResetSweepFlagsF{f});
    for (std::size_t c = 0; c + 1 < group_offsets.size(); ++c) {
      const Index b = group_offsets[c], count = group_offsets[c + 1] - b;
      const Index* verts = group_vertices.data() + b;
      if (settings.psd_projection)
        detail::launch(count, detail::UpdateF<true, Real, View>{s, p, verts, in_contact.data(),
                                                                f, detail::Flag(c)});
      else
        detail::launch(count, detail::UpdateF<false, Real, View>{s, p, verts, in_contact.data(),
                                                                 f, detail::Flag(c)});
    }
    detail::SweepFlags h;
    sweep_flags.download_one(0, h);
    skipped += (long long)h.skipped;
    if (h.bad_key != detail::NO_BAD) {
      std::vector<Vec3> xh(x.size());
      x.download(xh);
      report.status = StepStatus::non_finite;
      report.message =
          vbd::detail::describe_non_finite(*model, xh.data(), Index(h.bad_key & 0xffffffffu));
      report.iterations = sweeps;
      restore_step_start();
      return false;
    }
    return true;
  }

  void accelerate() {
    ++cheb_n;
    omega = vbd::detail::chebyshev_omega(cheb_n, settings.chebyshev_rho, omega);
    if (cheb_n >= 2) {
      if (settings.chebyshev_guard) cheb_xbar.copy_from(x);
      detail::launch(n(), detail::ChebyshevF<Real>{x.data(), cheb_prev2.data(), cons.data(),
                                                   in_contact.data(), Real(omega)});
      if (settings.chebyshev_guard) {
        const double g = objective();
        if (!(g <= prev_objective + 1e-12 * std::abs(prev_objective))) {
          x.copy_from(cheb_xbar);
          cheb_n = 1;
          omega = 1.0;
          ++report.chebyshev_restarts;
          prev_objective = objective();
        } else {
          prev_objective = g;
        }
      }
    } else if (settings.chebyshev_guard) {
      prev_objective = objective();
    }
    std::swap(cheb_prev2, cheb_prev1);
    cheb_prev1.copy_from(x);
  }

  void correct_low_modes() {
    const int every = settings.rigid_correction_interval;
    if (every > 0 && sweeps % every == 0) {
      const double dec = correct_rigid_modes(settings.chebyshev);
      rigid_at_sweep = sweeps;
      if (settings.chebyshev && settings.chebyshev_guard) prev_objective -= dec;
    }
  }

  bool sweep() {
    if (!sweep_colors()) return false;
    ++sweeps;
    if (settings.chebyshev) accelerate();
    correct_low_modes();
    return true;
  }

  bool check_early_stop() {
    if (!(settings.residual_tolerance > 0)) return false;
    const int every = std::max(1, settings.residual_check_interval);
    if (sweeps % every != 0) return false;
    const double r0 = report.initial_residual;
    const double r = residual_norm();
    report.final_residual = r;
    report.relative_residual = r0 > 0 ? r / r0 : 0.0;
    return report.relative_residual < settings.residual_tolerance;
  }

  StepReport end_step() {
    if (rigid_at_sweep != sweeps) correct_rigid_modes(false);
    if (settings.report_residual) {
      const double r0 = report.initial_residual;
      report.final_residual = residual_norm();
      report.relative_residual = r0 > 0 ? report.final_residual / r0 : 0.0;
    }
    report.iterations = sweeps;
    report.skipped_vertex_updates = skipped;
    report.near_incompressible = max_lame_ratio > 10.0 * double(std::max(1, sweeps));
    if (!vbd::detail::check_step_progress(report, settings, sweeps, num_free, skipped,
                                          force_scale)) {
      restore_step_start();
      return report;
    }
    // A residual at its rounding floor is not a stall (Solver::check_progress).
    if (report.stalled) {
      detail::launch(n(), detail::RoundingFloorF<Real, View>{view(), terms.data()});
      if (report.initial_residual <= std::sqrt(total(n()))) report.stalled = false;
    }
    v_prev.copy_from(v_start);
    detail::launch(n(), detail::VelocityF<Real>{v.data(), x.data(), x_prev.data(), Real(1) / h});
    report.active_plane_contacts = Index(count(in_contact.data()));
    for (std::size_t k = 0; k < h_planes.size(); ++k) {  // moved planes are at rest at t + h
      h_plane_start[k] = cast<double>(h_planes[k].point);
      if (h_planes[k].shift != Real(0)) {
        h_planes[k].shift = Real(0);
        planes.upload_one(k, h_planes[k]);
      }
    }
    time += double(h);
    in_step = false;
    return report;
  }

  StepReport step(double hh) {
    begin_step(hh);
    for (int k = 0; k < settings.iterations; ++k) {
      if (!sweep()) return report;
      if (check_early_stop()) break;
    }
    return end_step();
  }

  // Solver::constrain: vertex vtx restricted to the line / plane of the unit `axis_in`.
  void constrain(Index vtx, const Vec3d& axis_in, VertexConstraint kind, const char* what,
                 const char* axis_name) {
    check_vertex(vtx, what);
    const double nn = norm(axis_in);
    if (!(nn > 0) || !std::isfinite(nn))
      throw InvalidInput(std::string(what) + ": vertex " + std::to_string(vtx) + ": " +
                         axis_name + " must be finite and non-zero");
    h_cons[vtx] = kind;
    h_axis[vtx] = cast<Real>((1.0 / nn) * axis_in);
    cons.upload_one(std::size_t(vtx), kind);
    axis.upload_one(std::size_t(vtx), h_axis[vtx]);
    groups_dirty = true;
  }

  void check_vertex(Index vtx, const char* what) const {
    if (vtx < 0 || vtx >= Index(h_cons.size()))
      throw InvalidInput(std::string(what) + ": vertex index " + std::to_string(vtx) +
                         " out of range [0, " + std::to_string(h_cons.size()) + ")");
  }

  std::size_t bytes() const {
    std::size_t b = mass.bytes() + inertia.bytes() + drag_factor.bytes() + X.bytes() + planes.bytes() + x.bytes() + v.bytes() +
                    x_prev.bytes() + v_prev.bytes() + v_start.bytes() + y.bytes() +
                    target.bytes() + cons.bytes() + axis.bytes() + in_contact.bytes() +
                    moved.bytes() + group_vertices.bytes() +
                    body_offsets.bytes() + body_vertices.bytes() + body_out.bytes() +
                    kin_idx.bytes() + kin_val.bytes() + cheb_prev1.bytes() + cheb_prev2.bytes() +
                    cheb_xbar.bytes() + terms.bytes() + sum.bytes() + counts.bytes() +
                    sweep_flags.bytes() + rigid_mass_sums.bytes() + rigid_system_sums.bytes() +
                    rigid_energy_sums.bytes();
    std::apply([&](const auto&... blk) { ((b += blk.bytes()), ...); }, blocks);
    return b;
  }
};

// ---- the public class ------------------------------------------------------------------------

template <typename Real>
CudaSolver<Real>::CudaSolver(std::shared_ptr<const ModelType> model, const SolverSettings& s)
    : m(std::make_unique<Impl>(std::move(model), s)) {}
template <typename Real>
CudaSolver<Real>::~CudaSolver() = default;
template <typename Real>
CudaSolver<Real>::CudaSolver(CudaSolver&&) noexcept = default;
template <typename Real>
CudaSolver<Real>& CudaSolver<Real>::operator=(CudaSolver&&) noexcept = default;

template <typename Real>
const Model<Real>& CudaSolver<Real>::model() const { return *m->model; }
template <typename Real>
SolverSettings& CudaSolver<Real>::settings() { return m->settings; }
template <typename Real>
const SolverSettings& CudaSolver<Real>::settings() const { return m->settings; }
template <typename Real>
double CudaSolver<Real>::time() const { return m->time; }
template <typename Real>
double CudaSolver<Real>::max_lame_ratio() const { return m->max_lame_ratio; }

template <typename Real>
StepReport CudaSolver<Real>::step(double h) {
  try {
    return m->step(h);
  } catch (...) {
    // An exception after the step began (a device error, an allocation): back to its start,
    // as every reported failure is.
    if (m->in_step) m->restore_step_start();
    throw;
  }
}

template <typename Real>
void CudaSolver<Real>::download_positions(std::span<Vec3> out) const {
  if (out.size() != m->x.size())
    throw InvalidInput("download_positions: room for " + std::to_string(out.size()) +
                       " positions, the model has " + std::to_string(m->x.size()));
  m->x.download(out);
}
template <typename Real>
void CudaSolver<Real>::download_velocities(std::span<Vec3> out) const {
  if (out.size() != m->v.size())
    throw InvalidInput("download_velocities: room for " + std::to_string(out.size()) +
                       " velocities, the model has " + std::to_string(m->v.size()));
  m->v.download(out);
}
template <typename Real>
std::vector<Vec3T<Real>> CudaSolver<Real>::positions() const {
  std::vector<Vec3> out(m->x.size());
  m->x.download(out);
  return out;
}
template <typename Real>
std::vector<Vec3T<Real>> CudaSolver<Real>::velocities() const {
  std::vector<Vec3> out(m->v.size());
  m->v.download(out);
  return out;
}

template <typename Real>
void CudaSolver<Real>::set_positions(std::span<const Vec3> xs) {
  if (xs.size() != m->x.size())
    throw InvalidInput("set_positions: " + std::to_string(xs.size()) + " positions for " +
                       std::to_string(m->x.size()) + " vertices");
  for (std::size_t i = 0; i < xs.size(); ++i)
    if (!all_finite(xs[i]))
      throw InvalidInput("set_positions: vertex " + std::to_string(i) + ": non-finite position");
  m->x.upload(xs);
  m->guard_energy_valid = false;
  for (std::size_t i = 0; i < xs.size(); ++i)
    if (m->h_cons[i] == VertexConstraint::fixed) m->h_target[i] = xs[i];
  m->target.upload(m->h_target);
}

template <typename Real>
void CudaSolver<Real>::set_velocities(std::span<const Vec3> vs) {
  if (vs.size() != m->v.size())
    throw InvalidInput("set_velocities: " + std::to_string(vs.size()) + " velocities for " +
                       std::to_string(m->v.size()) + " vertices");
  for (std::size_t i = 0; i < vs.size(); ++i)
    if (!all_finite(vs[i]))
      throw InvalidInput("set_velocities: vertex " + std::to_string(i) + ": non-finite velocity");
  m->v.upload(vs);
  m->v_prev.upload(vs);
  m->guard_energy_valid = false;
}

template <typename Real>
void CudaSolver<Real>::set_kinematic_target(Index v, const Vec3& xt) {
  m->check_vertex(v, "set_kinematic_target");
  if (m->h_cons[v] != VertexConstraint::fixed)
    throw InvalidInput("set_kinematic_target: vertex " + std::to_string(v) +
                       " is not fixed (call fix_vertex first)");
  if (!all_finite(xt))
    throw InvalidInput("set_kinematic_target: vertex " + std::to_string(v) + ": non-finite target");
  m->h_target[v] = xt;
  m->target.upload_one(std::size_t(v), xt);
}

template <typename Real>
void CudaSolver<Real>::fix_vertex(Index v) {
  m->check_vertex(v, "fix_vertex");
  Vec3 here;
  m->x.download_one(std::size_t(v), here);
  fix_vertex(v, here);
}

template <typename Real>
void CudaSolver<Real>::fix_vertex(Index v, const Vec3& t) {
  m->check_vertex(v, "fix_vertex");
  if (!all_finite(t))
    throw InvalidInput("fix_vertex: vertex " + std::to_string(v) + ": non-finite target");
  if (m->h_cons[v] != VertexConstraint::fixed) m->groups_dirty = true;
  m->h_cons[v] = VertexConstraint::fixed;
  m->h_target[v] = t;
  m->cons.upload_one(std::size_t(v), VertexConstraint::fixed);
  m->target.upload_one(std::size_t(v), t);
  m->in_contact.upload_one(std::size_t(v), 0);
}

template <typename Real>
void CudaSolver<Real>::release_vertex(Index v) {
  m->check_vertex(v, "release_vertex");
  if (m->h_cons[v] != VertexConstraint::free) m->groups_dirty = true;
  m->h_cons[v] = VertexConstraint::free;
  m->cons.upload_one(std::size_t(v), VertexConstraint::free);
}

template <typename Real>
void CudaSolver<Real>::constrain_to_line(Index v, const Vec3d& d) {
  m->constrain(v, d, VertexConstraint::line, "constrain_to_line", "direction");
}

template <typename Real>
void CudaSolver<Real>::constrain_to_plane(Index v, const Vec3d& nrm) {
  m->constrain(v, nrm, VertexConstraint::plane, "constrain_to_plane", "normal");
}

template <typename Real>
void CudaSolver<Real>::set_plane(Index k, const Vec3d& point, const Vec3d& normal) {
  if (m->in_step) throw InvalidInput("set_plane: not during a step (call it between steps)");
  if (k < 0 || std::size_t(k) >= m->h_planes.size())
    throw InvalidInput("set_plane: plane " + std::to_string(k) + " out of range (the model has " +
                       std::to_string(m->h_planes.size()) + ")");
  const std::string what = "set_plane: plane " + std::to_string(k);
  const double n = norm(normal);
  if (!all_finite(point) || !all_finite(cast<Real>(point)))
    throw InvalidInput(what + ": non-finite point (or out of the scalar type's range)");
  if (!(n > 0) || !std::isfinite(n)) throw InvalidInput(what + ": normal must be finite and non-zero");
  Plane<Real>& p = m->h_planes[std::size_t(k)];
  p.point = cast<Real>(point);
  p.normal = cast<Real>((1.0 / n) * normal);
  p.shift = Real(dot(point - m->h_plane_start[std::size_t(k)], (1.0 / n) * normal));
  m->planes.upload_one(std::size_t(k), p);
  m->guard_energy_valid = false;  // as Solver::set_plane
}

template <typename Real>
void CudaSolver<Real>::set_body_drag(Index body, const BodyDrag& drag) {
  if (m->in_step) throw InvalidInput("set_body_drag: not during a step (call it between steps)");
  if (!vbd::detail::set_body_drag_entry(*m->model, m->h_body_drag, body, drag)) return;
  m->body_drag_on = vbd::detail::any_body_drag(m->h_body_drag);
  m->body_drag_dirty = true;
}

template <typename Real>
std::span<const Plane<Real>> CudaSolver<Real>::planes() const { return m->h_planes; }

template <typename Real>
BodyDrag CudaSolver<Real>::body_drag(Index body) const {
  return vbd::detail::body_drag_entry(*m->model, m->h_body_drag, body);
}

template <typename Real>
double CudaSolver<Real>::objective() const { return m->objective(); }
template <typename Real>
double CudaSolver<Real>::residual_norm() const { return m->residual_norm(); }
template <typename Real>
std::size_t CudaSolver<Real>::device_bytes() const { return m->bytes(); }

}  // namespace vbd::cuda
