#include "report/summary.h"

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/io.h"

namespace pf {
namespace {

// A run folder with two test tracks and a two-row progress.csv.
std::string MakeRun(const std::string& name, double cte1, double max_cte2, double pct2, double wall_s) {
  const std::string dir = (std::filesystem::path(::testing::TempDir()) / ("summary_" + name)).string();
  MakeDirs(dir + "/eval");
  WriteFileAtomic(dir + "/eval/results.json",
                  "{\"tracks\": [{\"seed\": 1, \"avg_cte\": " + std::to_string(cte1) +
                      ", \"max_cte\": 0.3, \"avg_abs_dv\": 0.4, \"max_abs_dv\": 2.0, \"completion_pct\": 100.0},"
                      "{\"seed\": 2, \"avg_cte\": 0.1, \"max_cte\": " + std::to_string(max_cte2) +
                      ", \"avg_abs_dv\": 0.6, \"max_abs_dv\": 1.0, \"completion_pct\": " + std::to_string(pct2) +
                      "}], \"average\": {}}");
  WriteFileAtomic(dir + "/progress.csv", "episode,total_steps,wall_s\n0,10,0.5\n1,1234,"+ std::to_string(wall_s) + "\n");
  return dir;
}

TEST(Summary, AveragesTracksAndChecksThePapersBar) {
  const RunSummary r = SummarizeRun(MakeRun("a", 0.05, 0.5, 100.0, 600.0));
  EXPECT_EQ(r.tracks, 2);
  EXPECT_EQ(r.tracks_completed, 2);
  EXPECT_NEAR(r.avg_cte, 0.075, 1e-12);
  EXPECT_NEAR(r.avg_max_cte, 0.4, 1e-12);
  EXPECT_NEAR(r.worst_max_cte, 0.5, 1e-12);
  EXPECT_NEAR(r.avg_abs_dv, 0.5, 1e-12);
  EXPECT_NEAR(r.avg_max_abs_dv, 1.5, 1e-12);
  EXPECT_EQ(r.total_steps, 1234);
  EXPECT_NEAR(r.wall_s, 600.0, 1e-9);
  EXPECT_EQ(r.bar_failure, "");

  EXPECT_NE(SummarizeRun(MakeRun("b", 0.05, 0.7, 100.0, 1.0)).bar_failure.find("max cte 0.700"), std::string::npos);
  EXPECT_NE(SummarizeRun(MakeRun("c", 0.05, 0.5, 99.0, 1.0)).bar_failure.find("1 track(s) not completed"),
            std::string::npos);
  EXPECT_NE(SummarizeRun(MakeRun("d", 0.2, 0.5, 100.0, 1.0)).bar_failure.find("avg cte"), std::string::npos);
}

TEST(Summary, ReadsTheNamedEvaluationFolder) {
  const std::string dir = MakeRun("g", 0.05, 0.5, 100.0, 1.0);
  std::filesystem::create_directories(dir + "/eval_last");
  std::filesystem::copy_file(dir + "/eval/results.json", dir + "/eval_last/results.json",
                             std::filesystem::copy_options::overwrite_existing);
  // eval_last differs from eval only in the first track's cte.
  std::string other = ReadFile(dir + "/eval_last/results.json");
  other.replace(other.find("0.050000"), 8, "0.250000");
  WriteFileAtomic(dir + "/eval_last/results.json", other);
  EXPECT_NEAR(SummarizeRun(dir).avg_cte, 0.075, 1e-9);
  EXPECT_NEAR(SummarizeRun(dir, TableOneBar{}, "eval_last").avg_cte, 0.175, 1e-9);
}

TEST(Summary, BarFailureWithAPipeStaysInItsTableCell) {
  TableOneBar bar;
  bar.avg_abs_dv = 0.1;
  const RunSummary r = SummarizeRun(MakeRun("h", 0.05, 0.5, 100.0, 1.0), bar);
  EXPECT_EQ(r.bar_failure, "avg |dv| 0.500 > 0.100");
  const std::string md = SummaryMarkdown({r});
  EXPECT_NE(md.find("| missed: avg \\|dv\\| 0.500 > 0.100 |"), std::string::npos) << md;
}

TEST(Summary, MeanAndSampleStandardDeviationOverRuns) {
  const std::vector<RunSummary> runs = {SummarizeRun(MakeRun("e", 0.10, 0.5, 100.0, 60.0)),
                                        SummarizeRun(MakeRun("f", 0.30, 0.5, 100.0, 180.0))};
  const std::string md = SummaryMarkdown(runs);
  // avg cte per run: 0.1 and 0.2 -> mean 0.150, sample sd 0.0707; wall 1 and 3 min -> 2.0, 1.4.
  EXPECT_NE(md.find("| **mean** | 2.0 | 0.150 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| **std** | 0.0 | 0.071 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 2.0 | 1/2 met |"), std::string::npos) << md;
  EXPECT_NE(SummaryJson(runs).find("\"meets_paper_bar\": false"), std::string::npos);
}

TEST(Summary, MissingOrMalformedInputsAreClearErrors) {
  const std::string dir = (std::filesystem::path(::testing::TempDir()) / "summary_missing").string();
  MakeDirs(dir);
  try {
    SummarizeRun(dir);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("eval/results.json"), std::string::npos) << e.what();
  }
  MakeDirs(dir + "/eval");
  WriteFileAtomic(dir + "/eval/results.json", "{\"tracks\": [");
  EXPECT_THROW(SummarizeRun(dir), Error);
  WriteFileAtomic(dir + "/eval/results.json", "{\"tracks\": [{\"avg_cte\": 1}]}");
  try {
    SummarizeRun(dir);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("max_cte"), std::string::npos) << e.what();
  }
}

// A progress.csv whose last row holds a step count no integer holds is
// refused before the conversion (which would be undefined behaviour).
TEST(Summary, ImpossibleStepCountsAreClearErrors) {
  const std::string dir = MakeRun("steps", 0.05, 0.5, 100.0, 600.0);
  for (const std::string steps : {"1e300", "-5", "12.5"}) {
    WriteFileAtomic(dir + "/progress.csv", "episode,total_steps,wall_s\n0," + steps + ",0.5\n");
    try {
      SummarizeRun(dir);
      ADD_FAILURE() << steps;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("progress.csv: last row: total_steps"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace pf
