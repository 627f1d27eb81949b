#include "common/io.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "support/error_of.h"

#include "common/error.h"
#include "common/process.h"

namespace pf {
namespace {

using pf::test::ErrorOf;

std::string Fresh(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/io_test_" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The atomic write renames a temporary over its target: over a link, FIFO or
// device that would replace it with a regular file. Such targets are refused.
TEST(WriteFileAtomic, RefusesAnOutputThatIsNotARegularFile) {
  const std::string dir = Fresh("nonregular");
  WriteFileAtomic(dir + "/target", "kept");
  std::filesystem::create_symlink(dir + "/target", dir + "/link");
  ASSERT_EQ(::mkfifo((dir + "/fifo").c_str(), 0644), 0);
  EXPECT_NE(ErrorOf([&] { WriteFileAtomic(dir + "/link", "new"); }).find("it is a symbolic link"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { WriteFileAtomic(dir + "/fifo", "new"); }).find("it is a FIFO"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { WriteFileAtomic(dir, "new"); }).find("it is a folder"), std::string::npos);
  EXPECT_TRUE(std::filesystem::is_symlink(dir + "/link"));
  EXPECT_TRUE(std::filesystem::is_fifo(dir + "/fifo"));
  EXPECT_EQ(ReadFile(dir + "/target"), "kept");
  // A regular file or a new name is written; no temporary is left behind.
  WriteFileAtomic(dir + "/target", "new");
  WriteFileAtomic(dir + "/other", "x");
  EXPECT_EQ(ReadFile(dir + "/target"), "new");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 4);
}

TEST(WriteFileAtomic, ReplacesAStaleTemporaryButNeverFollowsALinkThere) {
  const std::string dir = Fresh("stale");
  const std::string tmp = dir + "/out.tmp." + std::to_string(::getpid());
  WriteFileAtomic(tmp, "stale");  // as a killed process of the same pid left it
  WriteFileAtomic(dir + "/out", "fresh");
  EXPECT_EQ(ReadFile(dir + "/out"), "fresh");
  EXPECT_FALSE(FileExists(tmp));
  WriteFileAtomic(dir + "/victim", "kept");
  std::filesystem::create_symlink(dir + "/victim", tmp);
  EXPECT_NE(ErrorOf([&] { WriteFileAtomic(dir + "/out", "x"); }), "(no error)");
  EXPECT_EQ(ReadFile(dir + "/victim"), "kept");
}

TEST(ReadFile, StopsAtTheLimitOfItsKind) {
  const std::string dir = Fresh("limit");
  WriteFileAtomic(dir + "/f", "0123456789");
  EXPECT_EQ(ReadFile(dir + "/f", FileLimit{10, "a test file"}), "0123456789");
  EXPECT_EQ(ErrorOf([&] { ReadFile(dir + "/f", FileLimit{9, "a test file"}); }),
            "'" + dir + "/f' is larger than 0 MiB, the most a test file may be");
  // An endless stream ends at the limit, not in std::bad_alloc.
  EXPECT_EQ(ErrorOf([] { ReadFile("/dev/zero", kConfigFileLimit); }),
            "'/dev/zero' is larger than 16 MiB, the most a config, conditions or sweep file may be");
  EXPECT_NE(ErrorOf([] { ReadFile("/no/such/file"); }).find("cannot open '/no/such/file'"), std::string::npos);
  // A FIFO nobody writes to reads as empty, it does not hang.
  ASSERT_EQ(::mkfifo((dir + "/fifo").c_str(), 0644), 0);
  EXPECT_EQ(ReadFile(dir + "/fifo"), "");
  EXPECT_EQ(ErrorOf([&] { ReadFile(dir); }), "'" + dir + "' is a folder, not a file");
}

TEST(RunTool, NoShellTheToolsOwnErrorAndStatus) {
  const ToolRun r = RunTool({"sh", "-c", "echo out; echo first >&2; echo last >&2; exit 3"}, true);
  EXPECT_EQ(r.status, 3);
  EXPECT_EQ(r.output, "out\n");
  EXPECT_EQ(r.LastError(), "last");
  // An argument is one argv entry: ; and $() are not run.
  const ToolRun echo = RunTool({"echo", "a; touch /tmp/pf_never $(id)"}, true);
  EXPECT_EQ(echo.output, "a; touch /tmp/pf_never $(id)\n");
  const ToolRun missing = RunTool({"pf-no-such-tool"});
  EXPECT_NE(missing.status, 0);
  EXPECT_NE(missing.LastError().find("pf-no-such-tool"), std::string::npos);
  EXPECT_TRUE(ToolOnPath("sh"));
  EXPECT_FALSE(ToolOnPath("pf-no-such-tool"));
  EXPECT_EQ(AsOperand("-x.gif"), "./-x.gif");
  EXPECT_EQ(AsOperand("x.gif"), "x.gif");
}

}  // namespace
}  // namespace pf
