#include "track/path_folder.h"

#include <algorithm>
#include <filesystem>
#include <system_error>

#include "common/error.h"

namespace pf {

std::vector<NamedPath> LoadPathFolder(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw Error(dir + ": no such folder");
  if (!fs::is_directory(dir, ec)) throw Error(dir + ": not a folder (expected a folder of x,y,v_ref CSV files)");
  std::vector<std::string> names;
  bool empty = true;
  fs::directory_iterator it(dir, ec), end;
  if (ec) throw Error(dir + ": cannot list the folder (" + ec.message() + ")");
  for (; it != end; it.increment(ec)) {
    if (ec) throw Error(dir + ": cannot list the folder (" + ec.message() + ")");
    empty = false;
    const fs::path& p = it->path();
    if (p.extension() == ".csv" && !p.stem().empty() && it->is_regular_file(ec)) names.push_back(p.filename().string());
  }
  if (empty) throw Error(dir + ": the folder is empty (expected x,y,v_ref CSV files)");
  if (names.empty()) throw Error(dir + ": no *.csv file in the folder (expected x,y,v_ref CSV files)");
  std::sort(names.begin(), names.end());
  std::vector<NamedPath> out;
  for (const std::string& n : names) {
    NamedPath p;
    p.file = (fs::path(dir) / n).string();
    p.name = fs::path(n).stem().string();
    p.path = LoadPathCsv(p.file);
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace pf
