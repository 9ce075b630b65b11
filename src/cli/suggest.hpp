// Did-you-mean for the command line: a misspelt subcommand (`quadsim montecarl`) or long option
// (`--thread`) gets the nearest name that exists, by edit distance.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace quadsim::cli {

/// Levenshtein distance between a and b (insertions, deletions, substitutions of one character each).
std::size_t edit_distance(const std::string& a, const std::string& b);

/// After a parse error of `argv` against `app`: "did you mean ...?" lines for each word that names no
/// subcommand or no long option of the subcommand it follows, with the nearest name within edit distance
/// max(2, length/3) (or that starts with the word); "" if there is none.
std::string did_you_mean(CLI::App& app, int argc, const char* const* argv);

}  // namespace quadsim::cli
