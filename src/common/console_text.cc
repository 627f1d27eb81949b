#include "common/console_text.h"

#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <vector>

namespace pf {
namespace {

bool StartsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

// Removes `code` backticks, `**` bold markers (or turns them into ANSI bold)
// and the `\|` escape of a table cell.
std::string PlainInline(const std::string& s, bool bold_escapes) {
  std::string out;
  bool bold = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 1 < s.size() && (s[i + 1] == '|' || s[i + 1] == '*' || s[i + 1] == '`')) {
      out += s[++i];
    } else if (s[i] == '*' && i + 1 < s.size() && s[i + 1] == '*') {
      bold = !bold;
      if (bold_escapes) out += bold ? "\x1b[1m" : "\x1b[22m";
      ++i;
    } else if (s[i] == '`') {
      // a code span's backticks are dropped; its text stays
    } else {
      out += s[i];
    }
  }
  if (bold && bold_escapes) out += "\x1b[22m";
  return out;
}

// Width on a terminal: code points, without ANSI escape sequences.
std::size_t DisplayWidth(const std::string& s) {
  std::size_t w = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == 0x1b) {  // ESC [ ... letter
      while (i < s.size() && !((s[i] >= 'A' && s[i] <= 'Z') || (s[i] >= 'a' && s[i] <= 'z'))) ++i;
      continue;
    }
    if ((c & 0xC0) != 0x80) ++w;  // not a UTF-8 continuation byte
  }
  return w;
}

// The cells of a table row "| a | b \| c |": split on unescaped '|'.
std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::size_t i = line.find('|') + 1;
  for (; i < line.size(); ++i) {
    if (line[i] == '\\' && i + 1 < line.size()) {
      cell += line[i];
      cell += line[++i];
    } else if (line[i] == '|') {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell += line[i];
    }
  }
  std::string rest = cell;
  if (rest.find_first_not_of(" \t\r") != std::string::npos) cells.push_back(rest);  // no closing '|'
  for (std::string& c : cells) {
    const std::size_t b = c.find_first_not_of(' ');
    const std::size_t e = c.find_last_not_of(' ');
    c = b == std::string::npos ? std::string() : c.substr(b, e - b + 1);
  }
  return cells;
}

bool IsRuleRow(const std::vector<std::string>& cells) {
  if (cells.empty()) return false;
  for (const std::string& c : cells)
    if (c.empty() || c.find_first_not_of(":-") != std::string::npos || c.find('-') == std::string::npos) return false;
  return true;
}

// A Markdown table as aligned columns, two spaces apart, with a rule of '-'
// under the header; the alignment of each column from the rule row (right
// for "---:", left otherwise).
std::string PlainTable(const std::vector<std::string>& lines, bool bold_escapes) {
  std::vector<std::vector<std::string>> rows;
  std::vector<bool> right;
  bool has_rule = false;
  for (const std::string& l : lines) {
    std::vector<std::string> cells = Cells(l);
    if (!has_rule && rows.size() == 1 && IsRuleRow(cells)) {
      has_rule = true;
      for (const std::string& c : cells) right.push_back(c.back() == ':' && c.front() != ':');
      continue;
    }
    for (std::string& c : cells) c = PlainInline(c, bold_escapes);
    rows.push_back(std::move(cells));
  }
  std::size_t ncol = 0;
  for (const auto& r : rows) ncol = std::max(ncol, r.size());
  std::vector<std::size_t> width(ncol, 0);
  for (const auto& r : rows)
    for (std::size_t c = 0; c < r.size(); ++c) width[c] = std::max(width[c], DisplayWidth(r[c]));
  std::string out;
  for (std::size_t ri = 0; ri < rows.size(); ++ri) {
    std::string line;
    for (std::size_t c = 0; c < ncol; ++c) {
      const std::string cell = c < rows[ri].size() ? rows[ri][c] : std::string();
      const std::string pad(width[c] - DisplayWidth(cell), ' ');
      if (c > 0) line += "  ";
      line += c < right.size() && right[c] ? pad + cell : cell + pad;
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out += line + "\n";
    if (ri == 0 && has_rule) {
      std::size_t total = 0;
      for (std::size_t c = 0; c < ncol; ++c) total += width[c] + (c > 0 ? 2 : 0);
      out += std::string(total, '-') + "\n";
    }
  }
  return out;
}

}  // namespace

std::string PlainTextOfMarkdown(const std::string& markdown, bool bold_escapes) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < markdown.size()) {
    std::size_t end = markdown.find('\n', start);
    if (end == std::string::npos) end = markdown.size();
    lines.push_back(markdown.substr(start, end - start));
    start = end + 1;
  }
  const bool final_newline = !markdown.empty() && markdown.back() == '\n';
  std::string out;
  for (std::size_t i = 0; i < lines.size();) {
    std::string l = lines[i];
    const std::size_t lead = l.find_first_not_of(' ');
    if (lead != std::string::npos && l[lead] == '|') {
      std::vector<std::string> table;
      while (i < lines.size()) {
        const std::size_t b = lines[i].find_first_not_of(' ');
        if (b == std::string::npos || lines[i][b] != '|') break;
        table.push_back(lines[i++].substr(b));
      }
      out += PlainTable(table, bold_escapes);
      continue;
    }
    if (StartsWith(l, "#")) {  // "## Heading" -> "Heading"
      const std::size_t b = l.find_first_not_of('#');
      if (b != std::string::npos && l[b] == ' ') l = l.substr(b + 1);
    }
    out += PlainInline(l, bold_escapes);
    ++i;
    if (i < lines.size() || final_newline) out += "\n";
  }
  return out;
}

bool IsTerminal(std::FILE* stream) { return isatty(fileno(stream)) == 1; }

void PrintDocument(const std::string& markdown) {
  if (!IsTerminal(stdout)) {
    std::fputs(markdown.c_str(), stdout);
    return;
  }
  const char* no_color = std::getenv("NO_COLOR");
  const char* term = std::getenv("TERM");
  const bool bold = (no_color == nullptr || no_color[0] == '\0') && !(term != nullptr && std::strcmp(term, "dumb") == 0);
  std::fputs(PlainTextOfMarkdown(markdown, bold).c_str(), stdout);
}

}  // namespace pf
