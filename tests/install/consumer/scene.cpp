// A user of vbd::scene: parses a small scene from a string, builds it and steps it; then
// writes the same text to a file and reads it back with read_scene. Exits non-zero when the
// scene is not what the text says or a step fails.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <vbd/io/scene.hpp>
#include <vbd/solver/solver.hpp>

namespace {

const char* const scene_text = R"({
  "name": "consumer_drop",
  "frames": 3,
  "fps": 60,
  "objects": [
    { "name": "box",
      "shape": { "type": "tet_box", "cells": [2, 2, 2], "size": [0.2, 0.2, 0.2] },
      "material": { "youngs_modulus": 1e5, "density": 500 },
      "transform": { "translation": [0, 1, 0] } }
  ]
})";

}  // namespace

int main() {
  using namespace vbd;
  const SceneDescription d = parse_scene(scene_text, "consumer_drop.json");
  if (d.name != "consumer_drop" || d.frames != 3 || d.objects.size() != 1) return 1;
  BuiltScene<double> scene = build_scene<double>(d);
  if (scene.objects.size() != 1 || scene.model.num_vertices() != 27) return 2;
  const double y0 = scene.initial_positions[0][1];
  Solver<double> solver(std::move(scene.model), scene.settings);
  for (int k = 0; k < scene.frames; ++k)
    if (!solver.step(1.0 / scene.fps).ok()) return 3;
  const double y1 = solver.positions()[0][1];
  if (!(y1 < y0)) return 4;

  const std::filesystem::path file = std::filesystem::current_path() / "consumer_drop.json";
  std::ofstream(file) << scene_text;
  const SceneDescription from_file = read_scene(file);
  if (from_file.objects.size() != 1 || from_file.name != d.name) return 5;
  std::printf("scene %s: %d frames, vertex 0 y %.4f -> %.4f\n", d.name.c_str(), scene.frames, y0, y1);
  return 0;
}
