// Colors the vertex graph of structured tet grids (n^3 cubes, 5 tets each) of about 10K,
// 100K and 1M vertices and prints one CSV line per grid.
//
//   bench_coloring [max_vertices]   (default 1100000)
#include <cstdio>
#include <vector>

#include "common.hpp"
#include "vbd/solver/coloring.hpp"

namespace {

using vbd::Index;

// Same layout as a tet box: alternating 5-tet split so neighbouring cubes share faces.
std::vector<Index> make_tet_grid(Index n) {
  const Index m = n + 1;
  auto id = [m](Index i, Index j, Index k) { return (k * m + j) * m + i; };
  static constexpr int even[5][4] = {{1, 2, 4, 7}, {0, 1, 2, 4}, {3, 1, 2, 7}, {5, 1, 4, 7}, {6, 2, 4, 7}};
  static constexpr int odd[5][4] = {{0, 3, 5, 6}, {1, 0, 3, 5}, {2, 0, 3, 6}, {4, 0, 5, 6}, {7, 3, 5, 6}};
  std::vector<Index> tets;
  tets.reserve(std::size_t(n) * std::size_t(n) * std::size_t(n) * 20);
  for (Index k = 0; k < n; ++k) {
    for (Index j = 0; j < n; ++j) {
      for (Index i = 0; i < n; ++i) {
        Index c[8];
        for (int b = 0; b < 8; ++b) c[b] = id(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
        const auto& pattern = ((i + j + k) % 2 == 0) ? even : odd;
        for (const auto& t : pattern)
          for (int q : t) tets.push_back(c[q]);
      }
    }
  }
  return tets;
}

long parse(int argc, char** argv) {
  long max_vertices = 1100000;
  CLI::App app{"Colors the vertex graph of structured tet grids of about 10K, 100K and 1M "
               "vertices, one CSV line per grid.",
               "bench_coloring"};
  vbd::app::set_help(app);
  app.add_option("max_vertices", max_vertices, "the largest grid's vertices (default 1100000)")
      ->check(vbd::app::at_least(1));
  vbd::bench::parse_or_exit(app, argc, argv);
  return max_vertices;
}

using vbd::bench::seconds_since;
using Clock = vbd::bench::WallClock;

}  // namespace

int main(int argc, char** argv) {
  const long max_vertices = parse(argc, argv);
  std::printf("vertices,edges,colors,balance_ratio,graph_build_seconds,coloring_seconds\n");
  // 22^3 = 10648, 47^3 = 103823, 100^3 = 1000000 vertices
  for (const Index n : {21, 46, 99}) {
    const Index m = n + 1;
    if (long(m) * m * m > max_vertices) break;
    const std::vector<Index> tets = make_tet_grid(n);

    const auto t_build = Clock::now();
    vbd::GraphBuilder builder(m * m * m);
    builder.add_elements(tets, 4);
    const vbd::Graph g = builder.build();
    const double build_seconds = seconds_since(t_build);

    const auto t_color = Clock::now();
    const vbd::Coloring c = vbd::color_graph(g);
    const double color_seconds = seconds_since(t_color);

    if (!vbd::is_valid_coloring(g, c)) {
      std::fprintf(stderr, "invalid coloring for n=%d\n", int(n));
      return 1;
    }
    std::printf("%d,%zu,%d,%.4f,%.4f,%.4f\n", int(g.num_vertices()), g.adj.size() / 2,
                c.num_colors(), c.balance_ratio(), build_seconds, color_seconds);
  }
  return 0;
}
