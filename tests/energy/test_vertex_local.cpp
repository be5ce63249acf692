// The vertex-centric element form (E::Local, make_local, accumulate_local) the sweep uses:
// it must give the same block as accumulate() for every vertex and deformation, the model
// must store one record per incidence in sweep order, and a sweep through it must move the
// vertices as the element path does.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "fixtures/cloth_fixtures.hpp"
#include "fixtures/energy_fixtures.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/solver/model.hpp"
#include "vbd/solver/solver.hpp"

namespace {

using namespace vbd;
using vbd::test::Deformation;

template <typename R, int N>
double max_abs(const Vec<R, N>& v) {
  double m = 0.0;
  for (int i = 0; i < N; ++i) m = std::max(m, std::abs(double(v[i])));
  return m;
}
template <typename R>
double max_abs(const Mat3T<R>& a) {
  double m = 0.0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m = std::max(m, std::abs(double(a.m[r][c])));
  return m;
}
template <typename R, typename S>
double max_abs_diff(const Vec3T<R>& a, const Vec3T<S>& b) {
  double m = 0.0;
  for (int i = 0; i < 3; ++i) m = std::max(m, std::abs(double(a[i]) - double(b[i])));
  return m;
}
template <typename R, typename S>
double max_abs_diff(const Mat3T<R>& a, const Mat3T<S>& b) {
  double m = 0.0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m = std::max(m, std::abs(double(a.m[r][c]) - double(b.m[r][c])));
  return m;
}

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2e", v);
  return buf;
}

template <typename E, bool PROJECT = false>
void local_block(const typename E::Element& e, const Vec3T<typename E::Real>* x, int i,
                 Vec3T<typename E::Real>& f, Mat3T<typename E::Real>& H) {
  using Real = typename E::Real;
  const typename E::Local l = E::make_local(e, i);
  SymMat3T<Real> Hs = SymMat3T<Real>::zero();
  f = Vec3T<Real>::zero();
  E::template accumulate_local<PROJECT>(l, x[i], x, f, Hs);
  H = Mat3T<Real>::zero();
  add_to(H, Hs);
}

constexpr unsigned kSeed = 20261213u;
constexpr int kSamples = 100;

// Same algebra in another order: agreement to rounding, relative to the block's scale.
TEST(VertexLocal, StableNeoHookeanDoubleMatchesAccumulate) {
  using E = StableNeoHookeanTet<double>;
  std::mt19937 rng(kSeed);
  double worst_f = 0.0, worst_H = 0.0;
  for (Deformation mode : vbd::test::kAllDeformations)
    for (int n = 0; n < kSamples; ++n) {
      const auto s = vbd::test::make_sample<E>(rng);
      const auto x = vbd::test::deform(s, mode, rng);
      for (int i = 0; i < 4; ++i) {
        Vec3d f_ref = Vec3d::zero(), f;
        Mat3d H_ref = Mat3d::zero(), H;
        E::accumulate<false>(s.e, x.data(), i, f_ref, H_ref);
        local_block<E>(s.e, x.data(), i, f, H);
        const double ef = max_abs_diff(f, f_ref) / (max_abs(f_ref) + s.force_scale);
        const double eH = max_abs_diff(H, H_ref) / (max_abs(H_ref) + s.stiffness_scale);
        worst_f = std::max(worst_f, ef);
        worst_H = std::max(worst_H, eH);
        EXPECT_LT(ef, 1e-11) << vbd::test::to_string(mode) << " sample " << n << " vertex " << i;
        EXPECT_LT(eH, 1e-11) << vbd::test::to_string(mode) << " sample " << n << " vertex " << i;
      }
    }
  RecordProperty("worst_relative_f", sci(worst_f));
  RecordProperty("worst_relative_H", sci(worst_H));
}

// Float record (rest data cast from double) against the double element: float rounding only.
TEST(VertexLocal, StableNeoHookeanFloatMatchesDouble) {
  using Ed = StableNeoHookeanTet<double>;
  using Ef = StableNeoHookeanTet<float>;
  std::mt19937 rng(kSeed + 1);
  double worst_f = 0.0, worst_H = 0.0;
  for (Deformation mode : vbd::test::kAllDeformations)
    for (int n = 0; n < kSamples; ++n) {
      auto s = vbd::test::make_sample<Ed>(rng);
      auto x = vbd::test::deform(s, mode, rng);
      // Centred at the origin: float resolution far from it is the coordinates' business.
      Vec3d c = Vec3d::zero();
      for (const auto& p : s.X) c += 0.25 * p;
      for (auto& p : x) p -= c;
      Ef::Element ef{};
      for (int k = 0; k < 4; ++k) ef.v[k] = s.e.v[k];
      ef.Dm_inv = cast<float>(s.e.Dm_inv);
      ef.volume = float(s.e.volume);
      Ef::set_material(ef, float(s.lame.mu), float(s.lame.lambda));
      const auto xf = vbd::test::cast_positions<float>(x);
      for (int i = 0; i < 4; ++i) {
        Vec3d f_ref = Vec3d::zero();
        Mat3d H_ref = Mat3d::zero();
        Ed::accumulate<false>(s.e, x.data(), i, f_ref, H_ref);
        Vec3f f;
        Mat3f H;
        local_block<Ef>(ef, xf.data(), i, f, H);
        ASSERT_TRUE(all_finite(f) && all_finite(H));
        const double e1 = max_abs_diff(f, f_ref) / (max_abs(f_ref) + s.force_scale);
        const double e2 = max_abs_diff(H, H_ref) / (max_abs(H_ref) + s.stiffness_scale);
        worst_f = std::max(worst_f, e1);
        worst_H = std::max(worst_H, e2);
        EXPECT_LT(e1, 1e-4) << vbd::test::to_string(mode) << " sample " << n << " vertex " << i;
        EXPECT_LT(e2, 1e-4) << vbd::test::to_string(mode) << " sample " << n << " vertex " << i;
      }
    }
  RecordProperty("worst_relative_f", sci(worst_f));
  RecordProperty("worst_relative_H", sci(worst_H));
}

// Cloth elements, projected and unprojected, over the cloth fixtures' states (degenerate
// hinges and nearly collapsed triangles included).
template <typename E>
class VertexLocalCloth : public ::testing::Test {};
using ClothElements = ::testing::Types<StVKMembrane<double>, DihedralBending<double>>;
TYPED_TEST_SUITE(VertexLocalCloth, ClothElements);

template <typename E, bool PROJECT>
void compare_cloth(unsigned seed, double& worst) {
  namespace cl = vbd::test::cloth;
  constexpr int N = E::VERTICES;
  std::mt19937 rng(seed);
  std::vector<cl::Mode> modes(std::begin(cl::kSmoothModes), std::end(cl::kSmoothModes));
  modes.push_back(cl::Mode::near_collapse);
  for (cl::Mode mode : modes)
    for (int n = 0; n < kSamples; ++n) {
      const auto s = cl::make_sample<E>(rng);
      const auto x = cl::deform(s, mode, rng);
      for (int i = 0; i < N; ++i) {
        Vec3d f_ref = Vec3d::zero(), f;
        Mat3d H_ref = Mat3d::zero(), H;
        E::template accumulate<PROJECT>(s.e, x.data(), i, f_ref, H_ref);
        // The records accumulate a symmetric block: compare with accumulate()'s symmetric
        // part (the unprojected hinge block is symmetric only up to rounding).
        H_ref = 0.5 * (H_ref + transpose(H_ref));
        local_block<E, PROJECT>(s.e, x.data(), i, f, H);
        const double ef = max_abs_diff(f, f_ref) / (max_abs(f_ref) + s.force_scale);
        const double eH = max_abs_diff(H, H_ref) / (max_abs(H_ref) + s.stiffness_scale);
        worst = std::max({worst, ef, eH});
        EXPECT_LT(ef, 1e-11) << E::NAME << " " << cl::to_string(mode) << " sample " << n
                             << " vertex " << i << " project " << PROJECT;
        EXPECT_LT(eH, 1e-11) << E::NAME << " " << cl::to_string(mode) << " sample " << n
                             << " vertex " << i << " project " << PROJECT;
      }
    }
}

TYPED_TEST(VertexLocalCloth, MatchesAccumulateProjectedAndNot) {
  double worst = 0.0;
  compare_cloth<TypeParam, true>(kSeed + 2, worst);
  compare_cloth<TypeParam, false>(kSeed + 3, worst);
  this->RecordProperty("worst_relative", sci(worst));
}

// accumulate_local_all (the sweep's loop over a vertex's records, vectorized where the build
// allows) against the sum of single-record calls: many samples' records for the same vertex
// role in one call, the positions of all samples in one array, projected and unprojected.
// Same terms in another order: agreement to rounding of the sum's scale.
template <typename E, bool PROJECT>
void compare_batch(unsigned seed) {
  namespace cl = vbd::test::cloth;
  constexpr int N = E::VERTICES;
  constexpr int K = 37;  // not a multiple of any vector width
  std::mt19937 rng(seed);
  std::vector<cl::Mode> modes(std::begin(cl::kSmoothModes), std::end(cl::kSmoothModes));
  modes.push_back(cl::Mode::near_collapse);
  for (int i = 0; i < N; ++i)
    for (cl::Mode mode : modes) {
      std::vector<Vec3d> x(std::size_t(K) * N);
      std::vector<typename E::Local> recs;
      double fscale = 0.0, hscale = 0.0;
      for (int k = 0; k < K; ++k) {
        const auto s = cl::make_sample<E>(rng);
        const auto xs = cl::deform(s, mode, rng);
        auto e = s.e;
        for (int q = 0; q < N; ++q) {
          e.v[q] = Index(k * N + q);
          x[std::size_t(k * N + q)] = xs[std::size_t(q)];
        }
        recs.push_back(E::make_local(e, i));
        fscale += s.force_scale;
        hscale += s.stiffness_scale;
      }
      // every record's own vertex is the same point in the sweep; here each sample has its
      // own, so the batch runs one record at a time for the membrane's x_i and as one call
      // for the hinge (which reads x_i from the record)
      Vec3d f_single = Vec3d::zero(), f_batch = Vec3d::zero();
      SymMat3T<double> H_single = SymMat3T<double>::zero(), H_batch = SymMat3T<double>::zero();
      for (int k = 0; k < K; ++k) {
        const Vec3d xi = x[std::size_t(k * N + i)];
        E::template accumulate_local<PROJECT>(recs[std::size_t(k)], xi, x.data(), f_single,
                                              H_single);
      }
      if constexpr (std::is_same_v<E, DihedralBending<double>>) {
        E::template accumulate_local_all<PROJECT>(recs.data(), Index(K), x[std::size_t(i)],
                                                  x.data(), f_batch, H_batch);
      } else {
        // the membrane reads x_i from the call: give every sample the same x_i by
        // translating it (a translation changes nothing in the element)
        const Vec3d xi0 = x[std::size_t(i)];
        std::vector<Vec3d> y = x;
        for (int k = 0; k < K; ++k) {
          const Vec3d d = xi0 - x[std::size_t(k * N + i)];
          for (int q = 0; q < N; ++q) y[std::size_t(k * N + q)] = x[std::size_t(k * N + q)] + d;
        }
        E::template accumulate_local_all<PROJECT>(recs.data(), Index(K), xi0, y.data(), f_batch,
                                                  H_batch);
      }
      ASSERT_TRUE(all_finite(f_batch)) << E::NAME << " " << cl::to_string(mode);
      const double ef = max_abs_diff(f_batch, f_single) / fscale;
      Mat3d Hs = Mat3d::zero(), Hb = Mat3d::zero();
      add_to(Hs, H_single);
      add_to(Hb, H_batch);
      const double eH = max_abs_diff(Hb, Hs) / hscale;
      EXPECT_LT(ef, 1e-10) << E::NAME << " " << cl::to_string(mode) << " vertex " << i
                           << " project " << PROJECT;
      EXPECT_LT(eH, 1e-10) << E::NAME << " " << cl::to_string(mode) << " vertex " << i
                           << " project " << PROJECT;
    }
}

TYPED_TEST(VertexLocalCloth, BatchOfRecordsEqualsSumOfSingleRecords) {
  compare_batch<TypeParam, true>(kSeed + 4);
  compare_batch<TypeParam, false>(kSeed + 5);
}

// The hinge record stores its role in the sign of its last index: every role of every
// element maps back to the element's vertices.
TEST(VertexLocal, HingeRecordRolesRoundTrip) {
  using E = DihedralBending<double>;
  E::Element e{};
  e.v[0] = 7;
  e.v[1] = 0;
  e.v[2] = 123456;
  e.v[3] = 42;
  e.stiffness = 0.25;
  e.rest_angle = 0.5;
  for (int i = 0; i < 4; ++i) {
    const E::Local l = E::make_local(e, i);
    EXPECT_EQ(l.opposite(), i >= 2) << i;
    const E::Element b = E::element_of(l);
    // the record's own vertex is first (edge) or third (opposite)
    EXPECT_EQ(b.v[l.opposite() ? 2 : 0], e.v[i]) << i;
    std::array<Index, 4> got{b.v[0], b.v[1], b.v[2], b.v[3]}, want{e.v[0], e.v[1], e.v[2], e.v[3]};
    std::sort(got.begin(), got.end());
    std::sort(want.begin(), want.end());
    EXPECT_EQ(got, want) << i;
    EXPECT_EQ(b.stiffness, e.stiffness);
    EXPECT_EQ(b.rest_angle, e.rest_angle);
  }
}

SolidMaterial snh(double damping) {
  SolidMaterial m;
  m.youngs_modulus = 1e5;
  m.poisson_ratio = 0.3;
  m.density = 1000.0;
  m.damping = damping;
  m.model = SolidModel::stable_neo_hookean;
  return m;
}

std::shared_ptr<Model<double>> clamped_box(double damping) {
  const TetMesh mesh = make_tet_box(4, 3, 3, {{1.0, 0.5, 0.5}});
  auto m = std::make_shared<Model<double>>();
  m->add_tet_mesh(mesh, snh(damping), "box");
  for (Index i = 0; i < m->num_vertices(); ++i)
    if (mesh.X[i][0] <= 1e-12) m->fix_vertex(i);
  m->finalize();
  return m;
}

TEST(VertexLocal, ModelStoresOneRecordPerIncidenceInSweepOrder) {
  using E = StableNeoHookeanTet<double>;
  const auto m = clamped_box(0.0);
  const auto& b = m->block<E>();
  ASSERT_EQ(b.local.size(), b.entries.size());
  ASSERT_EQ(b.local_range.size(), std::size_t(m->num_vertices()));
  Index next = 0;
  const Coloring& col = m->coloring();
  for (int c = 0; c < col.num_colors(); ++c)
    for (Index v : col.group(c)) {
      const auto r = b.local_range[v];
      ASSERT_EQ(r.begin, next) << "vertex " << v << ": records not contiguous in sweep order";
      ASSERT_EQ(r.end - r.begin, Index(b.incident(v).size())) << "vertex " << v;
      Index k = r.begin;
      for (const Incidence inc : b.incident(v)) {
        const auto& e = b.elements[inc.element];
        std::vector<Index> others;
        for (int q = 0; q < 4; ++q)
          if (q != inc.local) others.push_back(e.v[q]);
        const auto& l = b.local[k++];
        EXPECT_EQ(std::vector<Index>(l.v, l.v + 3), others) << "vertex " << v;
      }
      next = r.end;
    }
  EXPECT_EQ(next, Index(b.local.size()));

  EXPECT_TRUE(b.local_k_d.empty());  // undamped: the undamped record loops

  // Damped elements keep their records. One material: local_k_d holds its k_d once per record
  // of the busiest vertex, not once per record.
  const auto damped = clamped_box(1e-3);
  const auto& bd = damped->block<E>();
  ASSERT_EQ(bd.local.size(), bd.entries.size());
  ASSERT_TRUE(bd.local_k_d_uniform);
  Index most = 0;
  for (Index v = 0; v < damped->num_vertices(); ++v)
    most = std::max(most, bd.local_range[v].end - bd.local_range[v].begin);
  ASSERT_EQ(bd.local_k_d.size(), std::size_t(most));
  EXPECT_LT(bd.local_k_d.size(), bd.local.size());
  for (double k_d : bd.local_k_d) EXPECT_EQ(k_d, 1e-3);
  EXPECT_TRUE(bd.view().local_k_d_uniform);

  // Two materials in one block: one k_d per record, each its element's.
  const TetMesh mesh = make_tet_box(2, 2, 2, {{0.5, 0.5, 0.5}});
  TetMesh moved = mesh;
  for (auto& x : moved.X) x[0] += 2.0;
  Model<double> two;
  two.add_tet_mesh(mesh, snh(1e-3), "a");
  two.add_tet_mesh(moved, snh(4e-3), "b");
  two.finalize();
  const auto& b2 = two.block<E>();
  EXPECT_FALSE(b2.local_k_d_uniform);
  ASSERT_EQ(b2.local_k_d.size(), b2.local.size());
  for (Index v = 0; v < two.num_vertices(); ++v) {
    const IndexRange r = b2.local_range[v];
    const Index inc0 = b2.first[v];
    for (Index k = r.begin; k < r.end; ++k)
      EXPECT_EQ(b2.local_k_d[std::size_t(k)],
                b2.elements[b2.entries[inc0 + (k - r.begin)].element].k_d)
          << "vertex " << v << " record " << k - r.begin;
  }
}

// The uniform k_d array gives every vertex's records the same damping terms as one k_d per
// record would: the record loops over each vertex of a damped box, both ways, bit for bit.
TEST(VertexLocal, UniformDampingCoefficientMatchesPerRecord) {
  using E = StableNeoHookeanTet<double>;
  const auto damped = clamped_box(2e-3);
  const auto& b = damped->block<E>();
  ASSERT_TRUE(b.local_k_d_uniform);
  const std::vector<double> per_record(b.local.size(), 2e-3);
  // A deformed, moving configuration: x^t the rest shape, x displaced.
  const auto& X = damped->rest_positions();
  std::vector<Vec3d> x(X.begin(), X.end());
  for (std::size_t i = 0; i < x.size(); ++i)
    x[i] += Vec3d{{0.01 * std::sin(3.0 * double(i)), -0.02 * X[i][0], 0.005 * std::cos(double(i))}};
  for (Index v = 0; v < damped->num_vertices(); ++v) {
    const IndexRange r = b.local_range[v];
    Vec3d f1 = Vec3d::zero(), f2 = Vec3d::zero();
    SymMat3T<double> H1 = SymMat3T<double>::zero(), H2 = SymMat3T<double>::zero();
    const RecordDamping<double> uniform{X.data(), b.local_k_d.data(), x[v] - X[v], 60.0};
    const RecordDamping<double> each{X.data(), per_record.data() + r.begin, x[v] - X[v], 60.0};
    accumulate_records<E, false, true>(b.local.data() + r.begin, r.end - r.begin, x[v], x.data(),
                                       f1, H1, uniform);
    accumulate_records<E, false, true>(b.local.data() + r.begin, r.end - r.begin, x[v], x.data(),
                                       f2, H2, each);
    for (int c = 0; c < 3; ++c) ASSERT_EQ(f1[c], f2[c]) << "vertex " << v;
    ASSERT_NE(norm(f1), 0.0);
    const double a[6] = {H1.xx, H1.yy, H1.zz, H1.xy, H1.xz, H1.yz};
    const double c6[6] = {H2.xx, H2.yy, H2.zz, H2.xy, H2.xz, H2.yz};
    for (int k = 0; k < 6; ++k) ASSERT_EQ(a[k], c6[k]) << "vertex " << v;
  }
}

// A step through the records against the same step through the elements (records removed
// from a copy of the model): the same iterates up to rounding.
// The cloth records through the library's own compiled sweep (where the hinge and membrane
// loops are vectorized: VBD_PRAGMA_SIMD is active in src/solver.cpp) against the element path,
// float and double: a pinned 12×12 cloth with bending, 5 steps of 10 sweeps. The two paths sum
// the same terms in another order. Tolerance: double 1e-9 of the sag (rounding, as the tet
// test); float 1e-3 of the sag (positions of O(1 m) round at 6e-8 m, and 50 sweeps of
// rounding-level differences in a contractive iteration stay within a few hundred of those,
// i.e. about 1e-5 m against a sag of more than 1 cm).
template <typename Real>
void cloth_sweep_matches_element_path(double damping = 0.0) {
  const TriMesh mesh = make_cloth_grid(12, 12, 1.0, 1.0);
  ClothMaterial mat;
  mat.youngs_modulus = 1e6;
  mat.thickness = 1e-3;
  mat.areal_density = 0.2;
  mat.damping = damping;
  auto fast = std::make_shared<Model<Real>>();
  fast->add_cloth(mesh, mat, "cloth");
  fast->fix_vertex(0);
  fast->fix_vertex(12);
  fast->finalize();
  auto plain = std::make_shared<Model<Real>>(*fast);
  ASSERT_FALSE(fast->template block<StVKMembrane<Real>>().local.empty());
  ASSERT_FALSE(fast->template block<DihedralBending<Real>>().local.empty());
  plain->clear_vertex_records();
  Solver<Real> a(fast), b(plain);
  for (auto* s : {&a, &b}) s->settings().iterations = 10;
  for (int step = 0; step < 5; ++step) {
    ASSERT_TRUE(a.step(1.0 / 60.0).ok());
    ASSERT_TRUE(b.step(1.0 / 60.0).ok());
  }
  double sag = 0.0, diff = 0.0;
  for (Index i = 0; i < fast->num_vertices(); ++i) {
    sag = std::max(sag, double(fast->rest_positions()[i][1]) - double(a.positions()[i][1]));
    diff = std::max(diff, max_abs_diff(a.positions()[i], b.positions()[i]));
  }
  EXPECT_GT(sag, 1e-2);  // it moved
  EXPECT_LT(diff, (sizeof(Real) == 4 ? 1e-3 : 1e-9) * sag);
  if (damping > 0) {
    // The damping acted: the same records with the damping removed end elsewhere.
    auto undamped = std::make_shared<Model<Real>>(*fast);
    ASSERT_FALSE(undamped->template block<StVKMembrane<Real>>().local_k_d.empty());
    ASSERT_FALSE(undamped->template block<DihedralBending<Real>>().local_k_d.empty());
    undamped->edit_blocks([](auto& blocks) {
      for (auto& e : std::get<ElementBlock<StVKMembrane<Real>>>(blocks).elements) e.k_d = Real(0);
      for (auto& e : std::get<ElementBlock<DihedralBending<Real>>>(blocks).elements) e.k_d = Real(0);
    });
    // the records were rebuilt without damping
    ASSERT_TRUE(undamped->template block<StVKMembrane<Real>>().local_k_d.empty());
    ASSERT_FALSE(undamped->template block<StVKMembrane<Real>>().local.empty());
    Solver<Real> u(undamped);
    u.settings().iterations = 10;
    for (int step = 0; step < 5; ++step) ASSERT_TRUE(u.step(1.0 / 60.0).ok());
    double moved = 0.0;
    for (Index i = 0; i < fast->num_vertices(); ++i)
      moved = std::max(moved, max_abs_diff(a.positions()[i], u.positions()[i]));
    EXPECT_GT(moved, 1e-2 * sag) << "damping changed nothing";
    std::printf("  damped vs undamped: largest difference %.3e m\n", moved);
  }
  std::printf("cloth records vs elements (%s, k_d = %g s): sag %.3e m, largest difference %.3e m\n",
              sizeof(Real) == 4 ? "float" : "double", damping, sag, diff);
}

TEST(VertexLocal, ClothSweepMatchesElementPathDouble) { cloth_sweep_matches_element_path<double>(); }
TEST(VertexLocal, ClothSweepMatchesElementPathFloat) { cloth_sweep_matches_element_path<float>(); }
// Damped: the damped record loops (vectorized in the library's sweep) against the element
// path's E::damping.
TEST(VertexLocal, DampedClothSweepMatchesElementPathDouble) {
  cloth_sweep_matches_element_path<double>(0.01);
}
TEST(VertexLocal, DampedClothSweepMatchesElementPathFloat) {
  cloth_sweep_matches_element_path<float>(0.01);
}

void tet_sweep_matches_element_path(double damping) {
  using E = StableNeoHookeanTet<double>;
  const auto fast = clamped_box(damping);
  auto plain = std::make_shared<Model<double>>(*fast);
  plain->clear_vertex_records();
  ASSERT_FALSE(fast->block<E>().local.empty());
  Solver<double> a(fast), b(plain);
  for (auto* s : {&a, &b}) s->settings().iterations = 10;
  double sag = 0.0, diff = 0.0;
  for (int step = 0; step < 5; ++step) {
    ASSERT_TRUE(a.step(1.0 / 60.0).ok());
    ASSERT_TRUE(b.step(1.0 / 60.0).ok());
  }
  for (Index i = 0; i < fast->num_vertices(); ++i) {
    sag = std::max(sag, fast->rest_positions()[i][1] - a.positions()[i][1]);
    diff = std::max(diff, max_abs_diff(a.positions()[i], b.positions()[i]));
  }
  EXPECT_GT(sag, 1e-3);  // it moved
  EXPECT_LT(diff, 1e-9 * sag);
  ::testing::Test::RecordProperty("max_position_difference", sci(diff));
  if (damping > 0) {
    // The damping acted: the same records with the damping removed end elsewhere.
    auto undamped = std::make_shared<Model<double>>(*fast);
    ASSERT_FALSE(undamped->block<E>().local_k_d.empty());
    undamped->edit_blocks([](auto& blocks) {
      for (auto& e : std::get<ElementBlock<E>>(blocks).elements) e.k_d = 0.0;
    });
    ASSERT_TRUE(undamped->block<E>().local_k_d.empty());
    Solver<double> u(undamped);
    u.settings().iterations = 10;
    for (int step = 0; step < 5; ++step) ASSERT_TRUE(u.step(1.0 / 60.0).ok());
    double moved = 0.0;
    for (Index i = 0; i < fast->num_vertices(); ++i)
      moved = std::max(moved, max_abs_diff(a.positions()[i], u.positions()[i]));
    EXPECT_GT(moved, 1e-2 * sag) << "damping changed nothing";
  }
}

TEST(VertexLocal, SweepMatchesElementPath) { tet_sweep_matches_element_path(0.0); }
TEST(VertexLocal, DampedSweepMatchesElementPath) { tet_sweep_matches_element_path(0.01); }

// ---- damped records ----------------------------------------------------------------------
// A damped record (accumulate_local<PROJECT, true>) against the element path: accumulate()
// plus (k_d/h) times damping()'s row and diagonal block, at random x and x^t.

constexpr double kDampingKd = 0.01, kDampingH = 1.0 / 60.0;

// x^t: x moved back by up to a tenth of the element's size per vertex (a step's motion).
template <std::size_t N>
std::array<Vec3d, N> step_start(const std::array<Vec3d, N>& x, double size, std::mt19937& rng) {
  std::array<Vec3d, N> xt = x;
  for (auto& p : xt) p -= (0.1 * size) * vbd::test::random_vec(rng);
  return xt;
}

template <typename E, bool PROJECT>
void element_damped(const typename E::Element& e, const Vec3T<typename E::Real>* x,
                    const Vec3T<typename E::Real>* xt, int i, Vec3T<typename E::Real>& f,
                    Mat3T<typename E::Real>& H) {
  using Real = typename E::Real;
  constexpr int N = E::VERTICES;
  f = Vec3T<Real>::zero();
  H = Mat3T<Real>::zero();
  E::template accumulate<PROJECT>(e, x, i, f, H);
  Vec3T<Real> d[N];
  for (int q = 0; q < N; ++q) d[q] = x[q] - xt[q];
  Vec3T<Real> Kd;
  Mat3T<Real> Kii;
  E::damping(e, x, i, d, Kd, Kii);
  const Real c = e.k_d / Real(kDampingH);
  f -= c * Kd;
  H += c * Kii;
  H = Real(0.5) * (H + transpose(H));  // the records accumulate a symmetric block
}

template <typename E, bool PROJECT>
void record_damped(const typename E::Element& e, const Vec3T<typename E::Real>* x,
                   const Vec3T<typename E::Real>* xt, int i, Vec3T<typename E::Real>& f,
                   Mat3T<typename E::Real>& H) {
  using Real = typename E::Real;
  const typename E::Local l = E::make_local(e, i);
  const Real k_d = e.k_d;
  const RecordDamping<Real> damp{xt, &k_d, x[i] - xt[i], Real(1) / Real(kDampingH)};
  SymMat3T<Real> Hs = SymMat3T<Real>::zero();
  f = Vec3T<Real>::zero();
  E::template accumulate_local<PROJECT, true>(l, x[i], x, f, Hs, damp);
  H = Mat3T<Real>::zero();
  add_to(H, Hs);
}

// The float copy of a double element.
StableNeoHookeanTet<float>::Element to_float(const StableNeoHookeanTet<double>::Element& d) {
  StableNeoHookeanTet<float>::Element e{};
  for (int k = 0; k < 4; ++k) e.v[k] = d.v[k];
  e.Dm_inv = cast<float>(d.Dm_inv);
  e.volume = float(d.volume);
  e.mu = float(d.mu);
  e.lambda = float(d.lambda);
  e.alpha = float(d.alpha);
  e.k_d = float(d.k_d);
  return e;
}
StVKMembrane<float>::Element to_float(const StVKMembrane<double>::Element& d) {
  StVKMembrane<float>::Element e{};
  for (int k = 0; k < 3; ++k) e.v[k] = d.v[k];
  e.Dm_inv = cast<float>(d.Dm_inv);
  e.area = float(d.area);
  e.mu = float(d.mu);
  e.lambda = float(d.lambda);
  e.k_d = float(d.k_d);
  return e;
}
DihedralBending<float>::Element to_float(const DihedralBending<double>::Element& d) {
  DihedralBending<float>::Element e{};
  for (int k = 0; k < 4; ++k) e.v[k] = d.v[k];
  e.rest_angle = float(d.rest_angle);
  e.stiffness = float(d.stiffness);
  e.k_d = float(d.k_d);
  return e;
}

// Samples (element, x, x^t, scales) of the tet fixtures or the cloth fixtures.
template <typename E>
struct DampedSample {
  typename E::Element e;
  std::vector<Vec3d> x, xt;
  double force_scale, stiffness_scale;
  std::string what;
};

template <typename E>
std::vector<DampedSample<E>> damped_samples(unsigned seed, bool smooth_only) {
  std::mt19937 rng(seed);
  std::vector<DampedSample<E>> out;
  auto add = [&](auto& s, const auto& x, const std::string& what) {
    s.e.k_d = kDampingKd;
    const auto xt = step_start(x, s.size, rng);
    // Centred at the origin: float resolution far from it is the coordinates' business.
    Vec3d c = Vec3d::zero();
    for (const auto& p : s.X) c += (1.0 / double(E::VERTICES)) * p;
    DampedSample<E> d{s.e, {}, {}, s.force_scale, s.stiffness_scale, what};
    for (std::size_t q = 0; q < x.size(); ++q) {
      d.x.push_back(x[q] - c);
      d.xt.push_back(xt[q] - c);
    }
    out.push_back(d);
  };
  if constexpr (std::is_same_v<E, StableNeoHookeanTet<double>>) {
    for (Deformation mode : vbd::test::kAllDeformations)
      for (int n = 0; n < kSamples; ++n) {
        auto s = vbd::test::make_sample<E>(rng);
        const auto x = vbd::test::deform(s, mode, rng);
        add(s, x, std::string(vbd::test::to_string(mode)) + " sample " + std::to_string(n));
      }
  } else {
    namespace cl = vbd::test::cloth;
    std::vector<cl::Mode> modes(std::begin(cl::kSmoothModes), std::end(cl::kSmoothModes));
    if (!smooth_only) modes.push_back(cl::Mode::near_collapse);
    for (cl::Mode mode : modes)
      for (int n = 0; n < kSamples; ++n) {
        auto s = cl::make_sample<E>(rng);
        const auto x = cl::deform(s, mode, rng);
        add(s, x, std::string(cl::to_string(mode)) + " sample " + std::to_string(n));
      }
  }
  return out;
}

// Double records against double elements: rounding (tol 1e-11 of the block's scale; 1e-10
// for nearly collapsed cloth triangles, whose 1/height conditioning the damping row's four
// angle gradients amplify in either vertex order).
template <typename E, bool PROJECT>
double compare_damped_double(unsigned seed) {
  double worst = 0.0;
  for (const auto& s : damped_samples<E>(seed, false))
    for (int i = 0; i < E::VERTICES; ++i) {
      const double tol = s.what.rfind("near_collapse", 0) == 0 ? 1e-10 : 1e-11;
      Vec3d f_ref, f;
      Mat3d H_ref, H;
      element_damped<E, PROJECT>(s.e, s.x.data(), s.xt.data(), i, f_ref, H_ref);
      record_damped<E, PROJECT>(s.e, s.x.data(), s.xt.data(), i, f, H);
      const double ef = max_abs_diff(f, f_ref) / (max_abs(f_ref) + s.force_scale);
      const double eH = max_abs_diff(H, H_ref) / (max_abs(H_ref) + s.stiffness_scale);
      worst = std::max({worst, ef, eH});
      EXPECT_LT(ef, tol) << E::NAME << " " << s.what << " vertex " << i << " project " << PROJECT;
      EXPECT_LT(eH, tol) << E::NAME << " " << s.what << " vertex " << i << " project " << PROJECT;
    }
  return worst;
}

// Float records (rest data cast from the double element) against double elements: float
// rounding (tol 1e-4 of the block's scale; smooth states only for the cloth, as a nearly
// collapsed triangle's float rounding is not the records' business).
template <typename E>
struct Rebind;
template <template <typename> class T, typename R>
struct Rebind<T<R>> {
  template <typename S>
  using as = T<S>;
};

template <typename Ed, bool PROJECT>
double compare_damped_float(unsigned seed) {
  using Ef = typename Rebind<Ed>::template as<float>;
  double worst = 0.0;
  for (const auto& s : damped_samples<Ed>(seed, true)) {
    const typename Ef::Element ef = to_float(s.e);
    std::vector<Vec3f> xf, xtf;
    for (std::size_t q = 0; q < s.x.size(); ++q) {
      xf.push_back(cast<float>(s.x[q]));
      xtf.push_back(cast<float>(s.xt[q]));
    }
    for (int i = 0; i < Ed::VERTICES; ++i) {
      Vec3d f_ref;
      Mat3d H_ref;
      element_damped<Ed, PROJECT>(s.e, s.x.data(), s.xt.data(), i, f_ref, H_ref);
      Vec3f f;
      Mat3f H;
      record_damped<Ef, PROJECT>(ef, xf.data(), xtf.data(), i, f, H);
      EXPECT_TRUE(all_finite(f) && all_finite(H)) << Ed::NAME << " " << s.what;
      const double e1 = max_abs_diff(f, f_ref) / (max_abs(f_ref) + s.force_scale);
      const double e2 = max_abs_diff(H, H_ref) / (max_abs(H_ref) + s.stiffness_scale);
      worst = std::max({worst, e1, e2});
      EXPECT_LT(e1, 1e-4) << Ed::NAME << " " << s.what << " vertex " << i << " project " << PROJECT;
      EXPECT_LT(e2, 1e-4) << Ed::NAME << " " << s.what << " vertex " << i << " project " << PROJECT;
    }
  }
  return worst;
}

template <typename E>
class VertexLocalDamped : public ::testing::Test {};
using DampedRecordElements = ::testing::Types<StableNeoHookeanTet<double>, StVKMembrane<double>,
                                              DihedralBending<double>>;
TYPED_TEST_SUITE(VertexLocalDamped, DampedRecordElements);

TYPED_TEST(VertexLocalDamped, DoubleRecordMatchesElementDamping) {
  const double worst = std::max(compare_damped_double<TypeParam, true>(kSeed + 10),
                                compare_damped_double<TypeParam, false>(kSeed + 11));
  this->RecordProperty("worst_relative", sci(worst));
}

TYPED_TEST(VertexLocalDamped, FloatRecordMatchesDoubleElementDamping) {
  const double worst = std::max(compare_damped_float<TypeParam, true>(kSeed + 12),
                                compare_damped_float<TypeParam, false>(kSeed + 13));
  this->RecordProperty("worst_relative", sci(worst));
}

// Undamped records are what they were: a damped call with k_d = 0 adds nothing but rounding
// of zero terms, so it matches the undamped call to the last bits of the sum.
TYPED_TEST(VertexLocalDamped, ZeroDampingMatchesUndampedRecord) {
  using E = TypeParam;
  for (const auto& s : damped_samples<E>(kSeed + 14, false))
    for (int i = 0; i < E::VERTICES; ++i) {
      const typename E::Local l = E::make_local(s.e, i);
      const double zero = 0.0;
      const RecordDamping<double> damp{s.xt.data(), &zero, s.x[i] - s.xt[i], 1.0 / kDampingH};
      Vec3d f0 = Vec3d::zero(), f1 = Vec3d::zero();
      SymMat3T<double> H0 = SymMat3T<double>::zero(), H1 = SymMat3T<double>::zero();
      E::template accumulate_local<true>(l, s.x[i], s.x.data(), f0, H0);
      E::template accumulate_local<true, true>(l, s.x[i], s.x.data(), f1, H1, damp);
      Mat3d A = Mat3d::zero(), B = Mat3d::zero();
      add_to(A, H0);
      add_to(B, H1);
      EXPECT_LE(max_abs_diff(f0, f1), 1e-14 * (max_abs(f0) + s.force_scale)) << s.what;
      EXPECT_LE(max_abs_diff(A, B), 1e-14 * (max_abs(A) + s.stiffness_scale)) << s.what;
    }
}

// The damped accumulate_local_all loops (membrane, hinge) against the sum of single damped
// records, k_d varying per record (zeros included), projected and not.
template <typename E, bool PROJECT>
void compare_damped_batch(unsigned seed) {
  namespace cl = vbd::test::cloth;
  constexpr int N = E::VERTICES;
  constexpr int K = 37;  // not a multiple of any vector width
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> kd_dist(0.0, 0.02);
  std::vector<cl::Mode> modes(std::begin(cl::kSmoothModes), std::end(cl::kSmoothModes));
  modes.push_back(cl::Mode::near_collapse);
  for (int i = 0; i < N; ++i)
    for (cl::Mode mode : modes) {
      std::vector<Vec3d> x(std::size_t(K) * N), xt(std::size_t(K) * N);
      std::vector<typename E::Local> recs;
      std::vector<double> kd;
      double fscale = 0.0, hscale = 0.0;
      for (int k = 0; k < K; ++k) {
        const auto s = cl::make_sample<E>(rng);
        auto xs = cl::deform(s, mode, rng);
        auto xts = step_start(xs, s.size, rng);
        // the records read x_i (membrane) and x_i − x_i^t (both) from the call: give every
        // sample the same ones by translating x and x^t (a translation changes nothing in
        // the element)
        if (k > 0) {
          const Vec3d dx = x[std::size_t(i)] - xs[std::size_t(i)];
          const Vec3d dt = xt[std::size_t(i)] - xts[std::size_t(i)];
          for (int q = 0; q < N; ++q) {
            xs[std::size_t(q)] += dx;
            xts[std::size_t(q)] += dt;
          }
        }
        auto e = s.e;
        for (int q = 0; q < N; ++q) {
          e.v[q] = Index(k * N + q);
          x[std::size_t(k * N + q)] = xs[std::size_t(q)];
          xt[std::size_t(k * N + q)] = xts[std::size_t(q)];
        }
        recs.push_back(E::make_local(e, i));
        kd.push_back(k % 5 == 3 ? 0.0 : kd_dist(rng));
        fscale += s.force_scale;
        hscale += s.stiffness_scale;
      }
      const Vec3d xi = x[std::size_t(i)], dxi = xi - xt[std::size_t(i)];
      Vec3d f_single = Vec3d::zero(), f_batch = Vec3d::zero();
      SymMat3T<double> H_single = SymMat3T<double>::zero(), H_batch = SymMat3T<double>::zero();
      for (int k = 0; k < K; ++k) {
        const RecordDamping<double> one{xt.data(), &kd[std::size_t(k)], dxi, 1.0 / kDampingH};
        E::template accumulate_local<PROJECT, true>(recs[std::size_t(k)], xi, x.data(),
                                                    f_single, H_single, one);
      }
      const RecordDamping<double> all{xt.data(), kd.data(), dxi, 1.0 / kDampingH};
      E::template accumulate_local_all<PROJECT, true>(recs.data(), Index(K), xi, x.data(),
                                                      f_batch, H_batch, all);
      ASSERT_TRUE(all_finite(f_batch)) << E::NAME << " " << cl::to_string(mode);
      const double ef = max_abs_diff(f_batch, f_single) / fscale;
      Mat3d Hs = Mat3d::zero(), Hb = Mat3d::zero();
      add_to(Hs, H_single);
      add_to(Hb, H_batch);
      const double eH = max_abs_diff(Hb, Hs) / hscale;
      EXPECT_LT(ef, 1e-10) << E::NAME << " " << cl::to_string(mode) << " vertex " << i
                           << " project " << PROJECT;
      EXPECT_LT(eH, 1e-10) << E::NAME << " " << cl::to_string(mode) << " vertex " << i
                           << " project " << PROJECT;
    }
}

TYPED_TEST(VertexLocalCloth, DampedBatchOfRecordsEqualsSumOfSingleRecords) {
  compare_damped_batch<TypeParam, true>(kSeed + 15);
  compare_damped_batch<TypeParam, false>(kSeed + 16);
}

// Damped scenes through the records: the same bits with 1 and 2 threads.
TEST(VertexLocal, DampedSweepSameBitsWithOneAndTwoThreads) {
  auto run = [](int threads) {
    set_num_threads(threads);
    const TriMesh cloth = make_cloth_grid(16, 16, 1.0, 1.0);
    ClothMaterial mat;
    mat.youngs_modulus = 1e6;
    mat.thickness = 1e-3;
    mat.areal_density = 0.2;
    mat.damping = 0.01;
    auto m = std::make_shared<Model<double>>();
    m->add_cloth(cloth, mat, "cloth");
    m->fix_vertex(0);
    m->fix_vertex(16);
    const TetMesh box = make_tet_box(6, 3, 3, {{1.0, 0.5, 0.5}}, {{0.0, -1.0, 0.0}});
    const Index first = m->add_tet_mesh(box, snh(0.01), "box").first_vertex;
    for (Index k = 0; k < Index(box.X.size()); ++k)
      if (box.X[std::size_t(k)][0] <= 1e-12) m->fix_vertex(first + k);
    m->finalize();
    Solver<double> s(m);
    s.settings().iterations = 10;
    for (int k = 0; k < 5; ++k) EXPECT_TRUE(s.step(1.0 / 60.0).ok());
    return std::vector<Vec3d>(s.positions().begin(), s.positions().end());
  };
  const int saved = max_threads();
  const auto a = run(1), b = run(2);
  set_num_threads(saved);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c)
      ASSERT_EQ(std::memcmp(&a[i][c], &b[i][c], sizeof(double)), 0) << "vertex " << i;
}

}  // namespace
