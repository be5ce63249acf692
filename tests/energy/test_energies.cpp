// Force elements (docs/method.md §10): analytic derivatives against finite differences, the per-vertex
// accumulate() against the full Hessian, PSD projection against an independent Eigen
// projection, rest-shape and rigid-motion invariants, and the Stable Neo-Hookean re-fit
// against linear elasticity.
//
// Tolerances (double). Every comparison is scale aware: errors are measured against
// max(|analytic|) + the element's own scale (force_scale ~ stiffness · size for gradients,
// stiffness_scale ~ (2μ+λ)V/size² or k for Hessians), so elements of any size and stiffness
// are judged alike and near-zero entries do not blow up a relative error.
//  * Finite differences: central, step h = 1e-6 · size. Truncation error ~ (h/size)² ~ 1e-12,
//    rounding ~ ε_mach · (energy terms)/h ~ 1e-10 of the scale. Measured worst cases over all
//    600 states per type are 2e-10 to 6e-10 (gradient and Hessian); the tolerance is 1e-7,
//    >100× margin, and any wrong term gives an O(1e-2..1) relative error.
//  * Identities that hold up to rounding (accumulate vs gradient/hessian_block, symmetry,
//    rigid motions): 1e-11 to 1e-12 of the scale.
//  * Projection vs Eigen: both are converged eigen-decompositions, 1e-10 of ‖H‖.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "fixtures/energy_fixtures.hpp"
#include "vbd/energy/concept.hpp"
#include "vbd/energy/neo_hookean_tet.hpp"
#include "vbd/energy/spring.hpp"
#include "vbd/energy/stvk_tet.hpp"
#include "vbd/math/small_matrix.hpp"

namespace {

using namespace vbd;
using vbd::test::Deformation;
using vbd::test::Sample;

// ---- the concept -------------------------------------------------------------------------
static_assert(ForceElement<Spring<double>>);
static_assert(ForceElement<Spring<float>>);
static_assert(ForceElement<StVKTet<double>>);
static_assert(ForceElement<StVKTet<float>>);
static_assert(ForceElement<StableNeoHookeanTet<double>>);
static_assert(ForceElement<StableNeoHookeanTet<float>>);
static_assert(Spring<double>::VERTICES == 2);
static_assert(StVKTet<double>::VERTICES == 4);
static_assert(StableNeoHookeanTet<double>::VERTICES == 4);
// Elements are POD records (they are copied to device memory as they are).
static_assert(std::is_trivially_copyable_v<Spring<double>::Element>);
static_assert(std::is_trivially_copyable_v<StVKTet<float>::Element>);
static_assert(std::is_trivially_copyable_v<StableNeoHookeanTet<float>::Element>);

template <typename E>
using Positions = std::array<Vec3T<typename E::Real>, E::VERTICES>;

// ---- helpers -----------------------------------------------------------------------------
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
template <typename R>
double max_abs_diff(const Mat3T<R>& a, const Mat3T<R>& b) {
  return max_abs(a - b);
}
template <typename R>
double max_abs_diff(const Vec3T<R>& a, const Vec3T<R>& b) {
  return max_abs(a - b);
}
template <typename R>
double frobenius(const Mat3T<R>& a) {
  return std::sqrt(double(frobenius_dot(a, a)));
}

inline std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", v);
  return buf;
}

inline Eigen::Matrix3d to_eigen(const Mat3d& a) {
  Eigen::Matrix3d o;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) o(r, c) = a.m[r][c];
  return o;
}
inline Mat3d from_eigen(const Eigen::Matrix3d& a) {
  Mat3d o{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) o.m[r][c] = a(r, c);
  return o;
}
// Independent PSD projection: Eigen's self-adjoint solver, negative eigenvalues clamped.
inline Mat3d eigen_project_psd(const Mat3d& a) {
  const Eigen::Matrix3d s = 0.5 * (to_eigen(a) + to_eigen(a).transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(s);
  const Eigen::Vector3d w = es.eigenvalues().cwiseMax(0.0);
  return from_eigen(es.eigenvectors() * w.asDiagonal() * es.eigenvectors().transpose());
}
inline double eigen_min_eigenvalue(const Mat3d& a) {
  const Eigen::Matrix3d s = 0.5 * (to_eigen(a) + to_eigen(a).transpose());
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(s, Eigen::EigenvaluesOnly)
      .eigenvalues()
      .minCoeff();
}

template <typename E>
Positions<E> to_positions(const std::array<Vec3d, E::VERTICES>& x) {
  return vbd::test::cast_positions<typename E::Real>(x);
}

template <typename E>
Positions<E> fd_gradient(const typename E::Element& e, const Positions<E>& x,
                         typename E::Real h) {
  using R = typename E::Real;
  Positions<E> g{};
  for (int k = 0; k < E::VERTICES; ++k)
    for (int a = 0; a < 3; ++a) {
      Positions<E> xp = x, xm = x;
      xp[k][a] += h;
      xm[k][a] -= h;
      // The step actually taken (x ± h rounds); matters in float.
      const R step = xp[k][a] - xm[k][a];
      g[k][a] = (E::energy(e, xp.data()) - E::energy(e, xm.data())) / step;
    }
  return g;
}

// H[i][j] by central differences of the gradient.
template <typename E>
std::array<std::array<Mat3T<typename E::Real>, E::VERTICES>, E::VERTICES> fd_hessian(
    const typename E::Element& e, const Positions<E>& x, typename E::Real h) {
  using R = typename E::Real;
  constexpr int N = E::VERTICES;
  std::array<std::array<Mat3T<R>, N>, N> H{};
  for (int j = 0; j < N; ++j)
    for (int b = 0; b < 3; ++b) {
      Positions<E> xp = x, xm = x, gp{}, gm{};
      xp[j][b] += h;
      xm[j][b] -= h;
      const R step = xp[j][b] - xm[j][b];
      E::gradient(e, xp.data(), gp.data());
      E::gradient(e, xm.data(), gm.data());
      for (int i = 0; i < N; ++i)
        for (int a = 0; a < 3; ++a) H[i][j].m[a][b] = (gp[i][a] - gm[i][a]) / step;
    }
  return H;
}

// The states every randomized test visits: several elements per deformation mode.
constexpr int kSamplesPerMode = 100;
constexpr unsigned kSeed = 20240521u;

template <typename E, typename F>
void for_each_state(unsigned seed, F&& f) {
  std::mt19937 rng(seed);
  for (Deformation mode : vbd::test::kAllDeformations)
    for (int n = 0; n < kSamplesPerMode; ++n) {
      const Sample<E> s = vbd::test::make_sample<E>(rng);
      const auto xd = vbd::test::deform(s, mode, rng);
      f(s, xd, mode, n);
    }
}

template <typename E>
std::string where(const Sample<E>& s, Deformation mode, int n) {
  return std::string(E::NAME) + " mode=" + vbd::test::to_string(mode) +
         " sample=" + std::to_string(n) + " size=" + std::to_string(s.size);
}

// ============================================================================================
// Typed tests over the three element types (double).
// ============================================================================================
template <typename E>
class EnergyTest : public ::testing::Test {};

using DoubleElements =
    ::testing::Types<Spring<double>, StVKTet<double>, StableNeoHookeanTet<double>>;
TYPED_TEST_SUITE(EnergyTest, DoubleElements);

TYPED_TEST(EnergyTest, FixtureProducesIntendedStates) {
  using E = TypeParam;
  int inverted = 0, compressed_springs = 0;
  for_each_state<E>(kSeed, [&](const Sample<E>& s, const auto& xd, Deformation mode, int) {
    if constexpr (E::VERTICES == 4) {
      Mat3d Dm{};
      for (int k = 0; k < 3; ++k) Dm.set_col(k, s.X[k + 1] - s.X[0]);
      ASSERT_GT(determinant(Dm), 0.0);
      EXPECT_NEAR(double(s.e.volume), determinant(Dm) / 6.0, 1e-14 * determinant(Dm));
      // Dm_inv really is the inverse of the rest shape matrix.
      EXPECT_LT(max_abs_diff(Dm * s.e.Dm_inv, Mat3d::identity()), 1e-12);
      if (mode == Deformation::inverted) {
        EXPECT_LT(vbd::test::deformation_determinant(s, xd), 0.0);
        ++inverted;
      }
    } else {
      if (mode == Deformation::compressed) {
        EXPECT_LT(norm(xd[0] - xd[1]), double(s.e.rest_length));
        ++compressed_springs;
      }
    }
  });
  if constexpr (E::VERTICES == 4) {
    EXPECT_EQ(inverted, kSamplesPerMode);
  } else {
    EXPECT_EQ(compressed_springs, kSamplesPerMode);
  }
}

TYPED_TEST(EnergyTest, GradientMatchesFiniteDifferences) {
  using E = TypeParam;
  double worst = 0.0;
  for_each_state<E>(kSeed, [&](const Sample<E>& s, const auto& xd, Deformation mode, int n) {
    const Positions<E> x = to_positions<E>(xd);
    Positions<E> g{};
    E::gradient(s.e, x.data(), g.data());
    const Positions<E> gfd = fd_gradient<E>(s.e, x, 1e-6 * s.size);
    double gmax = 0.0, err = 0.0;
    for (int k = 0; k < E::VERTICES; ++k) {
      ASSERT_TRUE(all_finite(g[k])) << where(s, mode, n);
      gmax = std::max(gmax, max_abs(g[k]));
      err = std::max(err, max_abs_diff(g[k], gfd[k]));
    }
    const double rel = err / (gmax + s.force_scale);
    worst = std::max(worst, rel);
    EXPECT_LT(rel, 1e-7) << where(s, mode, n) << " |g|max=" << gmax;
  });
  this->RecordProperty("worst_relative_error", sci(worst));
}

TYPED_TEST(EnergyTest, HessianBlocksMatchFiniteDifferencesAndAreSymmetric) {
  using E = TypeParam;
  constexpr int N = E::VERTICES;
  double worst = 0.0;
  for_each_state<E>(kSeed + 1, [&](const Sample<E>& s, const auto& xd, Deformation mode,
                                   int n) {
    const Positions<E> x = to_positions<E>(xd);
    const auto Hfd = fd_hessian<E>(s.e, x, 1e-6 * s.size);
    std::array<std::array<Mat3d, N>, N> H{};
    double hmax = 0.0;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) {
        E::hessian_block(s.e, x.data(), i, j, H[i][j]);
        ASSERT_TRUE(all_finite(H[i][j])) << where(s, mode, n);
        hmax = std::max(hmax, max_abs(H[i][j]));
      }
    const double scale = hmax + s.stiffness_scale;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) {
        const double rel = max_abs_diff(H[i][j], Hfd[i][j]) / scale;
        worst = std::max(worst, rel);
        EXPECT_LT(rel, 1e-7) << where(s, mode, n) << " block (" << i << "," << j << ")";
        EXPECT_LT(max_abs_diff(H[i][j], transpose(H[j][i])) / scale, 1e-12)
            << where(s, mode, n) << " H_ij != H_ji^T for (" << i << "," << j << ")";
      }
    // Translation invariance: every row of blocks sums to zero.
    for (int i = 0; i < N; ++i) {
      Mat3d sum = Mat3d::zero();
      for (int j = 0; j < N; ++j) sum += H[i][j];
      EXPECT_LT(max_abs(sum) / scale, 1e-11) << where(s, mode, n) << " row " << i;
    }
  });
  this->RecordProperty("worst_relative_error", sci(worst));
}

TYPED_TEST(EnergyTest, AccumulateUnprojectedMatchesGradientAndHessianBlock) {
  using E = TypeParam;
  for_each_state<E>(kSeed + 2, [&](const Sample<E>& s, const auto& xd, Deformation mode,
                                   int n) {
    const Positions<E> x = to_positions<E>(xd);
    Positions<E> g{};
    E::gradient(s.e, x.data(), g.data());
    double gmax = 0.0;
    for (const auto& gk : g) gmax = std::max(gmax, max_abs(gk));
    for (int i = 0; i < E::VERTICES; ++i) {
      Vec3d f = Vec3d::zero();
      Mat3d H = Mat3d::zero();
      E::template accumulate<false>(s.e, x.data(), i, f, H);
      Mat3d Hii;
      E::hessian_block(s.e, x.data(), i, i, Hii);
      EXPECT_LT(max_abs_diff(f, -g[i]) / (gmax + s.force_scale), 1e-12)
          << where(s, mode, n) << " vertex " << i;
      EXPECT_LT(max_abs_diff(H, Hii) / (max_abs(Hii) + s.stiffness_scale), 1e-12)
          << where(s, mode, n) << " vertex " << i;

      // accumulate adds: starting from non-zero f, H gives the same increments.
      const Vec3d f0{{1.5 * s.force_scale, -0.25 * s.force_scale, 3.0 * s.force_scale}};
      Mat3d H0 = Mat3d::identity();
      H0 = s.stiffness_scale * H0;
      Vec3d f2 = f0;
      Mat3d H2 = H0;
      E::template accumulate<false>(s.e, x.data(), i, f2, H2);
      EXPECT_LT(max_abs_diff(f2 - f0, f) / (gmax + s.force_scale), 1e-12);
      EXPECT_LT(max_abs_diff(H2 - H0, H) / (max_abs(Hii) + s.stiffness_scale), 1e-12);
    }
  });
}

TYPED_TEST(EnergyTest, AccumulateProjectedIsPsdAndClampsOnlyNegativeEigenvalues) {
  using E = TypeParam;
  int indefinite_blocks = 0, psd_blocks = 0;
  for_each_state<E>(kSeed + 3, [&](const Sample<E>& s, const auto& xd, Deformation mode,
                                   int n) {
    const Positions<E> x = to_positions<E>(xd);
    for (int i = 0; i < E::VERTICES; ++i) {
      Vec3d fp = Vec3d::zero(), fu = Vec3d::zero();
      Mat3d Hp = Mat3d::zero(), Hu = Mat3d::zero();
      E::template accumulate<true>(s.e, x.data(), i, fp, Hp);
      E::template accumulate<false>(s.e, x.data(), i, fu, Hu);
      Mat3d Hii;
      E::hessian_block(s.e, x.data(), i, i, Hii);
      const double scale = frobenius(Hii) + 1e-3 * s.stiffness_scale;
      ASSERT_TRUE(all_finite(Hp)) << where(s, mode, n);
      // The force is not affected by the projection.
      EXPECT_EQ(max_abs_diff(fp, fu), 0.0) << where(s, mode, n);
      // Symmetric and PSD.
      EXPECT_LT(max_abs_diff(Hp, transpose(Hp)) / scale, 1e-13) << where(s, mode, n);
      EXPECT_GE(eigen_min_eigenvalue(Hp) / scale, -1e-12) << where(s, mode, n);
      // Equal to the Eigen projection of the exact block: unchanged where the block is PSD,
      // only the negative eigenvalues clamped (same eigenvectors) where it is not.
      const double lmin = eigen_min_eigenvalue(Hii);
      if (lmin < -1e-9 * scale) ++indefinite_blocks;
      else ++psd_blocks;
      if (lmin >= 0.0) {
        EXPECT_LT(max_abs_diff(Hp, Hii) / scale, 1e-12) << where(s, mode, n) << " PSD block";
      }
      EXPECT_LT(max_abs_diff(Hp, eigen_project_psd(Hii)) / scale, 1e-10)
          << where(s, mode, n) << " vertex " << i << " min eig " << lmin;
    }
  });
  this->RecordProperty("indefinite_blocks", indefinite_blocks);
  this->RecordProperty("psd_blocks", psd_blocks);
  // The springs and StVK tets must really have been tested on indefinite blocks (compressed
  // states); Stable Neo-Hookean's diagonal blocks are PSD by construction.
  if constexpr (std::is_same_v<E, StableNeoHookeanTet<double>>) {
    EXPECT_EQ(indefinite_blocks, 0);
  } else {
    EXPECT_GT(indefinite_blocks, 20);
  }
  EXPECT_GT(psd_blocks, 20);
}

TYPED_TEST(EnergyTest, RestShapeIsStressFreeMinimum) {
  using E = TypeParam;
  std::mt19937 rng(kSeed + 4);
  for (int n = 0; n < 200; ++n) {
    const Sample<E> s = vbd::test::make_sample<E>(rng);
    const Positions<E> X = to_positions<E>(s.X);
    const double e0 = E::energy(s.e, X.data());
    // Energy at rest: zero for every type (Stable Neo-Hookean is shifted by its rest value).
    const double expected = 0.0;
    EXPECT_NEAR(e0, expected, 1e-13 * s.force_scale * s.size) << E::NAME << " sample " << n;
    // Gradient zero at rest (for SNH this is what α = 1 + 3μ/(4λ) is for).
    Positions<E> g{};
    E::gradient(s.e, X.data(), g.data());
    for (int k = 0; k < E::VERTICES; ++k)
      EXPECT_LT(max_abs(g[k]) / s.force_scale, 1e-12) << E::NAME << " sample " << n;
    // Accumulate's force agrees.
    for (int i = 0; i < E::VERTICES; ++i) {
      Vec3d f = Vec3d::zero();
      Mat3d H = Mat3d::zero();
      E::template accumulate<false>(s.e, X.data(), i, f, H);
      EXPECT_LT(max_abs(f) / s.force_scale, 1e-12);
    }
    // A strict local minimum up to rigid motions: small random non-rigid perturbations raise
    // the energy (by ~ stiffness · δ², far above rounding).
    for (int trial = 0; trial < 5; ++trial) {
      Positions<E> xp = X;
      for (auto& p : xp) p += (1e-4 * s.size) * vbd::test::random_vec(rng);
      EXPECT_GT(E::energy(s.e, xp.data()) - e0, 0.0) << E::NAME << " sample " << n;
    }
  }
}

TYPED_TEST(EnergyTest, RigidMotionsLeaveEnergyUnchangedAndRotateDerivatives) {
  using E = TypeParam;
  constexpr int N = E::VERTICES;
  for_each_state<E>(kSeed + 5, [&](const Sample<E>& s, const auto& xd, Deformation mode,
                                   int n) {
    std::mt19937 rng(kSeed + 1000u * unsigned(n) + unsigned(mode));
    const Mat3d R = vbd::test::random_rotation(rng);
    const Vec3d t = vbd::test::random_vec(rng, -5.0, 5.0);
    // At rest: a rigidly moved rest shape has the rest energy and no force.
    {
      Positions<E> X = to_positions<E>(s.X), Y{};
      for (int k = 0; k < N; ++k) Y[k] = R * X[k] + t;
      const double e0 = E::energy(s.e, X.data()), e1 = E::energy(s.e, Y.data());
      EXPECT_NEAR(e1, e0, 1e-12 * s.force_scale * s.size) << where(s, mode, n);
      Positions<E> g{};
      E::gradient(s.e, Y.data(), g.data());
      for (int k = 0; k < N; ++k) EXPECT_LT(max_abs(g[k]) / s.force_scale, 1e-11);
    }
    // At a deformed state: E(Rx + t) = E(x), g(Rx + t) = R g(x), H(Rx + t) = R H(x) Rᵀ.
    const Positions<E> x = to_positions<E>(xd);
    Positions<E> y{};
    for (int k = 0; k < N; ++k) y[k] = R * x[k] + t;
    const double ex = E::energy(s.e, x.data()), ey = E::energy(s.e, y.data());
    EXPECT_NEAR(ey, ex, 1e-11 * (std::abs(ex) + s.force_scale * s.size)) << where(s, mode, n);
    Positions<E> gx{}, gy{};
    E::gradient(s.e, x.data(), gx.data());
    E::gradient(s.e, y.data(), gy.data());
    double gmax = 0.0;
    for (const auto& gk : gx) gmax = std::max(gmax, max_abs(gk));
    for (int k = 0; k < N; ++k)
      EXPECT_LT(max_abs_diff(gy[k], R * gx[k]) / (gmax + s.force_scale), 1e-11)
          << where(s, mode, n);
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) {
        Mat3d Hx, Hy;
        E::hessian_block(s.e, x.data(), i, j, Hx);
        E::hessian_block(s.e, y.data(), i, j, Hy);
        EXPECT_LT(max_abs_diff(Hy, R * Hx * transpose(R)) / (max_abs(Hx) + s.stiffness_scale),
                  1e-11)
            << where(s, mode, n);
      }
  });
}

// ============================================================================================
// Stable Neo-Hookean: the re-fitted (μ, λ) reproduce linear elasticity with the user's (E, ν).
// ============================================================================================

// The linear-elastic stiffness of a tet straight from (E, ν): K_ij = V B_iᵀ D B_j with the
// Voigt strain-displacement matrices B and the isotropic constitutive matrix D. Independent of
// every formula in the headers (only the shape gradients come from Dm_inv).
Eigen::Matrix<double, 12, 12> linear_elastic_stiffness(const Mat3d& Dm_inv, double V,
                                                       double E, double nu) {
  Eigen::Matrix<double, 6, 6> D = Eigen::Matrix<double, 6, 6>::Zero();
  const double c = E / ((1.0 + nu) * (1.0 - 2.0 * nu));
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) D(a, b) = c * (a == b ? 1.0 - nu : nu);
  for (int a = 3; a < 6; ++a) D(a, a) = c * (1.0 - 2.0 * nu) / 2.0;
  Eigen::Matrix<double, 6, 12> B = Eigen::Matrix<double, 6, 12>::Zero();
  for (int i = 0; i < 4; ++i) {
    const Vec3d g = vbd::detail::shape_gradient(Dm_inv, i);
    B(0, 3 * i + 0) = g[0];
    B(1, 3 * i + 1) = g[1];
    B(2, 3 * i + 2) = g[2];
    B(3, 3 * i + 0) = g[1];  // γ_xy
    B(3, 3 * i + 1) = g[0];
    B(4, 3 * i + 1) = g[2];  // γ_yz
    B(4, 3 * i + 2) = g[1];
    B(5, 3 * i + 0) = g[2];  // γ_zx
    B(5, 3 * i + 2) = g[0];
  }
  return V * B.transpose() * D * B;
}

TEST(EnergySNHLinearization, TangentAtRestEqualsLinearElasticityWithUserYoungPoisson) {
  using SNH = StableNeoHookeanTet<double>;
  using StVK = StVKTet<double>;
  std::mt19937 rng(kSeed + 6);
  for (int n = 0; n < 300; ++n) {
    const Sample<SNH> s = vbd::test::make_sample<SNH>(rng);
    // StVK with the plain Lamé parameters linearizes to linear elasticity at rest.
    StVK::Element lin{};
    for (int k = 0; k < 4; ++k) lin.v[k] = s.e.v[k];
    lin.Dm_inv = s.e.Dm_inv;
    lin.volume = s.e.volume;
    lin.mu = s.lame.mu;
    lin.lambda = s.lame.lambda;
    const Positions<SNH> X = to_positions<SNH>(s.X);
    const Eigen::Matrix<double, 12, 12> K =
        linear_elastic_stiffness(s.e.Dm_inv, s.e.volume, s.youngs, s.poisson);
    const double kmax = K.cwiseAbs().maxCoeff();
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        Mat3d Hs, Hl;
        SNH::hessian_block(s.e, X.data(), i, j, Hs);
        StVK::hessian_block(lin, X.data(), i, j, Hl);
        const Mat3d Kij = from_eigen(K.block<3, 3>(3 * i, 3 * j));
        EXPECT_LT(max_abs_diff(Hs, Hl) / kmax, 1e-10)
            << "SNH vs StVK(Lamé) at rest, sample " << n << " block (" << i << "," << j
            << ") E=" << s.youngs << " nu=" << s.poisson;
        EXPECT_LT(max_abs_diff(Hl, Kij) / kmax, 1e-10)
            << "StVK(Lamé) vs Voigt K, sample " << n << " block (" << i << "," << j << ")";
        EXPECT_LT(max_abs_diff(Hs, Kij) / kmax, 1e-10)
            << "SNH vs Voigt K, sample " << n << " block (" << i << "," << j << ")";
      }
    // And in use: for a small displacement u the SNH force is −K u to first order.
    const double eps = 1e-6 * s.size;
    Eigen::Matrix<double, 12, 1> u;
    for (int k = 0; k < 12; ++k) u[k] = vbd::test::uniform(rng, -1.0, 1.0);
    Positions<SNH> x = X;
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) x[k][a] += eps * u[3 * k + a];
    Positions<SNH> g{};
    SNH::gradient(s.e, x.data(), g.data());
    const Eigen::Matrix<double, 12, 1> Ku = eps * (K * u);
    double err = 0.0;
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) err = std::max(err, std::abs(g[k][a] - Ku[3 * k + a]));
    // Second-order remainder ~ (eps/size) relative; rounding ~ 1e-16/(eps/size).
    EXPECT_LT(err / Ku.cwiseAbs().maxCoeff(), 1e-5) << "sample " << n;
  }
}

TEST(EnergySNHLinearization, SetMaterialRefitsLameAndRestStressFreeAlpha) {
  StableNeoHookeanTet<double>::Element e{};
  const Lame l = lame_from_young_poisson(1.0e6, 0.3);
  StableNeoHookeanTet<double>::set_material(e, l.mu, l.lambda);
  EXPECT_NEAR(e.mu, 4.0 / 3.0 * l.mu, 1e-9 * l.mu);
  EXPECT_NEAR(e.lambda, l.lambda + 5.0 / 6.0 * l.mu, 1e-9 * l.lambda);
  // P(I) = μ(1 − 1/4) I + λ(1 − α) I = 0.
  EXPECT_NEAR(0.75 * e.mu + e.lambda * (1.0 - e.alpha), 0.0, 1e-9 * e.mu);
}

// ============================================================================================
// Float: everything compiles, is finite, and the gradient matches FD to float accuracy.
// ============================================================================================
template <typename E>
class EnergyFloatTest : public ::testing::Test {};

using FloatElements = ::testing::Types<Spring<float>, StVKTet<float>, StableNeoHookeanTet<float>>;
TYPED_TEST_SUITE(EnergyFloatTest, FloatElements);

// Float tolerances: a central difference with step h = 3e-3 · size has truncation error
// ~(h/size)² ~ 1e-5 and rounding error ~ ε_f · (energy terms)/h ~ 6e-8/3e-3 ~ 2e-5 of the
// scale; the stress itself carries ~ε_f/strain relative error near rest. 2e-3 of
// (max |g| + force_scale) leaves a ~10–50× margin over the measured worst case and still
// flags any wrong term (measured worst: 1.1e-4). The float gradient is also compared to the
// double one (same element, rest data cast from double) with 1e-5: float rounding of F, E, S
// only (measured worst: 4e-7).
TYPED_TEST(EnergyFloatTest, FiniteAndGradientMatchesFiniteDifferences) {
  using E = TypeParam;
  using Ed = std::conditional_t<
      std::is_same_v<E, Spring<float>>, Spring<double>,
      std::conditional_t<std::is_same_v<E, StVKTet<float>>, StVKTet<double>,
                         StableNeoHookeanTet<double>>>;
  constexpr int N = E::VERTICES;
  double worst_fd = 0.0, worst_vs_double = 0.0;
  std::mt19937 rng(kSeed + 7);
  for (Deformation mode : vbd::test::kAllDeformations)
    for (int n = 0; n < kSamplesPerMode; ++n) {
      // Build the element in double and cast its data, as a float simulation would.
      Sample<Ed> sd = vbd::test::make_sample<Ed>(rng);
      auto xd = vbd::test::deform(sd, mode, rng);
      // Centre the element at the origin: float resolution far from the origin is a property of
      // the coordinates, not of the energy.
      Vec3d c = Vec3d::zero();
      for (const auto& p : sd.X) c += (1.0 / N) * p;
      for (int k = 0; k < N; ++k) {
        sd.X[k] -= c;
        xd[k] -= c;
      }
      typename E::Element e{};
      for (int k = 0; k < N; ++k) e.v[k] = sd.e.v[k];
      e.k_d = float(sd.e.k_d);
      if constexpr (N == 2) {
        e.rest_length = float(sd.e.rest_length);
        e.k = float(sd.e.k);
      } else {
        e.Dm_inv = cast<float>(sd.e.Dm_inv);
        e.volume = float(sd.e.volume);
        vbd::test::ElementTraits<E>::set_lame(e, sd.lame.mu, sd.lame.lambda);
      }
      const Positions<E> x = vbd::test::cast_positions<float>(xd);
      const std::string at = std::string(E::NAME) + "<float> mode=" +
                             vbd::test::to_string(mode) + " sample=" + std::to_string(n);

      // Finite everywhere.
      EXPECT_TRUE(std::isfinite(E::energy(e, x.data()))) << at;
      Positions<E> g{};
      E::gradient(e, x.data(), g.data());
      for (int i = 0; i < N; ++i) {
        ASSERT_TRUE(all_finite(g[i])) << at;
        Vec3f f = Vec3f::zero();
        Mat3f Hu = Mat3f::zero(), Hp = Mat3f::zero();
        E::template accumulate<false>(e, x.data(), i, f, Hu);
        E::template accumulate<true>(e, x.data(), i, f, Hp);
        EXPECT_TRUE(all_finite(f)) << at;
        EXPECT_TRUE(all_finite(Hu)) << at;
        EXPECT_TRUE(all_finite(Hp)) << at;
        for (int j = 0; j < N; ++j) {
          Mat3f Hij;
          E::hessian_block(e, x.data(), i, j, Hij);
          EXPECT_TRUE(all_finite(Hij)) << at;
        }
      }

      // Gradient vs finite differences (in float).
      const Positions<E> gfd = fd_gradient<E>(e, x, float(3e-3 * sd.size));
      double gmax = 0.0, err = 0.0;
      for (int k = 0; k < N; ++k) {
        gmax = std::max(gmax, max_abs(g[k]));
        err = std::max(err, max_abs_diff(g[k], gfd[k]));
      }
      const double rel = err / (gmax + sd.force_scale);
      worst_fd = std::max(worst_fd, rel);
      EXPECT_LT(rel, 2e-3) << at << " |g|max=" << gmax;

      // Gradient vs the double element at the same (float-representable) state.
      Positions<Ed> xdd{};
      for (int k = 0; k < N; ++k) xdd[k] = cast<double>(x[k]);
      typename Ed::Element ed = sd.e;
      if constexpr (N == 4) ed.Dm_inv = cast<double>(e.Dm_inv);
      Positions<Ed> gd{};
      Ed::gradient(ed, xdd.data(), gd.data());
      double errd = 0.0, gdmax = 0.0;
      for (int k = 0; k < N; ++k) {
        gdmax = std::max(gdmax, max_abs(gd[k]));
        errd = std::max(errd, max_abs_diff(cast<double>(g[k]), gd[k]));
      }
      const double reld = errd / (gdmax + sd.force_scale);
      worst_vs_double = std::max(worst_vs_double, reld);
      EXPECT_LT(reld, 1e-5) << at;
    }
  this->RecordProperty("worst_fd_relative_error", sci(worst_fd));
  this->RecordProperty("worst_vs_double_relative_error", sci(worst_vs_double));
}

}  // namespace
