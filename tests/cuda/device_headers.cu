// The device-ready headers compiled by nvcc and run in a kernel.
//
// 1. Every element type's energy(), gradient(), hessian_block() and accumulate<false/true>()
//    is evaluated on a few small elements, one element per thread, together with the 3×3
//    kernels of small_matrix.hpp the solver uses on a vertex block (solve_symmetric3,
//    symmetric_eigen3).
// 2. The vertex kernel (vbd/solver/vertex_kernel.hpp), which the CPU solver's sweep calls, runs
//    on a small system holding all six element types (damped and undamped), a half space with
//    friction, and free, line, plane and fixed vertices: accumulate_vertex, solve_vertex and
//    local_objective for every vertex (one thread each), and Gauss–Seidel sweeps of
//    update_vertex (one thread), through the vertex-centric records and through the incidence.
// The same VBD_HD code runs on the host for the reference, and the two must agree to rounding.
// The host part (including records against incidence) runs first on any machine; without a
// CUDA device the program then prints why and exits 77, which ctest reports as skipped.
#include <cuda_runtime.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <type_traits>
#include <vector>

#include "vbd/config.hpp"
#include "vbd/core/types.hpp"
#include <tuple>
#include <utility>

#include "vbd/energy/dihedral_bending.hpp"
#include "vbd/energy/neo_hookean_membrane.hpp"
#include "vbd/energy/neo_hookean_tet.hpp"
#include "vbd/energy/spring.hpp"
#include "vbd/energy/stvk_membrane.hpp"
#include "vbd/energy/stvk_tet.hpp"
#include "vbd/math/small_matrix.hpp"
#include "vbd/solver/vertex_kernel.hpp"

namespace {

constexpr int SKIP = 77;

// Everything one element produces, all of type Real so that it compares as a flat array.
template <typename E>
struct Result {
  using Real = typename E::Real;
  static constexpr int V = E::VERTICES;
  Real energy;
  vbd::Vec3T<Real> gradient[V];
  vbd::Mat3T<Real> hessian[V][V];
  vbd::Vec3T<Real> force[2][V];  // accumulate<PROJECT>, [PROJECT][vertex]
  vbd::Mat3T<Real> block[2][V];
  vbd::Vec3T<Real> step[V];  // solve_symmetric3(block[1] + m I, force[1])
  Real solved[V];
  vbd::Vec3T<Real> eigenvalues[V];  // symmetric_eigen3(block[0])
};

template <typename E>
VBD_HD void evaluate(const typename E::Element& e, const vbd::Vec3T<typename E::Real>* x,
                     Result<E>& r) {
  using Real = typename E::Real;
  using Vec3 = vbd::Vec3T<Real>;
  using Mat3 = vbd::Mat3T<Real>;
  constexpr int V = E::VERTICES;
  r.energy = E::energy(e, x);
  E::gradient(e, x, r.gradient);
  for (int i = 0; i < V; ++i)
    for (int j = 0; j < V; ++j) E::hessian_block(e, x, i, j, r.hessian[i][j]);
  for (int i = 0; i < V; ++i) {
    r.force[0][i] = Vec3::zero();
    r.force[1][i] = Vec3::zero();
    r.block[0][i] = Mat3::zero();
    r.block[1][i] = Mat3::zero();
    E::template accumulate<false>(e, x, i, r.force[0][i], r.block[0][i]);
    E::template accumulate<true>(e, x, i, r.force[1][i], r.block[1][i]);

    Mat3 A = r.block[1][i];
    vbd::add_diagonal(A, Real(1));  // an inertia term m/h², as the solver adds
    r.step[i] = Vec3::zero();
    r.solved[i] =
        vbd::solve_symmetric3(A, r.force[1][i], Real(1e-12), r.step[i]) ? Real(1) : Real(0);
    Mat3 Q;
    vbd::symmetric_eigen3(r.block[0][i], r.eigenvalues[i], Q);
    // Ascending: with a repeated eigenvalue the order Jacobi leaves them in is arbitrary.
    Vec3& w = r.eigenvalues[i];
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2 - a; ++b)
        if (w[b] > w[b + 1]) {
          const Real s = w[b];
          w[b] = w[b + 1];
          w[b + 1] = s;
        }
  }
}

template <typename E>
__global__ void evaluate_kernel(const typename E::Element* elements,
                                const vbd::Vec3T<typename E::Real>* positions, int n,
                                Result<E>* results) {
  const int t = blockIdx.x * blockDim.x + threadIdx.x;
  if (t < n) evaluate<E>(elements[t], positions + t * E::VERTICES, results[t]);
}

#define CUDA_CHECK(call)                                                 \
  do {                                                                   \
    const cudaError_t err_ = (call);                                     \
    if (err_ != cudaSuccess) {                                           \
      std::fprintf(stderr, "%s:%d: %s: %s\n", __FILE__, __LINE__, #call, \
                   cudaGetErrorString(err_));                            \
      return false;                                                      \
    }                                                                    \
  } while (0)

// Runs the kernel on every element and compares with the host; false on any mismatch.
template <typename E>
bool check(const std::vector<typename E::Element>& elements,
           const std::vector<vbd::Vec3T<typename E::Real>>& positions, double rel_tol) {
  using Real = typename E::Real;
  using Vec3 = vbd::Vec3T<Real>;
  const int n = static_cast<int>(elements.size());

  std::vector<Result<E>> host(n), device(n);
  for (int t = 0; t < n; ++t) evaluate<E>(elements[t], positions.data() + t * E::VERTICES, host[t]);

  typename E::Element* d_elements = nullptr;
  Vec3* d_positions = nullptr;
  Result<E>* d_results = nullptr;
  CUDA_CHECK(cudaMalloc(&d_elements, n * sizeof(typename E::Element)));
  CUDA_CHECK(cudaMalloc(&d_positions, positions.size() * sizeof(Vec3)));
  CUDA_CHECK(cudaMalloc(&d_results, n * sizeof(Result<E>)));
  CUDA_CHECK(cudaMemcpy(d_elements, elements.data(), n * sizeof(typename E::Element),
                        cudaMemcpyHostToDevice));
  CUDA_CHECK(cudaMemcpy(d_positions, positions.data(), positions.size() * sizeof(Vec3),
                        cudaMemcpyHostToDevice));
  evaluate_kernel<E><<<1, 32>>>(d_elements, d_positions, n, d_results);
  CUDA_CHECK(cudaGetLastError());
  CUDA_CHECK(cudaDeviceSynchronize());
  CUDA_CHECK(cudaMemcpy(device.data(), d_results, n * sizeof(Result<E>), cudaMemcpyDeviceToHost));
  CUDA_CHECK(cudaFree(d_elements));
  CUDA_CHECK(cudaFree(d_positions));
  CUDA_CHECK(cudaFree(d_results));

  static_assert(sizeof(Result<E>) % sizeof(Real) == 0, "Result must be a flat Real array");
  constexpr int count = static_cast<int>(sizeof(Result<E>) / sizeof(Real));
  bool ok = true;
  for (int t = 0; t < n; ++t) {
    const Real* h = reinterpret_cast<const Real*>(&host[t]);
    const Real* d = reinterpret_cast<const Real*>(&device[t]);
    // Scale: the largest magnitude in this element's results (Hessian entries dwarf forces).
    double scale = 0.0;
    for (int k = 0; k < count; ++k) scale = std::fmax(scale, std::fabs(double(h[k])));
    for (int k = 0; k < count; ++k) {
      const double diff = std::fabs(double(h[k]) - double(d[k]));
      if (!std::isfinite(double(d[k])) || diff > rel_tol * (scale + 1.0)) {
        std::fprintf(stderr, "%s, element %d, value %d: host %.17g, device %.17g\n", E::NAME, t, k,
                     double(h[k]), double(d[k]));
        ok = false;
      }
    }
  }
  std::printf("%-24s %-6s %d element(s): %s\n", E::NAME, sizeof(Real) == 8 ? "double" : "float", n,
              ok ? "device matches host" : "MISMATCH");
  return ok;
}

// Three deformations of one tetrahedron: stretched, compressed (StVK's indefinite block, so
// its PSD projection runs), and sheared plus rotated.
template <typename Real>
std::vector<vbd::Vec3T<Real>> tet_positions() {
  const double p[3][4][3] = {
      {{0, 0, 0}, {1.2, 0, 0}, {0, 1.05, 0}, {0, 0, 0.97}},
      {{0, 0, 0}, {0.6, 0.02, 0}, {0.01, 0.55, 0}, {0, 0.03, 0.5}},
      {{0.1, -0.2, 0.05}, {0.9, 0.5, 0.1}, {-0.6, 0.8, 0.2}, {0.3, 0.1, 1.1}},
  };
  std::vector<vbd::Vec3T<Real>> x;
  for (const auto& tet : p)
    for (const auto& v : tet) x.push_back({{Real(v[0]), Real(v[1]), Real(v[2])}});
  return x;
}

template <typename E>
std::vector<typename E::Element> tet_elements(int n) {
  using Real = typename E::Real;
  // Rest shape: a slightly irregular tetrahedron, D_m = [X1−X0, X2−X0, X3−X0].
  vbd::Mat3d Dm{};
  Dm.set_col(0, vbd::Vec3d{{1.0, 0.1, 0.0}});
  Dm.set_col(1, vbd::Vec3d{{0.0, 1.0, 0.2}});
  Dm.set_col(2, vbd::Vec3d{{0.1, 0.0, 0.9}});
  const double det = vbd::determinant(Dm);
  std::vector<typename E::Element> elements(n);
  for (int t = 0; t < n; ++t) {
    auto& e = elements[t];
    for (int k = 0; k < 4; ++k) e.v[k] = 4 * t + k;
    e.Dm_inv = vbd::cast<Real>(vbd::inverse(Dm, det));
    e.volume = Real(det / 6.0);
    e.k_d = Real(0);
  }
  return elements;
}

bool check_springs() {
  using E = vbd::Spring<double>;
  // Stretched, compressed (the transverse term is negative: PROJECT drops it), coincident.
  const std::vector<vbd::Vec3d> x = {{{0, 0, 0}},       {{1.5, 0.2, 0}},   {{0, 0, 0}},
                                     {{0.3, 0.4, 0.1}}, {{0.5, 0.5, 0.5}}, {{0.5, 0.5, 0.5}}};
  std::vector<E::Element> elements(3);
  for (int t = 0; t < 3; ++t) elements[t] = E::Element{{2 * t, 2 * t + 1}, 1.0, 250.0, 0.0};
  return check<E>(elements, x, 1e-10);
}

template <typename Real>
bool check_stvk(double tol) {
  using E = vbd::StVKTet<Real>;
  auto elements = tet_elements<E>(3);
  for (auto& e : elements) {
    e.mu = Real(3.0e4);
    e.lambda = Real(1.2e5);
  }
  return check<E>(elements, tet_positions<Real>(), tol);
}

template <typename Real>
bool check_neo_hookean(double tol) {
  using E = vbd::StableNeoHookeanTet<Real>;
  auto elements = tet_elements<E>(3);
  for (auto& e : elements) E::set_material(e, Real(3.0e4), Real(1.2e5));
  return check<E>(elements, tet_positions<Real>(), tol);
}

// Three deformations of one triangle (rest: make_element from a slightly irregular triangle):
// stretched, compressed (the geometric term goes indefinite) and sheared, rotated out of plane.
template <typename Real>
std::vector<vbd::Vec3T<Real>> triangle_positions() {
  const double p[3][3][3] = {
      {{0, 0, 0}, {1.3, 0.1, 0}, {0.2, 1.1, 0.05}},
      {{0, 0, 0}, {0.6, 0.05, 0.01}, {0.1, 0.5, 0.02}},
      {{0.1, -0.2, 0.05}, {0.8, 0.4, 0.5}, {-0.3, 0.7, 0.3}},
  };
  std::vector<vbd::Vec3T<Real>> x;
  for (const auto& tri : p)
    for (const auto& v : tri) x.push_back({{Real(v[0]), Real(v[1]), Real(v[2])}});
  return x;
}

template <typename E>
bool check_membrane(double tol) {
  using Real = typename E::Real;
  const vbd::Vec3d X0{{0, 0, 0}}, X1{{1, 0.1, 0}}, X2{{0.2, 0.9, 0.05}};
  std::vector<typename E::Element> elements;
  for (int t = 0; t < 3; ++t)
    elements.push_back(E::make_element(X0, X1, X2, 3 * t, 3 * t + 1, 3 * t + 2, 3.0e3, 1.0e4, 0.0));
  return check<E>(elements, triangle_positions<Real>(), tol);
}

// A hinge v0–v1 with wings v2, v3: flat at rest, folded both ways and nearly closed.
template <typename Real>
bool check_bending(double tol) {
  using E = vbd::DihedralBending<Real>;
  const vbd::Vec3d X[4] = {{{0, 0, 0}}, {{1, 0, 0}}, {{0.5, 0.8, 0}}, {{0.4, -0.7, 0}}};
  const double angles[3] = {0.6, -1.2, 2.9};
  std::vector<typename E::Element> elements;
  std::vector<vbd::Vec3T<Real>> x;
  for (int t = 0; t < 3; ++t) {
    elements.push_back(E::make_element(X[0], X[1], X[2], X[3], 4 * t, 4 * t + 1, 4 * t + 2,
                                       4 * t + 3, 0.5, E::rest_dihedral_angle(X[0], X[1], X[2], X[3]),
                                       0.0));
    const double c = std::cos(angles[t]), s = std::sin(angles[t]);
    const double w[4][3] = {{0, 0, 0}, {1, 0, 0}, {0.5, 0.8, 0}, {0.4, -0.7 * c, 0.7 * s}};
    for (const auto& v : w) x.push_back({{Real(v[0]), Real(v[1]), Real(v[2])}});
  }
  return check<E>(elements, x, tol);
}

// ---- the vertex kernel ------------------------------------------------------------------------

template <typename Real>
using AllTypes = std::tuple<vbd::Spring<Real>, vbd::StVKTet<Real>, vbd::StableNeoHookeanTet<Real>,
                            vbd::StVKMembrane<Real>, vbd::NeoHookeanMembrane<Real>,
                            vbd::DihedralBending<Real>>;
template <typename Real, typename Tuple>
struct ViewOf;
template <typename Real, typename... E>
struct ViewOf<Real, std::tuple<E...>> {
  using type = vbd::kernel::SystemView<Real, E...>;
};
template <typename Real>
using View = typename ViewOf<Real, AllTypes<Real>>::type;

// One block's arrays on the host: elements, incidence, and the records in vertex order.
template <typename E>
struct HostBlock {
  using Real = typename E::Real;
  using Local = typename vbd::detail::LocalRecordOf<E>::type;
  std::vector<typename E::Element> elements;
  std::vector<vbd::Index> first, last;
  std::vector<vbd::Incidence> entries;
  std::vector<Local> local;
  std::vector<vbd::IndexRange> range;
  std::vector<Real> k_d;
  void finish(int nv) {
    first.assign(nv, 0);
    last.assign(nv, 0);
    for (int v = 0; v < nv; ++v) {
      first[v] = vbd::Index(entries.size());
      for (std::size_t k = 0; k < elements.size(); ++k)
        for (int q = 0; q < E::VERTICES; ++q)
          if (elements[k].v[q] == v) entries.push_back({vbd::Index(k), vbd::Index(q)});
      last[v] = vbd::Index(entries.size());
    }
    if constexpr (vbd::HasVertexLocal<E>) {
      range.assign(nv, vbd::IndexRange{0, 0});
      for (int v = 0; v < nv; ++v) {
        range[v].begin = vbd::Index(local.size());
        for (vbd::Index k = first[v]; k < last[v]; ++k) {
          const auto& e = elements[entries[k].element];
          local.push_back(E::make_local(e, int(entries[k].local)));
          k_d.push_back(e.k_d);
        }
        range[v].end = vbd::Index(local.size());
      }
    }
  }
};

template <typename Real>
struct HostSystem {
  using Vec3 = vbd::Vec3T<Real>;
  int n = 6;
  std::vector<Real> mass;
  std::vector<Vec3> x, x_t, y, axis;
  std::vector<vbd::VertexConstraint> cons;
  std::vector<vbd::Plane<Real>> planes;
  Real h = Real(1.0 / 60.0);
  std::tuple<HostBlock<vbd::Spring<Real>>, HostBlock<vbd::StVKTet<Real>>,
             HostBlock<vbd::StableNeoHookeanTet<Real>>, HostBlock<vbd::StVKMembrane<Real>>,
             HostBlock<vbd::NeoHookeanMembrane<Real>>, HostBlock<vbd::DihedralBending<Real>>>
      blocks;
};

template <typename E>
typename E::Element make_tet(const vbd::Vec3d* X, vbd::Index a, vbd::Index b, vbd::Index c,
                             vbd::Index d, double k_d) {
  using Real = typename E::Real;
  vbd::Mat3d Dm{};
  Dm.set_col(0, X[b] - X[a]);
  Dm.set_col(1, X[c] - X[a]);
  Dm.set_col(2, X[d] - X[a]);
  const double det = vbd::determinant(Dm);
  typename E::Element e{};
  e.v[0] = a;
  e.v[1] = b;
  e.v[2] = c;
  e.v[3] = d;
  e.Dm_inv = vbd::cast<Real>(vbd::inverse(Dm, det));
  e.volume = Real(det / 6.0);
  e.k_d = Real(k_d);
  if constexpr (requires { E::set_material(e, Real(1), Real(1)); }) {
    E::set_material(e, Real(2.0e4), Real(8.0e4));
  } else {
    e.mu = Real(2.0e4);
    e.lambda = Real(8.0e4);
  }
  return e;
}

// Six vertices: two tets (0 1 2 3) and (1 2 3 5), two triangles (0 1 2) and (1 4 2) with a
// hinge on their edge 1–2, three springs; every type damped on some elements. Vertex 0 is
// fixed, 3 moves on a line, 5 in a plane; vertex 1 starts the step inside a frictional half
// space. The iterate is a deformed rest shape, y the start positions moved by gravity.
template <typename Real>
HostSystem<Real> make_system() {
  using Vec3 = vbd::Vec3T<Real>;
  HostSystem<Real> s;
  const vbd::Vec3d X[6] = {{{0, 0, 0}},   {{1, 0, 0}},     {{0, 1, 0}},
                           {{0, 0, 1}},   {{1, 1, 0.1}},   {{0.5, 0.5, 1.2}}};
  for (int v = 0; v < s.n; ++v) {
    const double t = 0.3 * v + 0.1;
    const vbd::Vec3d xt = X[v] + vbd::Vec3d{{0.02 * std::sin(t), -0.03 * std::cos(2 * t), 0.01 * t}};
    const vbd::Vec3d xi = xt + vbd::Vec3d{{0.04 * std::cos(3 * t), 0.05 * std::sin(t), -0.03 * t}};
    s.x_t.push_back(vbd::cast<Real>(xt));
    s.x.push_back(vbd::cast<Real>(xi));
    s.y.push_back(vbd::cast<Real>(xt + vbd::Vec3d{{0.0, -9.81 / 3600.0, 0.0}}));
    s.mass.push_back(Real(0.1 + 0.02 * v));
    s.axis.push_back(Vec3::zero());
    s.cons.push_back(vbd::VertexConstraint::free);
  }
  s.x_t[1][1] = Real(-0.06);
  s.x[1][1] = Real(-0.065);
  s.cons[0] = vbd::VertexConstraint::fixed;
  s.cons[3] = vbd::VertexConstraint::line;
  s.axis[3] = {{Real(0.6), Real(0.8), Real(0)}};
  s.cons[5] = vbd::VertexConstraint::plane;
  s.axis[5] = {{Real(0), Real(0), Real(1)}};
  s.planes.push_back({{{Real(0), Real(-0.05), Real(0)}}, {{Real(0), Real(1), Real(0)}},
                      Real(1.0e4), Real(0.4), Real(0.01)});

  auto& springs = std::get<0>(s.blocks).elements;
  const int sp[3][2] = {{0, 4}, {3, 5}, {2, 5}};
  for (int k = 0; k < 3; ++k)
    springs.push_back({{sp[k][0], sp[k][1]}, Real(vbd::norm(X[sp[k][0]] - X[sp[k][1]])),
                       Real(300.0), Real(k == 1 ? 0.02 : 0.0)});
  std::get<1>(s.blocks).elements = {make_tet<vbd::StVKTet<Real>>(X, 0, 1, 2, 3, 0.01),
                                    make_tet<vbd::StVKTet<Real>>(X, 1, 2, 3, 5, 0.0)};
  std::get<2>(s.blocks).elements = {make_tet<vbd::StableNeoHookeanTet<Real>>(X, 0, 1, 2, 3, 0.0),
                                    make_tet<vbd::StableNeoHookeanTet<Real>>(X, 1, 2, 3, 5, 0.01)};
  using SM = vbd::StVKMembrane<Real>;
  using NM = vbd::NeoHookeanMembrane<Real>;
  std::get<3>(s.blocks).elements = {SM::make_element(X[0], X[1], X[2], 0, 1, 2, 2.0e3, 6.0e3, 0.01),
                                    SM::make_element(X[1], X[4], X[2], 1, 4, 2, 2.0e3, 6.0e3, 0.0)};
  std::get<4>(s.blocks).elements = {NM::make_element(X[0], X[1], X[2], 0, 1, 2, 1.0e3, 3.0e3, 0.0),
                                    NM::make_element(X[1], X[4], X[2], 1, 4, 2, 1.0e3, 3.0e3, 0.02)};
  using B = vbd::DihedralBending<Real>;
  std::get<5>(s.blocks).elements = {B::make_element(
      X[1], X[2], X[0], X[4], 1, 2, 0, 4, 0.3, B::rest_dihedral_angle(X[1], X[2], X[0], X[4]), 0.01)};
  std::apply([&](auto&... b) { (b.finish(s.n), ...); }, s.blocks);
  return s;
}

// Device (or host) copies of the arrays; freed with the object.
struct Arrays {
  bool device;
  std::vector<void*> owned;
  explicit Arrays(bool on_device) : device(on_device) {}
  Arrays(const Arrays&) = delete;
  Arrays& operator=(const Arrays&) = delete;
  ~Arrays() {
    for (void* p : owned) device ? (void)cudaFree(p) : std::free(p);
  }
  template <typename T>
  T* put(const std::vector<T>& v) {
    if (v.empty()) return nullptr;
    void* p = nullptr;
    if (device) {
      if (cudaMalloc(&p, v.size() * sizeof(T)) != cudaSuccess) return nullptr;
      cudaMemcpy(p, v.data(), v.size() * sizeof(T), cudaMemcpyHostToDevice);
    } else {
      p = std::malloc(v.size() * sizeof(T));
      std::memcpy(p, v.data(), v.size() * sizeof(T));
    }
    owned.push_back(p);
    return static_cast<T*>(p);
  }
};

template <typename E>
vbd::kernel::BlockView<E> block_view(const HostBlock<E>& b, Arrays& a, bool records) {
  vbd::kernel::BlockView<E> v;
  v.elements = a.put(b.elements);
  v.num_elements = vbd::Index(b.elements.size());
  v.first = a.put(b.first);
  v.last = a.put(b.last);
  v.entries = a.put(b.entries);
  if constexpr (vbd::HasVertexLocal<E>) {
    if (records) {
      v.local = a.put(b.local);
      v.local_range = a.put(b.range);
      v.local_k_d = a.put(b.k_d);
    }
  }
  return v;
}

template <typename Real>
View<Real> system_view(const HostSystem<Real>& h, Arrays& a, bool records) {
  View<Real> s;
  s.num_vertices = h.n;
  s.mass = a.put(h.mass);
  s.x = a.put(h.x);
  s.x_t = a.put(h.x_t);
  s.y = a.put(h.y);
  s.constraint = a.put(h.cons);
  s.axis = a.put(h.axis);
  s.planes = a.put(h.planes);
  s.num_planes = int(h.planes.size());
  s.h = h.h;
  s.inv_h = Real(1) / h.h;
  s.inv_h2 = s.inv_h * s.inv_h;
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    ((vbd::kernel::get<int(I)>(s.blocks) = block_view(std::get<I>(h.blocks), a, records)), ...);
  }(std::make_index_sequence<6>{});
  return s;
}

// What the kernel computes for one vertex, all of type Real.
template <typename Real>
struct VertexResult {
  vbd::Vec3T<Real> f[2];
  vbd::Mat3T<Real> H[2];  // [PROJECT]
  vbd::Vec3T<Real> dx;
  Real solved, touching, g0, g1;
};

template <typename Real>
VBD_HD void evaluate_vertex(const View<Real>& s, const vbd::kernel::UpdateParams<Real>& p,
                            vbd::Index i, VertexResult<Real>& r) {
  namespace k = vbd::kernel;
  const vbd::Vec3T<Real> xi = s.x[i];
  k::accumulate_vertex<false>(s, i, r.f[0], r.H[0]);
  r.touching = k::accumulate_vertex<true>(s, i, r.f[1], r.H[1]) ? Real(1) : Real(0);
  r.dx = vbd::Vec3T<Real>::zero();
  r.solved = k::solve_vertex(s.constraint[i], s.axis[i], r.H[1], r.f[1], p.singular_epsilon, r.dx)
                 ? Real(1)
                 : Real(0);
  r.g0 = k::local_objective(s, i, xi);
  r.g1 = k::local_objective(s, i, xi + Real(0.5) * r.dx);
}

// Gauss–Seidel: `sweeps` passes of update_vertex over the non-fixed vertices, in order.
template <typename Real>
VBD_HD void gauss_seidel(const View<Real>& s, const vbd::kernel::UpdateParams<Real>& p, int sweeps,
                         int* outcomes) {
  vbd::kernel::NoExtra none;
  for (int k = 0; k < sweeps; ++k)
    for (vbd::Index i = 0; i < s.num_vertices; ++i) {
      if (s.constraint[i] == vbd::VertexConstraint::fixed) continue;
      bool touching = false;
      outcomes[k * s.num_vertices + i] =
          int(vbd::kernel::update_vertex<true>(s, i, p, none, touching));
    }
}

template <typename Real>
__global__ void evaluate_vertex_kernel(View<Real> s, vbd::kernel::UpdateParams<Real> p,
                                       VertexResult<Real>* out) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < s.num_vertices) evaluate_vertex(s, p, i, out[i]);
}

template <typename Real>
__global__ void gauss_seidel_kernel(View<Real> s, vbd::kernel::UpdateParams<Real> p, int sweeps,
                                    int* outcomes) {
  if (blockIdx.x == 0 && threadIdx.x == 0) gauss_seidel(s, p, sweeps, outcomes);
}

// a and b as flat arrays of R, compared relative to a's largest magnitude.
template <typename R, typename T>
bool close(const T& a, const T& b, double rel_tol, const char* what, int index) {
  static_assert(sizeof(T) % sizeof(R) == 0, "compared as a flat array of R");
  const R* x = reinterpret_cast<const R*>(&a);
  const R* y = reinterpret_cast<const R*>(&b);
  constexpr int count = int(sizeof(T) / sizeof(R));
  double scale = 0.0;
  for (int k = 0; k < count; ++k) scale = std::fmax(scale, std::fabs(double(x[k])));
  bool ok = true;
  for (int k = 0; k < count; ++k)
    if (!std::isfinite(double(y[k])) || std::fabs(double(x[k]) - double(y[k])) > rel_tol * (scale + 1.0)) {
      std::fprintf(stderr, "%s %d, value %d: %.17g against %.17g\n", what, index, k, double(x[k]),
                   double(y[k]));
      ok = false;
    }
  return ok;
}

template <typename Real>
vbd::kernel::UpdateParams<Real> kernel_params() {
  vbd::kernel::UpdateParams<Real> p;
  p.singular_epsilon = Real(1e-12) > Real(10) * std::numeric_limits<Real>::epsilon()
                           ? Real(1e-12)
                           : Real(10) * std::numeric_limits<Real>::epsilon();
  p.definite_when_massive = true;
  p.line_search = true;
  p.line_search_max_halvings = 8;
  return p;
}

// The host half: the vertex kernel through the records against through the incidence.
template <typename Real>
bool check_kernel_host(double tol) {
  const HostSystem<Real> h = make_system<Real>();
  const auto p = kernel_params<Real>();
  bool ok = true;
  Arrays ra(false), ia(false);
  const View<Real> rec = system_view(h, ra, true), inc = system_view(h, ia, false);
  for (int i = 0; i < h.n; ++i) {
    VertexResult<Real> a{}, b{};
    evaluate_vertex(rec, p, i, a);
    evaluate_vertex(inc, p, i, b);
    ok = close<Real>(a, b, tol, "records against incidence, vertex", i) && ok;
    if ((a.touching > Real(0)) != (i == 1)) {  // only vertex 1 is in the half space
      std::fprintf(stderr, "vertex %d: touching %g\n", i, double(a.touching));
      ok = false;
    }
  }
  std::vector<int> oa(3 * h.n, -1), ob(3 * h.n, -1);
  gauss_seidel(rec, p, 3, oa.data());
  gauss_seidel(inc, p, 3, ob.data());
  for (int i = 0; i < h.n; ++i) ok = close<Real>(rec.x[i], inc.x[i], tol, "sweeps, vertex", i) && ok;
  for (int i = 1; i < h.n; ++i)
    if (oa[i] != int(vbd::kernel::UpdateOutcome::moved)) {  // the first sweep moves them all
      std::fprintf(stderr, "vertex %d: outcome %d in the first sweep\n", i, oa[i]);
      ok = false;
    }
  std::printf("vertex kernel %-6s host, records against incidence: %s\n",
              sizeof(Real) == 8 ? "double" : "float", ok ? "match" : "MISMATCH");
  return ok;
}

// The device half: the same calls in kernels, against the host.
template <typename Real>
bool check_kernel_device(double tol) {
  using Vec3 = vbd::Vec3T<Real>;
  const HostSystem<Real> h = make_system<Real>();
  const auto p = kernel_params<Real>();
  bool ok = true;
  for (const bool records : {true, false}) {
    Arrays ha(false), da(true);
    const View<Real> hv = system_view(h, ha, records), dv = system_view(h, da, records);
    std::vector<VertexResult<Real>> host(h.n), device(h.n);
    for (int i = 0; i < h.n; ++i) evaluate_vertex(hv, p, i, host[i]);
    std::vector<int> host_out(3 * h.n, -1), device_out(3 * h.n, -1);
    gauss_seidel(hv, p, 3, host_out.data());

    VertexResult<Real>* d_results = nullptr;
    int* d_out = nullptr;
    CUDA_CHECK(cudaMalloc(&d_results, h.n * sizeof(VertexResult<Real>)));
    CUDA_CHECK(cudaMalloc(&d_out, 3 * h.n * sizeof(int)));
    CUDA_CHECK(cudaMemcpy(d_out, device_out.data(), 3 * h.n * sizeof(int), cudaMemcpyHostToDevice));
    evaluate_vertex_kernel<Real><<<1, 32>>>(dv, p, d_results);
    CUDA_CHECK(cudaGetLastError());
    gauss_seidel_kernel<Real><<<1, 1>>>(dv, p, 3, d_out);
    CUDA_CHECK(cudaGetLastError());
    CUDA_CHECK(cudaDeviceSynchronize());
    std::vector<Vec3> x(h.n);
    CUDA_CHECK(cudaMemcpy(device.data(), d_results, h.n * sizeof(VertexResult<Real>),
                          cudaMemcpyDeviceToHost));
    CUDA_CHECK(cudaMemcpy(device_out.data(), d_out, 3 * h.n * sizeof(int), cudaMemcpyDeviceToHost));
    CUDA_CHECK(cudaMemcpy(x.data(), dv.x, h.n * sizeof(Vec3), cudaMemcpyDeviceToHost));
    CUDA_CHECK(cudaFree(d_results));
    CUDA_CHECK(cudaFree(d_out));
    for (int i = 0; i < h.n; ++i) {
      ok = close<Real>(host[i], device[i], tol, "device vertex", i) && ok;
      ok = close<Real>(hv.x[i], x[i], tol, "device sweeps, vertex", i) && ok;
    }
    ok = host_out == device_out && ok;
    std::printf("vertex kernel %-6s %-9s device matches host: %s\n",
                sizeof(Real) == 8 ? "double" : "float", records ? "records" : "incidence",
                ok ? "yes" : "NO");
  }
  return ok;
}

}  // namespace

int main() {
  // The host half runs everywhere: the same kernel through records and through incidence.
  bool host_ok = check_kernel_host<double>(1e-10);
  host_ok = check_kernel_host<float>(1e-4) && host_ok;
  if (!host_ok) {
    std::printf("cuda_device_headers: FAILED on the host\n");
    return 1;
  }
  int devices = 0;
  const cudaError_t err = cudaGetDeviceCount(&devices);
  if (err != cudaSuccess || devices == 0) {
    std::printf("SKIP: no CUDA device (%s); the device headers compiled with nvcc %d.%d\n",
                err != cudaSuccess ? cudaGetErrorString(err) : "0 devices", __CUDACC_VER_MAJOR__,
                __CUDACC_VER_MINOR__);
    return SKIP;
  }
  cudaDeviceProp prop{};
  if (cudaGetDeviceProperties(&prop, 0) == cudaSuccess)
    std::printf("device 0: %s (sm_%d%d)\n", prop.name, prop.major, prop.minor);

  // Device and host differ only by FMA contraction and libm rounding.
  bool ok = true;
  ok = check_springs() && ok;
  ok = check_stvk<double>(1e-10) && ok;
  ok = check_stvk<float>(2e-4) && ok;
  ok = check_neo_hookean<double>(1e-10) && ok;
  ok = check_neo_hookean<float>(2e-4) && ok;
  ok = check_membrane<vbd::StVKMembrane<double>>(1e-10) && ok;
  ok = check_membrane<vbd::StVKMembrane<float>>(2e-4) && ok;
  ok = check_membrane<vbd::NeoHookeanMembrane<double>>(1e-10) && ok;
  ok = check_membrane<vbd::NeoHookeanMembrane<float>>(2e-4) && ok;
  ok = check_bending<double>(1e-10) && ok;
  ok = check_bending<float>(2e-4) && ok;
  ok = check_kernel_device<double>(1e-10) && ok;
  ok = check_kernel_device<float>(2e-4) && ok;
  std::printf(ok ? "cuda_device_headers: all passed\n" : "cuda_device_headers: FAILED\n");
  return ok ? 0 : 1;
}
