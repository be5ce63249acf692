// `vbd render`: PNG pictures of frame files with a small software rasterizer (z-buffer,
// Lambert + ambient + a little specular shading, two-sided surfaces, a checkered floor with
// the objects' shadows, a sky gradient, supersampled edges), framed automatically.
//
//   vbd render FRAME.obj|.ply [-o OUT.png] [options]
//   vbd render DIR [--every N] [-o OUTDIR] [options]   DIR/frame_*.{obj,ply} -> frame_*.png
//
// Static collider files DIR/collider_*.{obj,ply} (written by `vbd run --out DIR`) are drawn
// with the frames (also with a single frame_* file). One camera serves all frames of a
// directory (framed on all of them).
#pragma once

#include <array>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mesh_output.hpp"
#include "vbd/core/types.hpp"
#include "vbd/mesh/mesh.hpp"
#include "vbd_png/png.hpp"

namespace CLI {
class App;
}

namespace vbd::app {

struct RenderOptions {
  int width = 640;
  int height = 480;
  Vec3d view{{0.9, 0.55, 1.5}};       // direction from the scene towards the camera (y up)
  double fov_deg = 30.0;              // vertical field of view
  bool floor = true;                  // draw a floor (and shadows on it)
  std::optional<double> floor_y;      // floor height; unset: the lowest vertex
  int supersample = 3;                // samples per pixel along each axis
};

// What is drawn: positions, triangles (two-sided) and line segments, one color.
struct RenderMesh {
  std::vector<Vec3d> x;
  std::vector<std::array<Index, 3>> triangles;
  std::vector<std::array<Index, 2>> lines;
  std::array<double, 3> color{{0.90, 0.50, 0.22}};
};

// Reads an OBJ (v, f, l) or ASCII PLY (vertex x y z, face vertex_indices, edge vertex1
// vertex2) frame file; other PLY files go through vbd::load_surface_mesh. InvalidInput
// naming the file (and line) on errors.
RenderMesh load_render_mesh(const std::filesystem::path& path);

// A fixed camera: built from the meshes that should fit into the picture.
struct Camera {
  Vec3d eye, forward, right, up;
  Vec3d light;  // unit, towards the key light (y > 0)
  double tan_half_y = 0.0, tan_half_x = 0.0;
  double floor_y = 0.0;
  bool floor = true;
  double scale = 1.0;  // scene size (bounding radius), for the floor pattern and fade
};
Camera frame_camera(std::span<const RenderMesh* const> meshes, const RenderOptions& options);

// Renders the meshes seen by `camera`: width·height RGB, top row first.
io::RgbImage render_image(std::span<const RenderMesh* const> meshes, const Camera& camera,
                          const RenderOptions& options);

// What `vbd render` draws, and how.
struct RenderCommand {
  RenderOptions options;
  std::string input;  // a frame file or a run directory
  std::string out;    // -o: the picture, or the pictures' directory; empty: next to the input
  int every = 1;      // every N-th frame of a directory
  bool colliders_too = true;
};

// Declares `vbd render`'s positional and options on `cmd` (CLI11), bound to `c`.
void add_render_options(CLI::App& cmd, RenderCommand& c);

// Draws what `c` names; returns the exit code. Errors are reported on stderr.
int render_command(const RenderCommand& c);

// Pictures written while `vbd run` simulates (--render-every): the camera is framed on the
// first state (with the floor plane, if the scene has one) and kept for the whole run.
class RunRenderer {
 public:
  RunRenderer(std::filesystem::path dir, int every, std::optional<double> floor_y,
              std::span<const TriMesh> colliders, int frame_count);
  bool due(int frame) const { return m_every > 0 && frame % m_every == 0; }
  // x: all model vertices; topology: what the frame shows (as in the frame files).
  template <typename Real>
  void render(int frame, std::span<const Vec3T<Real>> x, const OutputTopology& topology);
  int written() const { return m_written; }

 private:
  std::filesystem::path m_dir;
  int m_every;
  std::optional<double> m_floor_y;
  std::vector<RenderMesh> m_colliders;
  int m_digits;
  std::optional<Camera> m_camera;
  RenderOptions m_options;
  int m_written = 0;
};

}  // namespace vbd::app
