// Text for HTML and SVG (XML): the one escaper of the reports and plots.
#pragma once

#include <string>

namespace pf {

// `text` with & < > " ' as character references, safe in element content
// and in attribute values quoted either way.
inline std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace pf
