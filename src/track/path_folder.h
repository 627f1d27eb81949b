// A folder of user paths (x,y,v_ref CSVs, track/path.h), e.g. real road
// geometry, driven by `compare --paths DIR` and `robustness --paths DIR` in
// place of the generated test tracks.
#pragma once

#include <string>
#include <vector>

#include "track/path.h"

namespace pf {

// One path of a folder: its file and the name results give it (the file's
// stem: roads/a2_exit.csv -> "a2_exit").
struct NamedPath {
  std::string name;
  std::string file;
  Path path;
};

// Every *.csv file directly in `dir`, sorted by file name (byte order, so
// the order is the same on every machine), each loaded with LoadPathCsv.
// Other files and subfolders are ignored. Throws pf::Error naming the
// folder if it is missing, not a folder, empty or holds no *.csv, and
// naming the file and line for a malformed CSV.
std::vector<NamedPath> LoadPathFolder(const std::string& dir);

}  // namespace pf
