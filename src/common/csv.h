// The result CSVs the project writes itself (progress.csv, track logs,
// waypoint files), read back by the report and the run summaries: a header
// row, then rows of cells; columns are looked up by name.
#pragma once

#include <string>
#include <vector>

namespace pf {

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // blank lines skipped

  // The named column as numbers; non-numeric or missing cells become NaN.
  // Throws pf::Error "FILE: no column 'NAME'" (file is only for the message).
  std::vector<double> Column(const std::string& name, const std::string& file) const;
};

// Throws pf::Error naming the file if it is missing or empty.
Csv ReadCsv(const std::string& file);

// One cell for writing: as is, or quoted (RFC 4180: in double quotes, inner
// quotes doubled) if it holds a comma, a quote or a line break, the way
// spreadsheets and pandas read it. The project's own names never need it.
std::string CsvField(const std::string& s);

}  // namespace pf
