// libFuzzer target: the JSON reader and the scene schema (parse_json, parse_scene), and
// build_scene for inputs that describe a small scene. Any input must either parse or throw
// vbd::InvalidInput with a message; a built scene's sizes must agree and every initial
// position must be finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "vbd/core/error.hpp"
#include "vbd/io/json.hpp"
#include "vbd/io/scene.hpp"

namespace {

// Build only what stays small, so each input runs in milliseconds.
bool small_enough(const vbd::SceneDescription& d) {
  long long total = 0;
  for (const auto& o : d.objects) {
    const auto& s = o.shape;
    switch (s.type) {
      case vbd::SceneShapeType::tet_box: total += 1LL * s.cells[0] * s.cells[1] * s.cells[2]; break;
      case vbd::SceneShapeType::tet_ball: total += 1LL * s.cells[0] * s.cells[0] * s.cells[0]; break;
      case vbd::SceneShapeType::cloth_grid: total += 1LL * s.cells[0] * s.cells[1]; break;
      case vbd::SceneShapeType::chain: total += s.springs; break;
      case vbd::SceneShapeType::tet_capsule:
        total += 1LL * s.cells[0] * s.cells[0] *
                 (s.cells[0] + std::llround(s.cells[0] * s.height / (2.0 * s.radius)));
        break;
      default: return false;  // no files
    }
  }
  for (const auto& c : d.colliders)
    if (c.type == vbd::SceneColliderType::mesh || c.subdivisions > 3) return false;
  return total <= 2000 && d.objects.size() <= 8;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbd;
  const std::string_view text = fuzz::as_text(data, size);
  try {
    parse_json(text, "fuzz.json");
  } catch (const InvalidInput& e) {
    fuzz::check(std::string(e.what()).rfind("fuzz.json", 0) == 0, "json error without the file name");
  }
  SceneDescription d;
  try {
    d = parse_scene(text, "fuzz.json", "/nonexistent");
  } catch (const InvalidInput& e) {
    fuzz::check(std::string(e.what()).rfind("fuzz.json", 0) == 0, "scene error without the file name");
    return 0;
  }
  if (!small_enough(d)) return 0;
  try {
    const BuiltScene<double> s = build_scene<double>(d);
    fuzz::check(s.initial_positions.size() == std::size_t(s.model.num_vertices()), "initial positions size");
    fuzz::check(s.initial_velocities.size() == std::size_t(s.model.num_vertices()), "initial velocities size");
    for (const auto& x : s.initial_positions)
      for (int k = 0; k < 3; ++k) fuzz::check(std::isfinite(x[k]), "non-finite initial position");
    for (const auto& x : s.model.rest_positions())
      for (int k = 0; k < 3; ++k) fuzz::check(std::isfinite(x[k]), "non-finite rest position");
  } catch (const InvalidInput&) {
  }
  return 0;
}
