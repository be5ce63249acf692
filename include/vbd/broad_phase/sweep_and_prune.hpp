/// \file
/// Sweep-and-prune broad phase (single axis): the boxes sorted on lo.x, each box then tested
/// against the boxes whose lo.x falls in its x-interval. O(n log n + k_x), k_x the number of
/// pairs overlapping in x. No dependency: the broad phase of builds without FCL.
#pragma once

#include <algorithm>
#include <numeric>
#include <span>
#include <vector>

#include "vbd/broad_phase/brute_force.hpp"

namespace vbd {

/// BroadPhaseKind::sweep_and_prune: set_boxes sorts on lo.x (O(n log n)), the queries sweep
/// the x-intervals and test y and z; pairs_with only against another SweepAndPruneBroadPhase.
class SweepAndPruneBroadPhase final : public BroadPhase {
 public:
  BroadPhaseKind kind() const override { return BroadPhaseKind::sweep_and_prune; }

  void set_boxes(std::span<const Aabb> boxes) override {
    const std::size_t n = boxes.size();
    m_boxes.resize(n);
    for (std::size_t i = 0; i < n; ++i) m_boxes[i] = detail::sanitized_box(boxes[i]);
    m_order.resize(n);
    std::iota(m_order.begin(), m_order.end(), Index(0));
    // (lo.x, index): a total order, so the sweep does not depend on the sort's stability.
    std::sort(m_order.begin(), m_order.end(), [&](Index a, Index b) {
      const double la = m_boxes[a].lo[0], lb = m_boxes[b].lo[0];
      return la < lb || (la == lb && a < b);
    });
    m_lo_x.resize(n);
    for (std::size_t k = 0; k < n; ++k) m_lo_x[k] = m_boxes[m_order[k]].lo[0];
  }
  std::size_t size() const override { return m_boxes.size(); }

  void self_pairs(std::vector<IndexPair>& out) const override {
    const std::size_t n = m_order.size();
    for (std::size_t k = 0; k < n; ++k) {
      const Aabb& a = m_boxes[m_order[k]];
      for (std::size_t m = k + 1; m < n && m_lo_x[m] <= a.hi[0]; ++m) {
        const Aabb& b = m_boxes[m_order[m]];
        if (overlaps_yz(a, b)) {
          const Index i = m_order[k], j = m_order[m];
          out.push_back(i < j ? IndexPair{i, j} : IndexPair{j, i});
        }
      }
    }
  }

  void pairs_with(const BroadPhase& other, std::vector<IndexPair>& out) const override {
    const auto* o = dynamic_cast<const SweepAndPruneBroadPhase*>(&other);
    if (!o)
      throw InvalidInput(
          "SweepAndPruneBroadPhase::pairs_with: the other set is not sweep_and_prune");
    // Every pair overlapping in x has either lo_b >= lo_a (b starts inside a's interval) or
    // lo_a > lo_b (a starts inside b's): two sweeps, each pair found by exactly one.
    sweep(*this, *o, false, out);
    sweep(*o, *this, true, out);
  }

 private:
  static bool overlaps_yz(const Aabb& a, const Aabb& b) {
    for (int k = 1; k < 3; ++k)
      if (a.lo[k] > b.hi[k] || b.lo[k] > a.hi[k]) return false;
    return true;
  }
  /// For each box a of `s` (in lo.x order), the boxes b of `t` with lo_a <= lo_b <= hi_a
  /// (strictly lo_a < lo_b when `strict`); pairs stored as (a, b), or (b, a) when `swap`.
  static void sweep(const SweepAndPruneBroadPhase& s, const SweepAndPruneBroadPhase& t,
                    bool swap, std::vector<IndexPair>& out) {
    const bool strict = swap;
    std::size_t start = 0;
    const std::size_t nt = t.m_order.size();
    for (std::size_t k = 0; k < s.m_order.size(); ++k) {
      const Index ia = s.m_order[k];
      const Aabb& a = s.m_boxes[ia];
      const double lo = a.lo[0];
      // First b with lo_b >= lo_a (> when strict): monotone in k.
      while (start < nt && (strict ? t.m_lo_x[start] <= lo : t.m_lo_x[start] < lo)) ++start;
      for (std::size_t m = start; m < nt && t.m_lo_x[m] <= a.hi[0]; ++m) {
        const Index ib = t.m_order[m];
        if (overlaps_yz(a, t.m_boxes[ib])) out.push_back(swap ? IndexPair{ib, ia} : IndexPair{ia, ib});
      }
    }
  }

  std::vector<Aabb> m_boxes;
  std::vector<Index> m_order;  ///< box indices sorted on (lo.x, index)
  std::vector<double> m_lo_x;  ///< lo.x in that order
};

}  // namespace vbd
