#include "vbd_cli/cli.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <cstddef>

#include "vbd/core/printable.hpp"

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

ParsedArgs parse_args(std::span<char*> args, std::span<const OptionInfo> table) {
  const std::vector<std::string> copy(args.begin(), args.end());
  return parse_args(copy, table);
}

ParsedArgs parse_args(std::span<const std::string> args, std::span<const OptionInfo> table) {
  auto find = [&](std::string_view name) -> const OptionInfo* {
    for (const OptionInfo& o : table)
      if (o.name == name || (!o.alias.empty() && o.alias == name)) return &o;
    return nullptr;
  };
  auto missing = [](const OptionInfo& o) {
    return UsageError(std::string(o.name) + " is missing its value" +
                      (o.help.empty() ? "" : " " + std::string(o.value) + ": " + std::string(o.help)));
  };
  // Folded into --name=VALUE before CLI11 sees them: a value after a known option that starts
  // with '-' but not "--" ("-x", "-.5"), which CLI11 would take for an option, and "--name="
  // with nothing after it, which CLI11 would fill from the next argument. A flag given a value
  // ("--quiet=1", "--quiet=true") is refused here: CLI11 takes "true" for a flag.
  std::vector<std::string> argv;
  bool positional_only = false;  // after "--"
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (positional_only || a == "--" || !a.starts_with("-")) {
      positional_only = positional_only || a == "--";
      argv.push_back(a);
      continue;
    }
    const std::size_t eq = a.find('=');
    const OptionInfo* o = find(std::string_view(a).substr(0, eq));
    if (!o) {
      argv.push_back(a);
      continue;
    }
    if (o->value.empty()) {
      if (eq != std::string::npos) throw UsageError(std::string(o->name) + " takes no value");
      argv.push_back(std::string(o->name));
    } else if (eq != std::string::npos) {
      if (eq + 1 == a.size()) {
        // --name= : an empty value, kept as one so the typed parser names it
        argv.push_back(std::string(o->name) + "=" + std::string(1, '\0'));
      } else {
        argv.push_back(std::string(o->name) + a.substr(eq));
      }
    } else if (i + 1 < args.size() && !args[i + 1].starts_with("--")) {
      argv.push_back(std::string(o->name) + "=" + (args[i + 1].empty() ? std::string(1, '\0') : args[i + 1]));
      ++i;
    } else {
      throw missing(*o);
    }
  }

  CLI::App app;
  app.set_help_flag();  // --help belongs to the command (its text lists scenes and notes)
  app.allow_extras();   // unknown options and positionals come back in order (below)
  std::vector<std::pair<const CLI::Option*, const OptionInfo*>> options;
  std::vector<std::string_view> names;
  for (const OptionInfo& o : table) {
    CLI::Option* opt = o.value.empty() ? app.add_flag(std::string(o.name))
                                       : app.add_option(std::string(o.name))->expected(1);
    opt->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    options.emplace_back(opt, &o);
    names.push_back(o.name);
    if (!o.alias.empty()) names.push_back(o.alias);
  }
  std::vector<std::string> reversed(argv.rbegin(), argv.rend());  // CLI11 reads from the back
  try {
    app.parse(reversed);
  } catch (const CLI::Error& e) {
    throw UsageError(e.what());
  }

  ParsedArgs r;
  // Unknown options first: in "--framez 3" the 3 is left over as a positional. Positionals are
  // CLI11's extras too, so that none is split ("[a,b]" is a list to a CLI11 positional).
  bool after_dashes = false;
  for (const std::string& extra : app.remaining()) {
    after_dashes = after_dashes || extra == "--";
    if (extra == "--") continue;
    const bool number = extra.size() > 1 && (std::isdigit(static_cast<unsigned char>(extra[1])) ||
                                              extra[1] == '.');
    if (!after_dashes && extra.size() > 1 && extra[0] == '-' && !number) {
      const std::string name = extra.substr(0, extra.find('='));
      throw UsageError("unknown option " + quote(name) + suggestion(name, names));
    }
    r.positionals.push_back(extra);
  }
  // Back into the order given: each parsed occurrence takes its option's next result.
  std::vector<std::size_t> used(options.size(), 0);
  for (const CLI::Option* opt : app.parse_order()) {
    for (std::size_t i = 0; i < options.size(); ++i) {
      if (options[i].first != opt) continue;
      const OptionInfo& info = *options[i].second;
      if (info.value.empty()) {
        r.options.emplace_back(info.name, std::string());
      } else {
        const std::string& v = opt->results().at(used[i]++);
        r.options.emplace_back(info.name, v == std::string(1, '\0') ? std::string() : v);
      }
    }
  }
  return r;
}

}  // namespace vbd::app
