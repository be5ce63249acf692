#include "render.hpp"

#include "vbd_cli/cli.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>

#include "vbd/core/error.hpp"
#include "vbd/core/printable.hpp"
#include "vbd/io/surface_io.hpp"

namespace vbd::app {
namespace {

// A PNG through a temporary file and a rename: never a partial picture.
void write_png_atomically(const std::filesystem::path& path, const io::RgbImage& img) {
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    io::write_png(tmp.string(), img.width, img.height, img.rgb);
  });
}

constexpr double INF = std::numeric_limits<double>::infinity();

Vec3d unit(const Vec3d& v) {
  const double n = norm(v);
  return n > 0 ? (1.0 / n) * v : v;
}

// ---- rasterizer -----------------------------------------------------------------------------

struct Frame {
  int w = 0, h = 0;
  std::vector<float> depth;          // view-space depth, INF: nothing
  std::vector<std::uint8_t> floor;   // 1 where the floor is the visible surface
  std::vector<std::uint8_t> shadow;  // 1 where a floor sample is in shadow
  std::vector<std::array<float, 3>> color;
};

struct Projected {
  double sx, sy, z;  // pixel coordinates (samples) and view depth
};

struct View {
  const Camera& cam;
  double fx, fy, cx, cy;  // sample-space focal lengths and center
  Projected project(const Vec3d& p) const {
    const Vec3d d = p - cam.eye;
    const double z = dot(d, cam.forward);
    return {cx + fx * dot(d, cam.right) / z, cy - fy * dot(d, cam.up) / z, z};
  }
};

std::array<float, 3> sky(double v) {  // v in [0, 1], 0 at the top
  const double t = std::clamp(v, 0.0, 1.0);
  return {float(0.80 + 0.12 * t), float(0.86 + 0.09 * t), float(0.95 + 0.03 * t)};
}

double nice_step(double target) {
  const double k = std::floor(std::log10(target));
  const double base = std::pow(10.0, k);
  const double m = target / base;
  return base * (m < 1.5 ? 1.0 : m < 3.5 ? 2.0 : m < 7.5 ? 5.0 : 10.0);
}

void draw_floor(Frame& f, const View& v) {
  const Camera& c = v.cam;
  const double step = nice_step(c.scale / 2.5);
  for (int y = 0; y < f.h; ++y)
    for (int x = 0; x < f.w; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(f.w) + std::size_t(x);
      const double a = (x + 0.5 - v.cx) / v.fx;
      const double b = -(y + 0.5 - v.cy) / v.fy;
      const Vec3d dir = c.forward + a * c.right + b * c.up;
      f.color[i] = sky(double(y) / f.h);
      if (!c.floor || dir[1] >= 0 || c.eye[1] <= c.floor_y) continue;
      const double t = (c.floor_y - c.eye[1]) / dir[1];
      const Vec3d hit = c.eye + t * dir;
      const bool odd = (static_cast<long long>(std::floor(hit[0] / step)) +
                        static_cast<long long>(std::floor(hit[2] / step))) & 1;
      const double shade = odd ? 0.74 : 0.84;
      const double dist = norm(hit - c.eye);
      const double fade = std::exp(-dist / (12.0 * c.scale));
      const auto bg = sky(1.0);
      for (int k = 0; k < 3; ++k)
        f.color[i][std::size_t(k)] = float(fade * shade + (1 - fade) * bg[std::size_t(k)]);
      f.depth[i] = float(t);  // dir·forward = 1: t is the view depth
      f.floor[i] = 1;
    }
}

template <typename Fn>
void raster_triangle(const Frame& f, const Projected& a, const Projected& b, const Projected& c,
                     Fn&& fn) {
  const double area = (b.sx - a.sx) * (c.sy - a.sy) - (b.sy - a.sy) * (c.sx - a.sx);
  if (std::abs(area) < 1e-12) return;
  const int x0 = std::max(0, int(std::floor(std::min({a.sx, b.sx, c.sx}))));
  const int x1 = std::min(f.w - 1, int(std::ceil(std::max({a.sx, b.sx, c.sx}))));
  const int y0 = std::max(0, int(std::floor(std::min({a.sy, b.sy, c.sy}))));
  const int y1 = std::min(f.h - 1, int(std::ceil(std::max({a.sy, b.sy, c.sy}))));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double px = x + 0.5, py = y + 0.5;
      const double w0 = ((b.sx - px) * (c.sy - py) - (b.sy - py) * (c.sx - px)) / area;
      const double w1 = ((c.sx - px) * (a.sy - py) - (c.sy - py) * (a.sx - px)) / area;
      const double w2 = 1.0 - w0 - w1;
      if (w0 < 0 || w1 < 0 || w2 < 0) continue;
      fn(std::size_t(y) * std::size_t(f.w) + std::size_t(x), w0, w1, w2);
    }
}

std::vector<Vec3d> vertex_normals(const RenderMesh& m) {
  std::vector<Vec3d> n(m.x.size(), Vec3d::zero());
  for (const auto& t : m.triangles) {
    const Vec3d fn = cross(m.x[t[1]] - m.x[t[0]], m.x[t[2]] - m.x[t[0]]);
    for (Index v : t) n[v] += fn;
  }
  for (auto& v : n) v = unit(v);
  return n;
}

void draw_mesh(Frame& f, const View& v, const RenderMesh& m, int samples) {
  const Camera& c = v.cam;
  const double near = 1e-6 * c.scale;
  std::vector<Projected> p(m.x.size());
  for (std::size_t i = 0; i < m.x.size(); ++i) p[i] = v.project(m.x[i]);
  const std::vector<Vec3d> n = vertex_normals(m);
  const Vec3d& LIGHT = c.light;
  const Vec3d half = unit(LIGHT - c.forward);
  const std::array<double, 3> back{{0.62, 0.70, 0.88}};  // the other side of open surfaces

  // Shadows: each triangle pushed along the light onto the floor.
  if (c.floor) {
    for (const auto& t : m.triangles) {
      std::array<Projected, 3> q;
      bool ok = true;
      for (int k = 0; k < 3; ++k) {
        const Vec3d& x = m.x[t[std::size_t(k)]];
        const double lift = std::max(0.0, x[1] - c.floor_y);
        Vec3d on_floor = x - (lift / LIGHT[1]) * LIGHT;
        on_floor[1] = c.floor_y;
        q[std::size_t(k)] = v.project(on_floor);
        ok = ok && q[std::size_t(k)].z > near;
      }
      if (!ok) continue;
      raster_triangle(f, q[0], q[1], q[2], [&](std::size_t i, double, double, double) {
        if (f.floor[i]) f.shadow[i] = 1;
      });
    }
  }

  for (const auto& t : m.triangles) {
    const Projected &a = p[t[0]], &b = p[t[1]], &cc = p[t[2]];
    if (a.z <= near || b.z <= near || cc.z <= near) continue;
    const Vec3d face = unit(cross(m.x[t[1]] - m.x[t[0]], m.x[t[2]] - m.x[t[0]]));
    // Smooth shading except across creases (a cube's edges): corners whose vertex normal is
    // more than ~37 degrees off the face use the face normal.
    std::array<Vec3d, 3> cn;
    for (int k = 0; k < 3; ++k) {
      const Vec3d& vn = n[t[std::size_t(k)]];
      cn[std::size_t(k)] = dot(vn, face) > 0.8 ? vn : face;
    }
    raster_triangle(f, a, b, cc, [&](std::size_t i, double w0, double w1, double w2) {
      // Perspective-correct depth: 1/z is linear in screen space.
      const double inv = w0 / a.z + w1 / b.z + w2 / cc.z;
      const double z = 1.0 / inv;
      if (z >= f.depth[i]) return;
      const double q0 = w0 / a.z * z, q1 = w1 / b.z * z, q2 = w2 / cc.z * z;
      Vec3d nn = unit(q0 * cn[0] + q1 * cn[1] + q2 * cn[2]);
      if (norm(nn) == 0) nn = face;
      const Vec3d pos = q0 * m.x[t[0]] + q1 * m.x[t[1]] + q2 * m.x[t[2]];
      bool front = dot(face, pos - c.eye) < 0;
      if (!front) nn = -1.0 * nn;
      if (dot(nn, pos - c.eye) > 0) nn = -1.0 * nn;  // smooth normal turned away: face the eye
      const double diffuse = std::max(0.0, dot(nn, LIGHT));
      const double spec = std::pow(std::max(0.0, dot(nn, half)), 40.0);
      const double fill = 0.5 + 0.5 * nn[1];  // sky light from above
      const double head = std::max(0.0, -dot(nn, c.forward));  // a dim light at the camera
      const double light = 0.20 + 0.08 * fill + 0.42 * diffuse + 0.45 * head;
      const auto& base = front ? m.color : back;
      for (int k = 0; k < 3; ++k)
        f.color[i][std::size_t(k)] =
            float(std::min(1.0, base[std::size_t(k)] * light + 0.15 * spec));
      f.depth[i] = float(z);
      f.floor[i] = 0;
    });
  }

  // Lines: discs of about 2 output pixels along each segment, depth tested.
  const double radius = 1.0 * samples + 0.5;
  const std::array<float, 3> ink{{0.12f, 0.22f, 0.40f}};
  for (const auto& l : m.lines) {
    const Projected &a = p[l[0]], &b = p[l[1]];
    if (a.z <= near || b.z <= near) continue;
    const double len = std::hypot(b.sx - a.sx, b.sy - a.sy);
    const int steps = std::max(1, int(std::ceil(len / 0.5)));
    for (int s = 0; s <= steps; ++s) {
      const double t = double(s) / steps;
      const double sx = a.sx + t * (b.sx - a.sx), sy = a.sy + t * (b.sy - a.sy);
      const double z = 1.0 / ((1 - t) / a.z + t / b.z);
      for (int y = int(sy - radius); y <= int(sy + radius); ++y)
        for (int x = int(sx - radius); x <= int(sx + radius); ++x) {
          if (x < 0 || y < 0 || x >= f.w || y >= f.h) continue;
          if ((x + 0.5 - sx) * (x + 0.5 - sx) + (y + 0.5 - sy) * (y + 0.5 - sy) > radius * radius)
            continue;
          const std::size_t i = std::size_t(y) * std::size_t(f.w) + std::size_t(x);
          if (z > f.depth[i] + 1e-3 * c.scale) continue;
          f.color[i] = ink;
          f.depth[i] = float(z);
          f.floor[i] = 0;
        }
    }
  }
}

// Camera-space extents of the points for a camera at distance `dist` from `center`.
void fit(const std::vector<Vec3d>& pts, const Vec3d& center, const Vec3d& back, const Vec3d& right,
         const Vec3d& up, double tx, double ty, double& dist, double& shift_x, double& shift_y) {
  // The smallest distance along `back` at which every point is inside the frustum.
  dist = 0;
  for (const Vec3d& p : pts) {
    const Vec3d d = p - center;
    const double q = dot(d, back);  // towards the camera
    dist = std::max({dist, std::abs(dot(d, right)) / tx + q, std::abs(dot(d, up)) / ty + q});
  }
  // The picture's center of the points at that distance, as an offset to re-aim by.
  double lo_x = INF, hi_x = -INF, lo_y = INF, hi_y = -INF;
  for (const Vec3d& p : pts) {
    const Vec3d d = p - center;
    const double z = dist - dot(d, back);
    if (z <= 0) continue;
    lo_x = std::min(lo_x, dot(d, right) / z);
    hi_x = std::max(hi_x, dot(d, right) / z);
    lo_y = std::min(lo_y, dot(d, up) / z);
    hi_y = std::max(hi_y, dot(d, up) / z);
  }
  shift_x = lo_x < hi_x ? 0.5 * (lo_x + hi_x) * dist : 0.0;
  shift_y = lo_y < hi_y ? 0.5 * (lo_y + hi_y) * dist : 0.0;
}

bool is_frame_file(const std::filesystem::path& p, std::string_view stem_prefix) {
  const std::string name = p.filename().string();
  const std::string ext = p.extension().string();
  return name.starts_with(stem_prefix) && (ext == ".obj" || ext == ".ply" || ext == ".vtu");
}

std::vector<std::filesystem::path> files_with_prefix(const std::filesystem::path& dir,
                                                     std::string_view prefix) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.is_regular_file() && is_frame_file(e.path(), prefix)) out.push_back(e.path());
  if (ec) throw InvalidInput(dir.string() + ": cannot list directory: " + ec.message());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

RenderMesh load_render_mesh(const std::filesystem::path& path) {
  FrameMesh frame = read_frame_mesh(path);  // the library's frame readers (vbd/io/surface_io.hpp)
  RenderMesh m;
  m.x = std::move(frame.X);
  m.triangles = std::move(frame.tris);
  m.lines = std::move(frame.lines);
  return m;
}

Camera frame_camera(std::span<const RenderMesh* const> meshes, const RenderOptions& o) {
  // Points to fit: at most ~20 000 of all vertices (every k-th).
  std::size_t total = 0;
  for (const RenderMesh* m : meshes) total += m->x.size();
  const std::size_t stride = std::max<std::size_t>(1, total / 20000);
  std::vector<Vec3d> pts;
  Vec3d lo{{INF, INF, INF}}, hi{{-INF, -INF, -INF}};
  std::size_t k = 0;
  for (const RenderMesh* m : meshes)
    for (const Vec3d& x : m->x) {
      for (int d = 0; d < 3; ++d) {
        lo[d] = std::min(lo[d], x[d]);
        hi[d] = std::max(hi[d], x[d]);
      }
      if (k++ % stride == 0) pts.push_back(x);
    }
  if (pts.empty()) {  // nothing to frame: a unit box at the origin
    lo = Vec3d{{-0.5, 0, -0.5}};
    hi = Vec3d{{0.5, 1, 0.5}};
    pts = {lo, hi};
  }
  Camera c;
  c.floor = o.floor;
  c.floor_y = o.floor_y ? *o.floor_y : lo[1];
  if (o.floor && c.floor_y < lo[1]) {  // a floor below the objects: keep their contact area in view
    pts.push_back(Vec3d{{lo[0], c.floor_y, 0.5 * (lo[2] + hi[2])}});
    pts.push_back(Vec3d{{hi[0], c.floor_y, 0.5 * (lo[2] + hi[2])}});
    lo[1] = c.floor_y;
  }
  const Vec3d center = 0.5 * (lo + hi);
  c.scale = std::max(1e-9, 0.5 * norm(hi - lo));
  const Vec3d back = unit(norm(o.view) > 0 ? o.view : Vec3d{{0, 0, 1}});
  c.forward = -1.0 * back;
  Vec3d up_hint{{0, 1, 0}};
  if (std::abs(dot(up_hint, back)) > 0.999) up_hint = Vec3d{{0, 0, -1}};
  c.right = unit(cross(c.forward, up_hint));
  c.up = cross(c.right, c.forward);
  // Key light above and a little to the side of the camera, so the visible sides are lit
  // and shadows fall behind the objects.
  Vec3d level{{back[0], 0.0, back[2]}};
  level = norm(level) > 1e-6 ? unit(level) : Vec3d{{0, 0, 1}};
  c.light = unit(0.8 * level + Vec3d{{0, 0.9, 0}} - 0.35 * c.right);
  c.tan_half_y = std::tan(0.5 * o.fov_deg * 3.14159265358979323846 / 180.0);
  c.tan_half_x = c.tan_half_y * double(o.width) / double(o.height);
  // A margin of ~6 % around the objects.
  const double tx = 0.94 * c.tan_half_x, ty = 0.94 * c.tan_half_y;
  Vec3d aim = center;
  double dist = 0, sx = 0, sy = 0;
  for (int pass = 0; pass < 3; ++pass) {
    fit(pts, aim, back, c.right, c.up, tx, ty, dist, sx, sy);
    aim = aim + sx * c.right + sy * c.up;
  }
  fit(pts, aim, back, c.right, c.up, tx, ty, dist, sx, sy);
  dist = std::max(dist, 1e-3 * c.scale);
  c.eye = aim + dist * back;
  return c;
}

io::RgbImage render_image(std::span<const RenderMesh* const> meshes, const Camera& cam,
                          const RenderOptions& o) {
  const int s = std::clamp(o.supersample, 1, 8);
  Frame f;
  f.w = o.width * s;
  f.h = o.height * s;
  const std::size_t n = std::size_t(f.w) * std::size_t(f.h);
  f.depth.assign(n, std::numeric_limits<float>::infinity());
  f.floor.assign(n, 0);
  f.shadow.assign(n, 0);
  f.color.assign(n, {0, 0, 0});
  const View v{cam, 0.5 * f.w / cam.tan_half_x, 0.5 * f.h / cam.tan_half_y, 0.5 * f.w, 0.5 * f.h};
  draw_floor(f, v);
  for (const RenderMesh* m : meshes) draw_mesh(f, v, *m, s);
  for (std::size_t i = 0; i < n; ++i)
    if (f.floor[i] && f.shadow[i])
      for (auto& ch : f.color[i]) ch *= 0.62f;

  io::RgbImage img;
  img.width = o.width;
  img.height = o.height;
  img.rgb.resize(std::size_t(o.width) * std::size_t(o.height) * 3);
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x)
      for (int k = 0; k < 3; ++k) {
        double sum = 0;
        for (int dy = 0; dy < s; ++dy)
          for (int dx = 0; dx < s; ++dx)
            sum += f.color[std::size_t(y * s + dy) * std::size_t(f.w) + std::size_t(x * s + dx)]
                          [std::size_t(k)];
        const double c = std::clamp(sum / (s * s), 0.0, 1.0);
        img.rgb[(std::size_t(y) * std::size_t(o.width) + std::size_t(x)) * 3 + std::size_t(k)] =
            static_cast<std::uint8_t>(std::lround(255.0 * c));
      }
  return img;
}

void add_render_options(CLI::App& cmd, RenderCommand& c) {
  RenderOptions& o = c.options;
  cmd.footer(
      "Usage:\n"
      "  vbd render FRAME.obj|FRAME.ply|FRAME.vtu [-o OUT.png] [options]\n"
      "      one picture (default OUT: the frame's name with .png); for a frame_* file,\n"
      "      the collider_* files next to it are drawn too\n"
      "  vbd render DIR [--every N] [-o OUTDIR] [options]\n"
      "      every N-th DIR/frame_*.obj|ply|vtu to OUTDIR/frame_*.png (default OUTDIR: DIR),\n"
      "      with one camera for all; DIR/collider_*.obj|ply are drawn in each");
  cmd.add_option("input", c.input, "a frame file (.obj, .ply, .vtu) or a run directory")
      ->type_name("FRAME|DIR")->required();
  cmd.add_option("-o,--out", c.out, "output file (one frame) or directory (DIR)")->type_name("PATH");
  cmd.add_option("--every", c.every, "render frames 0, N, 2N, ... of DIR (default 1)")
      ->type_name("N")->check(CLI::Range(1, 1'000'000));
  cmd.add_option("--width", o.width, "picture width in pixels (default 640)")
      ->type_name("W")->check(CLI::Range(16, 8192));
  cmd.add_option("--height", o.height, "picture height in pixels (default 480)")
      ->type_name("H")->check(CLI::Range(16, 8192));
  cmd.add_option_function<std::vector<double>>(
         "--view", [&o](const std::vector<double>& d) { o.view = Vec3d{{d[0], d[1], d[2]}}; },
         "direction from the scene to the camera, y up (default 0.9,0.55,1.5)")
      ->type_name("X,Y,Z")->expected(3)->delimiter(',')->check(number_in());
  cmd.add_option("--fov", o.fov_deg, "vertical field of view in degrees (default 30)")
      ->type_name("DEG")->check(number_in(1, false, 170, false));
  cmd.add_option_function<double>("--floor", [&o](const double& y) { o.floor_y = y; },
                                  "floor height (default: the lowest vertex)")
      ->type_name("Y")->check(number_in(-1e12, false, 1e12, false));
  cmd.add_flag_callback("--no-floor", [&o] { o.floor = false; }, "no floor and no shadows")
      ->disable_flag_override();
  cmd.add_option("--samples", o.supersample, "supersampling per axis (default 3)")
      ->type_name("S")->check(CLI::Range(1, 8));
  cmd.add_flag_callback("--no-colliders", [&c] { c.colliders_too = false; },
                        "do not draw the collider_* files next to the frames")
      ->disable_flag_override();
}

int render_command(const RenderCommand& c) {
  const RenderOptions& o = c.options;
  const std::string& input = c.input;
  const std::string& out = c.out;
  const int every = c.every;
  const bool colliders_too = c.colliders_too;
  if (norm(o.view) == 0) {  // a direction: CLI11 has no check of the three together
    std::fprintf(stderr, "vbd: error: --view must not be 0,0,0\nRun 'vbd render --help' for the options.\n");
    return 2;
  }

  const std::filesystem::path in(input);
  std::error_code ec;
  if (!std::filesystem::exists(in, ec)) {
    std::fprintf(stderr, "vbd: error: %s: no such file or directory\n", printable(input).c_str());
    return 1;
  }
  // Static colliders of a run directory, drawn with every frame.
  auto load_colliders = [&](const std::filesystem::path& dir) {
    std::vector<RenderMesh> out;
    if (!colliders_too) return out;
    for (const auto& p : files_with_prefix(dir, "collider_")) {
      out.push_back(load_render_mesh(p));
      out.back().color = {0.55, 0.62, 0.72};
    }
    return out;
  };
  if (!std::filesystem::is_directory(in, ec)) {
    const RenderMesh m = load_render_mesh(in);
    const std::filesystem::path parent = in.has_parent_path() ? in.parent_path() : ".";
    const std::vector<RenderMesh> colliders =
        in.filename().string().starts_with("frame_") ? load_colliders(parent)
                                                     : std::vector<RenderMesh>{};
    std::vector<const RenderMesh*> list;
    for (const auto& c : colliders) list.push_back(&c);
    list.push_back(&m);
    const Camera cam = frame_camera(list, o);
    std::filesystem::path target = out.empty() ? std::filesystem::path(in).replace_extension(".png")
                                               : std::filesystem::path(out);
    const io::RgbImage img = render_image(list, cam, o);
    write_png_atomically(target, img);
    std::printf("rendered %s -> %s (%dx%d, %zu triangles, %zu lines)\n", printable(input).c_str(),
                printable(target.string()).c_str(), img.width, img.height, m.triangles.size(), m.lines.size());
    return 0;
  }

  const auto all = files_with_prefix(in, "frame_");
  if (all.empty()) {
    std::fprintf(stderr, "vbd: error: %s: no frame_*.obj, frame_*.ply or frame_*.vtu files\n", printable(input).c_str());
    return 1;
  }
  const std::vector<RenderMesh> colliders = load_colliders(in);
  std::vector<RenderMesh> frames;
  std::vector<std::filesystem::path> names;
  for (std::size_t k = 0; k < all.size(); k += std::size_t(every)) {
    frames.push_back(load_render_mesh(all[k]));
    names.push_back(all[k]);
  }
  std::vector<const RenderMesh*> fit_list;
  for (const auto& c : colliders) fit_list.push_back(&c);
  for (const auto& m : frames) fit_list.push_back(&m);
  const Camera cam = frame_camera(fit_list, o);
  const std::filesystem::path out_dir = out.empty() ? in : std::filesystem::path(out);
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "vbd: error: cannot create directory %s: %s\n", printable(out_dir.string()).c_str(),
                 ec.message().c_str());
    return 1;
  }
  for (std::size_t k = 0; k < frames.size(); ++k) {
    std::vector<const RenderMesh*> list;
    for (const auto& c : colliders) list.push_back(&c);
    list.push_back(&frames[k]);
    const io::RgbImage img = render_image(list, cam, o);
    const auto target = out_dir / std::filesystem::path(names[k].filename()).replace_extension(".png");
    write_png_atomically(target, img);
  }
  std::printf("rendered %zu of %zu frames (every %d) to %s (%dx%d)\n", frames.size(), all.size(),
              every, printable(out_dir.string()).c_str(), o.width, o.height);
  return 0;
}

RunRenderer::RunRenderer(std::filesystem::path dir, int every, std::optional<double> floor_y,
                         std::span<const TriMesh> colliders, int frame_count)
    : m_dir(std::move(dir)),
      m_every(every),
      m_floor_y(floor_y),
      m_digits(std::max(4, int(std::to_string(std::max(0, frame_count - 1)).size()))) {
  for (const TriMesh& t : colliders) {
    RenderMesh m;
    m.x = t.X;
    m.triangles = t.tris;
    m.color = {0.55, 0.62, 0.72};
    m_colliders.push_back(std::move(m));
  }
  m_options.floor_y = floor_y;
}

template <typename Real>
void RunRenderer::render(int frame, std::span<const Vec3T<Real>> x, const OutputTopology& t) {
  RenderMesh m;
  m.x.reserve(t.vertices.size());
  for (Index v : t.vertices) m.x.push_back(cast<double>(x[v]));
  m.triangles = t.triangles;
  m.lines = t.lines;
  std::vector<const RenderMesh*> list;
  for (const auto& c : m_colliders) list.push_back(&c);
  list.push_back(&m);
  if (!m_camera) m_camera = frame_camera(list, m_options);
  const io::RgbImage img = render_image(list, *m_camera, m_options);
  char name[64];
  std::snprintf(name, sizeof name, "frame_%0*d.png", m_digits, frame);
  try {
    write_png_atomically(m_dir / name, img);
  } catch (const InvalidInput& e) {
    throw OutputError(e.what());
  }
  ++m_written;
}

template void RunRenderer::render<float>(int, std::span<const Vec3f>, const OutputTopology&);
template void RunRenderer::render<double>(int, std::span<const Vec3d>, const OutputTopology&);

}  // namespace vbd::app
