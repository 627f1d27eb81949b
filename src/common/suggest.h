// "Did you mean ...?" for a mistyped name: of option names, subcommands,
// config keys, sections and controller names.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace pf {

// Levenshtein distance (insertions, deletions, substitutions; bytes).
std::size_t EditDistance(const std::string& a, const std::string& b);

// " (did you mean X?)" when X, one of `candidates`, is at most two edits
// from `word` or starts with it (an abbreviation); the nearest such X, the
// first of equals. "" when none is.
std::string DidYouMean(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace pf
