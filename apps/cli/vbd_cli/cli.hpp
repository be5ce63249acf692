// Command lines of the `vbd` app and the benchmark programs, through CLI11.
//
// CLI11 matches the arguments against the option table: `--name VALUE`, `--name=VALUE`, flags,
// a short alias (`-o`), `--` before positionals, unknown options kept aside. The values are
// then checked by each program's own typed parsers, so every message names the option and the
// range it expects ("--frames expects an integer in [1, 10000000], got 'abc'"), which CLI11's
// generic conversion errors do not. Kept by hand as well: "did you mean" for an unknown option
// (CLI11 has no suggestions); a value that starts with '-' (CLI11 takes only "-<digit>..." as
// a value) and an empty `--name=` (CLI11 would take the next argument instead), both folded
// into `--name=VALUE` before CLI11 sees them; and the help texts (scene lists and notes that
// CLI11's formatter does not lay out).
#pragma once

#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vbd::app {

// A bad command line; the message names the argument and what was expected (exit status 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct OptionInfo {
  std::string_view name;   // "--frames"
  std::string_view value;  // placeholder ("N"); empty for a flag
  std::string_view help = {};
  std::string_view alias = {};  // a short form ("-o"), or empty
};

struct ParsedArgs {
  std::vector<std::string> positionals;
  // The options in the order given, each with its value (empty for a flag); a repeated option
  // as often as it was given.
  std::vector<std::pair<std::string_view, std::string>> options;
};

// Parses `args` (the arguments after the command) against `table`. Throws UsageError for an
// unknown option (with the closest known name), an option without its value (named with its
// placeholder and help where the table has them), a value given to a flag, and anything else
// CLI11 refuses.
ParsedArgs parse_args(std::span<const std::string> args, std::span<const OptionInfo> table);
ParsedArgs parse_args(std::span<char*> args, std::span<const OptionInfo> table);

// " (did you mean 'x'?)" for the name in `names` closest to `given` (edit distance <= 2), else "".
std::string suggestion(std::string_view given, std::span<const std::string_view> names);

// 'text', with control characters and invalid UTF-8 escaped.
std::string quote(std::string_view s);

}  // namespace vbd::app
