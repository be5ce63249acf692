#include "vbd_cli/cli.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <memory>
#include <sstream>
#include <system_error>

#include "vbd/core/printable.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace vbd::app {
namespace {

// Levenshtein distance, for "did you mean" hints.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// CLI11's help with "usage: ..." first (CLI11 puts the description first), so that the help
// of every program starts with its usage line.
class UsageFirst : public CLI::Formatter {
 public:
  std::string make_help(const CLI::App* app, std::string name, CLI::AppFormatMode mode) const override {
    if (mode == CLI::AppFormatMode::Sub) return CLI::Formatter::make_help(app, name, mode);
    std::stringstream out;
    out << make_usage(app, name) << make_description(app) << make_positionals(app)
        << make_groups(app, mode) << make_subcommands(app, mode) << '\n' << make_footer(app);
    return out.str();
  }
};

// "-3", "-.5": a value, not an option.
bool is_number(std::string_view s) {
  return s.size() > 1 && s[0] == '-' && (std::isdigit(static_cast<unsigned char>(s[1])) || s[1] == '.');
}

// The (sub)command the command line selected last.
const CLI::App* selected(const CLI::App& app) {
  const CLI::App* cmd = &app;
  while (!cmd->get_subcommands().empty()) cmd = cmd->get_subcommands().front();
  return cmd;
}

// CLI11 lists the arguments it did not expect ("The following arguments were not expected:
// 3 --framez"); this names the first one, as an unknown option or command with the closest
// known name, or as a positional too many with the one already given.
std::string extras_message(const CLI::App& app, const std::vector<std::string>& extras) {
  const CLI::App* cmd = selected(app);
  const std::string& x = extras.front();
  if (x.size() > 1 && x[0] == '-' && !is_number(x)) {
    const std::string name = x.substr(0, x.find('='));
    std::vector<std::string> names;
    for (const CLI::Option* o : cmd->get_options()) {
      for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
      for (const std::string& s : o->get_snames()) names.push_back("-" + s);
    }
    return "unknown option " + quote(name) + suggestion(name, names);
  }
  const auto subs = cmd->get_subcommands([](const CLI::App*) { return true; });
  if (cmd == &app && !subs.empty()) {
    std::vector<std::string> names;
    std::string list;
    for (const CLI::App* s : subs) {
      names.push_back(s->get_name());
      list += (list.empty() ? "'" : ", '") + s->get_name() + "'";
    }
    return "unknown command " + quote(x) + suggestion(x, names) + "; expected one of " + list;
  }
  std::string note;
  for (const CLI::Option* o : cmd->get_options([](const CLI::Option* o) { return o->get_positional(); }))
    if (o->count() > 0) {
      note = " (the " + o->get_name() + " is already " + quote(o->results().front()) + ")";
      break;
    }
  return "unexpected argument " + quote(x) + note;
}

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::string quote(std::string_view s) { return "'" + printable(s) + "'"; }

std::string suggestion(std::string_view given, std::span<const std::string_view> names) {
  std::string best;
  std::size_t best_d = 3;  // suggest only close matches
  for (std::string_view n : names) {
    const std::size_t d = edit_distance(given, n);
    if (d < best_d) {
      best_d = d;
      best = n;
    }
  }
  return best.empty() ? "" : " (did you mean '" + best + "'?)";
}

std::string suggestion(std::string_view given, const std::vector<std::string>& names) {
  const std::vector<std::string_view> views(names.begin(), names.end());
  return suggestion(given, std::span<const std::string_view>(views));
}

void set_help(CLI::App& app) {
  app.set_help_flag();
  // Thrown as soon as it is read: CLI11's own help flag is looked at only after every value
  // was converted and checked, so a mistake elsewhere on the line would hide the help.
  app.add_flag_callback("-h,--help", [] { throw CLI::CallForHelp(); }, "show this help")
      ->trigger_on_parse();
  auto layout = std::make_shared<UsageFirst>();
  layout->label("Usage", "usage");
  layout->column_width(26);
  app.formatter(layout);
}

Parsed parse(CLI::App& app, int argc, char** argv) {
  return parse(app, std::vector<std::string>(argv + std::min(argc, 1), argv + std::max(argc, 1)));
}

Parsed parse(CLI::App& app, std::vector<std::string> args) {
  std::reverse(args.begin(), args.end());  // CLI11 reads from the back
  try {
    app.parse(args);
  } catch (const CLI::CallForHelp&) {
    return Parsed::help;
  } catch (const CLI::CallForAllHelp&) {
    return Parsed::help;
  } catch (const CLI::CallForVersion&) {
    return Parsed::version;
  } catch (const CLI::ParseError& e) {
    // An argument CLI11 did not expect is the first thing to name ("vbd rnu" is first of all
    // an unknown command, then a missing one).
    const std::vector<std::string> extras = app.remaining(true);
    const bool extras_first = dynamic_cast<const CLI::ExtrasError*>(&e) != nullptr ||
                              dynamic_cast<const CLI::RequiredError*>(&e) != nullptr;
    if (extras_first && !extras.empty()) throw UsageError(extras_message(app, extras));
    throw UsageError(e.what());
  }
  return Parsed::run;
}

std::string help_text(const CLI::App& app) {
  const CLI::App* cmd = selected(app);
  return cmd == &app ? app.help() : cmd->help(cmd->get_parent()->get_name());  // "vbd run"
}

CLI::Validator at_least(long long min) {
  const std::string what = min == 1   ? "a positive integer"
                           : min == 0 ? "a non-negative integer"
                                      : "an integer >= " + std::to_string(min);
  return CLI::Validator(
      [min, what](std::string& s) -> std::string {
        long long v = 0;
        const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        if (s.empty() || r.ec != std::errc{} || r.ptr != s.data() + s.size() || v < min)
          return "expected " + what + ", got " + quote(s);
        return {};
      },
      "INT >= " + std::to_string(min));
}

CLI::Validator number_in(double lo, bool lo_open, double hi, bool hi_open) {
  const bool bounded = std::isfinite(lo) || std::isfinite(hi);
  const std::string range = std::string(lo_open ? "(" : "[") + number_text(lo) + ", " +
                            number_text(hi) + (hi_open ? ")" : "]");
  const std::string what = bounded ? "a number in " + range : "a finite number";
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        double v = 0;
        const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        const bool ok = !s.empty() && r.ec == std::errc{} && r.ptr == s.data() + s.size() &&
                        std::isfinite(v) && (lo_open ? v > lo : v >= lo) &&
                        (hi_open ? v < hi : v <= hi);
        return ok ? std::string() : "expected " + what + ", got " + quote(s);
      },
      bounded ? "NUMBER in " + range : "NUMBER");
}

CLI::Validator positive_number() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        double v = 0;
        const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        if (s.empty() || r.ec != std::errc{} || r.ptr != s.data() + s.size() || !std::isfinite(v) ||
            !(v > 0))
          return "expected a positive number, got " + quote(s);
        return {};
      },
      "NUMBER > 0");
}

long long heap_bytes_in_use() {
#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 33))
  const struct mallinfo2 mi = mallinfo2();
  return static_cast<long long>(mi.uordblks) + static_cast<long long>(mi.hblkhd);
#else
  return -1;
#endif
}

}  // namespace vbd::app
