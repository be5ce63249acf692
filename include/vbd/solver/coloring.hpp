/// \file
/// Vertex graph coloring (docs/method.md §8): two vertices are adjacent when they share a force
/// element; vertices of one color have disjoint element sets and update in parallel.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "vbd/core/types.hpp"

namespace vbd {

/// Undirected graph in CSR form: the neighbours of v are adj[offsets[v] .. offsets[v+1]),
/// sorted, without v itself and without repeats.
struct Graph {
  std::vector<Index> offsets;  ///< #vertices + 1
  std::vector<Index> adj;      ///< neighbour lists, concatenated (2 entries per edge)
  /// Vertex count; 0 for an empty `offsets`.
  Index num_vertices() const { return offsets.empty() ? 0 : Index(offsets.size() - 1); }
};

/// Adds the clique of every element to a graph over `num_vertices` vertices.
/// `elements` holds `arity` vertex indices per element, back to back.
class GraphBuilder {
 public:
  /// A builder without edges over vertices [0, num_vertices); throws InvalidInput if negative.
  explicit GraphBuilder(Index num_vertices);
  /// Adds an edge between each pair of distinct vertices of each element. Throws InvalidInput
  /// (builder unchanged) for arity < 1, a size not a multiple of arity or an index out of range.
  void add_elements(std::span<const Index> elements, int arity);
  /// Adds the edge a–b (nothing for a == b); throws InvalidInput for an index out of range.
  void add_edge(Index a, Index b);
  /// The graph of the edges added so far, repeats merged; throws InvalidInput when the
  /// adjacency does not fit 32-bit offsets.
  Graph build() const;

 private:
  Index m_n;
  std::vector<std::uint64_t> m_edges;  ///< (min << 32) | max
};

/// The vertex order in which greedy coloring gives each vertex its lowest free color.
enum class ColoringOrder : std::uint8_t {
  largest_first,   ///< greedy in order of decreasing degree
  smallest_last,   ///< Matula–Beck degeneracy order (fewest colors on meshes, the default)
  natural,         ///< vertex index order
};

/// Options of color_graph().
struct ColoringSettings {
  /// Greedy vertex order.
  ColoringOrder order = ColoringOrder::smallest_last;
  bool balance = true;          ///< move vertices from large to small colors afterwards
  double balance_target = 1.1;  ///< stop when largest color <= target * smallest
  int balance_passes = 8;       ///< at most this many balancing sweeps over the vertices
};

/// A vertex coloring: a color per vertex and the vertices grouped by color.
struct Coloring {
  std::vector<std::int32_t> color;  ///< per vertex, in [0, num_colors)
  /// Vertices of color c are vertices[offsets[c] .. offsets[c+1]), ascending.
  std::vector<Index> offsets;
  std::vector<Index> vertices;      ///< all vertices, grouped by color (see `offsets`)

  /// Number of colors; 0 for an empty `offsets`.
  int num_colors() const { return offsets.empty() ? 0 : int(offsets.size() - 1); }
  /// Number of vertices of color c, 0 <= c < num_colors().
  Index color_size(int c) const { return offsets[c + 1] - offsets[c]; }
  /// The vertices of color c, ascending; a view into `vertices`, valid while it is unchanged.
  std::span<const Index> group(int c) const {
    return {vertices.data() + offsets[c], std::size_t(offsets[c + 1] - offsets[c])};
  }
  /// largest color size / smallest color size (1 for a single color)
  double balance_ratio() const;
};

/// Greedy coloring of g in `settings.order` (smallest_last tries two tie-breaks, keeps the one
/// with fewer colors), then optional balancing, which never adds a color.
Coloring color_graph(const Graph& g, const ColoringSettings& settings = {});

/// True when no edge joins two vertices of one color and the groups agree with `color`.
/// On failure, *why (if given) names the offending vertices.
bool is_valid_coloring(const Graph& g, const Coloring& c, std::string* why = nullptr);

}  // namespace vbd
