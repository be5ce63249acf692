// `vbd`: command-line front end of the Vertex Block Descent solver.
//
//   vbd run [SCENE] [options]     simulate a built-in scene (see --help)
//   vbd run FILE.json [options]   simulate a JSON scene file (docs/scene_format.md)
//   vbd render FRAME|DIR [options] PNG pictures of frame files (see render.hpp)
//
// Exit codes: 0 success, 1 the run failed (a failed step, I/O or library error),
// 2 bad command line, 130 / 143 stopped by SIGINT / SIGTERM (after the current step; the
// frames written are complete, the summary says "interrupted").
#include <cctype>
#include <cstdio>
#include <exception>
#include <functional>
#include <new>
#include <string>
#include <string_view>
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

constexpr const char* EXIT_STATUS_TEXT =
    "Exit status: 0 success, 1 the simulation or output failed, 2 bad arguments,\n"
    "130 interrupted by SIGINT, 143 interrupted by SIGTERM.\n";

// The notes under `vbd run --help`'s option list: the scenes (bench/bench_scenes.sh reads the
// lines under "Scenes" up to the blank line), then what a run writes and its exit status.
std::string run_footer() {
  std::string s = "Scenes (default: " + std::string(scene_catalog()[0].name) + "):\n";
  for (const auto& sc : scene_catalog()) {
    char line[256];
    std::snprintf(line, sizeof line, "  %-13s %s\n", std::string(sc.name).c_str(),
                  std::string(sc.summary).c_str());
    s += line;
  }
  return s +
         "\n"
         "A scene file's frames, fps, substeps, solver and output settings are defaults that\n"
         "the options override (docs/scene_format.md).\n\n"
         "Without --quiet, progress goes to stderr (a bar on a terminal, otherwise a line\n"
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
         "more nearly incompressible than the sweeps resolve (lambda/mu > 10 x sweeps).\n\n" +
         EXIT_STATUS_TEXT;
}

// A flag: --name alone, never --name=VALUE (CLI11 would take "--quiet=false" as a value).
CLI::Option* flag(CLI::App& cmd, const std::string& name, std::function<void()> set,
                  const std::string& help) {
  return cmd.add_flag_callback(name, std::move(set), help)->disable_flag_override();
}

// A file or directory name: not empty.
CLI::Validator file_name(const std::string& what) {
  return CLI::Validator(
      [what](std::string& s) {
        if (s.empty()) return "expected " + what + ", got ''";
        // CLI11 takes the next argument as the value even when it is an option.
        if (s.size() > 1 && s[0] == '-' && !std::isdigit(static_cast<unsigned char>(s[1])))
          return "expected " + what + ", got the option '" + s + "' (write ./" + s +
                 " for a name that starts with '-')";
        return std::string();
      },
      "");
}

// `vbd run`'s scene and options, bound to `o` (which holds the defaults: the built-in ones, or
// a scene file's, see scene_file_defaults).
void add_run_options(CLI::App& cmd, RunOptions& o) {
  cmd.footer(run_footer());
  cmd.add_option("scene", o.scene, "a built-in scene (below) or a JSON scene file")
      ->type_name("SCENE|FILE.json")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            if (is_scene(s) || is_scene_file(s)) return {};
            std::vector<std::string_view> names;
            std::string list;
            for (const auto& sc : scene_catalog()) {
              names.push_back(sc.name);
              list += std::string(list.empty() ? "" : ", ") + std::string(sc.name);
            }
            return "unknown scene " + quote(s) + suggestion(s, names) + "; expected one of: " + list;
          },
          ""));
  cmd.add_option("--frames", o.frames, "frames to simulate (default 120)")
      ->type_name("N")->check(CLI::Range(1, 10'000'000));
  cmd.add_option("--fps", o.fps, "frames per second (default 60)")
      ->type_name("F")->check(number_in(0.1, false, 1e6, false));
  cmd.add_option("--substeps", o.substeps, "solver steps per frame, h = 1/(fps*substeps) (default 1)")
      ->type_name("S")->check(CLI::Range(1, 10'000));
  cmd.add_option("--iterations", o.iterations, "VBD sweeps per step (default 20)")
      ->type_name("N")->check(CLI::Range(1, 1'000'000));
  cmd.add_option("--tolerance", o.tolerance,
                 "stop a step early at relative residual T, 0 = off (default 0)")
      ->type_name("T")->check(number_in(0, false, 1, true));
  flag(cmd, "--chebyshev", [&o] { o.chebyshev = true; }, "Chebyshev acceleration across sweeps (default off)");
  cmd.add_option_function<double>("--rho", [&o](const double& r) { o.rho = r; },
                                  "Chebyshev spectral radius estimate, needs --chebyshev (default 0.95)")
      ->type_name("R")->check(number_in(0, true, 1, true));
  flag(cmd, "--line-search", [&o] { o.line_search = true; }, "per-vertex backtracking line search (default off)");
  flag(cmd, "--coarse", [&o] { o.coarse = true; },
       "two-level correction of pinned bodies' bending (docs/method.md 16; default off)");
  flag(cmd, "--no-psd", [&o] { o.psd = false; },
       "do not project element Hessians onto the PSD cone (default: project)");
  flag(cmd, "--float", [&o] { o.use_float = true; }, "single precision, Solver<float> (default double)");
  cmd.add_option("--backend", o.backend,
                 "cpu (vbd::Solver), cuda (the device backend on a GPU; a -DVBD_WITH_CUDA=ON "
                 "build) or omp (the device backend's code on the CPU cores, for checks; builds "
                 "without CUDA) (default cpu)")
      ->type_name("B")->check(CLI::IsMember({"cpu", "cuda", "omp"}));
  cmd.add_option("--threads", o.threads, "worker threads (default: OpenMP's default)")
      ->type_name("N")->check(CLI::Range(1, 4096));
  cmd.add_option("--out", o.out_dir,
                 "write DIR/frame_0000.EXT, ... one per frame (default: no output); a DIR "
                 "holding an earlier run's frames is refused")
      ->type_name("DIR")->check(file_name("a directory name"));
  flag(cmd, "--overwrite", [&o] { o.overwrite = true; },
       "with --out: remove an earlier run's frame_*, collider_* and frames.pvd from DIR first");
  cmd.add_option_function<std::string>(
         "--format", [&o](const std::string& f) { o.format = *parse_mesh_format(f); },
         "frame file format: obj or ply (ASCII), or vtu (VTK XML: all cells, velocity) (default obj)")
      ->type_name("FMT")->check(CLI::IsMember({"obj", "ply", "vtu"}));
  cmd.add_option("--render-every", o.render_every,
                 "also write DIR/frame_*.png for every N-th frame (needs --out)")
      ->type_name("N")->check(CLI::Range(1, 10'000'000));
  flag(cmd, "--quiet", [&o] { o.quiet = true; }, "no progress output, only the final summary");
  cmd.add_option("--summary-json", o.summary_json, "also write the summary as JSON to FILE")
      ->type_name("FILE")->check(file_name("a file name"));
}

// The commands, their options bound to `run` and `render`.
void add_commands(CLI::App& app, RunOptions& run, RenderCommand& render) {
  set_help(app);
  app.add_flag_callback("--version", [] { throw CLI::CallForVersion(); }, "show the version");
  app.require_subcommand(1);
  app.footer(std::string("'vbd run --help' lists the scenes and the run options, 'vbd render --help' the\n"
             "render options. Options are also accepted as --option=VALUE.\n\n") +
             EXIT_STATUS_TEXT);
  CLI::App* run_cmd = app.add_subcommand(
      "run", "simulate a built-in scene or a JSON scene file (docs/scene_format.md)");
  set_help(*run_cmd);
  add_run_options(*run_cmd, run);
  CLI::App* render_cmd = app.add_subcommand("render", "PNG pictures of frame files (vbd render --help)");
  set_help(*render_cmd);
  add_render_options(*render_cmd, render);
}

// Checks of the options together, by hand rather than CLI11's ->needs(): a scene file's
// settings count as given (`vbd run file.json --render-every 2` with the file's output dir).
void check_run(const RunOptions& o) {
  if (o.rho && !o.chebyshev) throw UsageError("--rho needs --chebyshev");
  if (o.render_every > 0 && o.out_dir.empty()) throw UsageError("--render-every needs --out DIR");
  if (o.overwrite && o.out_dir.empty()) throw UsageError("--overwrite needs --out DIR");
  if (!(1.0 / (o.fps * o.substeps) <= 10.0))
    throw UsageError("the time step h = 1 / (fps * substeps) is more than 10 s: raise --fps or --substeps");
}

int usage_error(const std::string& message, const std::string& help_command) {
  std::fprintf(stderr, "vbd: error: %s\nRun '%s --help' for the %s.\n", vbd::printable(message).c_str(),
               help_command.c_str(), help_command == "vbd render" ? "options" : "scenes and options");
  return EXIT_USAGE;
}

int main_impl(int argc, char** argv) {
  RunOptions options;
  RenderCommand render;
  CLI::App app{"vbd " VBD_VERSION_STRING " - Vertex Block Descent elastic-body simulation", "vbd"};
  add_commands(app, options, render);
  std::string help_command = "vbd";
  try {
    const Parsed p = parse(app, argc, argv);
    if (p == Parsed::help) {
      std::fputs(help_text(app).c_str(), stdout);
      return EXIT_OK;
    }
    if (p == Parsed::version) {
      std::printf("vbd %s\n", VBD_VERSION_STRING);
      return EXIT_OK;
    }
    if (app.got_subcommand("render")) return render_command(render);
    help_command = "vbd run";
    if (is_scene_file(options.scene)) {
      // The file's settings are defaults under the options: the same command line again, on
      // top of them.
      RunOptions file = scene_file_defaults(options.scene, RunOptions{});
      RenderCommand unused;
      CLI::App again{"", "vbd"};
      add_commands(again, file, unused);
      parse(again, argc, argv);
      options = file;
    }
    check_run(options);
  } catch (const UsageError& e) {
    if (app.got_subcommand("render")) help_command = "vbd render";
    else if (app.got_subcommand("run")) help_command = "vbd run";
    return usage_error(e.what(), help_command);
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
