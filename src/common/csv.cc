#include "common/csv.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "common/error.h"
#include "common/io.h"

namespace pf {

std::vector<double> Csv::Column(const std::string& name, const std::string& file) const {
  std::size_t c = 0;
  while (c < header.size() && header[c] != name) ++c;
  if (c == header.size()) throw Error(file + ": no column '" + name + "'");
  std::vector<double> out;
  out.reserve(rows.size());
  for (const auto& r : rows) {
    char* end = nullptr;
    const double v = c < r.size() ? std::strtod(r[c].c_str(), &end) : NAN;
    out.push_back(c < r.size() && end != r[c].c_str() ? v : NAN);
  }
  return out;
}

Csv ReadCsv(const std::string& file) {
  std::istringstream in(ReadFile(file));
  std::string line;
  Csv csv;
  auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::string cur;
    for (char ch : l) {
      if (ch == ',') {
        f.push_back(cur);
        cur.clear();
      } else if (ch != '\r') {
        cur += ch;
      }
    }
    f.push_back(cur);
    return f;
  };
  if (!std::getline(in, line)) throw Error(file + ": empty file");
  csv.header = split(line);
  while (std::getline(in, line))
    if (!line.empty()) csv.rows.push_back(split(line));
  return csv;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace pf
