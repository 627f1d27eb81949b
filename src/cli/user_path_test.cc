// A user's own path at another waypoint spacing than the policies were
// trained at is resampled, and the user is told.
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "support/shell_test_support.h"

namespace {

TEST(UserPath, ACircleWithWaypointsEvery5mIsDrivenAsTheSameCircleAt1m) {
  const std::string dir = ::testing::TempDir() + "/user_path_" + std::to_string(::getpid());
  pf::RunShell("rm -rf '" + dir + "' && mkdir -p '" + dir + "'");
  {
    std::ofstream f(dir + "/circle.csv");
    f << "x,y,v_ref\n";
    const double r = 50.0;
    for (int i = 0; i <= static_cast<int>(2.0 * M_PI * r / 5.0); ++i)
      f << r * std::sin(i * 5.0 / r) << "," << r - r * std::cos(i * 5.0 / r) << ",8\n";
  }
  const std::string policy = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/policy.safetensors";
  const pf::ShellRun run = pf::RunShell("cd '" + dir + "' && " + PATHFOLLOW_CLI + " eval --policy " + policy +
                                        " --path circle.csv --out e --quiet 2>&1");
  ASSERT_EQ(run.status, 0) << run.out;
  EXPECT_NE(run.out.find("pathfollow: circle.csv: waypoints 5 m apart (median), resampled to waypoints every 1 m"),
            std::string::npos)
      << run.out;
  std::ifstream csv(dir + "/e/results.csv");
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  EXPECT_NE(row.find(",path_completed"), std::string::npos) << header << "\n" << row;
  EXPECT_NE(row.find(",100.000000,"), std::string::npos) << header << "\n" << row;
}

}  // namespace
