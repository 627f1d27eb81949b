// Small text helpers for tests that check generated files (SVG, HTML).
#pragma once

#include <cstddef>
#include <string>

namespace pf {

// How many times `what` occurs in `s` (overlapping occurrences count).
inline std::size_t CountOf(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

}  // namespace pf
