// Broad phase on FCL's dynamic AABB tree (fcl::DynamicAABBTreeCollisionManager<double>).
//
// Only the tree is used: every primitive is a CollisionObject whose world AABB is written
// directly (a shared placeholder geometry is never evaluated), and the manager's collide()
// callbacks record the overlapping leaf pairs without any narrow phase. When the box count is
// unchanged, set_boxes() rewrites the leaves' boxes and calls manager.update(), which refits
// the tree bottom up and rebalances it incrementally, instead of building a new one.
//
// Hostile boxes: FCL's tree adds and multiplies box extents (volumes, merge costs), so a
// non-finite box or one with coordinates near the double range makes it compute NaN costs and
// corrupt the tree (a crash in HierarchyTree::bottomup). Non-finite boxes are left out of the
// tree (they overlap nothing, as in the other broad phases), and finite coordinates are
// clamped to +-MAX_COORD: clamping is monotone, so every overlapping pair still overlaps
// (a pair beyond the clamp may be reported too, which a broad phase may do).
//
// FCL types stay in this file (pimpl behind vbd::BroadPhase): no public header includes FCL.
#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/sphere.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <span>
#include <vector>

#include "vbd/broad_phase/broad_phase.hpp"
#include "vbd/broad_phase/brute_force.hpp"
#include "vbd/core/error.hpp"

namespace vbd {
namespace detail {
namespace {

// A collision object whose world AABB is set from outside (CollisionObject::aabb is a
// protected member that only computeAABB() writes otherwise).
class BoxObject final : public fcl::CollisionObject<double> {
 public:
  BoxObject(const std::shared_ptr<fcl::CollisionGeometry<double>>& geometry, Index index)
      : fcl::CollisionObject<double>(geometry), m_index(index) {}
  void set_box(const Aabb& b) {
    aabb.min_ = fcl::Vector3<double>(b.lo[0], b.lo[1], b.lo[2]);
    aabb.max_ = fcl::Vector3<double>(b.hi[0], b.hi[1], b.hi[2]);
  }
  Index index() const { return m_index; }

 private:
  Index m_index;
};

constexpr double MAX_COORD = 1e30;  // (2e30)^3 and sums of such volumes stay finite

bool finite_box(const Aabb& b) {
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(b.lo[k]) || !std::isfinite(b.hi[k])) return false;
  return true;
}

Aabb clamped_box(const Aabb& b) {
  Aabb c;
  for (int k = 0; k < 3; ++k) {
    c.lo[k] = std::clamp(b.lo[k], -MAX_COORD, MAX_COORD);
    c.hi[k] = std::clamp(b.hi[k], -MAX_COORD, MAX_COORD);
  }
  return c;
}

struct PairSink {
  std::vector<IndexPair>* out;
  bool self;  // self query: order each pair as (min, max)
};

bool record_pair(fcl::CollisionObject<double>* o1, fcl::CollisionObject<double>* o2, void* data) {
  auto* sink = static_cast<PairSink*>(data);
  const Index i = static_cast<const BoxObject*>(o1)->index();
  const Index j = static_cast<const BoxObject*>(o2)->index();
  if (sink->self && j < i) sink->out->push_back({j, i});
  else sink->out->push_back({i, j});
  return false;  // never stop early
}

class FclBroadPhase final : public BroadPhase {
 public:
  FclBroadPhase()
      : m_geometry(std::make_shared<fcl::Sphere<double>>(0.0)),
        m_manager(std::make_unique<fcl::DynamicAABBTreeCollisionManager<double>>()) {}

  BroadPhaseKind kind() const override { return BroadPhaseKind::fcl; }
  std::size_t size() const override { return m_size; }

  void set_boxes(std::span<const Aabb> boxes) override {
    bool same = boxes.size() == m_size;
    for (std::size_t i = 0; same && i < boxes.size(); ++i)
      same = finite_box(boxes[i]) == (m_slot[i] >= 0);
    if (same) {
      // Refit in place (the same boxes are in the tree).
      for (std::size_t i = 0; i < boxes.size(); ++i)
        if (m_slot[i] >= 0) m_objects[std::size_t(m_slot[i])]->set_box(clamped_box(boxes[i]));
      if (!m_objects.empty()) m_manager->update();
      return;
    }
    // Rebuild: a new manager over new objects (the manager only holds raw pointers).
    m_manager = std::make_unique<fcl::DynamicAABBTreeCollisionManager<double>>();
    m_objects.clear();
    m_objects.reserve(boxes.size());
    m_size = boxes.size();
    m_slot.assign(boxes.size(), -1);
    std::vector<fcl::CollisionObject<double>*> raw;
    raw.reserve(boxes.size());
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      if (!finite_box(boxes[i])) continue;  // overlaps nothing
      m_slot[i] = Index(m_objects.size());
      auto obj = std::make_unique<BoxObject>(m_geometry, Index(i));
      obj->set_box(clamped_box(boxes[i]));
      raw.push_back(obj.get());
      m_objects.push_back(std::move(obj));
    }
    if (!raw.empty()) m_manager->registerObjects(raw);
    m_manager->setup();
  }

  void self_pairs(std::vector<IndexPair>& out) const override {
    if (m_objects.size() < 2) return;
    PairSink sink{&out, true};
    m_manager->collide(&sink, record_pair);
  }

  void pairs_with(const BroadPhase& other, std::vector<IndexPair>& out) const override {
    const auto* o = dynamic_cast<const FclBroadPhase*>(&other);
    if (!o) throw InvalidInput("FclBroadPhase::pairs_with: the other set is not fcl");
    if (m_objects.empty() || o->m_objects.empty()) return;
    PairSink sink{&out, false};
    // collide(other) calls back with (object of this manager, object of the other).
    m_manager->collide(o->m_manager.get(), &sink, record_pair);
  }

 private:
  std::shared_ptr<fcl::CollisionGeometry<double>> m_geometry;  // placeholder, never evaluated
  std::vector<std::unique_ptr<BoxObject>> m_objects;           // the finite boxes, in order
  std::vector<Index> m_slot;  // box i -> its object in m_objects, -1 when left out
  std::size_t m_size = 0;     // boxes given, left-out ones included
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManager<double>> m_manager;
};

}  // namespace

std::unique_ptr<BroadPhase> make_fcl_broad_phase() { return std::make_unique<FclBroadPhase>(); }

}  // namespace detail
}  // namespace vbd
