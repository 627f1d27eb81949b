// `pathfollow report`: the shipped model folder (tracked by git in this
// repository) is refused with a one-line error and left as it is; --out
// writes its report elsewhere.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "common/io.h"
#include "support/shell_test_support.h"

namespace {

TEST(ReportCommand, TheShippedModelFolderNeedsOut) {
  const std::string models = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default";
  if (pf::RunShell("git -C " + std::string(PATHFOLLOW_SOURCE_DIR) + " ls-files --error-unmatch models/default/config.toml"
                   " > /dev/null 2>&1").status != 0)
    GTEST_SKIP() << "not a git checkout, or git is not installed";
  const bool had_report = pf::FileExists(models + "/report.html");
  const pf::ShellRun refused = pf::RunShell(std::string(PATHFOLLOW_CLI) + " report " + models + " 2>&1");
  EXPECT_NE(refused.status, 0);
  EXPECT_EQ(refused.out.find('\n'), refused.out.size() - 1) << "one line: " << refused.out;
  EXPECT_NE(refused.out.find("tracked by git"), std::string::npos) << refused.out;
  EXPECT_NE(refused.out.find("pass --out FILE"), std::string::npos) << refused.out;
  EXPECT_EQ(pf::FileExists(models + "/report.html"), had_report) << "the folder is left as it was";

  const std::string out = ::testing::TempDir() + "/report_command_default";
  std::filesystem::remove_all(out);
  const pf::ShellRun ok =
      pf::RunShell(std::string(PATHFOLLOW_CLI) + " report " + models + " --out " + out + "/page.html 2>&1");
  ASSERT_EQ(ok.status, 0) << ok.out;
  const std::string html = pf::ReadFile(out + "/page.html");
  EXPECT_NE(html.find("id=\"verdict\""), std::string::npos);
  EXPECT_NE(html.find("best classical: "), std::string::npos) << "models/default holds comparison.json";
  EXPECT_TRUE(pf::FileExists(out + "/figures/training_completion.svg"));
}

}  // namespace
