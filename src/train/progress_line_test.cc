#include "train/progress_line.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstdlib>

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "config/config.h"
#include "common/csv.h"

namespace pf {
namespace {

// Replays the shipped run's progress.csv (its episode lengths, phases and
// wall times) through the estimator and compares the ETA at several points
// with the time the run really took from there on.
TEST(ProgressEstimator, PredictsTheShippedRunsRemainingTime) {
  const std::string dir = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default";
  const Config cfg = ResolveConfig(dir + "/config.toml", {});
  const ProgressPlan plan = PlanOfTraining(cfg);
  EXPECT_EQ(plan.total_episodes, 5000);
  EXPECT_EQ(plan.uniform_episodes, 1000);
  EXPECT_GT(plan.full_track_steps, 300.0);
  EXPECT_LT(plan.full_track_steps, 600.0);

  const std::string file = dir + "/progress.csv";
  const Csv progress = ReadCsv(file);
  const std::vector<double> steps = progress.Column("steps", file), wall = progress.Column("wall_s", file);
  std::size_t phase = 0;
  while (progress.header[phase] != "phase") ++phase;
  const double total_wall = wall.back();

  ProgressEstimator estimator(plan);
  int checked = 0;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const bool uniform = progress.rows[i][phase] == "uniform";
    estimator.AddEpisode(static_cast<int>(i + 1), static_cast<int>(steps[i]), uniform, wall[i]);
    if (i + 1 == 500 || i + 1 == 900 || i + 1 == 1500 || i + 1 == 3000 || i + 1 == 4500) {
      const double remaining = total_wall - wall[i];
      const double eta = estimator.EtaSeconds();
      // In the uniform phase the learning phase's pace and episode lengths
      // are not known yet (a full track at the uniform pace stands in): 35 %;
      // once it runs, its own pace and lengths: 25 % (measured: 207 s for
      // 250 s after episode 3000, as later episodes run slower).
      EXPECT_NEAR(eta / remaining, 1.0, uniform ? 0.35 : 0.25) << "after episode " << i + 1 << ": ETA " << eta << " s, really "
                                              << remaining << " s";
      // Seconds per episode of the uniform phase would have said a few per
      // cent of that (the failure this estimate replaces).
      if (uniform) {
        const double per_episode = wall[i] / static_cast<double>(i + 1);
        EXPECT_LT(per_episode * (5000 - static_cast<double>(i + 1)), 0.2 * remaining);
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 5);
}

TEST(ProgressEstimator, UsesTheCurrentPhasesPace) {
  ProgressPlan plan;
  plan.total_episodes = 20;
  plan.uniform_episodes = 10;
  plan.full_track_steps = 100;
  ProgressEstimator e(plan);
  EXPECT_LT(e.EtaSeconds(), 0.0) << "unknown before two episodes";
  // Uniform: 10-step episodes at 1000 steps/s.
  for (int i = 1; i <= 10; ++i) e.AddEpisode(i, 10, true, 0.01 * i);
  EXPECT_NEAR(e.PhasePace(), 1000.0, 1e-6);
  EXPECT_NEAR(e.EtaSeconds(), 10 * 100 / 1000.0, 1e-9);  // only learning episodes are left
  // Learning: 50-step episodes at 250 steps/s; the uniform pace no longer counts.
  e.AddEpisode(11, 50, false, 0.3);
  EXPECT_LT(e.EtaSeconds(), 0.0) << "one learning episode does not give a pace";
  e.AddEpisode(12, 50, false, 0.5);
  EXPECT_NEAR(e.PhasePace(), 250.0, 1e-6);
  EXPECT_NEAR(e.EtaSeconds(), 8 * 50 / 250.0, 1e-9);
  e.AddEpisode(20, 50, false, 2.0);
  EXPECT_NEAR(e.EtaSeconds(), 0.0, 1e-12);
}

TEST(ProgressLine, ShowsTheLastValidation) {
  EXPECT_EQ(LastValidation("").episode, -1);
  const ValidationSnapshot v = LastValidation(
      "1050,100,12,0.1,2.0,0.5,1.0,2.0,1.1,2.2,1\n1100,100,97,0.8,0.9,0.071,0.2,0.5,0.412,1.3,0\n");
  EXPECT_EQ(v.episode, 1100);
  EXPECT_EQ(v.tracks, 100);
  EXPECT_EQ(v.completed, 97);
  EXPECT_DOUBLE_EQ(v.avg_cte, 0.071);
  EXPECT_DOUBLE_EQ(v.avg_abs_dv, 0.412);

  ProgressLineInfo info;
  info.episodes_done = 1100;
  info.total_episodes = 5000;
  info.epoch = 2;
  info.uniform = false;
  info.steps_per_second = 3105;
  info.eta_seconds = 461;
  info.recent_count = 50;
  info.validation = v;
  const std::string line = FormatProgressLine(info);
  EXPECT_NE(line.find("episode 1100/5000"), std::string::npos) << line;
  EXPECT_NE(line.find("ETA 7m41s"), std::string::npos) << line;
  EXPECT_NE(line.find("validation@1100: 97/100 tracks, cte 0.071 m, |dv| 0.412 m/s"), std::string::npos) << line;
  info.validation = {};
  info.eta_seconds = -1;
  EXPECT_EQ(FormatProgressLine(info).find("validation"), std::string::npos);
  EXPECT_NE(FormatProgressLine(info).find("ETA ?"), std::string::npos);
  EXPECT_EQ(FormatDuration(3725), "1h02m");
}

// A line as long as a run's can get (large counts, a validation).
ProgressLineInfo LongLine() {
  ProgressLineInfo info;
  info.episodes_done = 123456;
  info.total_episodes = 1000000;
  info.epoch = 246;
  info.uniform = false;
  info.steps_per_second = 31050;
  info.eta_seconds = 3600 * 99;
  info.recent_count = 50;
  info.recent_return = -1234.5;
  info.recent_cte = 0.081;
  info.recent_completed_pct = 93.0;
  info.validation = {123400, 10000, 9999, 0.071, 0.412};
  return info;
}

TEST(ProgressLine, FitsTheTerminalWidth) {
  const ProgressLineInfo info = LongLine();
  const std::string whole = FormatProgressLine(info);
  ASSERT_GT(whole.size(), 169u) << whole;
  // Wide enough: the whole line.
  EXPECT_EQ(FormatProgressLine(info, 200), whole);
  EXPECT_EQ(FormatProgressLine(info, whole.size()), whole);
  for (std::size_t width : {79u, 80u, 119u, 120u}) {
    const std::string line = FormatProgressLine(info, width);
    EXPECT_LE(line.size(), width) << line;
    EXPECT_EQ(line.find('\n'), std::string::npos);
    EXPECT_NE(line.find("episode 123456/1000000"), std::string::npos) << line;
    EXPECT_NE(line.find("ETA 99h00m"), std::string::npos) << width << ": " << line;
    // The phase and the epoch go before the recent return and the validation.
    EXPECT_EQ(line.find("epoch"), std::string::npos) << line;
    EXPECT_EQ(line.find("noise"), std::string::npos) << line;
    EXPECT_NE(line.find("return -1234.5"), std::string::npos) << line;
  }
  // 120 columns still hold the validation (in its short form) and steps/s.
  const std::string at120 = FormatProgressLine(info, 119);
  EXPECT_NE(at120.find("validation@123400: 9999/10000 tracks"), std::string::npos) << at120;
  EXPECT_EQ(at120.find("|dv|"), std::string::npos) << at120;
  EXPECT_NE(at120.find("31050 steps/s"), std::string::npos) << at120;
  // The least important field that fits stays: 80 columns lose the
  // validation before the return.
  const std::string at80 = FormatProgressLine(info, 79);
  EXPECT_EQ(at80.find("validation"), std::string::npos) << at80;
  // Narrower than the episode count alone: cut, never longer.
  EXPECT_EQ(FormatProgressLine(info, 10), "episode 12");
}

TEST(ProgressLine, TerminalColumnsFallBackToColumnsThen80) {
  // A file descriptor that is not a terminal (ioctl fails).
  const int fd = ::open("/dev/null", O_RDONLY);
  ASSERT_GE(fd, 0);
  const char* before = std::getenv("COLUMNS");
  const std::string saved = before ? before : "";
  ::setenv("COLUMNS", "132", 1);
  EXPECT_EQ(TerminalColumns(fd), 132u);
  for (const char* bad : {"", "0", "-5", "abc", "80x"}) {
    ::setenv("COLUMNS", bad, 1);
    EXPECT_EQ(TerminalColumns(fd), 80u) << bad;
  }
  ::unsetenv("COLUMNS");
  EXPECT_EQ(TerminalColumns(fd), 80u);
  ::close(fd);
  if (before) ::setenv("COLUMNS", saved.c_str(), 1);
}

}  // namespace
}  // namespace pf
