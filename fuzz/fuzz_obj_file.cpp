// libFuzzer target: the OBJ path `vbd run` really takes for a surface_file shape or a mesh
// collider: the input is written to a file and read back with load_surface_mesh (file
// checks, size cap, extension dispatch to the built-in reader, weld and degenerate-triangle
// handling of the defaults). Any input must load a mesh with valid indices and finite
// coordinates or throw vbd::InvalidInput naming the file.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "fuzz_common.hpp"
#include "vbd/core/error.hpp"
#include "vbd/io/surface_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbd;
  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("vbd_fuzz_obj_" + std::to_string(::getpid()) + ".obj");
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  const bool wrote = std::fwrite(data, 1, size, f) == size;
  std::fclose(f);
  if (!wrote) return 0;
  try {
    const TriMesh m = load_surface_mesh(path);
    fuzz::check(!m.tris.empty(), "a mesh without triangles");
    for (const auto& t : m.tris)
      for (const Index i : t) fuzz::check(i >= 0 && std::size_t(i) < m.X.size(), "index out of range");
    for (const auto& x : m.X)
      for (int c = 0; c < 3; ++c) fuzz::check(std::isfinite(x[c]), "non-finite coordinate");
  } catch (const InvalidInput& e) {
    fuzz::check(std::string(e.what()).find(path.string()) != std::string::npos,
                "error without the file name");
  }
  std::error_code ec;
  std::filesystem::remove(path, ec);  // no file left behind
  return 0;
}
