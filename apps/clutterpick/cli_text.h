#pragma once

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

// How the command line speaks to a user: help without the parser's jargon, and a suggestion for
// a mistyped subcommand or flag.
namespace clutterpick::app {

// Help texts: "--sims N  POMCP simulations per decision (default: 1000)" instead of CLI11's
// "--sims UINT:INT in [1 - 100000000]=1000".
class HelpFormatter : public CLI::Formatter {
 public:
  std::string make_option_name(const CLI::Option* option, bool positional) const override;
  std::string make_option_opts(const CLI::Option* option) const override;
  std::string make_option_desc(const CLI::Option* option) const override;
};

// The candidate closest to `word` by edit distance, when it is close enough to be a typo.
std::optional<std::string> Closest(const std::string& word,
                                   const std::vector<std::string>& candidates);

// The first word of `args` (argv without the program) that names no subcommand or no flag of
// its subcommand, as one line with a suggestion; nothing when every word is known. CLI11 alone
// says "A subcommand is required" for "valdate".
std::optional<std::string> UnknownWord(const CLI::App& app, const std::vector<std::string>& args);

}  // namespace clutterpick::app
