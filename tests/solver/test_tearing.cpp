// Tearing: over-stretched membrane triangles are removed and vertices split in place; the
// coloring stays valid with no recoloring, incidence stays consistent, mass is conserved.
#include <gtest/gtest.h>

#include <numeric>

#include "fixtures/scenes.hpp"

using namespace vbd;

namespace {

// Every entry points at an element that holds the vertex at that local index, and every
// element vertex has its entry.
template <typename Real>
void expect_consistent_incidence(const Model<Real>& m) {
  std::apply(
      [&](const auto&... block) {
        (
            [&](const auto& b) {
              using E = typename std::remove_cvref_t<decltype(b)>::Type;
              ASSERT_EQ(b.first.size(), std::size_t(m.num_vertices())) << E::NAME;
              std::size_t entries = 0;
              for (Index v = 0; v < m.num_vertices(); ++v)
                for (const Incidence inc : b.incident(v)) {
                  ASSERT_LT(inc.element, Index(b.elements.size())) << E::NAME;
                  ASSERT_EQ(b.elements[inc.element].v[inc.local], v) << E::NAME;
                  ++entries;
                }
              EXPECT_EQ(entries, b.elements.size() * E::VERTICES) << E::NAME;
              for (const auto& e : b.elements)
                for (int q = 0; q < E::VERTICES; ++q) {
                  ASSERT_GE(e.v[q], 0);
                  ASSERT_LT(e.v[q], m.num_vertices()) << E::NAME << " references a missing vertex";
                }
            }(block),
            ...);
      },
      m.blocks());
}

int count_pieces(const Model<double>& m) {
  std::vector<int> parent(m.num_vertices());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  std::vector<char> used(m.num_vertices(), 0);
  for (const auto& e : m.block<StVKMembrane<double>>().elements) {
    for (int q = 0; q < 3; ++q) used[e.v[q]] = 1;
    parent[find(e.v[0])] = find(e.v[1]);
    parent[find(e.v[1])] = find(e.v[2]);
  }
  int pieces = 0;
  for (Index v = 0; v < m.num_vertices(); ++v) pieces += used[v] && find(v) == v;
  return pieces;
}

}  // namespace

TEST(Tearing, PulledClothTearsWithValidColoringAndConservedMass) {
  ClothMaterial mat;
  mat.youngs_modulus = 1e6;
  mat.thickness = 1e-3;
  mat.areal_density = 0.2;
  mat.tear_stretch = 1.3;
  Model<double> m = fixtures::pulled_cloth(20, mat);
  const int colors = m.coloring().num_colors();
  const double mass0 = std::accumulate(m.masses().begin(), m.masses().end(), 0.0);
  Solver<double> s(std::move(m));
  s.settings().gravity = Vec3d::zero();
  Index torn = 0, split = 0;
  for (int step = 0; step < 120; ++step) {
    const auto r = s.step(1.0 / 60.0);
    ASSERT_TRUE(r.ok()) << r.message;
    torn += r.torn_elements;
    split += r.split_vertices;
    const auto& model = s.model();
    ASSERT_EQ(s.positions().size(), std::size_t(model.num_vertices()));
    if (r.torn_elements > 0) {
      std::string why;
      ASSERT_TRUE(is_valid_coloring(model.build_vertex_graph(), model.coloring(), &why))
          << "step " << step << ": " << why;
      EXPECT_EQ(model.coloring().num_colors(), colors) << "no recoloring";
      expect_consistent_incidence(model);
      const double mass = std::accumulate(model.masses().begin(), model.masses().end(), 0.0);
      EXPECT_NEAR(mass, mass0, 1e-12 * mass0) << "step " << step;
    }
    for (const auto& p : s.positions()) ASSERT_TRUE(all_finite(p));
  }
  std::printf("tearing: %d triangles torn, %d vertices split, %d pieces\n", int(torn), int(split),
              count_pieces(s.model()));
  EXPECT_GT(torn, 0);
  EXPECT_GT(split, 0);
  EXPECT_GE(count_pieces(s.model()), 2) << "the cloth did not come apart";
  // Driven duplicates follow their group's motion too.
  for (const auto& g : s.model().kinematic_groups())
    for (Index v : g.vertices)
      EXPECT_LT(norm(s.positions()[v] -
                     g.motion.at(s.model().rest_positions()[v], s.time())), 1e-12);
}

TEST(Tearing, NoThresholdNoTearing) {
  Model<double> m;
  m.add_cloth(make_cloth_grid(6, 6, 1.0, 1.0), ClothMaterial{});
  m.finalize();
  EXPECT_FALSE(m.has_tearing());
  ClothMaterial bad;
  bad.tear_stretch = 0.5;
  Model<double> m2;
  EXPECT_THROW(m2.add_cloth(make_cloth_grid(2, 2, 1.0, 1.0), bad), InvalidInput);
}
