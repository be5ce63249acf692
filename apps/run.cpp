#include "run.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <concepts>
#include <csignal>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "render.hpp"
#include "scene_file.hpp"
#include "scenes.hpp"
#include "vbd/config.hpp"
#include "vbd/core/parallel.hpp"
#include "vbd/core/printable.hpp"
#include "vbd/core/simd.hpp"
#include "vbd/io/scene.hpp"
#include "vbd/io/tet_io.hpp"
#include "vbd/solver/solver.hpp"
#include "vbd_cli/cli.hpp"
#if VBD_APP_DEVICE_BACKEND
#include "vbd/cuda/solver.hpp"
#endif

#if defined(_WIN32)
#include <io.h>
#define VBD_ISATTY _isatty
#define VBD_FILENO _fileno
#else
#include <unistd.h>
#define VBD_ISATTY isatty
#define VBD_FILENO fileno
#endif

namespace vbd::app {
namespace {

using Clock = std::chrono::steady_clock;

// SIGINT / SIGTERM: the run stops after the current step (see run_scene). The handler only
// records the signal; SA_RESETHAND makes a second one act as usual (terminate at once).
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_stop_signal(int sig) { g_signal = sig; }

void install_stop_handlers() {
  g_signal = 0;
#if defined(_WIN32)
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
#else
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
#endif
}

const char* signal_name(int sig) { return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal"; }

// Progress on stderr. On a terminal: one bar rewritten with '\r' (at most ~10 times a second,
// and for the last frame); otherwise a line every 10 frames (and for the last one) so logs
// stay short. Both show frames/s (wall clock, output included), ms and sweeps per step, the
// relative residual and the contact count.
class Progress {
 public:
  Progress(bool enabled, int frames)
      : m_enabled(enabled),
        m_tty(VBD_ISATTY(VBD_FILENO(stderr)) != 0),
        m_frames(frames),
        m_start(Clock::now()) {}

  // contacts: the contact count at the frame's end, < 0 for a scene without contacts.
  void frame(int done, double ms_per_step, double iterations, double residual,
             long long contacts = -1) {
    if (!m_enabled) return;
    const auto now = Clock::now();
    if (m_tty && done != m_frames && now - m_last < std::chrono::milliseconds(100)) return;
    if (!m_tty && done % 10 != 0 && done != m_frames) return;
    m_last = now;
    const double elapsed = std::chrono::duration<double>(now - m_start).count();
    const double fps = elapsed > 0 ? done / elapsed : 0.0;
    char res[32];
    if (residual >= 0) std::snprintf(res, sizeof res, "%.2e", residual);
    else std::snprintf(res, sizeof res, "n/a");
    char con[48] = "";
    if (contacts >= 0) std::snprintf(con, sizeof con, "  %lld contacts", contacts);
    if (m_tty) {
      constexpr int WIDTH = 24;
      const int filled = int(double(WIDTH) * done / std::max(1, m_frames));
      char bar[WIDTH + 1];
      for (int k = 0; k < WIDTH; ++k) bar[k] = k < filled ? '#' : '-';
      bar[WIDTH] = '\0';
      const double eta = fps > 0 ? (m_frames - done) / fps : 0.0;
      std::fprintf(stderr,
                   "\r[%s] %*d/%d  %6.1f frames/s  %7.2f ms/step  %5.1f it/step  res %s%s  ETA %.0fs   ",
                   bar, digits(m_frames), done, m_frames, fps, ms_per_step, iterations, res, con,
                   eta);
    } else {
      std::fprintf(stderr,
                   "frame %*d/%d  %6.1f frames/s  %8.3f ms/step  %5.1f it  rel. residual %s%s\n",
                   digits(m_frames), done, m_frames, fps, ms_per_step, iterations, res, con);
    }
    std::fflush(stderr);
    m_open_line = m_tty;
  }
  // Ends a '\r' line before anything else is printed.
  void finish() {
    if (m_open_line) std::fputc('\n', stderr);
    m_open_line = false;
  }

 private:
  static int digits(int n) { return int(std::to_string(n).size()); }
  bool m_enabled, m_tty;
  int m_frames;
  Clock::time_point m_start, m_last{};
  bool m_open_line = false;
};

// Calls f(block) for each block of the model, in the order of its element list.
template <typename Real, typename Elements, typename F>
void for_each_block(const Model<Real, Elements>& model, F&& f) {
  std::apply([&](const auto&... block) { (f(block), ...); }, model.blocks());
}

// The element type of a block.
template <typename B>
using type_of = typename std::remove_cvref_t<B>::Type;

// Every cell of the model over all its vertices, for .vtu frames, by the element types'
// traits (energy/traits.hpp): tets (SURFACE tetrahedron), triangles (SURFACE triangle: the
// membranes) and two-vertex elements (springs) as lines; the rest (bending hinges) are not
// cells. Re-read each frame: tearing changes the model.
template <typename Real>
OutputTopology model_cells(const Model<Real>& model) {
  OutputTopology t;
  t.vertices.resize(std::size_t(model.num_vertices()));
  for (std::size_t v = 0; v < t.vertices.size(); ++v) t.vertices[v] = Index(v);
  for_each_block(model, [&](const auto& b) {
    using E = type_of<decltype(b)>;
    if constexpr (surface_kind<E>() == SurfaceKind::tetrahedron) {
      for (const auto& e : b.elements) t.tets.push_back({e.v[0], e.v[1], e.v[2], e.v[3]});
    } else if constexpr (surface_kind<E>() == SurfaceKind::triangle) {
      for (const auto& e : b.elements) t.triangles.push_back({e.v[0], e.v[1], e.v[2]});
    } else if constexpr (E::VERTICES == 2) {
      for (const auto& e : b.elements) t.lines.push_back({e.v[0], e.v[1]});
    }
  });
  return t;
}

// A measured figure, or null for one that was not measured (negative) or is not finite.
nlohmann::ordered_json json_number(double v, bool negative_is_null = false) {
  if (!std::isfinite(v) || (negative_is_null && v < 0)) return nullptr;
  return v;
}

template <typename Real>
std::string element_breakdown(const Model<Real>& model) {
  std::string s;
  std::apply(
      [&](const auto&... block) {
        (
            [&](const auto& b) {
              if (b.empty()) return;
              using E = typename std::remove_cvref_t<decltype(b)>::Type;
              s += std::string(s.empty() ? "" : ", ") + std::to_string(b.elements.size()) + ' ' +
                   E::NAME;
            }(block),
            ...);
      },
      model.blocks());
  return s;
}

// The membrane triangles (the types whose SURFACE trait is triangle) of the model as it is
// now, over the vertices they use (in model order). Tearing changes both between frames, so
// cloth scenes call this for every frame they write.
template <typename Real>
OutputTopology membrane_topology(const Model<Real>& model) {
  OutputTopology t;
  std::vector<std::array<Index, 3>> tris;
  for_each_block(model, [&](const auto& b) {
    if constexpr (surface_kind<type_of<decltype(b)>>() == SurfaceKind::triangle)
      for (const auto& e : b.elements) tris.push_back({e.v[0], e.v[1], e.v[2]});
  });
  std::vector<Index> local(std::size_t(model.num_vertices()), -1);
  for (const auto& tri : tris)
    for (Index v : tri) local[v] = 0;
  for (std::size_t v = 0; v < local.size(); ++v)
    if (local[v] == 0) {
      local[v] = Index(t.vertices.size());
      t.vertices.push_back(Index(v));
    }
  t.triangles.reserve(tris.size());
  for (const auto& tri : tris) t.triangles.push_back({local[tri[0]], local[tri[1]], local[tri[2]]});
  return t;
}

// Membrane triangles (SURFACE triangle) of the model as it is now.
template <typename Real>
std::size_t membrane_count(const Model<Real>& model) {
  std::size_t n = 0;
  for_each_block(model, [&](const auto& b) {
    if constexpr (surface_kind<type_of<decltype(b)>>() == SurfaceKind::triangle)
      n += b.elements.size();
  });
  return n;
}

// Bending hinges (TEAR hinge: the elements tearing moves with the triangles).
template <typename Real>
std::size_t hinge_count(const Model<Real>& model) {
  std::size_t n = 0;
  for_each_block(model, [&](const auto& b) {
    if constexpr (tear_role<type_of<decltype(b)>>() == TearRole::hinge) n += b.elements.size();
  });
  return n;
}

// Elements the step tore, where the library's StepReport says (a `torn_elements` count or
// list); -1 when it does not.
template <typename Report>
long long torn_in_step(const Report& r) {
  if constexpr (requires { { r.torn_elements } -> std::convertible_to<long long>; })
    return static_cast<long long>(r.torn_elements);
  else if constexpr (requires { r.torn_elements.size(); })
    return static_cast<long long>(r.torn_elements.size());
  else
    return -1;
}

SolverSettings make_settings(const RunOptions& o) {
  SolverSettings s;
  s.iterations = o.iterations;
  s.residual_tolerance = o.tolerance;
  s.chebyshev = o.chebyshev;
  if (o.rho) s.chebyshev_rho = *o.rho;
  s.line_search = o.line_search;
  s.coarse_correction = o.coarse;
  s.psd_projection = o.psd;
  return s;
}

std::string solver_flags(const RunOptions& o, const SolverSettings& s) {
  std::string f = std::to_string(s.iterations) + " iterations";
  if (s.residual_tolerance > 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, " max, tolerance %g", s.residual_tolerance);
    f += buf;
  }
  if (s.chebyshev) {
    char buf[64];
    std::snprintf(buf, sizeof buf, ", chebyshev (rho %g)", s.chebyshev_rho);
    f += buf;
  }
  if (s.drag > 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, ", drag %g /s", s.drag);
    f += buf;
  }
  if (s.line_search) f += ", line search";
  if (s.coarse_correction) f += ", coarse correction";
  if (!s.psd_projection) f += ", no PSD projection";
  // Scene-file keys without a flag, when not at their default.
  if (!s.initial_guess_energy_guard) f += ", no initial-guess energy guard";
  if (s.min_chunk_vertices != SolverSettings{}.min_chunk_vertices)
    f += ", chunks of >= " + std::to_string(s.min_chunk_vertices) + " vertices";
  f += o.use_float ? ", float" : ", double";
  return f;
}

}  // namespace

template <typename Real>
int run_scene(const RunOptions& o) {
  if (o.threads > 0) {
    if (!VBD_WITH_OPENMP)
      std::fprintf(stderr, "vbd: warning: --threads ignored: this build has no OpenMP\n");
    set_num_threads(o.threads);
  }

  // A scene file: what it will take, before anything is allocated.
  if (is_scene_file(o.scene) && !o.quiet) {
    const SceneDescription d = read_scene(o.scene);
    const SceneSize z = estimate_scene_size(d);
    std::fprintf(stderr, "vbd: scene %s: %zu object%s, %s%llu vertices, %s%llu elements, about %s%.1f MiB\n",
                 printable(o.scene).c_str(), d.objects.size(), d.objects.size() == 1 ? "" : "s",
                 z.exact ? "" : "~", static_cast<unsigned long long>(z.vertices), z.exact ? "" : "~",
                 static_cast<unsigned long long>(z.elements), z.exact ? "" : "~",
                 double(z.bytes) / double(1 << 20));
  }
  SceneFileState file_state;  // initial state and settings of a .json scene file
  // The summary's heap_bytes: what building and running the scene holds (vbd_cli/cli.hpp).
  const long long heap_at_start = heap_bytes_in_use();
  Scene<Real> scene = is_scene_file(o.scene) ? load_scene_file<Real>(o.scene, file_state)
                                             : build_scene<Real>(o.scene);
  // Create the output directory before simulating, so a bad --out fails at once.
  std::optional<FrameWriter> writer;
  if (!o.out_dir.empty())
    writer.emplace(o.out_dir, o.format, std::move(scene.output), o.frames, o.overwrite);
  // An unwritable --summary-json fails now, not after the run (after --out, which may be
  // the folder it goes into).
  if (!o.summary_json.empty()) check_writable(o.summary_json, "--summary-json");

  SolverSettings settings = make_settings(o);
  settings.gravity = scene.gravity;
  validate(settings, "settings");
  const bool with_contacts = scene.contacts != nullptr;
  // The run itself, for either solver (vbd::Solver, vbd::cuda::CudaSolver).
  auto simulate = [&](auto& solver) -> int {
  // .vtu frames hold the simulated cells; the static colliders go next to them as OBJ.
  if (writer)
    write_colliders(scene.colliders, writer->directory(),
                    o.format == MeshFormat::vtu ? MeshFormat::obj : o.format);
  std::optional<RunRenderer> renderer;
  if (writer && o.render_every > 0) {
    std::optional<double> floor_y;
    for (const auto& p : solver.model().planes())
      if (p.normal[1] > 0.99) floor_y = double(p.point[1]);
    renderer.emplace(writer->directory(), o.render_every, floor_y, scene.colliders, o.frames);
  }
  // Always through solver.model(), never a reference kept across steps: tearing changes the
  // model during the run.
  const Index vertices_at_start = solver.model().num_vertices();
  const std::size_t triangles_at_start = membrane_count(solver.model());

  const double h = 1.0 / (o.fps * o.substeps);
  const std::int64_t total_steps = std::int64_t(o.frames) * o.substeps;
  Progress progress(!o.quiet, o.frames);

  std::int64_t stalled_steps = 0, non_finite_steps = 0, incompressible_steps = 0;
  std::string failed_status;  // the status of the failed step, empty when none failed
  int interrupted = 0;        // the signal that stopped the run, 0 when none
  install_stop_handlers();
  double sum_ms = 0.0, max_ms = 0.0, sum_res = 0.0, sum_iters = 0.0, max_res = -1.0;
  int max_iters = 0, frames_done = 0;
  const auto run_start = Clock::now();
  auto wall_s = [&] { return std::chrono::duration<double>(Clock::now() - run_start).count(); };
  std::int64_t steps = 0, res_count = 0;
  StepReport last;
  long long torn = 0;
  bool torn_reported = false;
  long long sum_contacts = 0, max_contacts = 0;
  // --summary-json: the figures of the human summary, machine-readable (also for a failed run).
  auto write_json = [&](const char* status, const std::string& error) {
    if (o.summary_json.empty()) return;
    const double wall = wall_s();
    nlohmann::ordered_json j;
    j["status"] = status;
    if (!error.empty()) j["error"] = error;
    j["scene"] = scene.name;
    j["description"] = scene.description;
    j["precision"] = o.use_float ? "float" : "double";
    j["backend"] = o.backend;
    j["threads"] = max_threads();
    if (o.backend == "cpu") j["simd"] = to_string(simd_level());  // the CPU solver's copy
    j["frames"] = o.frames;
    j["frames_done"] = frames_done;
    j["substeps"] = o.substeps;
    j["steps"] = steps;
    j["h"] = json_number(h);
    j["simulated_time_s"] = json_number(double(steps) * h);
    j["wall_time_s"] = json_number(wall);
    j["frames_per_second"] = json_number(wall > 0 ? frames_done / wall : 0.0);
    j["ms_per_step_mean"] = json_number(steps > 0 ? sum_ms / double(steps) : 0.0);
    j["ms_per_step_max"] = json_number(max_ms);
    j["sweeps_per_step_mean"] = json_number(steps > 0 ? sum_iters / double(steps) : 0.0);
    j["sweeps_per_step_max"] = max_iters;
    j["relative_residual_final"] = json_number(last.relative_residual, true);
    j["relative_residual_mean"] =
        res_count > 0 ? json_number(sum_res / double(res_count)) : nlohmann::ordered_json();
    j["relative_residual_max"] = json_number(max_res, true);
    j["non_finite_steps"] = non_finite_steps;
    j["stalled_steps"] = stalled_steps;
    j["near_incompressible_steps"] = incompressible_steps;
    j["failed_status"] =
        failed_status.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(failed_status);
    if (interrupted) j["interrupted_by"] = signal_name(interrupted);
    j["contacts_max"] = with_contacts ? nlohmann::ordered_json(max_contacts) : nlohmann::ordered_json();
    j["contacts_final"] =
        with_contacts ? nlohmann::ordered_json(last.contacts) : nlohmann::ordered_json();
    j["torn_elements"] = torn_reported ? nlohmann::ordered_json(torn) : nlohmann::ordered_json();
    j["vertices"] = solver.model().num_vertices();
    j["elements"] = solver.model().num_elements();
    // Heap in use now minus before the scene was built (the scene, the solver, the output
    // buffers); null where the C library cannot say.
    const long long heap_now = heap_bytes_in_use();
    j["heap_bytes"] = heap_at_start >= 0 && heap_now >= 0
                          ? nlohmann::ordered_json(heap_now - heap_at_start)
                          : nlohmann::ordered_json();
    j["output_dir"] =
        writer ? nlohmann::ordered_json(writer->directory().string()) : nlohmann::ordered_json();
    j["frame_format"] = writer ? nlohmann::ordered_json(std::string(extension(o.format)))
                               : nlohmann::ordered_json();
    j["pngs_written"] = renderer ? renderer->written() : 0;
    // Strings from scene files and error messages may hold bytes that are not UTF-8: written as
    // U+FFFD, never a failed summary.
    write_text_atomically(o.summary_json,
                          j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) +
                              "\n");
  };
  for (int frame = 1; frame <= o.frames; ++frame) {
    if (g_signal) {
      interrupted = g_signal;
      break;
    }
    double frame_ms = 0.0, frame_iters = 0.0, frame_res = 0.0;
    int frame_res_count = 0;
    for (int sub = 0; sub < o.substeps && !g_signal; ++sub) {
      const auto t0 = Clock::now();
      last = solver.step(h);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      ++steps;
      if (last.status == StepStatus::non_finite) ++non_finite_steps;
      // A failed step: any status but ok, and a residual that is NaN or Inf (never "ok").
      const bool bad_residual = std::isnan(last.relative_residual) || std::isinf(last.relative_residual);
      if (!last.ok() || bad_residual) {
        progress.finish();
        failed_status = last.ok() ? "non_finite_residual" : to_string(last.status);
        const std::string what = !last.ok() ? last.message
                                            : "the relative residual is not finite (" +
                                                  std::string(std::isnan(last.relative_residual) ? "NaN" : "Inf") +
                                                  "): the state overflowed";
        std::fprintf(stderr, "vbd: error: step %lld (frame %d) failed (%s): %s\n",
                     static_cast<long long>(steps), frame, failed_status.c_str(),
                     printable(what).c_str());
        write_json("failed", "step " + std::to_string(steps) + " (frame " + std::to_string(frame) +
                                 ") failed (" + failed_status + "): " + what);
        return EXIT_FAILURE_RUN;
      }
      if (last.stalled) {
        if (stalled_steps == 0) {
          progress.finish();
          std::fprintf(stderr,
                       "vbd: warning: step %lld (frame %d) stalled: the relative residual %.3g did "
                       "not fall (further stalled steps are counted and reported at the end)\n",
                       static_cast<long long>(steps), frame, last.relative_residual);
        }
        ++stalled_steps;
      }
      if (last.near_incompressible) {
        if (incompressible_steps == 0) {
          progress.finish();
          std::fprintf(stderr,
                       "vbd: warning: step %lld (frame %d): the material is more nearly "
                       "incompressible (lambda/mu = %.3g) than %d sweeps per step resolve "
                       "(lambda/mu <= 10 x sweeps, 250 x with --coarse): bending and other "
                       "volume-preserving motion is frozen, the body is stiffer than its "
                       "material; lower the Poisson ratio, raise the sweeps or use --coarse "
                       "(further such steps are counted)\n",
                       static_cast<long long>(steps), frame, solver.max_lame_ratio(),
                       last.iterations);
        }
        ++incompressible_steps;
      }
      if (const long long t = torn_in_step(last); t >= 0) {
        torn += t;
        torn_reported = true;
      }
      sum_contacts += last.contacts;
      max_contacts = std::max(max_contacts, (long long)last.contacts);
      frame_ms += ms;
      max_ms = std::max(max_ms, ms);
      frame_iters += last.iterations;
      max_iters = std::max(max_iters, last.iterations);
      max_res = std::max(max_res, last.relative_residual);
      if (last.relative_residual >= 0) {
        frame_res += last.relative_residual;
        ++frame_res_count;
      }
    }
    sum_ms += frame_ms;
    sum_iters += frame_iters;
    sum_res += frame_res;
    res_count += frame_res_count;
    progress.frame(frame, frame_ms / o.substeps, frame_iters / o.substeps,
                   frame_res_count > 0 ? frame_res / frame_res_count : -1.0,
                   with_contacts ? (long long)last.contacts : -1);
    if (g_signal) {
      // Stopped inside this frame: it is discarded (not written), the earlier ones are
      // complete (every file is written to a temporary name, then renamed).
      interrupted = g_signal;
      break;
    }
    frames_done = frame;
    if (writer) {
      try {
        const bool png = renderer && renderer->due(frame - 1);
        OutputTopology cloth;
        if (scene.cloth && (png || o.format != MeshFormat::vtu))
          cloth = membrane_topology(solver.model());
        const OutputTopology& shown = scene.cloth ? cloth : writer->topology();
        if (o.format == MeshFormat::vtu)
          writer->write<Real>(frame - 1, solver.positions(), frame / o.fps,
                              model_cells(solver.model()), solver.velocities());
        else
          writer->write<Real>(frame - 1, solver.positions(), frame / o.fps, shown);
        if (png) renderer->render<Real>(frame - 1, solver.positions(), shown);
      } catch (...) {
        progress.finish();  // the caller's error message starts on a fresh line
        throw;
      }
    }
  }
  progress.finish();
  if (!interrupted && g_signal) interrupted = g_signal;  // after the last frame was written
  // .vtu frames: a ParaView collection listing them with their times.
  if (writer && o.format == MeshFormat::vtu) {
    std::vector<PvdEntry> entries;
    for (int k = 0; k < frames_done; ++k)
      entries.push_back({(k + 1) / o.fps, writer->frame_path(k).filename()});
    const std::filesystem::path pvd = writer->directory() / "frames.pvd";
    write_atomically(pvd, [&](const std::filesystem::path& tmp) { write_pvd(tmp, entries); });
  }
  if (interrupted) {
    std::fprintf(stderr,
                 "vbd: interrupted by %s after step %lld: %d of %d frames complete%s; the frame "
                 "in progress was discarded\n",
                 signal_name(interrupted), static_cast<long long>(steps), frames_done, o.frames,
                 writer ? " and written" : "");
    write_json("interrupted", std::string("interrupted by ") + signal_name(interrupted));
    if (!o.summary_json.empty())
      std::fprintf(stderr, "vbd: summary JSON: %s\n", printable(o.summary_json).c_str());
    return 128 + interrupted;
  }

  const Model<Real>& model = solver.model();
  Index fixed = 0;
  for (auto c : model.constraints()) fixed += c == VertexConstraint::fixed ? 1 : 0;
  Vec3d lo{{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
            std::numeric_limits<double>::infinity()}};
  Vec3d hi = -lo;
  for (const auto& p : solver.positions())
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(p[k]));
      hi[k] = std::max(hi[k], double(p[k]));
    }

  std::printf("scene:          %s (%s)\n", printable(scene.name).c_str(),
              printable(scene.description).c_str());
  // The CPU solver's instruction set (vbd/core/simd.hpp), or the device backend.
  const std::string where = o.backend == "cpu" ? std::string(", simd ") + to_string(simd_level())
                                               : ", backend " + o.backend;
  std::printf("solver:         %s, %d thread%s%s\n", solver_flags(o, solver.settings()).c_str(),
              max_threads(), max_threads() == 1 ? "" : "s", where.c_str());
  std::printf("vertices:       %d (%d fixed)\n", model.num_vertices(), fixed);
  std::printf("elements:       %zu (%s)\n", model.num_elements(), element_breakdown(model).c_str());
  if (scene.cloth) {
    std::printf("triangles:      %zu membranes\n", membrane_count(model));
    std::printf("hinges:         %zu dihedral bending\n", hinge_count(model));
  }
  std::printf("colors:         %d\n", model.coloring().num_colors());
  std::printf("steps:          %lld (%d frames x %d substeps, h = %.4g s, simulated %.4g s)\n",
              static_cast<long long>(steps), o.frames, o.substeps, h, double(total_steps) * h);
  std::printf("ms per step:    avg %.3f, max %.3f (total %.1f ms)\n", sum_ms / double(steps),
              max_ms, sum_ms);
  std::printf("iterations:     avg %.2f, max %d per step\n", sum_iters / double(steps), max_iters);
  if (stalled_steps > 0) {
    std::printf("stalled steps:  %lld of %lld (the residual did not fall)\n",
                static_cast<long long>(stalled_steps), static_cast<long long>(steps));
    std::fprintf(stderr, "vbd: warning: %lld of %lld steps stalled (the residual did not fall)\n",
                 static_cast<long long>(stalled_steps), static_cast<long long>(steps));
  }
  if (incompressible_steps > 0) {
    std::printf("unresolved:     %lld of %lld steps too few sweeps for lambda/mu = %.3g\n",
                static_cast<long long>(incompressible_steps), static_cast<long long>(steps),
                solver.max_lame_ratio());
  }
  if (res_count > 0)
    std::printf("rel. residual:  avg %.3e, last %.3e\n", sum_res / double(res_count),
                last.relative_residual);
  else
    std::printf("rel. residual:  not measured\n");
  if (scene.cloth && model.has_tearing()) {
    const long long removed = (long long)triangles_at_start - (long long)membrane_count(model);
    const long long added = (long long)model.num_vertices() - (long long)vertices_at_start;
    std::printf("tearing:        %lld triangles removed, %lld vertices added", removed, added);
    if (torn_reported) std::printf(" (%lld torn elements reported)", torn);
    else std::printf(" (this library reports no torn elements)");
    std::printf("\n");
  }
  // StepReport::active_plane_contacts counts the vertices pushed by any contact: planes and,
  // with a contact set, mesh contacts too.
  if (!model.planes().empty() || with_contacts)
    std::printf("contacts:       %d vertices %s at the end\n", last.active_plane_contacts,
                with_contacts ? "in contact (planes or meshes)" : "on a plane");
  if (with_contacts)
    std::printf("mesh contacts:  %d at the end, avg %.1f, max %lld per step (%zu collider%s)\n",
                last.contacts, double(sum_contacts) / double(steps), max_contacts,
                scene.colliders.size(), scene.colliders.size() == 1 ? "" : "s");
  if (with_contacts) {
    const auto& n = scene.contacts->detection_count();
    std::printf("broad phase:    %zu searches, %zu detections reused the kept candidates "
                "(candidate_margin %g)\n",
                n.searches, n.reuses, scene.contacts->params().candidate_margin);
    if (n.bound_searches + n.bound_reuses > 0)
      std::printf("bound refresh:  %zu, %zu of them reused the kept pairs, %.1f ms in all\n",
                  n.bound_searches + n.bound_reuses, n.bound_reuses, n.bound_ms);
  }
  std::printf("bounding box:   [%.4f, %.4f, %.4f] .. [%.4f, %.4f, %.4f]\n", lo[0], lo[1], lo[2],
              hi[0], hi[1], hi[2]);
  if (writer)
    std::printf("frames written: %d to %s (%s .. %s)\n", o.frames,
                printable(writer->directory().string()).c_str(),
                writer->frame_path(0).filename().string().c_str(),
                writer->frame_path(o.frames - 1).filename().string().c_str());
  if (writer && o.format == MeshFormat::vtu)
    std::printf("collection:     %s (open in ParaView)\n",
                printable((writer->directory() / "frames.pvd").string()).c_str());
  if (!writer) std::printf("frames written: none (use --out DIR)\n");
  if (renderer)
    std::printf("pictures:       %d PNG (every %d frames) to %s\n", renderer->written(),
                o.render_every, printable(writer->directory().string()).c_str());
  const double wall = wall_s();
  std::printf("wall time:      %.3f s (%.1f frames/s)\n", wall, wall > 0 ? o.frames / wall : 0.0);
  write_json("ok", "");
  if (!o.summary_json.empty())
    std::printf("summary JSON:   %s\n", printable(o.summary_json).c_str());
  return EXIT_OK;
  };

  if (o.backend == "cpu") {
    Solver<Real> solver(std::move(scene.model), settings);
    if (is_scene_file(o.scene)) apply_scene_file_state(solver, file_state);
    if (with_contacts) solver.set_contacts(scene.contacts, scene.ccd_interval);
    return simulate(solver);
  }
#if VBD_APP_DEVICE_BACKEND
  if (o.backend != cuda::device_system())
    throw InvalidInput(o.backend == "cuda"
                           ? "--backend cuda: this vbd was built without CUDA (its device backend "
                             "runs on the CPU cores: --backend omp); configure with "
                             "-DVBD_WITH_CUDA=ON for cuda"
                           : "--backend omp: this vbd's device backend is the CUDA one (--backend "
                             "cuda); omp is the device backend of builds without CUDA");
  if (with_contacts)
    throw InvalidInput("--backend " + o.backend +
                       ": the scene has mesh contacts (a mesh or sphere collider, self or body "
                       "contact), which the device backend does not run yet; use --backend cpu");
  cuda::CudaSolver<Real> solver(std::make_shared<const Model<Real>>(std::move(scene.model)), settings);
  if (is_scene_file(o.scene)) apply_scene_file_state(solver, file_state);
  return simulate(solver);
#else
  throw InvalidInput("--backend " + o.backend +
                     ": this vbd was built without the device backend (configure with "
                     "-DVBD_WITH_CUDA=ON for cuda)");
#endif
}

template int run_scene<float>(const RunOptions&);
template int run_scene<double>(const RunOptions&);

}  // namespace vbd::app
