// Command lines of the `vbd` app and the benchmark programs, declared with CLI11.
//
// Each program declares its options, flags, positionals and subcommands on a CLI::App, bound
// to typed variables, with CLI11's checks (CLI::Range, CLI::IsMember, ->needs, ->delimiter(',')
// for lists); CLI11 does the splitting, the conversion and the range errors. Kept here, by
// hand, is what CLI11 does not do:
//   - "did you mean" for an unknown option or command (CLI11 only lists the extras), and
//     "unexpected argument 'x' (the scene is already 'beam')" for a second positional;
//   - exit status 2 for every usage error (CLI11's exit codes are its own, 105, 109, ...);
//   - --help that wins over mistakes elsewhere on the line (CLI11 checks the values first);
//   - the help layout: "usage: ..." first, then the description and CLI11's option list;
//   - the validators below, for bounds CLI11 has no validator for: an integer bounded below
//     only, and finite numbers in intervals with open ends (CLI::Range is closed on both
//     sides and lets NaN through).
#pragma once

#include <CLI/CLI.hpp>

#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace vbd::app {

// A bad command line; the message names the argument and what was expected (exit status 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Sets the project's help flag (-h, --help, winning over other mistakes) and help layout on
// `app`; call it for the app and for each subcommand.
void set_help(CLI::App& app);

// What parse() found.
enum class Parsed { run, help, version };

// Parses the command line with `app` (argv[0] is the program). Returns help or version when
// one was asked for (the caller prints it: help_text() or the version); throws UsageError for
// anything CLI11 refuses, with CLI11's message, or for an unknown option or command a message
// naming it and the closest known name.
Parsed parse(CLI::App& app, int argc, char** argv);
Parsed parse(CLI::App& app, std::vector<std::string> args);  // the arguments after argv[0]

// The help of the (sub)command that was selected on the command line.
std::string help_text(const CLI::App& app);

// An integer >= min: "expected a positive integer, got '0'", "expected an integer >= 8, ...".
CLI::Validator at_least(long long min);

// A finite number in the interval lo..hi, each end open or closed: "expected a number in
// (0, 1), got '1.5'". Without bounds: any finite number.
CLI::Validator number_in(double lo = -std::numeric_limits<double>::infinity(), bool lo_open = true,
                         double hi = std::numeric_limits<double>::infinity(), bool hi_open = true);
// A finite number > 0.
CLI::Validator positive_number();

// " (did you mean 'x'?)" for the name in `names` closest to `given` (edit distance <= 2), else "".
std::string suggestion(std::string_view given, std::span<const std::string_view> names);
std::string suggestion(std::string_view given, const std::vector<std::string>& names);

// 'text', with control characters and invalid UTF-8 escaped.
std::string quote(std::string_view s);

// Heap bytes in use now, as the C library's allocator counts them (glibc >= 2.33: mallinfo2's
// small and mmapped blocks); -1 where it cannot say. For memory figures of a run (vbd run's
// summary, bench_memory), not for decisions.
long long heap_bytes_in_use();

}  // namespace vbd::app
