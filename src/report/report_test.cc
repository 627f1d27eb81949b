#include "report/report.h"

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <regex>

#include <gtest/gtest.h>

#include "agent/policy.h"
#include "agent/trainer.h"
#include "common/error.h"
#include "common/io.h"
#include "eval/results_io.h"
#include "report/svg_plot.h"

namespace pf {
namespace {

// A folder per test: ctest runs the tests of this file in parallel
// processes, which must not share (and delete) one run folder.
std::string SmallRunWithEval() {
  const std::string dir =
      ::testing::TempDir() + "/report_run_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::remove_all(dir);
  Config cfg;
  cfg.train.epochs = 1;
  cfg.train.episodes_per_epoch = 8;
  cfg.train.initial_explore_episodes = 4;
  cfg.train.learning_starts = 64;
  cfg.train.validate_every = 2;  // validations after episodes 4, 6, 8
  cfg.train.validation_tracks = 3;
  TrainOptions o;
  o.run_dir = dir;
  o.progress_line = false;
  const TrainSummary s = Train(cfg, o);
  PolicyController policy(s.policy_file);
  PathFollowEnv env(cfg.vehicle, cfg.env, cfg.path);
  WriteEvalResults(EvaluateOnSeeds(policy, env, cfg.eval, true), dir + "/eval");
  return dir;
}

int Shell(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(SvgPlot, MovingAverage) {
  const std::vector<double> v = {0, 0, 3, 0, 0};
  const std::vector<double> m = MovingAverage(v, 3);
  EXPECT_DOUBLE_EQ(m[0], 0.0);
  EXPECT_DOUBLE_EQ(m[1], 1.0);
  EXPECT_DOUBLE_EQ(m[2], 1.0);
  EXPECT_DOUBLE_EQ(m[4], 0.0);
}

TEST(SvgPlot, RendersSeriesAndMarkers) {
  PlotSpec p;
  p.title = "t";
  p.series.push_back({"a", {0, 1, 2}, {0, 1, 4}});
  p.markers.push_back({1.0, "m"});
  const std::string svg = RenderSvg(p);
  EXPECT_NE(svg.find("<polyline class=\"series\""), std::string::npos);
  EXPECT_NE(svg.find(">m</text>"), std::string::npos);
  EXPECT_EQ(svg, RenderSvg(p));
}

TEST(Report, WritesHtmlAndFigures) {
  const std::string run = SmallRunWithEval();
  ReportOptions o;
  o.run_dir = run;
  const std::string html_file = WriteReport(o);
  const std::string html = ReadFile(html_file);
  EXPECT_NE(html.find("id=\"table1\""), std::string::npos);
  EXPECT_NE(html.find("0.115"), std::string::npos) << "the paper's average cte is shown";
  EXPECT_NE(html.find("[ddpg]"), std::string::npos) << "the config is shown";
  for (const char* f : {"training_cte_per_m", "training_dv_per_m", "training_reward_per_step", "training_completion",
                        "track_06_path", "track_06_cte", "track_06_dv", "validation_reward", "validation_abs_dv",
                        "validation_cte"})
    EXPECT_TRUE(FileExists(run + "/figures/" + f + ".svg")) << f;
  std::size_t svgs = 0;
  for (std::size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) ++svgs;
  EXPECT_EQ(svgs, 10u);
  // Which weights the policy file holds, from its metadata.
  EXPECT_NE(html.find("id=\"selection\">Policy: best: validated after episode "), std::string::npos);
}

TEST(Report, MissingInputsAreClearErrors) {
  ReportOptions o;
  o.run_dir = ::testing::TempDir() + "/no_such_run";
  try {
    WriteReport(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("progress.csv"), std::string::npos) << e.what();
  }
}

// Opens the report in headless Chromium: the table and all figures must be in
// the rendered DOM, and the screenshot must not be blank.
TEST(Report, RendersInHeadlessChromium) {
  if (!FileExists("/usr/bin/chromium")) GTEST_SKIP() << "chromium is not installed (scripts/install_deps.sh installs it)";
  const std::string run = SmallRunWithEval();
  ReportOptions o;
  o.run_dir = run;
  const std::string html_file = std::filesystem::absolute(WriteReport(o)).string();
  const std::string flags =
      "--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking "
      "--disable-component-update --disable-sync --hide-scrollbars --window-size=1200,3000 --user-data-dir=" +
      run + "/chromium-profile";
  const std::string dom = run + "/dom.html";
  ASSERT_EQ(Shell("timeout 120 /usr/bin/chromium " + flags + " --dump-dom file://" + html_file + " > " + dom +
                " 2>/dev/null"), 0);
  const std::string rendered = ReadFile(dom);
  EXPECT_NE(rendered.find("id=\"table1\""), std::string::npos);
  std::size_t polylines = 0;
  for (std::size_t at = rendered.find("class=\"series\""); at != std::string::npos;
       at = rendered.find("class=\"series\"", at + 1))
    ++polylines;
  EXPECT_GE(polylines, 14u) << "4 training figures x 2 series + 3 validation + path (2) + cte + dv";

  // A screenshot of the report against one of an empty page of the same size:
  // a blank PNG compresses to a few kilobytes.
  const std::string shot = run + "/report.png", blank = run + "/blank.png";
  const std::string empty_html = run + "/empty.html";
  WriteFileAtomic(empty_html, "<!DOCTYPE html><html><body></body></html>");
  ASSERT_EQ(Shell("timeout 120 /usr/bin/chromium " + flags + " --screenshot=" + shot + " file://" + html_file +
                " >/dev/null 2>&1"), 0);
  ASSERT_EQ(Shell("timeout 120 /usr/bin/chromium " + flags + " --screenshot=" + blank + " file://" +
                std::filesystem::absolute(empty_html).string() + " >/dev/null 2>&1"), 0);
  const std::size_t shot_size = ReadFile(shot).size(), blank_size = ReadFile(blank).size();
  EXPECT_GT(shot_size, 10 * blank_size) << "report screenshot " << shot_size << " B, blank page " << blank_size << " B";
}

}  // namespace
}  // namespace pf
