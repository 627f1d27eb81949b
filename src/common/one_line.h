// Keeps error messages on one line when they quote user input.
#pragma once

#include <cstdio>
#include <string>

namespace pf {

// `text` with line breaks and other control characters written as escapes
// (\n, \r, \t, \xNN): a message that quotes user input stays one line.
inline std::string OneLine(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", u);
      out += hex;
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace pf
