/// \file
/// Brute-force broad phase: every pair of boxes is tested. O(n m); the reference the other
/// implementations are tested against, and fine for a few hundred primitives.
#pragma once

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "vbd/broad_phase/broad_phase.hpp"
#include "vbd/core/error.hpp"

namespace vbd {

namespace detail {

/// A box with a non-finite coordinate becomes the empty box [+inf, -inf], which overlaps
/// nothing (and sorts last on lo.x).
inline Aabb sanitized_box(const Aabb& b) {
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(b.lo[k]) || !std::isfinite(b.hi[k])) {
      const double inf = HUGE_VAL;
      return Aabb{{{inf, inf, inf}}, {{-inf, -inf, -inf}}};
    }
  return b;
}

}  // namespace detail

/// BroadPhaseKind::brute_force: tests every pair of boxes; pairs_with only against another
/// BruteForceBroadPhase.
class BruteForceBroadPhase final : public BroadPhase {
 public:
  BroadPhaseKind kind() const override { return BroadPhaseKind::brute_force; }

  void set_boxes(std::span<const Aabb> boxes) override {
    m_boxes.resize(boxes.size());
    for (std::size_t i = 0; i < boxes.size(); ++i) m_boxes[i] = detail::sanitized_box(boxes[i]);
  }
  std::size_t size() const override { return m_boxes.size(); }
  /// The stored boxes (a non-finite one as the empty box); valid until the next set_boxes.
  std::span<const Aabb> boxes() const { return m_boxes; }

  void self_pairs(std::vector<IndexPair>& out) const override {
    const std::size_t n = m_boxes.size();
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j)
        if (overlaps(m_boxes[i], m_boxes[j])) out.push_back({Index(i), Index(j)});
  }

  void pairs_with(const BroadPhase& other, std::vector<IndexPair>& out) const override {
    const auto* o = dynamic_cast<const BruteForceBroadPhase*>(&other);
    if (!o) throw InvalidInput("BruteForceBroadPhase::pairs_with: the other set is not brute_force");
    for (std::size_t i = 0; i < m_boxes.size(); ++i)
      for (std::size_t j = 0; j < o->m_boxes.size(); ++j)
        if (overlaps(m_boxes[i], o->m_boxes[j])) out.push_back({Index(i), Index(j)});
  }

 private:
  std::vector<Aabb> m_boxes;
};

}  // namespace vbd
