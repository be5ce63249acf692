// Vertex graph coloring (docs/method.md §8): CSR graph construction, greedy coloring in three orders,
// and a balancing pass that evens out color sizes without adding colors.
#include "vbd/solver/coloring.hpp"

#include <algorithm>
#include <cstddef>
#include <limits>
#include <sstream>

#include "vbd/core/error.hpp"

namespace vbd {

namespace {

constexpr std::uint64_t pack_edge(Index a, Index b) {
  const auto lo = std::uint64_t(std::uint32_t(std::min(a, b)));
  const auto hi = std::uint64_t(std::uint32_t(std::max(a, b)));
  return (lo << 32) | hi;
}

Index degree(const Graph& g, Index v) { return g.offsets[v + 1] - g.offsets[v]; }

Index max_degree(const Graph& g) {
  Index d = 0;
  for (Index v = 0; v < g.num_vertices(); ++v) d = std::max(d, degree(g, v));
  return d;
}

// Matula–Beck: repeatedly remove a vertex of minimum remaining degree; color in reverse
// removal order. Bucket queue of doubly linked lists keeps it O(V + E). `fifo` picks how ties
// within a bucket break: LIFO peels structured grids in a way that colors them best, FIFO
// does better on irregular vertex orders, so color_graph tries both.
std::vector<Index> smallest_last_order(const Graph& g, bool fifo) {
  const Index n = g.num_vertices();
  std::vector<Index> deg(n);
  for (Index v = 0; v < n; ++v) deg[v] = degree(g, v);
  const Index max_deg = max_degree(g);

  std::vector<Index> head(std::size_t(max_deg) + 1, -1);
  std::vector<Index> tail(std::size_t(max_deg) + 1, -1);
  std::vector<Index> next(n, -1);
  std::vector<Index> prev(n, -1);
  auto link = [&](Index v) {
    const Index d = deg[v];
    if (fifo) {
      next[v] = -1;
      prev[v] = tail[d];
      if (tail[d] >= 0) {
        next[tail[d]] = v;
      } else {
        head[d] = v;
      }
      tail[d] = v;
    } else {
      prev[v] = -1;
      next[v] = head[d];
      if (head[d] >= 0) {
        prev[head[d]] = v;
      } else {
        tail[d] = v;
      }
      head[d] = v;
    }
  };
  auto unlink = [&](Index v) {
    const Index d = deg[v];
    if (prev[v] >= 0) {
      next[prev[v]] = next[v];
    } else {
      head[d] = next[v];
    }
    if (next[v] >= 0) {
      prev[next[v]] = prev[v];
    } else {
      tail[d] = prev[v];
    }
  };
  for (Index v = 0; v < n; ++v) link(v);

  std::vector<char> removed(n, 0);
  std::vector<Index> order(n);
  Index min_deg = 0;
  for (Index step = 0; step < n; ++step) {
    while (head[min_deg] < 0) ++min_deg;
    const Index v = head[min_deg];
    unlink(v);
    removed[v] = 1;
    order[n - 1 - step] = v;
    for (Index k = g.offsets[v]; k < g.offsets[v + 1]; ++k) {
      const Index u = g.adj[k];
      if (removed[u]) continue;
      unlink(u);
      --deg[u];
      link(u);
    }
    // a neighbour's degree fell by at most one below the current minimum
    min_deg = std::max<Index>(min_deg - 1, 0);
  }
  return order;
}

// Decreasing degree, ties by ascending index (counting sort, so O(V + max degree)).
std::vector<Index> largest_first_order(const Graph& g) {
  const Index n = g.num_vertices();
  const Index max_deg = max_degree(g);
  std::vector<Index> start(std::size_t(max_deg) + 2, 0);
  for (Index v = 0; v < n; ++v) ++start[std::size_t(max_deg - degree(g, v)) + 1];
  for (std::size_t d = 1; d < start.size(); ++d) start[d] += start[d - 1];
  std::vector<Index> order(n);
  for (Index v = 0; v < n; ++v) order[start[std::size_t(max_deg - degree(g, v))]++] = v;
  return order;
}

std::vector<Index> natural_order(const Graph& g) {
  std::vector<Index> order(g.num_vertices());
  for (Index v = 0; v < g.num_vertices(); ++v) order[v] = v;
  return order;
}

// First fit in the given order; returns the number of colors.
int greedy_color(const Graph& g, const std::vector<Index>& order, std::vector<std::int32_t>& color) {
  const Index n = g.num_vertices();
  color.assign(n, -1);
  // a vertex of degree d always finds a free color in [0, d]
  std::vector<Index> mark(std::size_t(max_degree(g)) + 1, -1);
  int num_colors = 0;
  for (const Index v : order) {
    for (Index k = g.offsets[v]; k < g.offsets[v + 1]; ++k) {
      const std::int32_t c = color[g.adj[k]];
      if (c >= 0) mark[c] = v;
    }
    std::int32_t c = 0;
    while (mark[c] == v) ++c;
    color[v] = c;
    num_colors = std::max(num_colors, c + 1);
  }
  return num_colors;
}

bool balanced(const std::vector<Index>& sizes, double target) {
  const auto [lo, hi] = std::minmax_element(sizes.begin(), sizes.end());
  return double(*hi) <= target * double(*lo);
}

// Moves vertices out of colors above the mean size into the smallest below-mean color that
// no neighbour uses. Each move strictly shrinks the gap between its two colors, so a source
// color never empties and the color count never grows.
void balance_colors(const Graph& g, const ColoringSettings& s, int num_colors,
                    std::vector<std::int32_t>& color) {
  if (num_colors < 2) return;
  const Index n = g.num_vertices();
  std::vector<Index> sizes(num_colors, 0);
  for (Index v = 0; v < n; ++v) ++sizes[color[v]];

  const double mean = double(n) / double(num_colors);
  std::vector<std::int64_t> mark(num_colors, -1);
  std::int64_t stamp = 0;
  for (int pass = 0; pass < s.balance_passes; ++pass) {
    if (balanced(sizes, s.balance_target)) break;
    Index moved = 0;
    for (Index v = 0; v < n; ++v) {
      const std::int32_t from = color[v];
      if (double(sizes[from]) <= mean) continue;
      ++stamp;
      for (Index k = g.offsets[v]; k < g.offsets[v + 1]; ++k) mark[color[g.adj[k]]] = stamp;
      std::int32_t best = -1;
      for (std::int32_t c = 0; c < num_colors; ++c) {
        if (mark[c] == stamp || double(sizes[c]) >= mean || sizes[c] + 1 >= sizes[from]) continue;
        if (best < 0 || sizes[c] < sizes[best]) best = c;
      }
      if (best < 0) continue;
      --sizes[from];
      ++sizes[best];
      color[v] = best;
      ++moved;
    }
    if (moved == 0) break;
  }
}

}  // namespace

GraphBuilder::GraphBuilder(Index num_vertices) : m_n(num_vertices) {
  if (num_vertices < 0) {
    throw InvalidInput("GraphBuilder: negative vertex count " + std::to_string(num_vertices));
  }
}

void GraphBuilder::add_elements(std::span<const Index> elements, int arity) {
  if (arity < 1) {
    throw InvalidInput("GraphBuilder::add_elements: arity " + std::to_string(arity) +
                       " must be at least 1");
  }
  if (elements.size() % std::size_t(arity) != 0) {
    throw InvalidInput("GraphBuilder::add_elements: " + std::to_string(elements.size()) +
                       " indices is not a whole number of elements of arity " +
                       std::to_string(arity));
  }
  const std::size_t count = elements.size() / std::size_t(arity);
  const std::size_t a = std::size_t(arity);
  // validate everything first so a bad element leaves the builder unchanged
  for (std::size_t e = 0; e < count; ++e) {
    for (std::size_t i = 0; i < a; ++i) {
      const Index v = elements[e * a + i];
      if (v < 0 || v >= m_n) {
        throw InvalidInput("GraphBuilder::add_elements: element " + std::to_string(e) +
                           " has vertex index " + std::to_string(v) + " outside [0, " +
                           std::to_string(m_n) + ")");
      }
    }
  }
  // geometric growth, so many small calls stay linear
  const std::size_t needed = m_edges.size() + count * (a * (a - 1) / 2);
  if (needed > m_edges.capacity()) m_edges.reserve(std::max(needed, 2 * m_edges.capacity()));
  for (std::size_t e = 0; e < count; ++e) {
    const Index* el = elements.data() + e * a;
    for (std::size_t i = 0; i < a; ++i) {
      for (std::size_t j = i + 1; j < a; ++j) {
        if (el[i] != el[j]) m_edges.push_back(pack_edge(el[i], el[j]));
      }
    }
  }
}

void GraphBuilder::add_edge(Index a, Index b) {
  for (const Index v : {a, b}) {
    if (v < 0 || v >= m_n) {
      throw InvalidInput("GraphBuilder::add_edge: edge (" + std::to_string(a) + ", " +
                         std::to_string(b) + ") has vertex index " + std::to_string(v) +
                         " outside [0, " + std::to_string(m_n) + ")");
    }
  }
  if (a != b) m_edges.push_back(pack_edge(a, b));
}

// Bucket the packed edges by their smaller endpoint (counting sort, no global sort), dedupe
// each short bucket, then mirror into the symmetric CSR. Rows come out sorted because lower
// neighbours are appended in ascending order before a vertex's own upper bucket.
Graph GraphBuilder::build() const {
  const Index n = m_n;
  const std::size_t num_raw = m_edges.size();

  std::vector<std::size_t> start(std::size_t(n) + 1, 0);
  for (const std::uint64_t e : m_edges) ++start[std::size_t(e >> 32) + 1];
  for (std::size_t v = 0; v < std::size_t(n); ++v) start[v + 1] += start[v];
  std::vector<Index> upper(num_raw);
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (const std::uint64_t e : m_edges) upper[fill[e >> 32]++] = Index(e & 0xffffffffu);
  }

  // dedupe in place; upper_start[v] .. upper_start[v+1] is v's compacted bucket
  std::vector<std::size_t> upper_start(std::size_t(n) + 1, 0);
  std::vector<Index> seen(n, -1);
  std::vector<std::size_t> deg(n, 0);
  std::size_t w = 0;
  for (Index v = 0; v < n; ++v) {
    upper_start[v] = w;
    const std::size_t row = w;
    for (std::size_t k = start[v]; k < start[v + 1]; ++k) {
      const Index u = upper[k];
      if (seen[u] == v) continue;
      seen[u] = v;
      upper[w++] = u;
    }
    std::sort(upper.begin() + std::ptrdiff_t(row), upper.begin() + std::ptrdiff_t(w));
    for (std::size_t k = row; k < w; ++k) {
      ++deg[v];
      ++deg[upper[k]];
    }
  }
  upper_start[n] = w;

  if (2 * w > std::size_t(std::numeric_limits<Index>::max())) {
    throw InvalidInput("GraphBuilder::build: " + std::to_string(w) +
                       " edges do not fit 32-bit adjacency offsets");
  }

  Graph g;
  g.offsets.assign(std::size_t(n) + 1, 0);
  for (Index v = 0; v < n; ++v) g.offsets[v + 1] = g.offsets[v] + Index(deg[v]);
  g.adj.resize(std::size_t(g.offsets[n]));
  std::vector<Index> pos(g.offsets.begin(), g.offsets.end() - 1);
  for (Index v = 0; v < n; ++v) {
    for (std::size_t k = upper_start[v]; k < upper_start[v + 1]; ++k) {
      const Index u = upper[k];
      g.adj[pos[v]++] = u;
      g.adj[pos[u]++] = v;
    }
  }
  return g;
}

double Coloring::balance_ratio() const {
  const int k = num_colors();
  if (k <= 1) return 1.0;
  Index lo = color_size(0);
  Index hi = lo;
  for (int c = 1; c < k; ++c) {
    lo = std::min(lo, color_size(c));
    hi = std::max(hi, color_size(c));
  }
  if (lo == 0) return std::numeric_limits<double>::infinity();
  return double(hi) / double(lo);
}

Coloring color_graph(const Graph& g, const ColoringSettings& settings) {
  const Index n = g.num_vertices();
  Coloring result;
  int num_colors = 0;
  switch (settings.order) {
    case ColoringOrder::smallest_last: {
      // both tie-breaks cost O(V + E); keep the one with fewer colors (LIFO on a tie)
      num_colors = greedy_color(g, smallest_last_order(g, false), result.color);
      std::vector<std::int32_t> other;
      const int other_colors = greedy_color(g, smallest_last_order(g, true), other);
      if (other_colors < num_colors) {
        num_colors = other_colors;
        result.color.swap(other);
      }
      break;
    }
    case ColoringOrder::largest_first:
      num_colors = greedy_color(g, largest_first_order(g), result.color);
      break;
    case ColoringOrder::natural:
      num_colors = greedy_color(g, natural_order(g), result.color);
      break;
  }
  if (settings.balance) balance_colors(g, settings, num_colors, result.color);

  // groups by counting sort over ascending vertices, so each group is ascending
  result.offsets.assign(std::size_t(num_colors) + 1, 0);
  for (Index v = 0; v < n; ++v) ++result.offsets[std::size_t(result.color[v]) + 1];
  for (int c = 0; c < num_colors; ++c) result.offsets[c + 1] += result.offsets[c];
  result.vertices.resize(n);
  std::vector<Index> fill(result.offsets.begin(), result.offsets.end() - 1);
  for (Index v = 0; v < n; ++v) result.vertices[fill[result.color[v]]++] = v;
  return result;
}

bool is_valid_coloring(const Graph& g, const Coloring& c, std::string* why) {
  auto fail = [why](const std::string& msg) {
    if (why) *why = msg;
    return false;
  };
  const Index n = g.num_vertices();
  if (!g.offsets.empty() && (g.offsets[0] != 0 || std::size_t(g.offsets[n]) != g.adj.size())) {
    return fail("graph offsets do not span the adjacency array");
  }
  if (c.color.size() != std::size_t(n)) {
    return fail("color array has " + std::to_string(c.color.size()) + " entries for " +
                std::to_string(n) + " vertices");
  }
  const int k = c.num_colors();
  for (Index v = 0; v < n; ++v) {
    if (c.color[v] < 0 || c.color[v] >= k) {
      return fail("vertex " + std::to_string(v) + " has color " + std::to_string(c.color[v]) +
                  " outside [0, " + std::to_string(k) + ")");
    }
  }

  // groups: offsets monotone and covering all vertices, each entry has its group's color and
  // groups strictly ascending; n such entries are then a permutation of the vertices
  if (k > 0 && c.offsets[0] != 0) return fail("group offsets do not start at 0");
  for (int col = 0; col < k; ++col) {
    if (c.offsets[col + 1] < c.offsets[col]) {
      return fail("group offsets decrease at color " + std::to_string(col));
    }
  }
  const std::size_t total = k > 0 ? std::size_t(c.offsets[k]) : 0;
  if (total != std::size_t(n) || c.vertices.size() != std::size_t(n)) {
    return fail("groups hold " + std::to_string(total) + " entries (vertices array " +
                std::to_string(c.vertices.size()) + ") for " + std::to_string(n) +
                " vertices");
  }
  for (int col = 0; col < k; ++col) {
    const auto grp = c.group(col);
    for (std::size_t i = 0; i < grp.size(); ++i) {
      const Index v = grp[i];
      if (v < 0 || v >= n) {
        return fail("group " + std::to_string(col) + " holds vertex index " +
                    std::to_string(v) + " outside [0, " + std::to_string(n) + ")");
      }
      if (c.color[v] != col) {
        return fail("vertex " + std::to_string(v) + " is in group " + std::to_string(col) +
                    " but has color " + std::to_string(c.color[v]));
      }
      if (i > 0 && grp[i - 1] >= v) {
        return fail("group " + std::to_string(col) + " is not strictly ascending at vertices " +
                    std::to_string(grp[i - 1]) + ", " + std::to_string(v));
      }
    }
  }

  // edges: report the first few conflicts and how many there are
  std::ostringstream conflicts;
  std::size_t num_conflicts = 0;
  for (Index v = 0; v < n; ++v) {
    for (Index e = g.offsets[v]; e < g.offsets[v + 1]; ++e) {
      const Index u = g.adj[e];
      if (u < 0 || u >= n) {
        return fail("graph: vertex " + std::to_string(v) + " has neighbour index " +
                    std::to_string(u) + " outside [0, " + std::to_string(n) + ")");
      }
      if (u <= v || c.color[u] != c.color[v]) continue;
      if (num_conflicts < 4) {
        conflicts << (num_conflicts ? "; " : "") << "vertices " << v << " and " << u
                  << " share color " << c.color[v];
      }
      ++num_conflicts;
    }
  }
  if (num_conflicts > 0) {
    return fail(std::to_string(num_conflicts) + " conflicting edge(s): " + conflicts.str());
  }
  return true;
}

}  // namespace vbd
