// JSON scene files: schema (parse_scene) and construction (build_scene). The format is
// documented in docs/scene_format.md; keep the two in step.
#include "vbd/io/scene.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <map>
#include <numbers>
#include <utility>

#include "vbd/core/error.hpp"
#include "vbd/io/json.hpp"
#include "vbd/io/surface_io.hpp"
#include "vbd/io/tet_io.hpp"
#include "vbd/mesh/builders.hpp"
#include "vbd/solver/solver.hpp"
#include "io_text.hpp"

namespace vbd {

Vec3d SceneTransform::apply(const Vec3d& x) const {
  Vec3d p{{scale[0] * x[0], scale[1] * x[1], scale[2] * x[2]}};
  for (const auto& r : rotations) {
    const double th = r.degrees * std::numbers::pi / 180.0, c = std::cos(th), s = std::sin(th);
    p = c * p + s * cross(r.axis, p) + ((1.0 - c) * dot(r.axis, p)) * r.axis;  // Rodrigues
  }
  return p + translation;
}

namespace {

// Size caps: a scene file cannot ask for more than this (hostile or mistyped counts).
constexpr long long MAX_CELLS = 2'000'000;     // tet_box cells, cloth_grid quads
constexpr int MAX_BALL_CELLS = 160;            // tet_ball cells across
constexpr int MAX_SPRINGS = 2'000'000;         // chain
constexpr int MAX_SUBDIVISIONS = 7;            // icosphere levels (327 680 triangles)
constexpr int MAX_FRAMES = 10'000'000;

// Physical ranges. Every value of a scene file lies where the solver's float and double
// arithmetic stays far from overflow and the physics stays meaningful; beyond them a step
// either overflows (E = 1e200: a NaN residual) or a body freezes or explodes silently.
constexpr double MAX_COORD = 1e9;          // m: any coordinate, translation, collider geometry
constexpr double MIN_LENGTH = 1e-9;        // m: sizes, radii, segments
constexpr double MAX_SCALE = 1e9, MIN_SCALE = 1e-9;
constexpr double MAX_MODULUS = 1e13;       // Pa: Young's modulus (diamond: 1.2e12)
constexpr double MAX_LAME = 1e15;          // Pa: λ = Eν / ((1+ν)(1−2ν)) as ν → 0.5
constexpr double MIN_DENSITY = 1e-6, MAX_DENSITY = 1e6;                // kg/m³
constexpr double MIN_AREAL_DENSITY = 1e-9, MAX_AREAL_DENSITY = 1e4;    // kg/m²
constexpr double MAX_THICKNESS = 1.0;      // m, cloth
constexpr double MAX_DAMPING = 1e3;        // s (stiffness-proportional damping)
constexpr double MAX_STIFFNESS = 1e13;     // N/m: springs, contact k_c
constexpr double MIN_VERTEX_MASS = 1e-12, MAX_VERTEX_MASS = 1e9;       // kg
constexpr double MAX_FRICTION = 10.0;      // Coulomb μ (rubber on rubber is about 1-2)
constexpr double MAX_EPS_V = 1e3;          // m/s
constexpr double MAX_CANDIDATE_MARGIN = 10.0;  // in units of the largest contact distance
constexpr double MAX_SPEED = 1e6;          // m/s (initial and animated)
constexpr double MAX_ANGULAR_SPEED = 1e6;  // rad/s
constexpr double MAX_DEGREES = 1e6;
constexpr double MAX_GRAVITY = 1e6;        // m/s², per component
constexpr double MIN_FPS = 0.1, MAX_FPS = 1e6;
constexpr double MAX_STEP = 10.0;          // s: h = 1 / (fps · substeps)
// contact.d_hat at most this fraction of the scene's extent (the diagonal of the bounding box
// of every body and collider): a contact distance as large as the scene is no contact model.
constexpr double MAX_D_HAT_FRACTION = 0.25;

struct Ctx {
  std::string name;  // the file, for messages
  std::filesystem::path base;
};

std::string join_path(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

// The shortest digits that read back as v ("0.9", not "0.90000000000000002"), in fixed
// notation for magnitudes in [1e-4, 1e16) ("1000000000", "0.001"), else the shorter form.
std::string fmt_number(double v) {
  char buf[400];
  const double a = std::fabs(v);
  const auto r = (a == 0.0 || (a >= 1e-4 && a < 1e16))
                     ? std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed)
                     : std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// Reads one JSON object of the schema: rejects unknown keys on construction and offers
// typed getters that name the key's path and location in their errors.
class ObjectReader {
 public:
  ObjectReader(const Ctx& ctx, const JsonValue& v, std::string path,
               std::initializer_list<std::string_view> allowed)
      : m_ctx(ctx), m_v(v), m_path(std::move(path)) {
    if (!v.is_object())
      fail(v.location(), m_path.empty() ? std::string("(top level)") : m_path,
           std::string("expected an object, got ") + json_type_name(v.type()));
    for (const auto& m : v.as_object()) {
      if (std::find(allowed.begin(), allowed.end(), m.key) != allowed.end()) continue;
      std::string list;
      for (auto a : allowed) list += std::string(list.empty() ? "" : ", ") + std::string(a);
      fail(m.key_location, m_path.empty() ? std::string("(top level)") : m_path,
           "unknown key \"" + m.key + "\"; expected one of: " + list);
    }
  }

  [[noreturn]] void fail(JsonLocation at, const std::string& path, const std::string& what) const {
    throw InvalidInput(json_where(m_ctx.name, at) + path + ": " + what);
  }
  [[noreturn]] void fail_key(std::string_view key, const std::string& what) const {
    const JsonValue* v = m_v.find(key);
    fail(v ? v->location() : m_v.location(), join_path(m_path, key), what);
  }

  const JsonValue* get(std::string_view key) const { return m_v.find(key); }
  bool has(std::string_view key) const { return get(key) != nullptr; }
  const std::string& path() const { return m_path; }
  std::string path_of(std::string_view key) const { return join_path(m_path, key); }
  std::string where(std::string_view key) const {
    const JsonValue* v = get(key);
    return json_where(m_ctx.name, v ? v->location() : m_v.location()) + path_of(key);
  }
  std::string where() const {
    return json_where(m_ctx.name, m_v.location()) + (m_path.empty() ? "(top level)" : m_path);
  }
  const Ctx& ctx() const { return m_ctx; }
  JsonLocation location() const { return m_v.location(); }

  const JsonValue& require(std::string_view key) const {
    const JsonValue* v = get(key);
    if (!v) fail(m_v.location(), m_path.empty() ? "(top level)" : m_path,
                 "missing required key \"" + std::string(key) + "\"");
    return *v;
  }

  void expect_type(std::string_view key, const JsonValue& v, JsonType t) const {
    if (v.type() != t)
      fail(v.location(), path_of(key),
           std::string("expected ") + json_type_name(t) + ", got " + json_type_name(v.type()));
  }

  // A number in [lo, hi] (open ends where asked); `expected` describes the range.
  double number(std::string_view key, double def, double lo, double hi, bool lo_open = false,
                bool hi_open = false, const char* expected = nullptr) const {
    const JsonValue* v = get(key);
    if (!v) return def;
    return number_value(*v, path_of(key), lo, hi, lo_open, hi_open, expected);
  }
  double number_value(const JsonValue& v, const std::string& path, double lo, double hi,
                      bool lo_open, bool hi_open, const char* expected) const {
    std::string range = expected ? std::string(expected) : range_text(lo, hi, lo_open, hi_open);
    if (!v.is_number())
      fail(v.location(), path, "expected " + range + ", got " + json_type_name(v.type()));
    const double d = v.as_number();
    const bool below = lo_open ? !(d > lo) : !(d >= lo);
    const bool above = hi_open ? !(d < hi) : !(d <= hi);
    if (!std::isfinite(d) || below || above)
      fail(v.location(), path, "expected " + range + ", got " + fmt_number(d));
    return d;
  }
  static std::string range_text(double lo, double hi, bool lo_open, bool hi_open) {
    const bool no_lo = lo == -HUGE_VAL, no_hi = hi == HUGE_VAL;
    if (no_lo && no_hi) return "a finite number";
    if (no_hi) return std::string("a number ") + (lo_open ? "> " : ">= ") + fmt_number(lo);
    if (no_lo) return std::string("a number ") + (hi_open ? "< " : "<= ") + fmt_number(hi);
    return std::string("a number in ") + (lo_open ? "(" : "[") + fmt_number(lo) + ", " +
           fmt_number(hi) + (hi_open ? ")" : "]");
  }

  long long integer_value(const JsonValue& v, const std::string& path, long long lo,
                          long long hi) const {
    const std::string range = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v.is_number())
      fail(v.location(), path, "expected " + range + ", got " + json_type_name(v.type()));
    const double d = v.as_number();
    if (!(d >= double(lo) && d <= double(hi)) || std::floor(d) != d)
      fail(v.location(), path, "expected " + range + ", got " + fmt_number(d));
    return static_cast<long long>(d);
  }
  long long integer(std::string_view key, long long def, long long lo, long long hi) const {
    const JsonValue* v = get(key);
    return v ? integer_value(*v, path_of(key), lo, hi) : def;
  }

  bool boolean(std::string_view key, bool def) const {
    const JsonValue* v = get(key);
    if (!v) return def;
    expect_type(key, *v, JsonType::boolean);
    return v->as_bool();
  }

  std::string string(std::string_view key, std::string def) const {
    const JsonValue* v = get(key);
    if (!v) return def;
    expect_type(key, *v, JsonType::string);
    return v->as_string();
  }

  // One of `choices`; returns its index (or def when the key is absent).
  int choice(std::string_view key, int def, std::initializer_list<std::string_view> choices) const {
    const JsonValue* v = get(key);
    if (!v) return def;
    std::string list;
    for (auto c : choices) list += std::string(list.empty() ? "" : ", ") + "\"" + std::string(c) + "\"";
    if (!v->is_string())
      fail(v->location(), path_of(key),
           "expected one of " + list + ", got " + json_type_name(v->type()));
    int k = 0;
    for (auto c : choices) {
      if (c == v->as_string()) return k;
      ++k;
    }
    fail(v->location(), path_of(key), "unknown value \"" + v->as_string() + "\"; expected one of " + list);
  }

  Vec3d vec3_value(const JsonValue& v, const std::string& path, double bound = MAX_COORD,
                   const char* expected = "a number in [-1e9, 1e9] (m)") const {
    if (!v.is_array() || v.as_array().size() != 3)
      fail(v.location(), path,
           std::string("expected an array of 3 numbers, got ") +
               (v.is_array() ? "an array of " + std::to_string(v.as_array().size()) : json_type_name(v.type())));
    Vec3d out{};
    for (int k = 0; k < 3; ++k)
      out[k] = number_value(v.as_array()[k], path + "[" + std::to_string(k) + "]", -bound,
                            bound, false, false, expected);
    return out;
  }
  Vec3d vec3(std::string_view key, const Vec3d& def, double bound = MAX_COORD,
             const char* expected = "a number in [-1e9, 1e9] (m)") const {
    const JsonValue* v = get(key);
    return v ? vec3_value(*v, path_of(key), bound, expected) : def;
  }
  // A non-zero vector, normalized.
  Vec3d direction(std::string_view key, const Vec3d& def) const {
    if (!has(key)) return def;
    const Vec3d d = vec3(key, def);
    const double n = norm(d);
    if (!(n > 1e-12)) fail_key(key, "expected a non-zero direction, got [0, 0, 0]");
    return (1.0 / n) * d;
  }

  const JsonValue::Array& array(std::string_view key) const {
    static const JsonValue::Array EMPTY;
    const JsonValue* v = get(key);
    if (!v) return EMPTY;
    expect_type(key, *v, JsonType::array);
    return v->as_array();
  }

 private:
  const Ctx& m_ctx;
  const JsonValue& m_v;
  std::string m_path;
};

std::filesystem::path resolve(const Ctx& ctx, const ObjectReader& r, std::string_view key) {
  const std::string p = r.string(key, "");
  if (p.empty()) r.fail_key(key, "expected a non-empty file path");
  std::filesystem::path path(p);
  if (path.is_relative()) path = ctx.base / path;
  return path;
}

// λ = Eν / ((1+ν)(1−2ν)) (the first Lamé parameter) grows without bound as ν → 0.5.
void check_lame(const ObjectReader& mr, double E, double nu) {
  const double lambda = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
  if (!(lambda <= MAX_LAME))
    mr.fail_key(mr.has("poisson_ratio") ? "poisson_ratio" : "youngs_modulus",
                "the Lame parameter lambda = E nu / ((1 + nu)(1 - 2 nu)) = " + fmt_number(lambda) +
                    " Pa, expected at most " + fmt_number(MAX_LAME) +
                    " Pa (a smaller Young's modulus or a Poisson ratio further from 0.5)");
}

// The solver's own check of its settings (vbd::validate), its message pointed at the key.
void validate_settings(const ObjectReader& sr, const SolverSettings& st) {
  try {
    validate(st, "solver");
  } catch (const InvalidInput& e) {
    // "solver.<field> = ...": the field's JSON key where the names differ.
    std::string msg = e.what();
    std::string field = msg.substr(0, msg.find(' '));
    if (field.starts_with("solver.")) field = field.substr(7);
    const std::size_t bracket = field.find('[');
    if (bracket != std::string::npos) field = field.substr(0, bracket);
    std::string key = field == "residual_tolerance" ? "tolerance" : field;
    if (key != field) msg.replace(msg.find(field), field.size(), key);
    const JsonValue* v = sr.get(key);
    throw InvalidInput(json_where(sr.ctx().name, v ? v->location() : sr.location()) + msg);
  }
}

SceneTransform read_transform(const ObjectReader& parent, std::string_view key) {
  SceneTransform t;
  const JsonValue* v = parent.get(key);
  if (!v) return t;
  ObjectReader r(parent.ctx(), *v, parent.path_of(key), {"scale", "rotations", "translation"});
  if (const JsonValue* s = r.get("scale")) {
    if (s->is_number()) {
      const double k = r.number("scale", 1.0, MIN_SCALE, MAX_SCALE);
      t.scale = {{k, k, k}};
    } else {
      t.scale = r.vec3("scale", t.scale, MAX_SCALE, "a scale factor in [1e-9, 1e9]");
      for (int d = 0; d < 3; ++d)
        if (!(t.scale[d] >= MIN_SCALE))
          r.fail_key("scale", "expected positive scale factors (a mirror would invert the elements), got " +
                                  fmt_number(t.scale[d]));
    }
  }
  const auto& rots = r.array("rotations");
  for (std::size_t k = 0; k < rots.size(); ++k) {
    ObjectReader rr(r.ctx(), rots[k], r.path_of("rotations") + "[" + std::to_string(k) + "]",
                    {"axis", "degrees"});
    rr.require("axis");
    rr.require("degrees");
    t.rotations.push_back({rr.direction("axis", {}), rr.number("degrees", 0, -MAX_DEGREES, MAX_DEGREES)});
  }
  t.translation = r.vec3("translation", t.translation);
  return t;
}

SceneSelection read_selection(const ObjectReader& parent, const JsonValue& v, const std::string& path,
                              bool animated, std::function<void(const ObjectReader&)> more = {}) {
  const ObjectReader r =
      animated ? ObjectReader(parent.ctx(), v, path,
                              {"vertices", "box", "linear_velocity", "angular_velocity", "axis", "pivot"})
               : ObjectReader(parent.ctx(), v, path, {"vertices", "box"});
  SceneSelection s;
  s.where = r.where();
  const auto& idx = r.array("vertices");
  for (std::size_t k = 0; k < idx.size(); ++k)
    s.vertices.push_back(Index(r.integer_value(idx[k], r.path_of("vertices") + "[" + std::to_string(k) + "]",
                                               0, 2'147'483'646)));
  if (const JsonValue* b = r.get("box")) {
    ObjectReader br(r.ctx(), *b, r.path_of("box"), {"min", "max"});
    br.require("min");
    br.require("max");
    const Vec3d lo = br.vec3("min", {}), hi = br.vec3("max", {});
    for (int d = 0; d < 3; ++d)
      if (lo[d] > hi[d]) br.fail_key("max", "expected max >= min in every coordinate");
    s.box = std::array<Vec3d, 2>{lo, hi};
  }
  if (idx.empty() && !s.box)
    r.fail(v.location(), path, "expected \"vertices\" (mesh indices) or \"box\" ({\"min\", \"max\"})");
  if (more) more(r);
  return s;
}

SceneShape read_shape(const ObjectReader& parent, SceneObjectKind& kind) {
  const JsonValue& v = parent.require("shape");
  const std::string path = parent.path_of("shape");
  if (!v.is_object())
    parent.fail(v.location(), path, std::string("expected an object, got ") + json_type_name(v.type()));
  // The type decides which keys are allowed.
  ObjectReader peek(parent.ctx(), v, path,
                    {"type", "cells", "size", "radius", "height", "springs", "segment", "direction",
                     "path"});
  peek.require("type");
  const int type = peek.choice("type", 0, {"tet_box", "tet_ball", "tet_file", "cloth_grid", "surface_file", "chain",
                                          "tet_capsule"});
  SceneShape s;
  s.type = SceneShapeType(type);
  auto cells = [&](const ObjectReader& r, int n, int cap) {
    const auto& a = r.array("cells");
    if (int(a.size()) != n)
      r.fail_key("cells", "expected an array of " + std::to_string(n) + " integers, got " +
                              std::to_string(a.size()) + " entries");
    long long total = 1;
    for (int k = 0; k < n; ++k) {
      s.cells[k] = int(r.integer_value(a[k], r.path_of("cells") + "[" + std::to_string(k) + "]", 1, cap));
      total *= s.cells[k];
    }
    if (total > MAX_CELLS)
      r.fail_key("cells", std::to_string(total) + " cells, more than the limit of " + std::to_string(MAX_CELLS));
  };
  switch (s.type) {
    case SceneShapeType::tet_box: {
      kind = SceneObjectKind::solid;
      ObjectReader r(parent.ctx(), v, path, {"type", "cells", "size"});
      r.require("cells");
      cells(r, 3, 1000);
      s.size = r.vec3("size", s.size);
      for (int k = 0; k < 3; ++k)
        if (!(s.size[k] >= MIN_LENGTH)) r.fail_key("size", "expected positive lengths, got " + fmt_number(s.size[k]));
      break;
    }
    case SceneShapeType::tet_ball: {
      kind = SceneObjectKind::solid;
      ObjectReader r(parent.ctx(), v, path, {"type", "cells", "radius"});
      s.cells[0] = int(r.integer("cells", 8, 1, MAX_BALL_CELLS));
      s.radius = r.number("radius", 0.5, MIN_LENGTH, MAX_COORD);
      break;
    }
    case SceneShapeType::tet_capsule: {
      kind = SceneObjectKind::solid;
      ObjectReader r(parent.ctx(), v, path, {"type", "cells", "radius", "height"});
      s.cells[0] = int(r.integer("cells", 8, 2, MAX_BALL_CELLS));
      if (s.cells[0] % 2 != 0)
        r.fail_key("cells", "expected an even number of cells across, got " + std::to_string(s.cells[0]));
      s.radius = r.number("radius", 0.25, MIN_LENGTH, MAX_COORD);
      s.height = r.number("height", 1.0, 0.0, MAX_COORD);
      // n across, n / 2 per cap, about n·height / (2·radius) along the cylinder; at most as
      // many cells as the largest ball
      const long long axis = tet_capsule_axis_cells(s.radius, s.height, s.cells[0]);
      const long long n = s.cells[0], limit = 1LL * MAX_BALL_CELLS * MAX_BALL_CELLS * MAX_BALL_CELLS;
      if (axis < 0 || n * n * axis > limit)
        r.fail_key("height", "height / radius = " + fmt_number(s.height / s.radius) + " at " +
                                 std::to_string(n) + " cells across needs more than " +
                                 std::to_string(limit) + " cells");
      break;
    }
    case SceneShapeType::cloth_grid: {
      kind = SceneObjectKind::cloth;
      ObjectReader r(parent.ctx(), v, path, {"type", "cells", "size"});
      r.require("cells");
      cells(r, 2, 100000);
      if (const JsonValue* sz = r.get("size")) {
        if (!sz->is_array() || sz->as_array().size() != 2)
          r.fail_key("size", "expected an array of 2 lengths [u, v]");
        for (int k = 0; k < 2; ++k)
          s.size[k] = r.number_value(sz->as_array()[k], r.path_of("size") + "[" + std::to_string(k) + "]",
                                     MIN_LENGTH, MAX_COORD, false, false, "a length in [1e-9, 1e9] (m)");
      }
      break;
    }
    case SceneShapeType::chain: {
      kind = SceneObjectKind::springs;
      ObjectReader r(parent.ctx(), v, path, {"type", "springs", "segment", "direction"});
      s.springs = int(r.integer("springs", 10, 1, MAX_SPRINGS));
      s.segment = r.number("segment", 0.1, MIN_LENGTH, MAX_COORD);
      s.direction = r.direction("direction", s.direction);
      break;
    }
    case SceneShapeType::tet_file:
    case SceneShapeType::surface_file: {
      kind = s.type == SceneShapeType::tet_file ? SceneObjectKind::solid : SceneObjectKind::cloth;
      ObjectReader r(parent.ctx(), v, path, {"type", "path"});
      r.require("path");
      s.path = resolve(parent.ctx(), r, "path");
      break;
    }
  }
  return s;
}

SceneObject read_object(const Ctx& ctx, const JsonValue& v, const std::string& path) {
  ObjectReader r(ctx, v, path,
                 {"name", "shape", "material", "transform", "pins", "animated", "velocity",
                  "initial_state", "contact_thickness", "contacts", "drag"});
  SceneObject o;
  o.where = r.where();
  o.name = r.string("name", path);
  o.shape = read_shape(r, o.kind);
  o.transform = read_transform(r, "transform");
  if (const JsonValue* m = r.get("material")) {
    const std::string mp = r.path_of("material");
    if (o.kind == SceneObjectKind::solid) {
      ObjectReader mr(ctx, *m, mp, {"model", "youngs_modulus", "poisson_ratio", "density", "damping"});
      o.solid.model = mr.choice("model", 0, {"neo_hookean", "stvk"}) == 0 ? SolidModel::stable_neo_hookean
                                                                           : SolidModel::stvk;
      o.solid.youngs_modulus = mr.number("youngs_modulus", o.solid.youngs_modulus, 0, MAX_MODULUS, true);
      o.solid.poisson_ratio = mr.number("poisson_ratio", o.solid.poisson_ratio, 0, 0.5, false, true);
      check_lame(mr, o.solid.youngs_modulus, o.solid.poisson_ratio);
      o.solid.density = mr.number("density", o.solid.density, MIN_DENSITY, MAX_DENSITY);
      o.solid.damping = mr.number("damping", o.solid.damping, 0, MAX_DAMPING);
    } else if (o.kind == SceneObjectKind::cloth) {
      ObjectReader mr(ctx, *m, mp,
                      {"model", "youngs_modulus", "poisson_ratio", "thickness", "areal_density",
                       "damping", "bending_stiffness", "flat_rest", "tear_stretch"});
      o.cloth.model = mr.choice("model", 0, {"stvk", "neo_hookean"}) == 0 ? MembraneModel::stvk
                                                                           : MembraneModel::neo_hookean;
      o.cloth.youngs_modulus = mr.number("youngs_modulus", o.cloth.youngs_modulus, 0, MAX_MODULUS, true);
      o.cloth.poisson_ratio = mr.number("poisson_ratio", o.cloth.poisson_ratio, 0, 0.5, false, true);
      check_lame(mr, o.cloth.youngs_modulus, o.cloth.poisson_ratio);
      o.cloth.thickness = mr.number("thickness", o.cloth.thickness, 0, MAX_THICKNESS, true);
      o.cloth.areal_density = mr.number("areal_density", o.cloth.areal_density, MIN_AREAL_DENSITY,
                                        MAX_AREAL_DENSITY);
      o.cloth.damping = mr.number("damping", o.cloth.damping, 0, MAX_DAMPING);
      o.cloth.bending_stiffness = mr.number("bending_stiffness", -1.0, 0, MAX_MODULUS);
      o.cloth.flat_rest = mr.boolean("flat_rest", false);
      o.cloth.tear_stretch = mr.number("tear_stretch", 0.0, 1.0, 1e6, true, false, "a stretch in (1, 1e6]");
    } else {
      ObjectReader mr(ctx, *m, mp, {"stiffness", "damping", "vertex_mass"});
      o.springs.k = mr.number("stiffness", o.springs.k, 0, MAX_STIFFNESS, true);
      o.springs.k_d = mr.number("damping", o.springs.k_d, 0, MAX_DAMPING);
      o.springs.vertex_mass =
          mr.number("vertex_mass", o.springs.vertex_mass, MIN_VERTEX_MASS, MAX_VERTEX_MASS);
    }
  }
  const auto& pins = r.array("pins");
  for (std::size_t k = 0; k < pins.size(); ++k)
    o.pins.push_back(read_selection(r, pins[k], r.path_of("pins") + "[" + std::to_string(k) + "]", false));
  const auto& anim = r.array("animated");
  for (std::size_t k = 0; k < anim.size(); ++k) {
    SceneAnimation a;
    a.select = read_selection(r, anim[k], r.path_of("animated") + "[" + std::to_string(k) + "]",
                              true, [&](const ObjectReader& ar) {
                                a.motion.linear_velocity =
                                    ar.vec3("linear_velocity", {}, MAX_SPEED, "a speed in [-1e6, 1e6] (m/s)");
                                a.motion.angular_velocity = ar.number(
                                    "angular_velocity", 0.0, -MAX_ANGULAR_SPEED, MAX_ANGULAR_SPEED);
                                a.motion.axis = ar.direction("axis", a.motion.axis);
                                a.motion.pivot = ar.vec3("pivot", {});
                              });
    o.animations.push_back(std::move(a));
  }
  o.velocity = r.vec3("velocity", {}, MAX_SPEED, "a speed in [-1e6, 1e6] (m/s)");
  // Checked against the scene's extent in build_scene, as contact.d_hat is.
  o.thickness = r.number("contact_thickness", -1.0, 0, MAX_THICKNESS);
  o.contacts = r.boolean("contacts", true);
  if (const JsonValue* dv = r.get("drag")) {
    ObjectReader dr(ctx, *dv, r.path_of("drag"), {"rate", "area"});
    o.drag.rate = dr.number("rate", 0.0, 0, 1e6, false, false, "a drag rate in [0, 1e6] (1/s)");
    o.drag.area = dr.number("area", 0.0, 0, 1e9, false, false, "an area drag in [0, 1e9] (kg/(m^2 s))");
  }
  if (const JsonValue* is = r.get("initial_state")) {
    ObjectReader ir(ctx, *is, r.path_of("initial_state"), {"type", "seed", "axis", "scale"});
    ir.require("type");
    o.initial_state.type = InitialStateType(ir.choice("type", 0, {"rest", "random", "flattened", "scaled"}));
    o.initial_state.seed = std::uint64_t(ir.integer("seed", 1, 0, 9'007'199'254'740'991LL));
    o.initial_state.axis = ir.choice("axis", 1, {"x", "y", "z"});
    if (ir.has("scale")) {
      o.initial_state.scale = ir.vec3("scale", {}, MAX_SCALE, "a scale factor in [1e-9, 1e9]");
      for (int d = 0; d < 3; ++d)
        if (!(o.initial_state.scale[d] >= MIN_SCALE))
          ir.fail_key("scale", "expected positive factors, got " + fmt_number(o.initial_state.scale[d]));
    }
    const auto t = o.initial_state.type;
    if (ir.has("seed") && t != InitialStateType::random) ir.fail_key("seed", "only for type \"random\"");
    if (ir.has("axis") && t != InitialStateType::flattened) ir.fail_key("axis", "only for type \"flattened\"");
    if (ir.has("scale") && t != InitialStateType::scaled) ir.fail_key("scale", "only for type \"scaled\"");
  }
  return o;
}

SceneCollider read_collider(const Ctx& ctx, const JsonValue& v, const std::string& path) {
  if (!v.is_object())
    throw InvalidInput(json_where(ctx.name, v.location()) + path + ": expected an object, got " +
                       json_type_name(v.type()));
  ObjectReader peek(ctx, v, path,
                    {"type", "point", "normal", "min", "max", "center", "radius", "subdivisions",
                     "path", "transform", "k_c", "mu_c"});
  peek.require("type");
  SceneCollider c;
  c.where = peek.where();
  c.type = SceneColliderType(peek.choice("type", 0, {"plane", "world_box", "sphere", "box", "mesh"}));
  auto penalty = [&](const ObjectReader& r) {
    if (r.has("k_c")) c.k_c = r.number("k_c", 0, 0, MAX_STIFFNESS, true);
    if (r.has("mu_c")) c.mu_c = r.number("mu_c", 0, 0, MAX_FRICTION);
  };
  auto box = [&](const ObjectReader& r) {
    r.require("min");
    r.require("max");
    c.min = r.vec3("min", {});
    c.max = r.vec3("max", {});
    for (int d = 0; d < 3; ++d)
      if (!(c.min[d] < c.max[d])) r.fail_key("max", "expected max > min in every coordinate");
  };
  switch (c.type) {
    case SceneColliderType::plane: {
      ObjectReader r(ctx, v, path, {"type", "point", "normal", "k_c", "mu_c"});
      c.point = r.vec3("point", {});
      c.normal = r.direction("normal", c.normal);
      penalty(r);
      break;
    }
    case SceneColliderType::world_box: {
      ObjectReader r(ctx, v, path, {"type", "min", "max", "k_c", "mu_c"});
      box(r);
      penalty(r);
      break;
    }
    case SceneColliderType::box: {
      ObjectReader r(ctx, v, path, {"type", "min", "max"});
      box(r);
      break;
    }
    case SceneColliderType::sphere: {
      ObjectReader r(ctx, v, path, {"type", "center", "radius", "subdivisions"});
      c.center = r.vec3("center", {});
      c.radius = r.number("radius", 0.5, MIN_LENGTH, MAX_COORD);
      c.subdivisions = int(r.integer("subdivisions", 3, 0, MAX_SUBDIVISIONS));
      break;
    }
    case SceneColliderType::mesh: {
      ObjectReader r(ctx, v, path, {"type", "path", "transform"});
      r.require("path");
      c.path = resolve(ctx, r, "path");
      c.transform = read_transform(r, "transform");
      break;
    }
  }
  return c;
}

}  // namespace

SceneDescription parse_scene(std::string_view json_text, std::string_view name,
                             const std::filesystem::path& base) {
  const JsonValue doc = parse_json(json_text, name);
  Ctx ctx{std::string(name), base};
  ObjectReader r(ctx, doc, "",
                 {"name", "description", "frames", "fps", "substeps", "gravity", "drag", "solver",
                  "contact", "objects", "colliders", "output", "backend"});
  SceneDescription d;
  d.file = std::filesystem::path(std::string(name));
  d.name = r.string("name", std::filesystem::path(std::string(name)).stem().string());
  d.description = r.string("description", "");
  d.frames = int(r.integer("frames", d.frames, 1, MAX_FRAMES));
  d.fps = r.number("fps", d.fps, MIN_FPS, MAX_FPS, false, false, "a frame rate in [0.1, 1e6] (1/s)");
  d.substeps = int(r.integer("substeps", d.substeps, 1, 10'000));
  if (r.has("backend")) {
    static constexpr const char* BACKENDS[] = {"cpu", "cuda", "omp"};
    d.backend = BACKENDS[r.choice("backend", 0, {"cpu", "cuda", "omp"})];
  }
  if (!(1.0 / (d.fps * d.substeps) <= MAX_STEP))
    r.fail_key(r.has("substeps") ? "substeps" : "fps",
               "the time step h = 1 / (fps * substeps) = " + fmt_number(1.0 / (d.fps * d.substeps)) +
                   " s, expected at most " + fmt_number(MAX_STEP) + " s");
  d.solver.gravity = r.vec3("gravity", d.solver.gravity, MAX_GRAVITY, "a number in [-1e6, 1e6] (m/s^2)");
  d.solver.drag = r.number("drag", d.solver.drag, 0, 1e6, false, false, "a drag rate in [0, 1e6] (1/s)");

  if (const JsonValue* s = r.get("solver")) {
    ObjectReader sr(ctx, *s, "solver",
                    {"iterations", "tolerance", "residual_check_interval", "report_residual",
                     "initialization", "initial_guess_energy_guard", "psd_projection",
                     "line_search", "line_search_max_halvings",
                     "chebyshev", "chebyshev_rho", "chebyshev_guard", "singular_epsilon",
                     "coarse_correction", "coarse_cells", "coarse_correction_interval",
                     "coarse_reassembly_interval", "min_chunk_vertices"});
    auto& st = d.solver;
    st.iterations = int(sr.integer("iterations", st.iterations, 1, 1'000'000));
    st.residual_tolerance = sr.number("tolerance", st.residual_tolerance, 0, 1, false, true);
    st.residual_check_interval = int(sr.integer("residual_check_interval", st.residual_check_interval, 1, 1'000'000));
    st.report_residual = sr.boolean("report_residual", st.report_residual);
    st.initialization = Initialization(sr.choice(
        "initialization", int(st.initialization),
        {"previous_position", "inertia", "inertial_target", "adaptive"}));
    st.initial_guess_energy_guard =
        sr.boolean("initial_guess_energy_guard", st.initial_guess_energy_guard);
    st.psd_projection = sr.boolean("psd_projection", st.psd_projection);
    st.line_search = sr.boolean("line_search", st.line_search);
    st.line_search_max_halvings = int(sr.integer("line_search_max_halvings", st.line_search_max_halvings, 0, 64));
    st.chebyshev = sr.boolean("chebyshev", st.chebyshev);
    st.chebyshev_rho = sr.number("chebyshev_rho", st.chebyshev_rho, 0, 1, true, true);
    st.chebyshev_guard = sr.boolean("chebyshev_guard", st.chebyshev_guard);
    st.singular_epsilon = sr.number("singular_epsilon", st.singular_epsilon, 0, 1, false, true);
    st.coarse_correction = sr.boolean("coarse_correction", st.coarse_correction);
    st.coarse_cells = int(sr.integer("coarse_cells", st.coarse_cells, 1, 16));
    st.coarse_correction_interval =
        int(sr.integer("coarse_correction_interval", st.coarse_correction_interval, 0, 1'000'000));
    st.coarse_reassembly_interval =
        int(sr.integer("coarse_reassembly_interval", st.coarse_reassembly_interval, 1, 1'000'000));
    st.min_chunk_vertices =
        int(sr.integer("min_chunk_vertices", st.min_chunk_vertices, 1, 1'000'000'000));
    validate_settings(sr, st);
  }

  // Scene files turn self contact off unless asked (ContactParams defaults it on), and body
  // contact too unless there is a "contact" section (where it defaults to on).
  d.contact.params.self_contact = false;
  d.contact.params.body_contact = false;
  if (const JsonValue* c = r.get("contact")) {
    d.contact_given = true;
    ObjectReader cr(ctx, *c, "contact",
                    {"k_c", "mu_c", "eps_v", "d_hat", "self_contact", "body_contact",
                     "ccd_interval", "candidate_margin"});
    auto& p = d.contact.params;
    p.k_c = cr.number("k_c", p.k_c, 0, MAX_STIFFNESS, true);
    p.mu_c = cr.number("mu_c", p.mu_c, 0, MAX_FRICTION);
    p.eps_v = cr.number("eps_v", p.eps_v, 0, MAX_EPS_V, true);
    // Also at most a fraction of the scene's extent, checked by build_scene.
    p.d_hat = cr.number("d_hat", p.d_hat, 0, MAX_COORD, true);
    d.contact.d_hat_where = cr.where("d_hat");
    p.self_contact = cr.boolean("self_contact", false);
    p.body_contact = cr.boolean("body_contact", true);
    d.contact.ccd_interval = int(cr.integer("ccd_interval", d.contact.ccd_interval, 0, 1'000'000));
    p.candidate_margin = cr.number("candidate_margin", p.candidate_margin, 0, MAX_CANDIDATE_MARGIN);
  }

  const JsonValue& objects = r.require("objects");
  r.expect_type("objects", objects, JsonType::array);
  if (objects.as_array().empty())
    r.fail(objects.location(), "objects", "expected at least one object");
  for (std::size_t k = 0; k < objects.as_array().size(); ++k)
    d.objects.push_back(read_object(ctx, objects.as_array()[k], "objects[" + std::to_string(k) + "]"));

  const auto& colliders = r.array("colliders");
  for (std::size_t k = 0; k < colliders.size(); ++k)
    d.colliders.push_back(read_collider(ctx, colliders[k], "colliders[" + std::to_string(k) + "]"));

  if (const JsonValue* o = r.get("output")) {
    ObjectReader orr(ctx, *o, "output", {"directory", "format"});
    d.output.directory = orr.string("directory", "");
    d.output.format = orr.choice("format", 0, {"obj", "ply"}) == 0 ? "obj" : "ply";
  }
  return d;
}

SceneDescription read_scene(const std::filesystem::path& path) {
  // Regular files only, the size checked before reading (JsonLimits::max_size).
  const std::string text = detail::io::read_file(path, JsonLimits{}.max_size, "a scene file");
  return parse_scene(text, path.string(), path.parent_path());
}

// ---- building -----------------------------------------------------------------------------

namespace {

// Deterministic uniform numbers in [0, 1) (SplitMix64), the same on every platform.
struct SplitMix64 {
  std::uint64_t state;
  double next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return double(z >> 11) * (1.0 / 9007199254740992.0);
  }
};

std::vector<Index> select(const SceneSelection& s, const std::vector<Vec3d>& X, const std::string& obj) {
  std::vector<Index> out;
  for (Index v : s.vertices) {
    if (v < 0 || std::size_t(v) >= X.size())
      throw InvalidInput(s.where + ": vertex " + std::to_string(v) + " out of range: object \"" + obj +
                         "\" has " + std::to_string(X.size()) + " vertices");
    out.push_back(v);
  }
  if (s.box) {
    const auto& [lo, hi] = *s.box;
    for (std::size_t v = 0; v < X.size(); ++v) {
      bool in = true;
      for (int d = 0; d < 3; ++d) in = in && X[v][d] >= lo[d] && X[v][d] <= hi[d];
      if (in) out.push_back(Index(v));
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  if (out.empty())
    throw InvalidInput(s.where + ": selects no vertex of object \"" + obj + "\"");
  return out;
}

// "<where>: <message>", without repeating the key path when the message already starts with
// it (a model error names the object, whose default name is its key path "objects[0]").
std::string prefixed(const std::string& where, const InvalidInput& e) {
  std::string_view msg = e.what();
  const std::size_t sep = where.rfind(": ");
  const std::string_view path =
      sep == std::string::npos ? std::string_view(where) : std::string_view(where).substr(sep + 2);
  for (int k = 0; k < 2 && !path.empty(); ++k)  // also "objects[0].shape: objects[0]: ..."
    if (msg.starts_with(path) && msg.substr(path.size()).starts_with(": "))
      msg.remove_prefix(path.size() + 2);
    else if (const std::size_t dot = path.rfind('.');
             dot != std::string_view::npos && msg.starts_with(path.substr(0, dot)) &&
             msg.substr(dot).starts_with(": "))
      msg.remove_prefix(dot + 2);
  return where + ": " + std::string(msg);
}

std::string fmt_count(std::uint64_t n) { return std::to_string(n); }

[[noreturn]] void over_cap(const std::string& where, const char* what, std::uint64_t n,
                           std::uint64_t cap, std::uint64_t bytes) {
  throw InvalidInput(where + ": the scene would have " + fmt_count(n) + " " + what +
                     ", more than the limit of " + fmt_count(cap) + " " + what +
                     " per scene (max_scene_" + what + "); about " +
                     fmt_count(bytes >> 20) + " MiB of model and solver memory");
}

// Refuses `vertices` / `elements` above the scene caps, naming `where`.
void check_scene_caps(const std::string& where, std::uint64_t vertices, std::uint64_t elements) {
  if (vertices > max_scene_vertices)
    over_cap(where, "vertices", vertices, max_scene_vertices,
             estimate_model_bytes(vertices, elements));
  if (elements > max_scene_elements)
    over_cap(where, "elements", elements, max_scene_elements,
             estimate_model_bytes(vertices, elements));
}

// Counts of a built-in shape (elements: an upper bound); files: a rough count from the size.
void shape_size(const SceneObject& o, SceneSize& z) {
  const SceneShape& s = o.shape;
  const auto c = [&](int k) { return std::uint64_t(s.cells[k]); };
  switch (s.type) {
    case SceneShapeType::tet_box:
      z.vertices += (c(0) + 1) * (c(1) + 1) * (c(2) + 1);
      z.elements += 6 * c(0) * c(1) * c(2);
      break;
    case SceneShapeType::tet_ball:
      z.vertices += (c(0) + 1) * (c(0) + 1) * (c(0) + 1);
      z.elements += 6 * c(0) * c(0) * c(0);
      break;
    case SceneShapeType::tet_capsule: {
      const auto ny = std::uint64_t(std::max(0LL, tet_capsule_axis_cells(s.radius, s.height, s.cells[0])));
      z.vertices += (c(0) + 1) * (ny + 1) * (c(0) + 1);
      z.elements += 6 * c(0) * ny * c(0);
      break;
    }
    case SceneShapeType::cloth_grid:
      z.vertices += (c(0) + 1) * (c(1) + 1);
      z.elements += 5 * c(0) * c(1);  // 2 membranes and about 3 hinges per quad
      break;
    case SceneShapeType::chain:
      z.vertices += std::uint64_t(s.springs) + 1;
      z.elements += std::uint64_t(s.springs);
      break;
    case SceneShapeType::tet_file:
    case SceneShapeType::surface_file: {
      std::error_code ec;
      const std::uintmax_t bytes = std::filesystem::file_size(s.path, ec);
      if (!ec) {
        z.vertices += bytes / 64;
        z.elements += bytes / 16;
      }
      z.exact = false;
      break;
    }
  }
}

}  // namespace

std::uint64_t estimate_model_bytes(std::uint64_t vertices, std::uint64_t elements) {
  // Peak RSS of `vbd run` (Model + Solver<double>, one step), measured 2026-12-16: a tet box
  // of 60^3 cells (227K vertices, 1.08M tets) 730 MB; a 400^2 cloth grid (161K vertices,
  // 800K membranes and hinges) 286 MB. These figures match the tets and overestimate cloth
  // about twice.
  constexpr std::uint64_t BYTES_PER_VERTEX = 400, BYTES_PER_ELEMENT = 600;
  return vertices * BYTES_PER_VERTEX + elements * BYTES_PER_ELEMENT;
}

SceneSize estimate_scene_size(const SceneDescription& d) {
  SceneSize z;
  for (const SceneObject& o : d.objects) shape_size(o, z);
  z.bytes = estimate_model_bytes(z.vertices, z.elements);
  return z;
}

namespace {

// Every coordinate of a placed object within ±MAX_COORD (a translation of 1e308 is out of
// range, not a "degenerate shape" later).
void check_coordinates(const std::vector<Vec3d>& X, const SceneObject& o) {
  for (std::size_t v = 0; v < X.size(); ++v)
    for (int k = 0; k < 3; ++k)
      if (!(std::abs(X[v][k]) <= MAX_COORD))
        throw InvalidInput(o.where + ".transform: vertex " + std::to_string(v) +
                           " is placed at coordinate " + fmt_number(X[v][k]) +
                           ", out of range: expected every coordinate within [-1e9, 1e9] m "
                           "(check the scale and translation)");
}

}  // namespace

template <typename Real>
BuiltScene<Real> build_scene(const SceneDescription& d) {
  BuiltScene<Real> out;
  out.settings = d.solver;
  out.frames = d.frames;
  out.fps = d.fps;
  out.substeps = d.substeps;
  out.output = d.output;
  out.ccd_interval = d.contact.ccd_interval;
  const ContactParams& cp = d.contact.params;
  std::vector<char> is_free;  // per model vertex, for the initial state

  // Total caps, before anything is allocated: the built-in shapes are counted exactly, mesh
  // files when read (below, before they go into the model).
  SceneSize exact;
  for (const SceneObject& o : d.objects)
    if (o.shape.type != SceneShapeType::tet_file && o.shape.type != SceneShapeType::surface_file)
      shape_size(o, exact);
  check_scene_caps(d.file.string(), exact.vertices, exact.elements);
  std::uint64_t total_vertices = 0, total_elements = 0;
  // The scene's extent: the bounding box of the placed bodies and the finite colliders.
  Vec3d ext_lo{{HUGE_VAL, HUGE_VAL, HUGE_VAL}}, ext_hi{{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}};
  auto extend = [&](const Vec3d& x) {
    for (int k = 0; k < 3; ++k) {
      ext_lo[k] = std::min(ext_lo[k], x[k]);
      ext_hi[k] = std::max(ext_hi[k], x[k]);
    }
  };

  for (const SceneObject& o : d.objects) {
    BuiltObject b;
    b.name = o.name;
    b.kind = o.kind;
    const SceneShape& s = o.shape;
    std::vector<Vec3d>* X = nullptr;
    try {
      switch (s.type) {
        case SceneShapeType::tet_box:
          b.tets = make_tet_box(s.cells[0], s.cells[1], s.cells[2], s.size, -0.5 * s.size);
          break;
        case SceneShapeType::tet_ball: b.tets = make_tet_ball(s.radius, s.cells[0]); break;
        case SceneShapeType::tet_capsule:
          b.tets = make_tet_capsule(s.radius, s.height, s.cells[0]);
          break;
        case SceneShapeType::tet_file: b.tets = load_tet_mesh(s.path); break;
        case SceneShapeType::cloth_grid:
          // xz plane, normal +y (x × −z), centred at the origin.
          b.cloth = make_cloth_grid(s.cells[0], s.cells[1], s.size[0], s.size[1],
                                    {{-0.5 * s.size[0], 0.0, 0.5 * s.size[1]}}, {{1.0, 0.0, 0.0}},
                                    {{0.0, 0.0, -1.0}});
          break;
        case SceneShapeType::surface_file: b.cloth = load_surface_mesh(s.path); break;
        case SceneShapeType::chain: b.springs = make_spring_chain(s.springs, s.segment, {}, s.direction); break;
      }
    } catch (const InvalidInput& e) {
      throw InvalidInput(prefixed(o.where + ".shape", e));
    }
    X = o.kind == SceneObjectKind::solid ? &b.tets.X : o.kind == SceneObjectKind::cloth ? &b.cloth.X : &b.springs.X;
    for (auto& x : *X) x = o.transform.apply(x);
    check_coordinates(*X, o);
    for (const auto& x : *X) extend(x);
    total_vertices += X->size();
    total_elements += o.kind == SceneObjectKind::solid   ? b.tets.tets.size()
                      : o.kind == SceneObjectKind::cloth ? 3 * b.cloth.tris.size()
                                                         : b.springs.edges.size();
    check_scene_caps(o.where, total_vertices, total_elements);

    Index first = 0;
    try {
      if (o.kind == SceneObjectKind::solid) first = out.model.add_tet_mesh(b.tets, o.solid, o.name).first_vertex;
      else if (o.kind == SceneObjectKind::cloth) first = out.model.add_cloth(b.cloth, o.cloth, o.name).first_vertex;
      else first = out.model.add_spring_mesh(b.springs, o.springs.vertex_mass, o.springs.k, o.springs.k_d, o.name).first_vertex;
    } catch (const InvalidInput& e) {
      throw InvalidInput(prefixed(o.where, e));
    }
    b.first_vertex = first;
    b.num_vertices = Index(X->size());
    is_free.resize(std::size_t(first) + X->size(), 1);
    for (const auto& pin : o.pins)
      for (Index v : select(pin, *X, o.name)) {
        out.model.fix_vertex(first + v);
        is_free[std::size_t(first + v)] = 0;
      }
    for (const auto& a : o.animations) {
      std::vector<Index> vs = select(a.select, *X, o.name);
      for (Index& v : vs) {
        v += first;
        is_free[std::size_t(v)] = 0;
      }
      try {
        out.model.add_kinematic_group(vs, a.motion);
      } catch (const InvalidInput& e) {
        throw InvalidInput(prefixed(a.select.where, e));
      }
    }

    // Initial state of the free vertices.
    Vec3d c{}, lo = (*X)[0], hi = (*X)[0];
    for (const auto& x : *X) {
      c = c + x;
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], x[k]);
        hi[k] = std::max(hi[k], x[k]);
      }
    }
    c = (1.0 / double(X->size())) * c;
    SplitMix64 rng{o.initial_state.seed};
    for (std::size_t v = 0; v < X->size(); ++v) {
      Vec3d x = (*X)[v];
      const bool free_vertex = is_free[std::size_t(first) + v] != 0;
      if (free_vertex) {
        switch (o.initial_state.type) {
          case InitialStateType::rest: break;
          case InitialStateType::random:
            for (int k = 0; k < 3; ++k) x[k] = lo[k] + (hi[k] - lo[k]) * rng.next();
            break;
          case InitialStateType::flattened: x[o.initial_state.axis] = c[o.initial_state.axis]; break;
          case InitialStateType::scaled:
            for (int k = 0; k < 3; ++k) x[k] = c[k] + o.initial_state.scale[k] * (x[k] - c[k]);
            break;
        }
      }
      if (!(std::abs(x[0]) <= MAX_COORD && std::abs(x[1]) <= MAX_COORD && std::abs(x[2]) <= MAX_COORD))
        throw InvalidInput(o.where + ".initial_state: vertex " + std::to_string(v) +
                           " starts at a position out of range (" + fmt_number(x[0]) + ", " +
                           fmt_number(x[1]) + ", " + fmt_number(x[2]) +
                           "): expected every coordinate within [-1e9, 1e9] m; use smaller values");
      out.initial_positions.push_back(x);
      out.initial_velocities.push_back(free_vertex ? o.velocity : Vec3d::zero());
    }
    out.objects.push_back(std::move(b));
    out.body_drag.push_back(o.drag);
  }

  // Colliders: planes and world boxes are Model planes; meshes go to the ContactSet.
  for (const SceneCollider& c : d.colliders) {
    const double k_c = c.k_c.value_or(cp.k_c), mu_c = c.mu_c.value_or(cp.mu_c);
    try {
      switch (c.type) {
        case SceneColliderType::plane: out.model.add_plane(c.point, c.normal, k_c, mu_c, cp.eps_v); break;
        case SceneColliderType::world_box: out.model.add_world_box(c.min, c.max, k_c, mu_c, cp.eps_v); break;
        case SceneColliderType::sphere:
          out.collider_meshes.push_back(make_icosphere(c.radius, c.subdivisions, c.center));
          break;
        case SceneColliderType::box: out.collider_meshes.push_back(make_box_surface(c.min, c.max)); break;
        case SceneColliderType::mesh: {
          TriMesh m = load_surface_mesh(c.path);
          for (auto& x : m.X) {
            x = c.transform.apply(x);
            for (int k = 0; k < 3; ++k)
              if (!(std::abs(x[k]) <= MAX_COORD))
                throw InvalidInput("transform: a vertex is placed at coordinate " + fmt_number(x[k]) +
                                   ", out of range: expected every coordinate within [-1e9, 1e9] m");
          }
          total_vertices += m.X.size();
          total_elements += m.tris.size();
          check_scene_caps(c.where, total_vertices, total_elements);
          out.collider_meshes.push_back(std::move(m));
          break;
        }
      }
      if (c.type == SceneColliderType::world_box || c.type == SceneColliderType::box) {
        extend(c.min);
        extend(c.max);
      } else if (c.type == SceneColliderType::sphere) {
        extend(c.center - Vec3d{{c.radius, c.radius, c.radius}});
        extend(c.center + Vec3d{{c.radius, c.radius, c.radius}});
      } else if (c.type == SceneColliderType::mesh) {
        for (const auto& x : out.collider_meshes.back().X) extend(x);
      }
    } catch (const InvalidInput& e) {
      throw InvalidInput(prefixed(c.where, e));
    }
  }
  // The objects' contact thicknesses small against the scene: each at most half of d_hat's
  // cap (a pair's distance is the sum of its two sides' thicknesses).
  const double thickness_cap = 0.5 * MAX_D_HAT_FRACTION * norm(ext_hi - ext_lo);
  for (const SceneObject& o : d.objects)
    if (o.thickness >= 0 && !(o.thickness <= thickness_cap))
      throw InvalidInput(o.where + ".contact_thickness: " + fmt_number(o.thickness) +
                         " m, expected at most " + fmt_number(0.5 * MAX_D_HAT_FRACTION) +
                         " of the scene's extent (" + fmt_number(norm(ext_hi - ext_lo)) +
                         " m), i.e. <= " + fmt_number(thickness_cap) + " m");
  // contact.d_hat small against the scene: at most MAX_D_HAT_FRACTION of its extent.
  if (d.contact_given) {
    const double extent = norm(ext_hi - ext_lo);
    if (!(cp.d_hat <= MAX_D_HAT_FRACTION * extent))
      throw InvalidInput((d.contact.d_hat_where.empty() ? d.file.string() + ": contact.d_hat"
                                                         : d.contact.d_hat_where) +
                         ": " + fmt_number(cp.d_hat) + " m, expected at most " +
                         fmt_number(MAX_D_HAT_FRACTION) + " of the scene's extent (" +
                         fmt_number(extent) + " m, the diagonal of the bodies' and colliders' "
                         "bounding box), i.e. <= " + fmt_number(MAX_D_HAT_FRACTION * extent) + " m");
  }
  out.model.finalize();

  // Without a "contact" section only mesh colliders ask for a ContactSet (body_contact and
  // self_contact are then off, see parse_scene).
  const bool want_contacts = !out.collider_meshes.empty() || cp.self_contact ||
                             (cp.body_contact && d.objects.size() >= 2);
  if (want_contacts) {
    if (out.model.has_tearing())
      throw InvalidInput(d.file.string() +
                         ": contacts and tearing cannot be combined yet: remove the mesh colliders "
                         "and set contact.self_contact and contact.body_contact to false");
    auto cs = std::make_shared<ContactSet<Real>>();
    std::vector<std::array<Index, 3>> tris;
    std::vector<Index> body;
    collision_surface(out.model, tris, body);
    cs->set_surface(out.model.num_vertices(), tris, body);
    cs->set_params(cp);
    // The per-object keys go to every surface body (connected piece) of the object: Model
    // body i is object i (the add_* calls above), its vertices a contiguous range.
    for (std::size_t i = 0; i < d.objects.size(); ++i) {
      const SceneObject& o = d.objects[i];
      if (o.thickness < 0 && o.contacts) continue;
      const auto& mb = out.model.bodies().at(i);  // one Model body per object
      std::vector<Index> ids(body.begin() + mb.first_vertex,
                             body.begin() + mb.first_vertex + mb.num_vertices);
      std::sort(ids.begin(), ids.end());
      ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
      for (const Index id : ids) {
        if (o.thickness >= 0) cs->set_thickness(id, o.thickness);
        if (!o.contacts) cs->set_body_contacts(id, false);
      }
    }
    for (const TriMesh& m : out.collider_meshes) {
      const Index id = cs->add_collider(m.X, m.tris);
      cs->set_collider_pose(id, m.X);
    }
    if (!cs->empty()) out.contacts = std::move(cs);
  }
  return out;
}

template BuiltScene<float> build_scene<float>(const SceneDescription&);
template BuiltScene<double> build_scene<double>(const SceneDescription&);

}  // namespace vbd
