// Pieces shared by the benchmark programs (bench/bench_*.cpp): the command line (CLI11, with
// the project's messages: vbd_cli/cli.hpp), the '#' comment lines of the CSV files (what ran,
// the command line, hardware threads, load average), the CSV/stdout writer, clocks and the
// median / minimum of repeated timings.
//
// A program declares its options on a CLI::App, bound to its variables, and hands it to
// parse_or_exit():
//
//   Options o;
//   CLI::App app{"what the program measures", "bench_x"};
//   vbd::app::set_help(app);
//   app.add_option("--sizes", o.sizes, "...")->delimiter(',')->check(vbd::app::at_least(1));
//   app.add_option("--clock", o.clock, "...")->check(CLI::IsMember({"wall", "cpu"}));
//   app.add_flag("--quick", o.quick, "...")->disable_flag_override();
//   bench::parse_or_exit(app, argc, argv);
//
// A bad value stops the program with "error: --sizes: expected a positive integer, got 'x'"
// and the help on stderr (exit status 2); --help and -h print the help on stdout (exit 0).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "vbd/core/simd.hpp"
#include "vbd_cli/cli.hpp"

namespace vbd::bench {

// ---- command line -------------------------------------------------------------------------

// A bad command line: the message names the option and what was expected.
using UsageError = app::UsageError;

// Parses the command line with `app`, then runs `check()` (checks of options together, which
// throw UsageError). A UsageError prints "error: <message>" and the help on stderr and exits
// with status 2; --help / -h print the help on stdout and exit with 0.
template <typename Check = void (*)()>
void parse_or_exit(CLI::App& app, int argc, char** argv, Check check = [] {}) {
  try {
    if (app::parse(app, argc, argv) != app::Parsed::run) {
      std::fputs(app::help_text(app).c_str(), stdout);
      std::exit(0);
    }
    check();
  } catch (const UsageError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    std::fputs(app::help_text(app).c_str(), stderr);
    std::exit(2);
  }
}

// ---- run context: command line, machine, load ------------------------------------------------

// The program's arguments joined by spaces, as they were given.
inline std::string command_line(int argc, char** argv) {
  std::string cmd;
  for (int k = 0; k < argc; ++k) {
    if (k) cmd += ' ';
    cmd += argv[k];
  }
  return cmd;
}

// The 1, 5 and 15 minute load averages from /proc/loadavg ("0.26 0.76 1.16"), "n/a" where
// there is none.
inline std::string load_average() {
  std::ifstream f("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  if (!(f >> a >> b >> c)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f %.2f %.2f", a, b, c);
  return buf;
}

inline unsigned hardware_threads() { return std::thread::hardware_concurrency(); }

// ---- output -------------------------------------------------------------------------------

// Creates the parent directories of `path` and opens it for writing; throws
// std::runtime_error "cannot write PATH: reason" when either fails.
inline std::ofstream open_output(const std::string& path) {
  const std::filesystem::path p(path);
  std::error_code ec;
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  if (ec) throw std::runtime_error("cannot write " + path + ": " + ec.message());
  std::ofstream f(p);
  if (!f) throw std::runtime_error("cannot write " + path);
  return f;
}

// Lines of a result table, to a CSV file (none for the path "") and, with `echo`, to stdout.
// Every line is flushed, so partial results survive an interrupted run.
class CsvWriter {
 public:
  CsvWriter() = default;
  explicit CsvWriter(const std::string& path, bool echo = true) : echo_(echo) {
    if (!path.empty()) file_ = open_output(path);
  }
  void line(const std::string& s) {
    if (echo_) {
      std::printf("%s\n", s.c_str());
      std::fflush(stdout);
    }
    if (file_.is_open()) {
      file_ << s << '\n';
      file_.flush();
    }
  }
  // A comment line: "# " + text.
  void comment(const std::string& text) { line("# " + text); }
  // The first comment lines of every benchmark CSV: "# <what ran>", "# command: <command>" and
  // the sweep's instruction set ("# simd: avx2 (supported: avx2)", vbd/core/simd.hpp).
  void header(const std::string& what, const std::string& command) {
    comment(what);
    comment("command: " + command);
    comment(std::string("simd: ") + vbd::to_string(vbd::simd_level()) +
            " (supported: " + vbd::to_string(vbd::supported_simd_level()) + ")");
  }

 private:
  std::ofstream file_;
  bool echo_ = true;
};

// A CsvWriter for `path`; on failure prints "error: cannot write PATH: reason" and exits with
// status 1.
inline CsvWriter open_csv_or_exit(const std::string& path, bool echo = true) {
  try {
    return CsvWriter(path, echo);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    std::exit(1);
  }
}

// ---- clocks -------------------------------------------------------------------------------

using WallClock = std::chrono::steady_clock;

// wall: elapsed (steady) time; cpu: the CPU time of the whole process, all threads summed.
enum class ClockKind { wall, cpu };

inline double ms_between(WallClock::time_point t0, WallClock::time_point t1) {
  return std::chrono::duration<double, std::milli>(t1 - t0).count();
}
inline double ms_since(WallClock::time_point t0) { return ms_between(t0, WallClock::now()); }
inline double seconds_since(WallClock::time_point t0) { return 1e-3 * ms_since(t0); }

// Milliseconds on the given clock from an arbitrary origin: differences are durations.
inline double now_ms(ClockKind kind) {
  if (kind == ClockKind::cpu) {
#if defined(CLOCK_PROCESS_CPUTIME_ID)
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
#else
    return 1e3 * double(std::clock()) / CLOCKS_PER_SEC;
#endif
  }
  return std::chrono::duration<double, std::milli>(WallClock::now().time_since_epoch()).count();
}

// ---- statistics of repeated timings ---------------------------------------------------------

// Median (mean of the middle two for an even count); 0 for no values.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

inline double minimum(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end());
}

// The p-quantile (0 <= p <= 1), linear between the sorted values; 0 for no values.
inline double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = p * double(v.size() - 1);
  const std::size_t lo = std::size_t(pos);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - double(lo)) * (v[hi] - v[lo]);
}

}  // namespace vbd::bench
