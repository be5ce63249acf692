// Hostile input, one generated case per class: the clean error (file, line or key, what was
// expected) or the robust result. Each case runs in milliseconds.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

#include "vbd/broad_phase/broad_phase.hpp"
#include "vbd/broad_phase/brute_force.hpp"
#include "vbd/core/error.hpp"
#include "vbd/core/printable.hpp"
#include "vbd/io/input_file.hpp"
#include "vbd/io/json.hpp"
#include "vbd/io/scene.hpp"
#include "vbd/io/surface_io.hpp"
#include "vbd/io/tet_io.hpp"
#include "vbd_png/png.hpp"

namespace vbd {
namespace {

namespace fs = std::filesystem;

// The error message of f(), or "" when it does not throw InvalidInput.
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::function<void()>& f, std::initializer_list<std::string> parts) {
  const std::string msg = error_of(f);
  ASSERT_FALSE(msg.empty()) << "no InvalidInput";
  for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
}

class HostileFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("vbd_hostile_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir / name, std::ios::binary) << text;
    return dir / name;
  }
  fs::path sparse(const std::string& name, std::uintmax_t bytes) {
    std::ofstream(dir / name, std::ios::binary).put('\0');
    fs::resize_file(dir / name, bytes);
    return dir / name;
  }
  fs::path dir;
};

// ---- JSON --------------------------------------------------------------------------------

TEST(HostileJson, ManyKeysParseInLinearishTime) {
  std::string text = "{";
  for (int k = 0; k < 100000; ++k) text += (k ? ",\"k" : "\"k") + std::to_string(k) + "\":1";
  text += "}";
  const auto t0 = std::chrono::steady_clock::now();
  const JsonValue v = parse_json(text, "keys.json");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(v.is_object());
  EXPECT_EQ(v.as_object().size(), 100000u);
  EXPECT_LT(s, 5.0);  // the quadratic check took 19.5 s
}

TEST(HostileJson, DuplicateKeyInALargeObjectNamesBothLines) {
  std::string text = "{\n";
  for (int k = 0; k < 100; ++k) text += "\"k" + std::to_string(k) + "\": 1,\n";
  text += "\"k7\": 2}";
  expect_error([&] { parse_json(text, "dup.json"); },
               {"dup.json:102:1: ", "duplicate key \"k7\"", "first at line 9"});
}

TEST(HostileJson, ValueCountIsCapped) {
  std::string text = "[";
  const std::size_t n = JsonLimits{}.max_values + 10;
  text.reserve(2 * n + 2);
  for (std::size_t k = 0; k < n; ++k) text += k ? ",0" : "0";
  text += "]";
  expect_error([&] { parse_json(text, "big.json"); },
               {"big.json:1:", "more than " + std::to_string(JsonLimits{}.max_values) + " values"});
}

TEST(HostileJson, CompactValueCopiesDeeply) {
  EXPECT_LE(sizeof(JsonValue), 24u);
  const JsonValue v = parse_json(R"({"a": [1, "x", {"b": null}], "c": true})");
  JsonValue copy = v;
  JsonValue moved = std::move(copy);
  ASSERT_TRUE(moved.is_object());
  EXPECT_EQ(moved.find("a")->as_array()[1].as_string(), "x");
  EXPECT_TRUE(moved.find("a")->as_array()[2].find("b")->is_null());
  EXPECT_TRUE(copy.is_null());  // NOLINT: moved-from is null
  EXPECT_THROW((void)moved.as_number(), std::bad_variant_access);
}

// ---- files -------------------------------------------------------------------------------

TEST_F(HostileFiles, FifoIsRefusedWithoutBlocking) {
  for (const char* name : {"pipe.msh", "pipe.vtk", "pipe.obj", "pipe.json", "pipe.png"}) {
    const fs::path p = dir / name;
    ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
    std::function<void()> read;
    const std::string ext = p.extension().string();
    if (ext == ".obj") read = [&] { load_surface_mesh(p); };
    else if (ext == ".json") read = [&] { read_scene(p); };
    else if (ext == ".png") read = [&] { io::read_png(p.string()); };
    else read = [&] { load_tet_mesh(p); };
    expect_error(read, {name, "FIFO", "expected a regular file"});
  }
}

TEST_F(HostileFiles, DeviceAndDirectoryAreRefused) {
  const fs::path zero = dir / "zero.msh";
  fs::create_symlink("/dev/zero", zero);
  expect_error([&] { load_tet_mesh(zero); }, {"zero.msh", "character device", "expected a regular file"});
  const fs::path zero_obj = dir / "zero.obj";
  fs::create_symlink("/dev/zero", zero_obj);
  expect_error([&] { load_surface_mesh(zero_obj); }, {"zero.obj", "character device"});
  fs::create_directory(dir / "d.msh");
  expect_error([&] { load_tet_mesh(dir / "d.msh"); }, {"d.msh", "a directory"});
  expect_error([&] { read_scene(dir / "d.msh"); }, {"d.msh", "a directory"});
  const fs::path dangling = dir / "gone.vtk";
  fs::create_symlink(dir / "nothing", dangling);
  expect_error([&] { load_tet_mesh(dangling); }, {"gone.vtk", "cannot open"});
}

TEST_F(HostileFiles, OversizedFilesFailBeforeReading) {
  // Sparse: no disk, and a reader that read them would take a gigabyte of memory.
  const std::uintmax_t GB = std::uintmax_t(1) << 30;
  const auto t0 = std::chrono::steady_clock::now();
  for (const char* name : {"big.msh", "big.vtk", "big.node", "big.obj"}) {
    const fs::path p = sparse(name, GB);
    if (fs::path(name).extension() == ".node") sparse("big.ele", GB);
    const std::string ext = p.extension().string();
    std::function<void()> read = ext == ".obj" ? std::function<void()>([&] { load_surface_mesh(p); })
                                               : std::function<void()>([&] { load_tet_mesh(p); });
    expect_error(read, {name, "1073741824 bytes, more than the limit of " +
                                  std::to_string(max_mesh_file_bytes) + " bytes for a mesh file"});
  }
  const fs::path scene = sparse("big.json", 100u << 20);
  expect_error([&] { read_scene(scene); },
               {"big.json", "bytes, more than the limit of 67108864 bytes for a scene file"});
  const fs::path png = sparse("big.png", GB);
  expect_error([&] { io::read_png(png.string()); }, {"big.png", "for a PNG file"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
}

TEST_F(HostileFiles, ObjGoesThroughTheExactReader) {
  // The built-in reader keeps doubles (assimp rounds to float) and names lines.
  const fs::path p = write("tri.obj", "v 0.1 0 0\nv 1 0 0\nv 0 1e300 0\nf 1 2 3\n");
  const TriMesh m = load_surface_mesh(p);
  ASSERT_EQ(m.X.size(), 3u);
  EXPECT_EQ(m.X[0][0], 0.1);
  EXPECT_EQ(m.X[2][1], 1e300);
  const fs::path bad = write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  expect_error([&] { load_surface_mesh(bad); }, {"bad.obj:4:"});
}

// ---- scenes ------------------------------------------------------------------------------

const std::string BOX = R"({"shape": {"type": "tet_box", "cells": [2, 2, 2], "size": [0.1, 0.1, 0.1]})";

SceneDescription scene(const std::string& json) { return parse_scene(json, "s.json"); }
void build(const std::string& json) { (void)build_scene<double>(scene(json)); }

TEST(HostileScene, ParametersOutOfPhysicalRangeNameTheirKey) {
  const std::string two = "[" + BOX + "}, " + BOX + R"(, "transform": {"translation": [0, 0.2, 0]}}])";
  struct Case {
    std::string json, key;
  };
  const std::vector<Case> cases = {
      {R"({"contact": {"d_hat": 1e154}, "objects": )" + two + "}", "contact.d_hat"},
      {R"({"contact": {"d_hat": 0}, "objects": )" + two + "}", "contact.d_hat"},
      {R"({"contact": {"k_c": 1e300}, "objects": )" + two + "}", "contact.k_c"},
      {R"({"contact": {"mu_c": 100}, "objects": )" + two + "}", "contact.mu_c"},
      {R"({"contact": {"eps_v": 0}, "objects": )" + two + "}", "contact.eps_v"},
      {R"({"objects": [)" + BOX + R"(, "material": {"youngs_modulus": 1e200}}]})", "objects[0].material.youngs_modulus"},
      {R"({"objects": [)" + BOX + R"(, "material": {"density": 1e-30}}]})", "objects[0].material.density"},
      {R"({"objects": [)" + BOX + R"(, "material": {"poisson_ratio": 0.5}}]})", "objects[0].material.poisson_ratio"},
      {R"({"objects": [)" + BOX + R"(, "material": {"youngs_modulus": 1e13, "poisson_ratio": 0.4999999}}]})",
       "objects[0].material.poisson_ratio"},
      {R"({"objects": [)" + BOX + R"(, "velocity": [1e300, 0, 0]}]})", "objects[0].velocity[0]"},
      {R"({"fps": 1e-300, "objects": [)" + BOX + "}]}", "fps"},
      {R"({"fps": 0.1, "objects": [)" + BOX + "}]}", "fps"},  // h = 10 s passes, see below
      {R"({"gravity": [0, -1e300, 0], "objects": [)" + BOX + "}]}", "gravity[1]"},
      {R"({"solver": {"chebyshev_rho": 1.5}, "objects": [)" + BOX + "}]}", "solver.chebyshev_rho"},
      {R"({"solver": {"singular_epsilon": 0.5}, "objects": [)" + BOX + "}]}", "solver.singular_epsilon"},
      {R"({"objects": [)" + BOX + R"(, "transform": {"translation": [1e308, 0, 0]}}]})",
       "objects[0].transform.translation[0]"},
  };
  for (const auto& c : cases) {
    if (c.json.find("\"fps\": 0.1") != std::string::npos) {
      EXPECT_NO_THROW(scene(c.json));
      continue;
    }
    const std::string msg = error_of([&] { build(c.json); });
    ASSERT_FALSE(msg.empty()) << c.json;
    EXPECT_EQ(msg.rfind("s.json:1:", 0), 0u) << msg;
    EXPECT_NE(msg.find(c.key), std::string::npos) << c.key << " not in: " << msg;
    EXPECT_EQ(msg.find("degenerate"), std::string::npos) << msg;
  }
}

TEST(HostileScene, DHatIsSmallAgainstTheScene) {
  // Two 10 cm boxes: a contact distance of 1 m is no contact model.
  const std::string json = R"({"contact": {"d_hat": 1}, "objects": [)" + BOX + "}, " + BOX +
                           R"(, "transform": {"translation": [0, 0.2, 0]}}]})";
  expect_error([&] { build(json); }, {"s.json:1:", "contact.d_hat", "of the scene's extent"});
  const std::string fine = R"({"contact": {"d_hat": 0.005}, "objects": [)" + BOX + "}, " + BOX +
                           R"(, "transform": {"translation": [0, 0.2, 0]}}]})";
  EXPECT_NO_THROW(build(fine));
}

TEST(HostileScene, PlacedCoordinatesOutOfRangeAreNotDegenerateShapes) {
  const std::string json = R"({"objects": [{"shape": {"type": "tet_box", "cells": [1, 1, 1]},
    "transform": {"scale": 1e9, "translation": [9e8, 0, 0]}}]})";
  expect_error([&] { build(json); }, {"objects[0].transform", "out of range", "[-1e9, 1e9]"});
}

TEST(HostileScene, NoRepeatedPrefix) {
  const std::string json = R"({"objects": [)" + BOX + R"(, "transform": {"scale": [1e-9, 1e8, 1e8]}}]})";
  const std::string msg = error_of([&] { build(json); });
  ASSERT_FALSE(msg.empty());
  EXPECT_EQ(msg.find("objects[0]: objects[0]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("objects[0]: tet 0"), std::string::npos) << msg;
}

TEST(HostileScene, TotalCapsRefuseBeforeAllocating) {
  std::string json = "{\"objects\": [";
  for (int k = 0; k < 100; ++k)
    json += std::string(k ? "," : "") + R"({"shape": {"type": "tet_box", "cells": [100, 100, 10]}})";
  json += "]}";
  const SceneDescription d = scene(json);
  const SceneSize z = estimate_scene_size(d);
  EXPECT_TRUE(z.exact);
  EXPECT_EQ(z.vertices, 100u * 101 * 101 * 11);
  EXPECT_GT(z.bytes, z.vertices);
  const auto t0 = std::chrono::steady_clock::now();
  expect_error([&] { (void)build_scene<double>(d); },
               {"s.json", std::to_string(z.vertices) + " vertices", "limit of " +
                std::to_string(max_scene_vertices), "max_scene_vertices", "MiB"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
}

// ---- broad phase -------------------------------------------------------------------------

TEST(HostileBroadPhase, HugeAndNonFiniteBoxesNeitherCrashNorLosePairs) {
  const double inf = HUGE_VAL, nan = std::nan("");
  std::vector<Aabb> boxes;
  auto box = [&](double lo, double hi) { boxes.push_back({{{lo, lo, lo}}, {{hi, hi, hi}}}); };
  box(0, 1);
  box(0.5, 2);
  box(-1e154, 1e154);  // contact.d_hat = 1e154 made such boxes
  box(-1e300, 1e300);
  box(1e300, 1.5e300);
  box(1.2e300, 1.7e300);
  box(-inf, inf);
  box(nan, 1);
  box(3, 4);
  for (int k = 0; k < 40; ++k) box(0.1 * k, 0.1 * k + 0.05);
  for (const BroadPhaseKind kind :
       {BroadPhaseKind::brute_force, BroadPhaseKind::sweep_and_prune, BroadPhaseKind::fcl}) {
    if (!broad_phase_available(kind)) continue;
    auto bp = make_broad_phase(kind);
    BruteForceBroadPhase ref;
    for (int round = 0; round < 3; ++round) {  // build, then refits with changed boxes
      bp->set_boxes(boxes);
      ref.set_boxes(boxes);
      std::vector<IndexPair> got, want;
      bp->self_pairs(got);
      ref.self_pairs(want);
      std::sort(got.begin(), got.end());
      for (const auto& p : got) {
        EXPECT_NE(p[0], 6);  // non-finite boxes overlap nothing
        EXPECT_NE(p[1], 7);
      }
      for (const auto& p : want)
        EXPECT_TRUE(std::binary_search(got.begin(), got.end(), p)) << p[0] << "," << p[1];
      boxes[2 + round].hi[0] *= 2;  // 2e154, 2e300 then overflow to inf
      boxes[9].lo[1] = round == 1 ? nan : 0.0;
    }
  }
}

// ---- echo --------------------------------------------------------------------------------

TEST(HostilePrintable, ControlCharactersAreEscaped) {
  EXPECT_EQ(printable("a\x1b[31mb"), "a\\x1b[31mb");
  EXPECT_EQ(printable("\x7f\r\n"), "\\x7f\\x0d\\x0a");
  EXPECT_EQ(printable("\xc2\x9b" "2J"), "\\xc2\\x9b2J");  // C1 CSI
  EXPECT_EQ(printable("caf\xc3\xa9 \xe2\x82\xac"), "caf\xc3\xa9 \xe2\x82\xac");
  EXPECT_EQ(printable("\xff\xc3"), "\\xff\\xc3");
  EXPECT_EQ(printable("a\\b"), "a\\x5cb");
}

}  // namespace
}  // namespace vbd
