// `vbd`: command-line front end of the Vertex Block Descent solver.
//
//   vbd run [SCENE] [options]     simulate a built-in scene (see --help)
//   vbd run FILE.json [options]   simulate a JSON scene file (docs/scene_format.md)
//   vbd render FRAME|DIR [options] PNG pictures of frame files (see render.hpp)
//
// Exit codes: 0 success, 1 the run failed (a failed step, I/O or library error),
// 2 bad command line, 130 / 143 stopped by SIGINT / SIGTERM (after the current step; the
// frames written are complete, the summary says "interrupted").
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <new>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "vbd_cli/cli.hpp"
#include "mesh_output.hpp"
#include "render.hpp"
#include "run.hpp"
#include "scene_file.hpp"
#include "scenes.hpp"
#include "vbd/config.hpp"
#include "vbd/core/error.hpp"
#include "vbd/core/printable.hpp"

namespace vbd::app {
namespace {

constexpr OptionInfo OPTIONS[] = {
    {"--frames", "N", "frames to simulate (default 120)"},
    {"--fps", "F", "frames per second in [0.1, 1e6] (default 60)"},
    {"--substeps", "S", "solver steps per frame, h = 1/(fps*substeps) (default 1)"},
    {"--iterations", "N", "VBD sweeps per step (default 20)"},
    {"--tolerance", "T", "stop a step early at relative residual T, 0 = off (default 0)"},
    {"--chebyshev", "", "Chebyshev acceleration across sweeps (default off)"},
    {"--rho", "R", "Chebyshev spectral radius estimate in (0, 1), needs --chebyshev (default 0.95)"},
    {"--line-search", "", "per-vertex backtracking line search (default off)"},
    {"--coarse", "", "two-level correction of pinned bodies' bending (docs/method.md 16; default off)"},
    {"--no-psd", "", "do not project element Hessians onto the PSD cone (default: project)"},
    {"--float", "", "single precision, Solver<float> (default double)"},
    {"--backend", "B", "cpu (vbd::Solver), cuda (the device backend on a GPU; a -DVBD_WITH_CUDA=ON build) or omp (the device backend's code on the CPU cores, for checks; builds without CUDA) (default cpu)"},
    {"--threads", "N", "worker threads (default: OpenMP's default)"},
    {"--out", "DIR", "write DIR/frame_0000.EXT, ... one per frame (default: no output); a DIR holding an earlier run's frames is refused"},
    {"--overwrite", "", "with --out: remove an earlier run's frame_*, collider_* and frames.pvd from DIR first"},
    {"--format", "FMT", "frame file format: obj or ply (ASCII), or vtu (VTK XML: all cells, velocity) (default obj)"},
    {"--render-every", "N", "also write DIR/frame_*.png for every N-th frame (needs --out)"},
    {"--quiet", "", "no progress output, only the final summary"},
    {"--summary-json", "FILE", "also write the summary as JSON to FILE"},
    {"--help", "", "show this help"},
};

void print_usage(std::FILE* f) {
  std::fprintf(f,
               "vbd %s - Vertex Block Descent elastic-body simulation\n\n"
               "Usage:\n"
               "  vbd run [SCENE] [options]   simulate a built-in scene\n"
               "  vbd run FILE.json [options] simulate a scene file (docs/scene_format.md); its\n"
               "                              frames, fps, substeps, solver and output settings\n"
               "                              are defaults that the options below override\n"
               "  vbd render FRAME|DIR [opts] PNG pictures of frame files (vbd render --help)\n"
               "  vbd --help, vbd run --help  show this help\n"
               "  vbd --version               show the version\n\n"
               "Scenes (default: %s):\n",
               VBD_VERSION_STRING, std::string(scene_catalog()[0].name).c_str());
  for (const auto& s : scene_catalog())
    std::fprintf(f, "  %-13s %s\n", std::string(s.name).c_str(), std::string(s.summary).c_str());
  std::fprintf(f, "\nOptions (also as --option=VALUE):\n");
  for (const auto& o : OPTIONS) {
    const std::string lhs = std::string(o.name) + (o.value.empty() ? "" : " ") + std::string(o.value);
    std::fprintf(f, "  %-17s %s\n", lhs.c_str(), std::string(o.help).c_str());
  }
  std::fprintf(f,
               "\nWithout --quiet, progress goes to stderr (a bar on a terminal, otherwise a line\n"
               "every 10 frames: frames/s, ms and sweeps per step, relative residual, contacts);\n"
               "the summary goes to stdout. frame_0000 is the state after the first frame.\n"
               "Tet scenes write their "
               "boundary surface with vertex normals, the chain its springs as line segments,\n"
               "cloth scenes their membrane triangles as they are in that frame (a torn cloth's\n"
               "vertex and triangle counts change between frames). Scenes with collider meshes\n"
               "also write each once as collider_0000, collider_0001, ...\n"
               "--format vtu writes every cell (tets, membranes, springs) over all vertices with\n"
               "the point data 'velocity' and the frame time, for ParaView (colliders as OBJ).\n"
               "--render-every N pictures use one camera framed on the first frame; 'vbd render\n"
               "DIR' frames all of them (see 'vbd render --help').\n\n"
               "Every output file (frames, pictures, summary) is written to a temporary name in\n"
               "its folder and then renamed, so none is ever partial. SIGINT (Ctrl-C) or SIGTERM\n"
               "stops the run after the current step: the frame in progress is discarded, the\n"
               "summary JSON is written with status \"interrupted\" (a second signal terminates\n"
               "at once). A step that fails (status non_finite or no_progress, or a residual\n"
               "that is not finite) ends the run; stalled steps (the residual did not fall) are\n"
               "a warning on stderr and counted in the summary, and so are steps of a material\n"
               "more nearly incompressible than the sweeps resolve (lambda/mu > 10 x sweeps).\n\n"
               "Exit status: 0 success, 1 the simulation or output failed, 2 bad arguments,\n"
               "130 interrupted by SIGINT, 143 interrupted by SIGTERM.\n");
}

int parse_int(std::string_view option, std::string_view text, int lo, int hi) {
  const std::string expected =
      "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  long long v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec == std::errc::invalid_argument || r.ptr != text.data() + text.size())
    throw UsageError(std::string(option) + " expects " + expected + ", got " + quote(text));
  if (r.ec == std::errc::result_out_of_range || v < lo || v > hi)
    throw UsageError(std::string(option) + " expects " + expected + ", got " + quote(text) +
                     " (out of range)");
  return int(v);
}

// A finite number in the interval given by lo, hi and whether each end is open.
double parse_real(std::string_view option, std::string_view text, double lo, bool lo_open,
                  double hi, bool hi_open, const std::string& expected) {
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec == std::errc::invalid_argument || r.ptr != text.data() + text.size() ||
      !std::isfinite(v))
    throw UsageError(std::string(option) + " expects " + expected + ", got " + quote(text));
  const bool below = lo_open ? !(v > lo) : !(v >= lo);
  const bool above = hi_open ? !(v < hi) : !(v <= hi);
  if (r.ec == std::errc::result_out_of_range || below || above)
    throw UsageError(std::string(option) + " expects " + expected + ", got " + quote(text) +
                     " (out of range)");
  return v;
}

// The arguments after `run`. --help is handled before (it wins over any mistakes).
// `o` holds the defaults (a scene file's, see scene_file_defaults); flags override them.
RunOptions parse_run(std::span<char*> args, RunOptions o = {}) {
  const ParsedArgs parsed = parse_args(args, OPTIONS);
  if (parsed.positionals.size() > 1)
    throw UsageError("unexpected argument " + quote(parsed.positionals[1]) +
                     " (the scene is already " + quote(parsed.positionals[0]) + ")");
  if (!parsed.positionals.empty()) {  // the scene
    const std::string& arg = parsed.positionals[0];
    if (!is_scene(arg) && !is_scene_file(arg)) {
      std::vector<std::string_view> names;
      std::string list;
      for (const auto& s : scene_catalog()) {
        names.push_back(s.name);
        list += std::string(list.empty() ? "" : ", ") + std::string(s.name);
      }
      throw UsageError("unknown scene " + quote(arg) + suggestion(arg, names) +
                       "; expected one of: " + list);
    }
    o.scene = arg;
  }
  for (const auto& [name, value_text] : parsed.options) {
    const std::string_view value = value_text;
    if (name == "--help") continue;
    if (name == "--frames") o.frames = parse_int(name, value, 1, 10'000'000);
    else if (name == "--fps")
      o.fps = parse_real(name, value, 0.1, false, 1e6, false, "a number in [0.1, 1e6]");
    else if (name == "--substeps") o.substeps = parse_int(name, value, 1, 10'000);
    else if (name == "--iterations") o.iterations = parse_int(name, value, 1, 1'000'000);
    else if (name == "--tolerance")
      o.tolerance = parse_real(name, value, 0, false, 1, true, "a number in [0, 1)");
    else if (name == "--chebyshev") o.chebyshev = true;
    else if (name == "--rho")
      o.rho = parse_real(name, value, 0, true, 1, true, "a number in (0, 1)");
    else if (name == "--line-search") o.line_search = true;
    else if (name == "--coarse") o.coarse = true;
    else if (name == "--no-psd") o.psd = false;
    else if (name == "--float") o.use_float = true;
    else if (name == "--backend") {
      if (value != "cpu" && value != "cuda" && value != "omp")
        throw UsageError("--backend expects 'cpu', 'cuda' or 'omp', got " + quote(value));
      o.backend = std::string(value);
    }
    else if (name == "--threads") o.threads = parse_int(name, value, 1, 4096);
    else if (name == "--out") {
      if (value.empty()) throw UsageError("--out expects a directory name, got ''");
      o.out_dir = std::string(value);
    } else if (name == "--overwrite") {
      o.overwrite = true;
    } else if (name == "--format") {
      const auto f = parse_mesh_format(value);
      if (!f) throw UsageError("--format expects 'obj', 'ply' or 'vtu', got " + quote(value));
      o.format = *f;
    } else if (name == "--quiet") o.quiet = true;
    else if (name == "--render-every") o.render_every = parse_int(name, value, 1, 10'000'000);
    else if (name == "--summary-json") {
      if (value.empty()) throw UsageError("--summary-json expects a file name, got ''");
      o.summary_json = std::string(value);
    }
  }
  if (o.rho && !o.chebyshev) throw UsageError("--rho needs --chebyshev");
  if (o.render_every > 0 && o.out_dir.empty()) throw UsageError("--render-every needs --out DIR");
  if (o.overwrite && o.out_dir.empty()) throw UsageError("--overwrite needs --out DIR");
  if (!(1.0 / (o.fps * o.substeps) <= 10.0))
    throw UsageError("the time step h = 1 / (fps * substeps) is more than 10 s: raise --fps or --substeps");
  return o;
}

int usage_error(const std::string& message) {
  std::fprintf(stderr, "vbd: error: %s\nRun 'vbd --help' for the scenes and options.\n",
               vbd::printable(message).c_str());
  return EXIT_USAGE;
}

int main_impl(int argc, char** argv) {
  std::span<char*> args(argv + 1, argc > 0 ? std::size_t(argc - 1) : 0);
  if (args.empty()) return usage_error("no command given; expected 'run' or 'render'");
  const std::string_view command = args[0];
  if (command == "--help" || command == "-h" || command == "help") {
    print_usage(stdout);
    return EXIT_OK;
  }
  if (command == "--version") {
    std::printf("vbd %s\n", VBD_VERSION_STRING);
    return EXIT_OK;
  }
  if (command == "render") return render_command(args.subspan(1));
  if (command != "run") {
    const std::string_view commands[] = {"run", "render"};
    return usage_error("unknown command " + quote(command) + suggestion(command, commands) +
                       "; expected 'run' or 'render'");
  }
  // --help anywhere wins over mistakes elsewhere on the line.
  for (std::string_view a : args.subspan(1))
    if (a == "--help" || a == "-h") {
      print_usage(stdout);
      return EXIT_OK;
    }
  RunOptions options;
  try {
    options = parse_run(args.subspan(1));
    if (is_scene_file(options.scene))  // the file's settings are defaults under the flags
      options = parse_run(args.subspan(1), scene_file_defaults(options.scene, RunOptions{}));
  } catch (const UsageError& e) {
    return usage_error(e.what());
  }
  return options.use_float ? run_scene<float>(options) : run_scene<double>(options);
}

}  // namespace
}  // namespace vbd::app

int main(int argc, char** argv) {
  try {
    return vbd::app::main_impl(argc, argv);
  } catch (const vbd::app::OutputError& e) {
    std::fprintf(stderr, "vbd: error: %s\n", vbd::printable(e.what()).c_str());
  } catch (const vbd::InvalidInput& e) {
    std::fprintf(stderr, "vbd: error: invalid input: %s\n", vbd::printable(e.what()).c_str());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "vbd: error: out of memory\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vbd: error: %s\n", vbd::printable(e.what()).c_str());
  }
  return vbd::app::EXIT_FAILURE_RUN;
}
