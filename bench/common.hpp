// Pieces shared by the benchmark programs (bench/bench_*.cpp): command-line parsing with
// clear error messages, comma-separated lists, the '#' comment lines of the CSV files (what
// ran, the command line, hardware threads, load average), the CSV/stdout writer, clocks and
// the median / minimum of repeated timings.
//
// A program lists its options (name, and whether a value follows) and describes them in a
// parse function over an Args cursor, handed both to parse_or_exit():
//
//   constexpr bench::Option OPTIONS[] = {{"--sizes"}, {"--clock"}, {"--quick", false}};
//   Options parse(bench::Args& a) {
//     Options o;
//     while (a.next()) {
//       if (a.is("--sizes")) o.sizes = a.integers<long>(1);
//       else if (a.is("--clock")) o.cpu = a.choice({"wall", "cpu"}) == "cpu";
//       else if (a.is("--quick")) o.quick = true;
//       else a.unknown();
//     }
//     return o;
//   }
//   const Options o = bench::parse_or_exit(argc, argv, USAGE, OPTIONS, parse);
//
// The app's CLI11 front end (vbd_cli/cli.hpp) splits the command line against the list
// (--name VALUE, --name=VALUE, flags, positionals, "--", unknown options with a suggestion);
// the cursor walks the result in the order given and its typed accessors check the values. A bad value stops the program with "error: --sizes:
// expected a comma-separated list of positive integers, got 'x'" and the usage text on stderr
// (exit status 2); --help and -h print the usage text on stdout (exit status 0).
#pragma once

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "vbd/core/simd.hpp"
#include "vbd_cli/cli.hpp"

namespace vbd::bench {

// ---- errors -------------------------------------------------------------------------------

// A bad command line: the message names the option and what was expected.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// --help or -h was given.
struct HelpRequested {};

// ---- values and lists ---------------------------------------------------------------------

// The non-empty items of a comma-separated list ("a,,b" gives a and b).
inline std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (begin <= s.size()) {
    std::size_t end = s.find(',', begin);
    if (end == std::string::npos) end = s.size();
    if (end > begin) out.push_back(s.substr(begin, end - begin));
    begin = end + 1;
  }
  return out;
}

// "a positive integer", "a non-negative integer", "an integer >= 3"; plural: "... integers".
inline std::string integer_bound_text(long long min, bool plural) {
  const char* noun = plural ? "integers" : "integer";
  if (min == 1) return std::string(plural ? "" : "a ") + "positive " + noun;
  if (min == 0) return std::string(plural ? "" : "a ") + "non-negative " + noun;
  if (min == std::numeric_limits<long long>::min()) return std::string(plural ? "" : "an ") + noun;
  return std::string(plural ? "" : "an ") + noun + " >= " + std::to_string(min);
}

// The whole of `text` as an integer of type T (decimal, no trailing characters, in T's range).
template <typename T>
bool to_integer(const std::string& text, T& out) {
  static_assert(std::is_integral_v<T>);
  if (text.empty() || std::isspace((unsigned char)text[0])) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (errno == ERANGE || *end != '\0' || v < (long long)std::numeric_limits<T>::min() ||
      v > (long long)std::numeric_limits<T>::max())
    return false;
  out = T(v);
  return true;
}

// The whole of `text` as a finite number.
inline bool to_number(const std::string& text, double& out) {
  if (text.empty() || std::isspace((unsigned char)text[0])) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (*end != '\0' || !std::isfinite(v)) return false;
  out = v;
  return true;
}

// `text` as an integer >= min; `what` names the value in the error ("--reps", "max_vertices").
template <typename T>
T parse_integer(const std::string& what, const std::string& text,
                long long min = std::numeric_limits<long long>::min()) {
  T v{};
  if (!to_integer(text, v) || (long long)v < min)
    throw UsageError(what + ": expected " + integer_bound_text(min, false) + ", got '" + text +
                     "'");
  return v;
}

// ---- the command-line cursor ----------------------------------------------------------------

// One option of a program's command line: its name, and whether a value follows it.
struct Option {
  const char* name;
  bool value = true;
};

// Walks the command line one option (or positional argument) at a time, in the order given;
// the typed accessors read the option's value and throw UsageError naming the option when it
// is malformed. --help / -h anywhere throw HelpRequested from next(). The splitting is the
// app's (vbd_cli/cli.hpp, CLI11): an unknown option, a missing value or a value given to a
// flag is an error there, with a suggestion for a near miss.
class Args {
 public:
  Args(int argc, char** argv, std::span<const Option> options)
      : Args(std::vector<std::string>(argv + 1, argv + std::max(argc, 1)), options) {}
  Args(const std::vector<std::string>& args, std::span<const Option> options) {
    for (const std::string& a : args)
      if (a == "--help" || a == "-h") help_ = true;
    if (help_) return;
    std::vector<app::OptionInfo> table;
    for (const Option& o : options) table.push_back({o.name, o.value ? "VALUE" : ""});
    app::ParsedArgs parsed;
    try {
      parsed = app::parse_args(args, table);
    } catch (const app::UsageError& e) {
      throw UsageError(e.what());
    }
    for (auto& [name, value] : parsed.options) items_.push_back({std::string(name), value, false});
    for (auto& p : parsed.positionals) items_.push_back({p, std::nullopt, true});
  }

  // Moves to the next option; false after the last one. --help / -h throw HelpRequested.
  bool next() {
    if (help_) throw HelpRequested{};
    if (pos_ >= items_.size()) return false;
    const Item& it = items_[pos_++];
    flag_ = it.text;
    value_ = it.value;
    positional_ = it.positional;
    return true;
  }
  const std::string& flag() const { return flag_; }
  bool is(const char* name) const { return flag_ == name; }

  [[noreturn]] void unknown() const {
    throw UsageError((positional_ ? "unexpected argument '" : "unknown option '") + flag_ + "'");
  }
  // A message about the current option: "--cells: <what>".
  [[noreturn]] void fail(const std::string& what) const { throw UsageError(flag_ + ": " + what); }

  // The raw value after the option.
  std::string value() {
    if (!value_) throw UsageError(flag_ + " takes no value");  // a flag read as an option
    std::string v = std::move(*value_);
    value_.reset();
    return v;
  }

  template <typename T = int>
  T integer(long long min = std::numeric_limits<long long>::min()) {
    return parse_integer<T>(flag_, value(), min);
  }

  // A finite number, > 0 when `positive`.
  double number(bool positive = false) {
    const std::string v = value();
    double d = 0;
    if (!to_number(v, d) || (positive && !(d > 0)))
      fail(std::string("expected a ") + (positive ? "positive " : "") + "number, got '" + v + "'");
    return d;
  }

  // One of `allowed`.
  std::string choice(std::initializer_list<const char*> allowed) {
    const std::string v = value();
    if (!contains(allowed.begin(), allowed.end(), v))
      fail("expected " + alternatives(allowed.begin(), allowed.end(), " or ") + ", got '" + v +
           "'");
    return v;
  }

  // A non-empty list of integers >= min; exactly `count` items when count > 0.
  template <typename T = int>
  std::vector<T> integers(long long min = std::numeric_limits<long long>::min(),
                          std::size_t count = 0) {
    const std::string v = value();
    std::vector<T> out;
    bool ok = true;
    for (const std::string& item : split_list(v)) {
      T x{};
      ok = ok && to_integer(item, x) && (long long)x >= min;
      out.push_back(x);
    }
    if (!ok || out.empty() || (count > 0 && out.size() != count))
      fail("expected " + list_text(count) + integer_bound_text(min, true) + ", got '" + v + "'");
    return out;
  }

  // A non-empty list of finite numbers; exactly `count` items when count > 0.
  std::vector<double> numbers(std::size_t count = 0) {
    const std::string v = value();
    std::vector<double> out;
    bool ok = true;
    for (const std::string& item : split_list(v)) {
      double x = 0;
      ok = ok && to_number(item, x);
      out.push_back(x);
    }
    if (!ok || out.empty() || (count > 0 && out.size() != count))
      fail("expected " + list_text(count) + "numbers, got '" + v + "'");
    return out;
  }

  // A list of names, possibly empty.
  std::vector<std::string> names() { return split_list(value()); }

  // A non-empty list of names, each one of `allowed`.
  template <typename Range>
  std::vector<std::string> names(const Range& allowed) {
    const std::string v = value();
    std::vector<std::string> out = split_list(v);
    const auto b = std::begin(allowed), e = std::end(allowed);
    bool ok = !out.empty();
    for (const std::string& item : out) ok = ok && contains(b, e, item);
    if (!ok)
      fail("expected a comma-separated list of " + alternatives(b, e, ", ") + ", got '" + v +
           "'");
    return out;
  }
  std::vector<std::string> names(std::initializer_list<const char*> allowed) {
    return names<std::initializer_list<const char*>>(allowed);
  }

 private:
  template <typename It>
  static bool contains(It b, It e, const std::string& v) {
    return std::any_of(b, e, [&](const char* a) { return v == a; });
  }
  template <typename It>
  static std::string alternatives(It b, It e, const char* last) {
    std::string s;
    for (It it = b; it != e; ++it) {
      if (it != b) s += std::next(it) == e ? last : ", ";
      s += *it;
    }
    return s;
  }
  static std::string list_text(std::size_t count) {
    return count > 0 ? std::to_string(count) + " comma-separated "
                     : std::string("a comma-separated list of ");
  }

  struct Item {
    std::string text;                  // the option's name, or a positional argument
    std::optional<std::string> value;  // the option's value; none for a flag or a positional
    bool positional = false;
  };
  std::vector<Item> items_;
  bool help_ = false;
  std::size_t pos_ = 0;
  std::string flag_;
  std::optional<std::string> value_;
  bool positional_ = false;
};

// Runs parse(args) over the command line, split against `options`. A UsageError prints
// "error: <message>" and `usage` on stderr and exits with status 2; --help / -h print `usage`
// on stdout and exit with 0.
template <typename Parse>
auto parse_or_exit(int argc, char** argv, const char* usage, std::span<const Option> options,
                   Parse&& parse) {
  try {
    Args args(argc, argv, options);
    return parse(args);
  } catch (const HelpRequested&) {
    std::fputs(usage, stdout);
    std::exit(0);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    std::fputs(usage, stderr);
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
