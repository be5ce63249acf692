// libFuzzer target: a scene file all the way to the solver. The input is parsed and built as
// `vbd run` does (parse_scene, build_scene<double>), then a few steps run, with the contact
// set when the scene has one. Bounded so that each input runs in milliseconds: at most 400
// vertices, 4 steps of at most 8 sweeps. Every step must either succeed with finite
// positions and a finite (or unmeasured) residual, or report a failed status with a message;
// nothing may crash, hang or trip a sanitizer.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "vbd/core/error.hpp"
#include "vbd/io/scene.hpp"
#include "vbd/solver/solver.hpp"

namespace {

constexpr std::uint64_t MAX_VERTICES = 400;
constexpr int MAX_STEPS = 4;
constexpr int MAX_SWEEPS = 8;

bool small_enough(const vbd::SceneDescription& d) {
  for (const auto& o : d.objects)
    if (o.shape.type == vbd::SceneShapeType::tet_file ||
        o.shape.type == vbd::SceneShapeType::surface_file)
      return false;  // no files
  for (const auto& c : d.colliders)
    if (c.type == vbd::SceneColliderType::mesh || c.subdivisions > 2) return false;
  const vbd::SceneSize z = vbd::estimate_scene_size(d);
  return z.vertices <= MAX_VERTICES && d.objects.size() <= 4;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbd;
  const std::string_view text = fuzz::as_text(data, size);
  SceneDescription d;
  try {
    d = parse_scene(text, "fuzz.json", "/nonexistent");
  } catch (const InvalidInput& e) {
    fuzz::check(std::string(e.what()).rfind("fuzz.json", 0) == 0, "scene error without the file name");
    return 0;
  }
  if (!small_enough(d)) return 0;
  d.solver.iterations = std::min(d.solver.iterations, MAX_SWEEPS);
  try {
    BuiltScene<double> s = build_scene<double>(d);
    const double h = 1.0 / (s.fps * s.substeps);
    Solver<double> solver(std::move(s.model), s.settings);
    solver.set_positions(s.initial_positions);
    solver.set_velocities(s.initial_velocities);
    if (s.contacts) solver.set_contacts(s.contacts, s.ccd_interval);
    for (int k = 0; k < MAX_STEPS; ++k) {
      const StepReport r = solver.step(h);
      if (!r.ok()) {
        fuzz::check(!r.message.empty(), "a failed step without a message");
        break;
      }
      fuzz::check(!std::isnan(r.relative_residual), "status ok with a NaN residual");
      for (const auto& x : solver.positions())
        for (int c = 0; c < 3; ++c) fuzz::check(std::isfinite(x[c]), "status ok with a non-finite position");
    }
  } catch (const InvalidInput&) {
  }
  return 0;
}
