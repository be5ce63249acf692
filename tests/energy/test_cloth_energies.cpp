// Cloth force elements (docs/method.md §10): StVK and Neo-Hookean membrane triangles and dihedral
// bending hinges. Analytic derivatives against finite differences, accumulate() against the
// full derivatives, PSD projection against an independent Eigen projection, the damping
// matrix K⁺ (PSD, translation free), rest-shape and rigid-motion invariants, degenerate and
// fully folded configurations, and the float instantiation.
//
// Tolerances (double) are scale aware as in test_energies.cpp: errors are measured against
// max(|analytic|) + the element's scale (force_scale for gradients, stiffness_scale for
// Hessians). Central differences use the step h = 1e-6 · size · ℓ, with ℓ ≤ 1 the relative
// length scale of the state (the area ratio J of a squashed membrane, the relative height of
// a thin hinge wing), so that truncation (~(h/ℓ size)²) and rounding (~ε/(h/ℓ size)) both stay
// ~1e-10; the tolerance is 1e-7. Thin hinge wings and squashed triangles (mode near_collapse)
// are ill-conditioned and get 1e-5 (see fd_step). Measured worst cases (recorded as test
// properties, --gtest_output=xml; four seeds): gradient and Hessian 4e-10..1.7e-9 on regular
// states; near collapse gradient ≤ 1.2e-7 (membranes), ≤ 1.8e-6 (hinges), Hessian ≤ 3.5e-7.
// Float: FD 8e-5..1.7e-4 (tolerance 2e-3), float vs double ≤ 1.1e-6 (tolerance 1e-4).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "fixtures/cloth_fixtures.hpp"
#include "vbd/energy/concept.hpp"
#include "vbd/energy/dihedral_bending.hpp"
#include "vbd/energy/material.hpp"
#include "vbd/energy/neo_hookean_membrane.hpp"
#include "vbd/energy/stvk_membrane.hpp"
#include "vbd/math/small_matrix.hpp"

namespace {

using namespace vbd;
using vbd::test::cloth::max_abs;
using vbd::test::cloth::Mode;
using vbd::test::cloth::Positions;
using vbd::test::cloth::Sample;

// ---- the concept -------------------------------------------------------------------------
static_assert(ForceElement<StVKMembrane<double>>);
static_assert(ForceElement<StVKMembrane<float>>);
static_assert(ForceElement<NeoHookeanMembrane<double>>);
static_assert(ForceElement<NeoHookeanMembrane<float>>);
static_assert(ForceElement<DihedralBending<double>>);
static_assert(ForceElement<DihedralBending<float>>);
static_assert(StVKMembrane<double>::VERTICES == 3);
static_assert(NeoHookeanMembrane<double>::VERTICES == 3);
static_assert(DihedralBending<double>::VERTICES == 4);
static_assert(std::is_trivially_copyable_v<StVKMembrane<float>::Element>);
static_assert(std::is_trivially_copyable_v<NeoHookeanMembrane<float>::Element>);
static_assert(std::is_trivially_copyable_v<DihedralBending<float>::Element>);

constexpr double kPi = 3.14159265358979323846;

// ---- helpers -----------------------------------------------------------------------------
inline std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", v);
  return buf;
}
template <typename R>
Eigen::Matrix3d to_eigen(const Mat3T<R>& a) {
  Eigen::Matrix3d o;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) o(r, c) = double(a.m[r][c]);
  return o;
}
inline Mat3d from_eigen(const Eigen::Matrix3d& a) {
  Mat3d o{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) o.m[r][c] = a(r, c);
  return o;
}
inline Mat3d eigen_project_psd(const Mat3d& a) {
  const Eigen::Matrix3d s = 0.5 * (to_eigen(a) + to_eigen(a).transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(s);
  const Eigen::Vector3d w = es.eigenvalues().cwiseMax(0.0);
  return from_eigen(es.eigenvectors() * w.asDiagonal() * es.eigenvectors().transpose());
}
template <typename Matrix>
double min_eigenvalue(const Matrix& a) {
  const Eigen::MatrixXd s = 0.5 * (a + a.transpose());
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(s, Eigen::EigenvaluesOnly)
      .eigenvalues()
      .minCoeff();
}
template <typename R>
double frobenius(const Mat3T<R>& a) {
  return std::sqrt(double(frobenius_dot(a, a)));
}

template <typename E>
Positions<E> to_positions(const std::array<Vec3d, E::VERTICES>& x) {
  return vbd::test::cloth::cast_positions<typename E::Real>(x);
}

// Relative length scale of a state (see the file comment).
template <typename E>
double state_scale(const Sample<E>& s, const std::array<Vec3d, E::VERTICES>& x) {
  if constexpr (E::VERTICES == 3) {
    return std::clamp(vbd::test::cloth::area_ratio(s, x), 1e-3, 1.0);
  } else {
    // The smallest of the edge length and the two wing heights, relative to the rest size.
    const double le = norm(x[1] - x[0]);
    const double h = vbd::test::cloth::hinge_min_relative_height(x) * le;
    return std::min(1.0, std::min(le, h) / s.size);
  }
}

template <typename E>
using Blocks = std::array<std::array<Mat3T<typename E::Real>, E::VERTICES>, E::VERTICES>;

template <typename E>
Blocks<E> hessian(const typename E::Element& e, const Positions<E>& x) {
  Blocks<E> H{};
  for (int i = 0; i < E::VERTICES; ++i)
    for (int j = 0; j < E::VERTICES; ++j) E::hessian_block(e, x.data(), i, j, H[i][j]);
  return H;
}
template <typename E>
double max_abs(const Blocks<E>& H) {
  double m = 0.0;
  for (const auto& row : H)
    for (const auto& b : row) m = std::max(m, max_abs(b));
  return m;
}
template <typename E>
Eigen::MatrixXd assemble(const Blocks<E>& H) {
  constexpr int N = E::VERTICES;
  Eigen::MatrixXd K(3 * N, 3 * N);
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) K.block<3, 3>(3 * i, 3 * j) = to_eigen(H[i][j]);
  return K;
}

// The states every randomized test visits: kSamplesPerMode elements per mode, including the
// near-collapse/thin-wing mode.
constexpr int kSamplesPerMode = 100;
constexpr unsigned kSeed = 20240611u;
constexpr Mode kModes[] = {Mode::near_rest, Mode::general, Mode::stretched,
                           Mode::compressed, Mode::random, Mode::near_collapse};

template <typename E, typename F>
void for_each_state(unsigned seed, F&& f) {
  std::mt19937 rng(seed);
  for (Mode mode : kModes)
    for (int n = 0; n < kSamplesPerMode; ++n) {
      const Sample<E> s = vbd::test::cloth::make_sample<E>(rng);
      const auto xd = vbd::test::cloth::deform(s, mode, rng);
      f(s, xd, mode, n);
    }
}

template <typename E>
std::string where(const Sample<E>& s, Mode mode, int n) {
  return std::string(E::NAME) + " mode=" + vbd::test::cloth::to_string(mode) +
         " sample=" + std::to_string(n) + " size=" + std::to_string(s.size);
}

// Bending states whose wrapped angle difference is close to ±π sit on the energy's kink
// (the configuration opposite to the rest angle); finite differences across it are
// meaningless.
template <typename E>
bool near_kink(const Sample<E>& s, const std::array<Vec3d, E::VERTICES>& x, double margin) {
  if constexpr (E::VERTICES == 4) {
    const double d = vbd::test::cloth::wrapped(vbd::test::cloth::hinge_angle(x) -
                                               double(s.e.rest_angle));
    return std::abs(d) > kPi - margin;
  } else {
    (void)s;
    (void)x;
    (void)margin;
    return false;
  }
}

// Finite-difference step (relative to size) and tolerance per state. Thin hinge wings are
// ill-conditioned: coordinate rounding moves θ by ~ε/ℓ, so the FD rounding error is
// ~ε/(h/size) of the gradient; the step 1e-4·ℓ balances it against truncation (~1e-8) and the
// tolerance is 1e-5 (measured worst cases are printed).
template <typename E>
double fd_step(const Sample<E>& s, const std::array<Vec3d, E::VERTICES>& x, Mode mode) {
  const double l = state_scale(s, x);
  return (E::VERTICES == 4 && mode == Mode::near_collapse ? 1e-4 : 1e-6) * l;
}
inline double fd_tolerance(Mode mode) { return mode == Mode::near_collapse ? 1e-5 : 1e-7; }
// Identities that hold up to rounding, scaled by the state's conditioning.
inline double rounding_tolerance(Mode mode, double base) {
  return mode == Mode::near_collapse ? 1e3 * base : base;
}

// ============================================================================================
// Typed tests over the three cloth elements (double).
// ============================================================================================
template <typename E>
class ClothEnergyTest : public ::testing::Test {};

using ClothElements = ::testing::Types<StVKMembrane<double>, NeoHookeanMembrane<double>,
                                       DihedralBending<double>>;
TYPED_TEST_SUITE(ClothEnergyTest, ClothElements);

TYPED_TEST(ClothEnergyTest, FixtureProducesIntendedStates) {
  using E = TypeParam;
  int squashed = 0, below_jmin = 0, folded = 0, thin = 0;
  for_each_state<E>(kSeed, [&](const Sample<E>& s, const auto& xd, Mode mode, int) {
    if constexpr (E::VERTICES == 3) {
      // make_element's rest data: F(X) has orthonormal columns and area is the rest area.
      const Positions<E> X = to_positions<E>(s.X);
      const auto F = vbd::detail::membrane_deformation_gradient(s.e.Dm_inv, X.data());
      const Mat2T<double> C = transpose(F) * F;
      EXPECT_LT(max_abs(C - Mat2T<double>::identity()), 1e-12);
      EXPECT_NEAR(s.e.area, 0.5 * norm(cross(s.X[1] - s.X[0], s.X[2] - s.X[0])),
                  1e-14 * s.size * s.size);
      EXPECT_GT(s.e.Dm_inv.m[1][1], 0.0);
      if (mode == Mode::near_collapse) {
        const double J = vbd::test::cloth::area_ratio(s, xd);
        EXPECT_LT(J, 0.5);
        ++squashed;
        if (J < NeoHookeanMembrane<double>::J_MIN) ++below_jmin;
      }
    } else {
      // make_element's stiffness is k‖ē‖²/(Ā₁+Ā₂) and the rest angle that of the rest shape.
      const double le2 = squared_norm(s.X[1] - s.X[0]);
      const double A = 0.5 * (norm(cross(s.X[1] - s.X[0], s.X[2] - s.X[0])) +
                              norm(cross(s.X[0] - s.X[1], s.X[3] - s.X[1])));
      EXPECT_NEAR(s.e.stiffness, s.k * le2 / A, 1e-13 * s.k * le2 / A);
      EXPECT_NEAR(s.e.rest_angle, vbd::test::cloth::hinge_angle(s.X), 1e-15);
      if (mode == Mode::compressed) {
        EXPECT_GT(std::abs(vbd::test::cloth::hinge_angle(xd)), 2.5);
        ++folded;
      }
      if (mode == Mode::near_collapse) {
        EXPECT_LT(vbd::test::cloth::hinge_min_relative_height(xd), 0.011);
        ++thin;
      }
    }
  });
  if constexpr (E::VERTICES == 3) {
    EXPECT_EQ(squashed, kSamplesPerMode);
    EXPECT_GT(below_jmin, 10);  // the quadratic extension of the NH log term is exercised
    EXPECT_LT(below_jmin, kSamplesPerMode - 10);
  } else {
    EXPECT_EQ(folded, kSamplesPerMode);
    EXPECT_EQ(thin, kSamplesPerMode);
  }
}

TYPED_TEST(ClothEnergyTest, GradientMatchesFiniteDifferences) {
  using E = TypeParam;
  double worst = 0.0, worst_thin = 0.0;
  int checked = 0;
  for_each_state<E>(kSeed + 1, [&](const Sample<E>& s, const auto& xd, Mode mode, int n) {
    const double h_rel = fd_step(s, xd, mode);
    if (near_kink(s, xd, 1e3 * h_rel)) return;
    const Positions<E> x = to_positions<E>(xd);
    Positions<E> g{};
    E::gradient(s.e, x.data(), g.data());
    const Positions<E> gfd = vbd::test::cloth::fd_gradient<E>(s.e, x, h_rel * s.size);
    double gmax = 0.0, err = 0.0;
    for (int k = 0; k < E::VERTICES; ++k) {
      ASSERT_TRUE(all_finite(g[k])) << where(s, mode, n);
      gmax = std::max(gmax, max_abs(g[k]));
      err = std::max(err, max_abs(g[k] - gfd[k]));
    }
    const double rel = err / (gmax + s.force_scale);
    ++checked;
    EXPECT_LT(rel, fd_tolerance(mode)) << where(s, mode, n) << " |g|max=" << gmax;
    if (mode == Mode::near_collapse) worst_thin = std::max(worst_thin, rel);
    else worst = std::max(worst, rel);
  });
  EXPECT_GT(checked, 5 * kSamplesPerMode);
  this->RecordProperty("worst_relative_error", sci(worst));
  this->RecordProperty("worst_relative_error_near_collapse", sci(worst_thin));
}

TYPED_TEST(ClothEnergyTest, HessianBlocksMatchFiniteDifferencesAndAreSymmetric) {
  using E = TypeParam;
  constexpr int N = E::VERTICES;
  double worst = 0.0, worst_thin = 0.0, worst_sym = 0.0;
  int checked = 0;
  for_each_state<E>(kSeed + 2, [&](const Sample<E>& s, const auto& xd, Mode mode, int n) {
    const double h_rel = fd_step(s, xd, mode);
    if (near_kink(s, xd, 1e3 * h_rel)) return;
    const Positions<E> x = to_positions<E>(xd);
    const auto Hfd = vbd::test::cloth::fd_hessian<E>(s.e, x, h_rel * s.size);
    const Blocks<E> H = hessian<E>(s.e, x);
    const double hmax = max_abs<E>(H);
    const double scale = hmax + s.stiffness_scale;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) {
        ASSERT_TRUE(all_finite(H[i][j])) << where(s, mode, n);
        const double rel = max_abs(H[i][j] - Hfd[i][j]) / scale;
        if (mode == Mode::near_collapse) worst_thin = std::max(worst_thin, rel);
        else worst = std::max(worst, rel);
        EXPECT_LT(rel, fd_tolerance(mode)) << where(s, mode, n) << " block (" << i << "," << j
                                           << ")";
        const double sym = max_abs(H[i][j] - transpose(H[j][i])) / scale;
        worst_sym = std::max(worst_sym, sym);
        EXPECT_LT(sym, rounding_tolerance(mode, 1e-12))
            << where(s, mode, n) << " H_ij != H_ji^T (" << i << "," << j << ")";
      }
    // Translation invariance: every row of blocks sums to zero.
    for (int i = 0; i < N; ++i) {
      Mat3d sum = Mat3d::zero();
      for (int j = 0; j < N; ++j) sum += H[i][j];
      EXPECT_LT(max_abs(sum) / scale, rounding_tolerance(mode, 1e-11))
          << where(s, mode, n) << " row " << i;
    }
    ++checked;
  });
  EXPECT_GT(checked, 5 * kSamplesPerMode);
  this->RecordProperty("worst_relative_error", sci(worst));
  this->RecordProperty("worst_relative_error_near_collapse", sci(worst_thin));
  this->RecordProperty("worst_asymmetry", sci(worst_sym));
}

TYPED_TEST(ClothEnergyTest, AccumulateUnprojectedMatchesGradientAndHessianBlock) {
  using E = TypeParam;
  for_each_state<E>(kSeed + 3, [&](const Sample<E>& s, const auto& xd, Mode mode, int n) {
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
      EXPECT_LT(max_abs(f + g[i]) / (gmax + s.force_scale), 1e-12)
          << where(s, mode, n) << " vertex " << i;
      EXPECT_LT(max_abs(H - Hii) / (max_abs(Hii) + s.stiffness_scale), 1e-12)
          << where(s, mode, n) << " vertex " << i;
      // accumulate adds to what is there.
      const Vec3d f0{{1.5 * s.force_scale, -0.25 * s.force_scale, 3.0 * s.force_scale}};
      const Mat3d H0 = s.stiffness_scale * Mat3d::identity();
      Vec3d f2 = f0;
      Mat3d H2 = H0;
      E::template accumulate<false>(s.e, x.data(), i, f2, H2);
      EXPECT_LT(max_abs((f2 - f0) - f) / (gmax + s.force_scale), 1e-12);
      EXPECT_LT(max_abs((H2 - H0) - H) / (max_abs(Hii) + s.stiffness_scale), 1e-12);
    }
  });
}

TYPED_TEST(ClothEnergyTest, AccumulateProjectedIsPsdAndClampsOnlyNegativeEigenvalues) {
  using E = TypeParam;
  int indefinite_blocks = 0, psd_blocks = 0;
  for_each_state<E>(kSeed + 4, [&](const Sample<E>& s, const auto& xd, Mode mode, int n) {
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
      EXPECT_EQ(max_abs(fp - fu), 0.0) << where(s, mode, n);
      EXPECT_LT(max_abs(Hp - transpose(Hp)) / scale, 1e-13) << where(s, mode, n);
      EXPECT_GE(min_eigenvalue(to_eigen(Hp)) / scale, -1e-12) << where(s, mode, n);
      const double lmin = min_eigenvalue(to_eigen(Hii));
      if (lmin < -1e-9 * scale) ++indefinite_blocks;
      else ++psd_blocks;
      if constexpr (std::is_same_v<E, NeoHookeanMembrane<double>>) {
        if (lmin >= 0.0) {
          EXPECT_LT(max_abs(Hp - Hii) / scale, 1e-12) << where(s, mode, n) << " PSD block";
        }
        // Equal to the eigenvalue clamp of the exact block.
        EXPECT_LT(max_abs(Hp - eigen_project_psd(Hii)) / scale, 1e-10)
            << where(s, mode, n) << " vertex " << i << " min eig " << lmin;
      } else {
        // StVK membrane (S → S⁺ in the geometric term) and bending (Gauss–Newton): the
        // projected block is the analytic PSD damping block K⁺_ii.
        Positions<E> zero{};
        Vec3d Kd;
        Mat3d Kii;
        E::damping(s.e, x.data(), i, zero.data(), Kd, Kii);
        EXPECT_LT(max_abs(Hp - Kii) / scale, 1e-12) << where(s, mode, n) << " vertex " << i;
      }
    }
  });
  this->RecordProperty("indefinite_blocks", indefinite_blocks);
  this->RecordProperty("psd_blocks", psd_blocks);
  EXPECT_GT(indefinite_blocks, 50);
  // A hinge's diagonal blocks are indefinite whenever θ ≠ θ₀ (the ∂²θ_ii part is traceless
  // in the plane ⊥ ∇_iθ); the membranes' are PSD in tension.
  if constexpr (E::VERTICES == 3) {
    EXPECT_GT(psd_blocks, 50);
  }
}

// K⁺ assembled column by column from damping() with unit displacements.
template <typename E>
Eigen::MatrixXd assemble_damping(const typename E::Element& e, const Positions<E>& x,
                                 std::array<Mat3d, E::VERTICES>& Kii) {
  constexpr int N = E::VERTICES;
  Eigen::MatrixXd K(3 * N, 3 * N);
  for (int j = 0; j < N; ++j)
    for (int b = 0; b < 3; ++b) {
      Positions<E> d{};
      for (auto& dk : d) dk = Vec3d::zero();
      d[j][b] = 1.0;
      for (int i = 0; i < N; ++i) {
        Vec3d Kd;
        E::damping(e, x.data(), i, d.data(), Kd, Kii[i]);
        for (int a = 0; a < 3; ++a) K(3 * i + a, 3 * j + b) = Kd[a];
      }
    }
  return K;
}

TYPED_TEST(ClothEnergyTest, DampingIsPsdTranslationFreeAndConsistent) {
  using E = TypeParam;
  constexpr int N = E::VERTICES;
  int equal_to_hessian = 0;
  for_each_state<E>(kSeed + 5, [&](const Sample<E>& s, const auto& xd, Mode mode, int n) {
    std::mt19937 rng(kSeed + 77u * unsigned(n) + unsigned(mode));
    const Positions<E> x = to_positions<E>(xd);
    std::array<Mat3d, N> Kii{};
    const Eigen::MatrixXd K = assemble_damping<E>(s.e, x, Kii);
    ASSERT_TRUE(K.allFinite()) << where(s, mode, n);
    const double scale = K.cwiseAbs().maxCoeff() + s.stiffness_scale;
    // Symmetric, PSD.
    EXPECT_LT((K - K.transpose()).cwiseAbs().maxCoeff() / scale, 1e-12) << where(s, mode, n);
    EXPECT_GE(min_eigenvalue(K) / scale, -1e-12) << where(s, mode, n);
    for (int i = 0; i < N; ++i) {
      // Kii is the diagonal block of K⁺ and is PSD.
      EXPECT_LT((to_eigen(Kii[i]) - K.block<3, 3>(3 * i, 3 * i)).cwiseAbs().maxCoeff() / scale,
                1e-12)
          << where(s, mode, n);
      EXPECT_GE(min_eigenvalue(to_eigen(Kii[i])) / scale, -1e-12) << where(s, mode, n);
    }
    // Kd = K⁺ d for a random d (linearity), and K⁺ d = 0 for a rigid translation.
    Positions<E> d{}, tr{};
    const Vec3d t = vbd::test::random_vec(rng);
    Eigen::VectorXd dv(3 * N);
    for (int k = 0; k < N; ++k) {
      d[k] = vbd::test::random_vec(rng);
      tr[k] = t;
      for (int a = 0; a < 3; ++a) dv[3 * k + a] = d[k][a];
    }
    const Eigen::VectorXd Kdv = K * dv;
    for (int i = 0; i < N; ++i) {
      Vec3d Kd, Kt;
      Mat3d Kiid;
      E::damping(s.e, x.data(), i, d.data(), Kd, Kiid);
      for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(Kd[a], Kdv[3 * i + a], 1e-12 * scale) << where(s, mode, n);
      E::damping(s.e, x.data(), i, tr.data(), Kt, Kiid);
      EXPECT_LT(max_abs(Kt) / scale, 1e-12) << where(s, mode, n) << " translation, vertex " << i;
    }
    // Where the Hessian itself is PSD the membranes' K⁺ is the Hessian; the hinge's is the
    // Gauss–Newton matrix 2k̄ ∇θ∇θᵀ, which also annihilates rigid rotations.
    const Eigen::MatrixXd H = assemble<E>(hessian<E>(s.e, x));
    if constexpr (E::VERTICES == 3) {
      // K⁺ replaces S (and for NH the material tangent M) by its PSD projection, so it is
      // the Hessian exactly when those are PSD.
      const auto F = vbd::detail::membrane_deformation_gradient(s.e.Dm_inv, x.data());
      bool exact = false;
      if constexpr (std::is_same_v<E, StVKMembrane<double>>) {
        Mat2T<double> S;
        E::stress(s.e, F, S);
        exact = S.m[0][0] >= 0 && S.m[0][0] * S.m[1][1] - S.m[0][1] * S.m[1][0] >= 0;
      } else {
        const auto st = E::state(s.e, x.data());
        const Mat2T<double> S = E::stress(s.e, st);
        exact = S.m[0][0] >= 0 && S.m[0][0] * S.m[1][1] - S.m[0][1] * S.m[1][0] >= 0 &&
                min_eigenvalue(to_eigen(E::material_tangent(st))) >= 0;
      }
      if (exact) {
        EXPECT_LT((K - H).cwiseAbs().maxCoeff() / scale, 1e-10) << where(s, mode, n);
        ++equal_to_hessian;
      }
    } else {
      typename E::Geometry g;
      if (E::geometry(x.data(), g)) {
        Eigen::VectorXd gt(12);
        for (int k = 0; k < 4; ++k)
          for (int a = 0; a < 3; ++a) gt[3 * k + a] = E::angle_gradient(g, k)[a];
        const Eigen::MatrixXd GN = 2.0 * s.e.stiffness * gt * gt.transpose();
        EXPECT_LT((K - GN).cwiseAbs().maxCoeff() / scale, 1e-12) << where(s, mode, n);
        ++equal_to_hessian;
      }
      // Rotation free: δx_k = ω × x_k.
      const Vec3d w = vbd::test::random_vec(rng);
      Eigen::VectorXd rv(12);
      for (int k = 0; k < 4; ++k) {
        const Vec3d r = cross(w, x[k]);
        for (int a = 0; a < 3; ++a) rv[3 * k + a] = r[a];
      }
      double xmax = 0.0;
      for (const auto& p : x) xmax = std::max(xmax, max_abs(p));
      EXPECT_LT((K * rv).cwiseAbs().maxCoeff() / (scale * xmax), 1e-10) << where(s, mode, n);
    }
  });
  this->RecordProperty("states_where_Kplus_equals_reference", equal_to_hessian);
  EXPECT_GT(equal_to_hessian, 100);
}

TYPED_TEST(ClothEnergyTest, RestShapeIsStressFree) {
  using E = TypeParam;
  std::mt19937 rng(kSeed + 6);
  int nonzero_rest_angles = 0;
  for (int n = 0; n < 300; ++n) {
    const Sample<E> s = vbd::test::cloth::make_sample<E>(rng);
    const Positions<E> X = to_positions<E>(s.X);
    if constexpr (E::VERTICES == 4) {
      if (std::abs(s.e.rest_angle) > 0.1) ++nonzero_rest_angles;
    }
    const double e0 = E::energy(s.e, X.data());
    EXPECT_NEAR(e0, 0.0, 1e-13 * s.force_scale * s.size) << E::NAME << " sample " << n;
    Positions<E> g{};
    E::gradient(s.e, X.data(), g.data());
    for (int k = 0; k < E::VERTICES; ++k)
      EXPECT_LT(max_abs(g[k]) / s.force_scale, 1e-12) << E::NAME << " sample " << n;
    for (int i = 0; i < E::VERTICES; ++i) {
      Vec3d f = Vec3d::zero();
      Mat3d H = Mat3d::zero();
      E::template accumulate<false>(s.e, X.data(), i, f, H);
      EXPECT_LT(max_abs(f) / s.force_scale, 1e-12);
      // At rest the blocks are PSD (membranes: no compression; hinges: Gauss–Newton only).
      Mat3d Hii;
      E::hessian_block(s.e, X.data(), i, i, Hii);
      EXPECT_GE(min_eigenvalue(to_eigen(Hii)), -1e-12 * (max_abs(Hii) + s.stiffness_scale));
    }
    // A minimum: small random non-rigid perturbations raise the energy.
    for (int trial = 0; trial < 5; ++trial) {
      Positions<E> xp = X;
      for (auto& p : xp) p += (1e-4 * s.size) * vbd::test::random_vec(rng);
      EXPECT_GT(E::energy(s.e, xp.data()) - e0, 0.0) << E::NAME << " sample " << n;
    }
    // Membranes: at rest K⁺ is the Hessian, so it does not damp (infinitesimal) rotations.
    if constexpr (E::VERTICES == 3) {
      std::array<Mat3d, 3> Kii{};
      const Eigen::MatrixXd K = assemble_damping<E>(s.e, X, Kii);
      const Eigen::MatrixXd H = assemble<E>(hessian<E>(s.e, X));
      const double scale = K.cwiseAbs().maxCoeff() + s.stiffness_scale;
      EXPECT_LT((K - H).cwiseAbs().maxCoeff() / scale, 1e-12) << E::NAME << " sample " << n;
      const Vec3d w = vbd::test::random_unit(rng);
      Eigen::VectorXd rv(9);
      for (int k = 0; k < 3; ++k) {
        const Vec3d r = cross(w, X[k] - X[0]);
        for (int a = 0; a < 3; ++a) rv[3 * k + a] = r[a];
      }
      EXPECT_LT((K * rv).cwiseAbs().maxCoeff() / (scale * s.size), 1e-11)
          << E::NAME << " sample " << n;
    }
  }
  if constexpr (E::VERTICES == 4) {
    EXPECT_GT(nonzero_rest_angles, 150);
  }
}

TYPED_TEST(ClothEnergyTest, RigidMotionsLeaveEnergyUnchangedAndRotateDerivatives) {
  using E = TypeParam;
  constexpr int N = E::VERTICES;
  for_each_state<E>(kSeed + 7, [&](const Sample<E>& s, const auto& xd, Mode mode, int n) {
    std::mt19937 rng(kSeed + 1000u * unsigned(n) + unsigned(mode));
    const Mat3d R = vbd::test::random_rotation(rng);
    // (Near-collapse states are ill-conditioned: translating them far away would only
    // measure coordinate rounding.)
    const Vec3d t =
        mode == Mode::near_collapse ? Vec3d::zero() : vbd::test::random_vec(rng, -5.0, 5.0);
    {
      Positions<E> X = to_positions<E>(s.X), Y{};
      for (int k = 0; k < N; ++k) Y[k] = R * X[k] + t;
      EXPECT_NEAR(E::energy(s.e, Y.data()), 0.0, 1e-12 * s.force_scale * s.size)
          << where(s, mode, n);
      Positions<E> g{};
      E::gradient(s.e, Y.data(), g.data());
      for (int k = 0; k < N; ++k) EXPECT_LT(max_abs(g[k]) / s.force_scale, 1e-11);
    }
    const Positions<E> x = to_positions<E>(xd);
    Positions<E> y{};
    for (int k = 0; k < N; ++k) y[k] = R * x[k] + t;
    const double ex = E::energy(s.e, x.data()), ey = E::energy(s.e, y.data());
    const double tol = rounding_tolerance(mode, 1e-10);
    EXPECT_NEAR(ey, ex, tol * (std::abs(ex) + s.force_scale * s.size)) << where(s, mode, n);
    if (near_kink(s, xd, 1e-9)) return;  // the gradient flips across the kink
    Positions<E> gx{}, gy{};
    E::gradient(s.e, x.data(), gx.data());
    E::gradient(s.e, y.data(), gy.data());
    double gmax = 0.0;
    for (const auto& gk : gx) gmax = std::max(gmax, max_abs(gk));
    for (int k = 0; k < N; ++k)
      EXPECT_LT(max_abs(gy[k] - R * gx[k]) / (gmax + s.force_scale), tol) << where(s, mode, n);
    const Blocks<E> Hx = hessian<E>(s.e, x), Hy = hessian<E>(s.e, y);
    const double hmax = max_abs<E>(Hx);
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j)
        EXPECT_LT(max_abs(Hy[i][j] - R * Hx[i][j] * transpose(R)) / (hmax + s.stiffness_scale),
                  tol)
            << where(s, mode, n);
  });
}

// ============================================================================================
// Degenerate configurations: finite everything, in double and float.
// ============================================================================================
template <typename E>
void expect_all_finite(const typename E::Element& e, const Positions<E>& x,
                       const std::string& at) {
  using R = typename E::Real;
  constexpr int N = E::VERTICES;
  using std::isfinite;
  EXPECT_TRUE(isfinite(E::energy(e, x.data()))) << at;
  Positions<E> g{};
  E::gradient(e, x.data(), g.data());
  Positions<E> d{};
  for (int k = 0; k < N; ++k) d[k] = Vec3T<R>{{R(0.3) * R(k), R(-1), R(0.5)}};
  for (int i = 0; i < N; ++i) {
    EXPECT_TRUE(all_finite(g[i])) << at;
    Vec3T<R> f = Vec3T<R>::zero(), Kd;
    Mat3T<R> Hu = Mat3T<R>::zero(), Hp = Mat3T<R>::zero(), Kii;
    E::template accumulate<false>(e, x.data(), i, f, Hu);
    E::template accumulate<true>(e, x.data(), i, f, Hp);
    E::damping(e, x.data(), i, d.data(), Kd, Kii);
    EXPECT_TRUE(all_finite(f)) << at;
    EXPECT_TRUE(all_finite(Hu)) << at;
    EXPECT_TRUE(all_finite(Hp)) << at;
    EXPECT_TRUE(all_finite(Kd)) << at;
    EXPECT_TRUE(all_finite(Kii)) << at;
    for (int j = 0; j < N; ++j) {
      Mat3T<R> Hij;
      E::hessian_block(e, x.data(), i, j, Hij);
      EXPECT_TRUE(all_finite(Hij)) << at;
    }
  }
}

template <typename E>
class ClothDegenerateTest : public ::testing::Test {};
using AllClothElements =
    ::testing::Types<StVKMembrane<double>, NeoHookeanMembrane<double>, DihedralBending<double>,
                     StVKMembrane<float>, NeoHookeanMembrane<float>, DihedralBending<float>>;
TYPED_TEST_SUITE(ClothDegenerateTest, AllClothElements);

TYPED_TEST(ClothDegenerateTest, CollapsedAndDegenerateStatesAreFinite) {
  using E = TypeParam;
  using R = typename E::Real;
  constexpr int N = E::VERTICES;
  std::mt19937 rng(kSeed + 8);
  for (int n = 0; n < 50; ++n) {
    // Rest data built in double around the origin (float coordinates stay well resolved).
    Sample<E> s = vbd::test::cloth::make_sample<E>(rng);
    Vec3d c = Vec3d::zero();
    for (const auto& p : s.X) c += (1.0 / N) * p;
    for (auto& p : s.X) p -= c;
    if constexpr (N == 3) {
      s.e = E::make_element(s.X[0], s.X[1], s.X[2], 0, 1, 2, s.mu, s.lambda, 1e-3);
    } else {
      s.e = E::make_element(s.X[0], s.X[1], s.X[2], s.X[3], 0, 1, 2, 3, s.k,
                            double(s.e.rest_angle), 1e-3);
    }
    const std::string at = std::string(E::NAME) + (sizeof(R) == 4 ? "<float>" : "<double>") +
                           " sample " + std::to_string(n);
    const double L = s.size;
    std::vector<std::pair<std::string, std::array<Vec3d, N>>> states;
    if constexpr (N == 3) {
      const Vec3d a = s.X[0], b = s.X[1];
      // Collinear (zero area), all three coincident, two coincident, area ratio 1e-9.
      states.push_back({"collinear", {a, b, a + 0.3 * (b - a)}});
      states.push_back({"point", {a, a, a}});
      states.push_back({"two coincident", {a, a, s.X[2]}});
      states.push_back({"outside collinear", {a, b, a + 2.5 * (b - a)}});
      const Vec3d m = 0.5 * (a + b);
      states.push_back({"squashed 1e-9", {a, b, m + 1e-9 * (s.X[2] - m)}});
    } else {
      const auto& X = s.X;
      const Vec3d e = X[1] - X[0];
      // Zero-area wing (opposite vertex on the edge line), zero-length edge, all coincident,
      // a wing of relative height 1e-9 (above the double threshold), fully folded (θ = ±π)
      // hinges, with the two opposite vertices coincident or not.
      states.push_back({"zero-area wing", {X[0], X[1], X[0] + 0.4 * e, X[3]}});
      states.push_back({"zero-area wing outside", {X[0], X[1], X[0] + 1.7 * e, X[3]}});
      states.push_back({"zero-length edge", {X[0], X[0], X[2], X[3]}});
      states.push_back({"all coincident", {X[0], X[0], X[0], X[0]}});
      const auto thin = vbd::test::cloth::hinge(L, 0.3, 1e-9, 0.6, 0.8, 0.7);
      states.push_back({"thin wing 1e-9", {thin[0], thin[1], thin[2], thin[3]}});
      const auto folded = vbd::test::cloth::hinge(L, 0.3, 0.9, 0.6, 0.8, kPi);
      states.push_back({"folded +pi", {folded[0], folded[1], folded[2], folded[3]}});
      const auto folded2 = vbd::test::cloth::hinge(L, 0.3, 0.9, 0.6, 0.8, -kPi);
      states.push_back({"folded -pi", {folded2[0], folded2[1], folded2[2], folded2[3]}});
      states.push_back({"folded coincident", {folded[0], folded[1], folded[2], folded[2]}});
    }
    for (const auto& [name, xd] : states) {
      const Positions<E> x = vbd::test::cloth::cast_positions<R>(xd);
      expect_all_finite<E>(s.e, x, at + " " + name);
      if constexpr (requires { typename E::Local; }) {
        // The damped records (x^t the rest shape) stay finite too, projected and not.
        const Positions<E> xt = vbd::test::cloth::cast_positions<R>(s.X);
        const R k_d = s.e.k_d;
        for (int i = 0; i < N; ++i) {
          const typename E::Local l = E::make_local(s.e, i);
          const RecordDamping<R> damp{xt.data(), &k_d, x[size_t(i)] - xt[size_t(i)], R(60)};
          Vec3T<R> f = Vec3T<R>::zero(), fu = Vec3T<R>::zero();
          SymMat3T<R> H = SymMat3T<R>::zero(), Hu = SymMat3T<R>::zero();
          E::template accumulate_local<true, true>(l, x[size_t(i)], x.data(), f, H, damp);
          E::template accumulate_local<false, true>(l, x[size_t(i)], x.data(), fu, Hu, damp);
          Mat3T<R> A = Mat3T<R>::zero(), B = Mat3T<R>::zero();
          add_to(A, H);
          add_to(B, Hu);
          EXPECT_TRUE(all_finite(f) && all_finite(A) && all_finite(fu) && all_finite(B))
              << at << " " << name << " damped record of vertex " << i;
        }
      }
    }
    // The hinge switches off (exactly zero) when a wing has zero area or the edge zero length.
    if constexpr (N == 4) {
      for (int k = 0; k < 4; ++k) {
        const Positions<E> x = vbd::test::cloth::cast_positions<R>(states[size_t(k)].second);
        EXPECT_EQ(E::energy(s.e, x.data()), R(0)) << at << " " << states[size_t(k)].first;
        Positions<E> g{};
        E::gradient(s.e, x.data(), g.data());
        for (const auto& gk : g) EXPECT_EQ(max_abs(gk), 0.0) << at;
        Mat3T<R> H;
        E::hessian_block(s.e, x.data(), 0, 2, H);
        EXPECT_EQ(max_abs(H), 0.0) << at;
      }
      // Fully folded hinges are regular: the energy is k̄ wrap(±π − θ₀)².
      const Positions<E> x = vbd::test::cloth::cast_positions<R>(states[5].second);
      const double dlt = vbd::test::cloth::wrapped(kPi - double(s.e.rest_angle));
      EXPECT_NEAR(E::energy(s.e, x.data()), double(s.e.stiffness) * dlt * dlt,
                  (sizeof(R) == 4 ? 1e-4 : 1e-10) * double(s.e.stiffness) * 10.0)
          << at;
    }
  }
}

// ============================================================================================
// Element-specific checks.
// ============================================================================================
TEST(MembraneNeoHookean, TangentAtRestEqualsStVKMembrane) {
  // Both models are written in the same (plane-stress, thickness-scaled) Lamé parameters and
  // must linearize to the same membrane stiffness at rest.
  std::mt19937 rng(kSeed + 9);
  for (int n = 0; n < 200; ++n) {
    const auto s = vbd::test::cloth::make_sample<NeoHookeanMembrane<double>>(rng);
    const auto st = StVKMembrane<double>::make_element(s.X[0], s.X[1], s.X[2], 0, 1, 2, s.mu,
                                                       s.lambda, 1e-3);
    // Rigidly moved rest shape.
    const Mat3d R = vbd::test::random_rotation(rng);
    std::array<Vec3d, 3> x;
    for (int k = 0; k < 3; ++k) x[k] = R * s.X[k];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        Mat3d Hn, Hs;
        NeoHookeanMembrane<double>::hessian_block(s.e, x.data(), i, j, Hn);
        StVKMembrane<double>::hessian_block(st, x.data(), i, j, Hs);
        EXPECT_LT(max_abs(Hn - Hs) / (max_abs(Hs) + s.stiffness_scale), 1e-12)
            << "sample " << n << " block (" << i << "," << j << ")";
      }
  }
}

TEST(MembraneNeoHookean, CollapseExtensionIsSmoothFiniteAndRestoring) {
  using NH = NeoHookeanMembrane<double>;
  const std::array<Vec3d, 3> X = {Vec3d{{0, 0, 0}}, Vec3d{{1, 0, 0}}, Vec3d{{0.3, 0.8, 0}}};
  const NH::Element e = NH::make_element(X[0], X[1], X[2], 0, 1, 2, 2.0, 5.0, 0.0);
  // Uniformly scaled state with area ratio J: x = diag(1, J) X (stretch 1 along x, J along y).
  auto state = [&](double J) {
    std::array<Vec3d, 3> x = X;
    for (auto& p : x) p[1] *= J;
    return x;
  };
  auto psi_exact = [&](double J) {  // the unmodified energy density at that state
    const double I1 = 1.0 + J * J, L = std::log(J);
    return e.mu / 2 * (I1 - 2) - e.mu * L + e.lambda / 2 * L * L;
  };
  // Above J_MIN: exactly the Neo-Hookean energy.
  for (double J : {2.0, 1.0, 0.5, 0.1, 1e-2, 2e-3, 1.0001e-3}) {
    const auto x = state(J);
    EXPECT_NEAR(NH::energy(e, x.data()), e.area * psi_exact(J), 1e-12 * e.area * psi_exact(J))
        << "J=" << J;
  }
  // C² across J_MIN: energy, gradient and Hessian blocks just above and below agree to
  // O(δ) (they would jump by O(1) if φ, φ' or φ'' were discontinuous there).
  const double Jm = NH::J_MIN;
  const auto xa = state(Jm * (1 + 1e-9)), xb = state(Jm * (1 - 1e-9));
  EXPECT_NEAR(NH::energy(e, xa.data()), NH::energy(e, xb.data()),
              1e-8 * NH::energy(e, xa.data()));  // slope · 2e-9 J_MIN ~ 6e-10 relative
  std::array<Vec3d, 3> ga, gb;
  NH::gradient(e, xa.data(), ga.data());
  NH::gradient(e, xb.data(), gb.data());
  double gmax = 0.0;
  for (const auto& g : ga) gmax = std::max(gmax, max_abs(g));
  for (int k = 0; k < 3; ++k) EXPECT_LT(max_abs(ga[k] - gb[k]), 1e-7 * gmax);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Mat3d Ha, Hb;
      NH::hessian_block(e, xa.data(), i, j, Ha);
      NH::hessian_block(e, xb.data(), i, j, Hb);
      EXPECT_LT(max_abs(Ha - Hb), 1e-7 * max_abs(Ha)) << i << "," << j;
    }
  // Finite at and near collapse, rising as J → 0, and the force pushes the area back up.
  double previous = -std::numeric_limits<double>::infinity();
  for (double J : {1e-2, 1e-3, 1e-4, 1e-6, 1e-9, 0.0}) {
    const auto x = state(J);
    const double E0 = NH::energy(e, x.data());
    EXPECT_TRUE(std::isfinite(E0));
    EXPECT_GE(E0, previous) << "J=" << J;
    previous = E0;
    std::array<Vec3d, 3> g;
    NH::gradient(e, x.data(), g.data());
    for (const auto& gk : g) EXPECT_TRUE(all_finite(gk));
    if (J > 0.0) {
      // Vertex 2 sits above the edge 0–1 (y > 0): −∂E/∂y₂ > 0 pushes it further up.
      EXPECT_GT(-g[2][1], 0.0) << "J=" << J;
    }
    for (int i = 0; i < 3; ++i) {
      Vec3d f = Vec3d::zero();
      Mat3d H = Mat3d::zero();
      NH::accumulate<true>(e, x.data(), i, f, H);
      EXPECT_TRUE(all_finite(f) && all_finite(H)) << "J=" << J;
    }
  }
}

TEST(MembraneStVK, LinearizesToPlaneStressElasticity) {
  // For an in-plane uniaxial stretch ε along e₁ with free lateral contraction, the plane
  // stress membrane force per unit length is t E ε: check through the energy density of
  // the pure stretch: Ψ(ε e₁⊗e₁, lateral −νε) = ½ t E ε² to leading order.
  const double Y = 2.0e6, nu = 0.3, t = 1e-3;
  const Lame l = lame_plane_stress(Y, nu);
  const std::array<Vec3d, 3> X = {Vec3d{{0, 0, 0}}, Vec3d{{1, 0, 0}}, Vec3d{{0.2, 0.9, 0}}};
  const auto e = StVKMembrane<double>::make_element(X[0], X[1], X[2], 0, 1, 2, t * l.mu,
                                                    t * l.lambda, 0.0);
  const double eps = 1e-5;
  std::array<Vec3d, 3> x = X;
  for (auto& p : x) {
    p[0] *= 1 + eps;
    p[1] *= 1 - nu * eps;
  }
  const double psi = StVKMembrane<double>::energy(e, x.data()) / e.area;
  EXPECT_NEAR(psi, 0.5 * t * Y * eps * eps, 1e-4 * 0.5 * t * Y * eps * eps);
}

TEST(BendingDihedral, SignConventionAndAngleRange) {
  using B = DihedralBending<double>;
  // hinge(angle) builds a hinge with exactly that dihedral angle (ridge > 0).
  for (double a : {0.0, 0.3, -0.3, 1.5, -1.5, 3.0, -3.0, kPi}) {
    const auto X = vbd::test::cloth::hinge(1.0, 0.4, 0.7, 0.5, 1.1, a);
    EXPECT_NEAR(B::rest_dihedral_angle(X[0], X[1], X[2], X[3]), a, 1e-14) << a;
  }
  // θ = π for the fully folded hinge (not −π): atan2 range (−π, π].
  {
    const auto X = vbd::test::cloth::hinge(1.0, 0.4, 0.7, 0.5, 1.1, kPi);
    EXPECT_GT(B::rest_dihedral_angle(X[0], X[1], X[2], X[3]), 0.0);
  }
  // Every edge of a closed convex surface with outward normals is a ridge: a regular tet with
  // outward-oriented faces has θ = π − acos(1/3) on each edge.
  const Vec3d P[4] = {{{1, 1, 1}}, {{1, -1, -1}}, {{-1, 1, -1}}, {{-1, -1, 1}}};
  // Faces oriented outward: (0,1,2) has normal pointing away from vertex 3, etc.
  int faces[4][3] = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  for (auto& f : faces) {
    const Vec3d n = cross(P[f[1]] - P[f[0]], P[f[2]] - P[f[0]]);
    const int opp = 6 - f[0] - f[1] - f[2];
    if (dot(n, P[opp] - P[f[0]]) > 0) std::swap(f[1], f[2]);
  }
  // Every directed edge (a, b) of face (a, b, c) pairs with the face holding (b, a, d).
  int edges = 0;
  for (const auto& f : faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3], c = f[(k + 2) % 3];
      for (const auto& g : faces)
        for (int m = 0; m < 3; ++m)
          if (g[m] == b && g[(m + 1) % 3] == a) {
            const int d = g[(m + 2) % 3];
            EXPECT_NEAR(B::rest_dihedral_angle(P[a], P[b], P[c], P[d]),
                        kPi - std::acos(1.0 / 3.0), 1e-14);
            ++edges;
          }
    }
  EXPECT_EQ(edges, 12);  // 6 edges, each seen from both sides
  // Energy is k̄ (θ − θ₀)² and the force on a lifted wing tip restores the rest angle.
  const auto X = vbd::test::cloth::hinge(1.0, 0.4, 0.7, 0.5, 1.1, 0.0);
  const B::Element e = B::make_element(X[0], X[1], X[2], X[3], 0, 1, 2, 3, 2.0, 0.25, 0.0);
  const auto x = vbd::test::cloth::hinge(1.0, 0.4, 0.7, 0.5, 1.1, 0.6);
  EXPECT_NEAR(B::energy(e, x.data()), e.stiffness * 0.35 * 0.35, 1e-13);
  std::array<Vec3d, 4> g;
  B::gradient(e, x.data(), g.data());
  // A small step along the force lowers the energy and moves θ towards θ₀.
  std::array<Vec3d, 4> y = x;
  for (int k = 0; k < 4; ++k) y[k] -= 1e-4 * g[k];
  EXPECT_LT(B::energy(e, y.data()), B::energy(e, x.data()));
  EXPECT_LT(std::abs(B::rest_dihedral_angle(y[0], y[1], y[2], y[3]) - 0.25), 0.35);
}

TEST(BendingDihedral, EnergyIsContinuousThroughFullFoldForNonZeroRestAngle) {
  using B = DihedralBending<double>;
  const auto X = vbd::test::cloth::hinge(1.0, 0.4, 0.7, 0.5, 1.1, 2.5);
  const B::Element e =
      B::make_element(X[0], X[1], X[2], X[3], 0, 1, 2, 3, 1.0,
                      B::rest_dihedral_angle(X[0], X[1], X[2], X[3]), 0.0);
  EXPECT_NEAR(e.rest_angle, 2.5, 1e-14);
  const auto a = vbd::test::cloth::hinge(1.0, 0.4, 0.7, 0.5, 1.1, kPi - 1e-6);
  const auto b = vbd::test::cloth::hinge(1.0, 0.4, 0.7, 0.5, 1.1, -kPi + 1e-6);
  const double ea = B::energy(e, a.data()), eb = B::energy(e, b.data());
  const double expected = e.stiffness * (kPi - 2.5) * (kPi - 2.5);
  EXPECT_NEAR(ea, expected, 1e-5 * expected);
  EXPECT_NEAR(eb, expected, 1e-5 * expected);
  // And the gradients agree (the fold is not where the energy's kink is: that is at θ₀ ± π).
  std::array<Vec3d, 4> ga, gb;
  B::gradient(e, a.data(), ga.data());
  B::gradient(e, b.data(), gb.data());
  for (int k = 0; k < 4; ++k) EXPECT_LT(max_abs(ga[k] - gb[k]), 1e-5 * max_abs(ga[3]));
}

// Equilateral lattice (edge a, rotated by psi in its plane) wrapped isometrically onto a
// cylinder of radius R about the y axis (the flat sheet's normals are +z and it curls down).
// Returns the energy density of the infinite lattice: one edge per direction per two
// triangles, so density = (E₀ + E₆₀ + E₁₂₀)/(2 A_T) from the three edges of one lattice cell.
double cylinder_energy_density(double k, double a, double R, double psi, double& angle_sum) {
  using B = DihedralBending<double>;
  const double s3 = std::sqrt(3.0);
  const double c = std::cos(psi), s = std::sin(psi);
  auto flat = [&](int i, int j) {
    const double u = a * (i + 0.5 * j), v = a * 0.5 * s3 * j;
    return Vec3d{{c * u - s * v, s * u + c * v, 0.0}};
  };
  auto bent = [&](const Vec3d& X) {
    return Vec3d{{R * std::sin(X[0] / R), X[1], R * (std::cos(X[0] / R) - 1.0)}};
  };
  // Lattice triangles (i,j),(i+1,j),(i,j+1) and (i+1,j),(i+1,j+1),(i,j+1) are CCW (+z).
  // Hinges (v0, v1, v2, v3) with (v0,v1,v2) and (v1,v0,v3) both CCW:
  const std::array<std::array<int, 8>, 3> hinges = {{
      {0, 0, 1, 0, 0, 1, 1, -1},  // edge direction 0°
      {0, 1, 0, 0, 1, 0, -1, 1},   // edge direction 60°
      {1, 0, 0, 1, 0, 0, 1, 1},    // edge direction 120°
  }};
  double energy = 0.0;
  angle_sum = 0.0;
  for (const auto& h : hinges) {
    Vec3d X[4], x[4];
    for (int k = 0; k < 4; ++k) {
      X[k] = flat(h[2 * k], h[2 * k + 1]);
      x[k] = bent(X[k]);
    }
    // Both wings CCW in the flat lattice.
    EXPECT_GT(cross(X[1] - X[0], X[2] - X[0])[2], 0.0);
    EXPECT_GT(cross(X[0] - X[1], X[3] - X[1])[2], 0.0);
    const B::Element e = B::make_element(X[0], X[1], X[2], X[3], 0, 1, 2, 3, k, 0.0, 0.0);
    energy += B::energy(e, x);
    angle_sum += B::rest_dihedral_angle(x[0], x[1], x[2], x[3]);
  }
  const double AT = 0.25 * s3 * a * a;
  return energy / (2.0 * AT);
}

TEST(BendingDihedral, CylinderCalibrationOnEquilateralMeshIsKKappaSquared) {
  // Documented calibration: on an equilateral mesh bent onto a cylinder of curvature κ (any
  // orientation) the energy density is k κ² (so k = D/2 reproduces the plate energy D/2 κ²).
  const double k = 1.7, a = 0.01, R = 2.0;
  for (double psi : {0.0, 0.2, 0.5, 0.9, 1.3, 2.0}) {
    double angle_sum = 0.0;
    const double density = cylinder_energy_density(k, a, R, psi, angle_sum);
    const double predicted = k / (R * R);
    EXPECT_NEAR(density / predicted, 1.0, 1e-3) << "psi=" << psi;
    // θ_e ≈ h (κ_mm − κ_tt/3) per edge (m ⊥ edge in the plane): the three sum to h κ > 0,
    // a ridge overall (edges along the bending direction alone are slightly negative).
    EXPECT_NEAR(angle_sum, 0.5 * std::sqrt(3.0) * a / R, 1e-2 * a / R) << "psi=" << psi;
  }
}

// ============================================================================================
// Float: compiles, finite, gradient matches FD in float and the double element.
// ============================================================================================
template <typename E>
class ClothFloatTest : public ::testing::Test {};
using FloatClothElements =
    ::testing::Types<StVKMembrane<float>, NeoHookeanMembrane<float>, DihedralBending<float>>;
TYPED_TEST_SUITE(ClothFloatTest, FloatClothElements);

template <typename E>
struct DoubleOf;
template <>
struct DoubleOf<StVKMembrane<float>> {
  using type = StVKMembrane<double>;
};
template <>
struct DoubleOf<NeoHookeanMembrane<float>> {
  using type = NeoHookeanMembrane<double>;
};
template <>
struct DoubleOf<DihedralBending<float>> {
  using type = DihedralBending<double>;
};

// Float tolerances as in test_energies.cpp: step 3e-3 · size · ℓ, tolerance 2e-3 of
// (max |g| + force_scale) against FD, 1e-4 against the double element at the same state
// (float rounding of the rest data, F, the angle).
TYPED_TEST(ClothFloatTest, FiniteAndGradientMatchesFiniteDifferences) {
  using E = TypeParam;
  using Ed = typename DoubleOf<E>::type;
  constexpr int N = E::VERTICES;
  double worst_fd = 0.0, worst_vs_double = 0.0;
  std::mt19937 rng(kSeed + 10);
  for (Mode mode : kModes)
    for (int n = 0; n < kSamplesPerMode; ++n) {
      Sample<Ed> sd = vbd::test::cloth::make_sample<Ed>(rng);
      auto xd = vbd::test::cloth::deform(sd, mode, rng);
      Vec3d c = Vec3d::zero();
      for (const auto& p : sd.X) c += (1.0 / N) * p;
      for (int k = 0; k < N; ++k) {
        sd.X[k] -= c;
        xd[k] -= c;
      }
      typename E::Element e{};
      typename Ed::Element ed{};
      if constexpr (N == 3) {
        e = E::make_element(sd.X[0], sd.X[1], sd.X[2], 0, 1, 2, sd.mu, sd.lambda, 1e-3);
        ed = Ed::make_element(sd.X[0], sd.X[1], sd.X[2], 0, 1, 2, sd.mu, sd.lambda, 1e-3);
      } else {
        const double th0 = double(sd.e.rest_angle);
        e = E::make_element(sd.X[0], sd.X[1], sd.X[2], sd.X[3], 0, 1, 2, 3, sd.k, th0, 1e-3);
        ed = Ed::make_element(sd.X[0], sd.X[1], sd.X[2], sd.X[3], 0, 1, 2, 3, sd.k, th0, 1e-3);
      }
      const Positions<E> x = vbd::test::cloth::cast_positions<float>(xd);
      const std::string at = std::string(E::NAME) + "<float> mode=" +
                             vbd::test::cloth::to_string(mode) + " sample=" + std::to_string(n);
      expect_all_finite<E>(e, x, at);
      if (mode == Mode::near_collapse) continue;  // float FD is meaningless at ℓ ≪ 1
      std::array<Vec3d, N> xf{};
      for (int k = 0; k < N; ++k) xf[k] = cast<double>(x[k]);
      const double h_rel = 3e-3 * state_scale(sd, xf);
      if (near_kink(sd, xf, 10.0 * h_rel)) continue;
      Positions<E> g{};
      E::gradient(e, x.data(), g.data());
      const Positions<E> gfd = vbd::test::cloth::fd_gradient<E>(e, x, float(h_rel * sd.size));
      double gmax = 0.0, err = 0.0;
      for (int k = 0; k < N; ++k) {
        gmax = std::max(gmax, max_abs(g[k]));
        err = std::max(err, max_abs(g[k] - gfd[k]));
      }
      const double rel = err / (gmax + sd.force_scale);
      worst_fd = std::max(worst_fd, rel);
      EXPECT_LT(rel, 2e-3) << at << " |g|max=" << gmax;
      // Against the double element at the same (float-representable) state.
      Positions<Ed> gd{};
      Ed::gradient(ed, xf.data(), gd.data());
      double errd = 0.0, gdmax = 0.0;
      for (int k = 0; k < N; ++k) {
        gdmax = std::max(gdmax, max_abs(gd[k]));
        errd = std::max(errd, max_abs(cast<double>(g[k]) - gd[k]));
      }
      const double reld = errd / (gdmax + sd.force_scale);
      worst_vs_double = std::max(worst_vs_double, reld);
      EXPECT_LT(reld, 1e-4) << at;
    }
  this->RecordProperty("worst_fd_relative_error", sci(worst_fd));
  this->RecordProperty("worst_vs_double_relative_error", sci(worst_vs_double));
}

}  // namespace
