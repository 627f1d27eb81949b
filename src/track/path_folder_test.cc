#include "track/path_folder.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/error.h"
#include "support/error_of.h"

namespace pf {
namespace {

namespace fs = std::filesystem;

const char* const kLine = "x,y,v_ref\n0,0,5\n1,0,5\n2,0,5\n";

std::string Folder(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/path_folder_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(PathFolder, EveryCsvInFileNameOrderNamedByItsStem) {
  const std::string dir = Folder("order");
  for (const char* f : {"b.csv", "B.csv", "a.csv", "a.b.csv"}) std::ofstream(dir + "/" + f) << kLine;
  std::ofstream(dir + "/c.csv") << "x,y,v_ref\n0,0,5\n0,3,6\n";
  // Not paths: another extension, a folder named like one.
  std::ofstream(dir + "/notes.txt") << "hello\n";
  std::ofstream(dir + "/upper.CSV") << kLine;
  fs::create_directories(dir + "/sub.csv");
  const std::vector<NamedPath> paths = LoadPathFolder(dir);
  ASSERT_EQ(paths.size(), 5u);
  const char* names[] = {"B", "a.b", "a", "b", "c"};  // byte order of the file names: "." < "c", upper case first
  for (std::size_t i = 0; i < paths.size(); ++i) {
    EXPECT_EQ(paths[i].name, names[i]);
    EXPECT_EQ(paths[i].file, dir + "/" + names[i] + ".csv");
  }
  ASSERT_EQ(paths[4].path.size(), 2u);
  EXPECT_EQ(paths[4].path.y[1], 3.0);
  EXPECT_EQ(paths[4].path.v_ref[1], 6.0);
  EXPECT_EQ(paths[4].path.s[1], 3.0);
}

TEST(PathFolder, ErrorsNameTheFolderOrTheFileAndLine) {
  const std::string empty = Folder("empty"), other = Folder("other"), bad = Folder("bad");
  std::ofstream(other + "/notes.txt") << "hello\n";
  std::ofstream(bad + "/a.csv") << kLine;
  std::ofstream(bad + "/b.csv") << "x,y,v_ref\n0,0,5\n1,zz,5\n";
  EXPECT_EQ(test::ErrorOf([&] { LoadPathFolder(empty); }),
            empty + ": the folder is empty (expected x,y,v_ref CSV files)");
  EXPECT_EQ(test::ErrorOf([&] { LoadPathFolder(other); }),
            other + ": no *.csv file in the folder (expected x,y,v_ref CSV files)");
  EXPECT_EQ(test::ErrorOf([&] { LoadPathFolder(bad); }), bad + "/b.csv:3: column 2 'zz' is not a number");
  EXPECT_EQ(test::ErrorOf([&] { LoadPathFolder(bad + "/a.csv"); }),
            bad + "/a.csv: not a folder (expected a folder of x,y,v_ref CSV files)");
  EXPECT_EQ(test::ErrorOf([&] { LoadPathFolder(bad + "/none"); }), bad + "/none: no such folder");
}

}  // namespace
}  // namespace pf
