#include "train/train_observer.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace pf {

const std::string* LogRow::Find(const std::string& name) const {
  for (std::size_t i = 0; i < names.size() && i < values.size(); ++i)
    if (names[i] == name) return &values[i];
  return nullptr;
}

double LogRow::Number(const std::string& name) const {
  const std::string* v = Find(name);
  if (!v || v->empty()) return std::numeric_limits<double>::quiet_NaN();
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(v->c_str(), &end);
  if (end != v->c_str() + v->size() || errno == ERANGE) return std::numeric_limits<double>::quiet_NaN();
  return d;
}

namespace {

std::string Join(const std::vector<std::string>& cells, std::size_t n) {
  std::string out;
  for (std::size_t i = 0; i < n && i < cells.size(); ++i) {
    if (i > 0) out += ',';
    out += cells[i];
  }
  return out + "\n";
}

}  // namespace

std::string LogRow::CsvHeader() const { return Join(names, csv_columns); }
std::string LogRow::CsvLine() const { return Join(values, csv_columns); }

}  // namespace pf
