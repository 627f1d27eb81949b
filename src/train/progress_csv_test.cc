// progress.csv and validation.csv as the rows are made, and the observers
// of a run (train/train_observer.h).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <sstream>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/io.h"
#include "common/safetensors.h"
#include "train/checkpoint.h"
#include "train/trainer.h"

namespace pf {
namespace {

namespace fs = std::filesystem;

Config SmallRun() {
  Config c;
  c.train.epochs = 2;
  c.train.episodes_per_epoch = 5;
  c.train.initial_explore_episodes = 3;
  c.train.learning_starts = 64;
  c.train.checkpoint_every = 4;
  c.train.seed = 7;
  c.train.validate_every = 3;
  c.train.validation_tracks = 2;
  return c;
}

std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/progress_csv_" + name;
  fs::remove_all(d);
  return d;
}

int Rows(const std::string& file) {
  std::istringstream in(ReadFile(file));
  int n = -1;  // the header
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

// The file without its wall-time columns (wall_s, steps_per_s): what must
// be identical between an interrupted and an uninterrupted run.
std::string WithoutWallTime(const std::string& file) {
  std::istringstream in(ReadFile(file));
  std::vector<bool> keep;
  std::string out;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::istringstream c(line);
    for (std::string cell; std::getline(c, cell, ',');) cells.push_back(cell);
    if (keep.empty())
      for (const std::string& name : cells) keep.push_back(name != "wall_s" && name != "steps_per_s");
    EXPECT_EQ(cells.size(), keep.size()) << file << ": " << line;
    for (std::size_t i = 0; i < cells.size() && i < keep.size(); ++i)
      if (keep[i]) out += cells[i] + ",";
    out += "\n";
  }
  return out;
}

// Calls `f` after each episode's row.
struct EpisodeHook : TrainObserver {
  std::function<bool(const LogRow&)> f;
  explicit EpisodeHook(std::function<bool(const LogRow&)> fn) : f(std::move(fn)) {}
  bool OnEpisode(const LogRow& row) override { return f(row); }
};

TEST(ProgressCsv, EachRowIsOnDiskAsItsEpisodeEnds) {
  const Config cfg = SmallRun();
  TrainOptions opts;
  opts.run_dir = Dir("live");
  opts.progress_line = false;
  opts.checkpoint_seconds = -1;
  int episodes = 0;
  EpisodeHook hook([&](const LogRow& row) {
    ++episodes;
    // Appended before the observers are told: one row per episode so far,
    // the last one this row (whatever the checkpoints did).
    EXPECT_EQ(Rows(opts.run_dir + "/progress.csv"), episodes);
    const std::string text = ReadFile(opts.run_dir + "/progress.csv");
    EXPECT_EQ(text.substr(text.size() - row.CsvLine().size()), row.CsvLine());
    EXPECT_EQ(row.CsvHeader(), text.substr(0, text.find('\n') + 1));
    // validation.csv: the validations after episodes 3 and 6 before their checkpoints.
    EXPECT_EQ(Rows(opts.run_dir + "/validation.csv"), episodes > 3 ? (episodes - 1) / 3 : 0) << episodes;
    EXPECT_GT(row.Number("steps_per_s"), 0.0);
    return true;
  });
  opts.observers = {&hook};
  ASSERT_TRUE(Train(cfg, opts).finished);
  EXPECT_EQ(episodes, 10);
  EXPECT_EQ(Rows(opts.run_dir + "/progress.csv"), 10);
  EXPECT_EQ(Rows(opts.run_dir + "/validation.csv"), 4);  // after 3, 6, 9 and the last (10)
}

// A process killed (SIGKILL) after rows it appended past its last
// checkpoint: the resume starts from the checkpoint, drops those rows and
// drives their episodes again, so the finished run's progress.csv and
// validation.csv are those of an uninterrupted run (but the wall times).
TEST(ProgressCsv, AKilledRunResumesWithoutDuplicatingOrLosingRows) {
  const Config cfg = SmallRun();
  TrainOptions full;
  full.run_dir = Dir("full");
  full.progress_line = false;
  ASSERT_TRUE(Train(cfg, full).finished);

  TrainOptions cut = full;
  cut.run_dir = Dir("killed");
  cut.checkpoint_seconds = -1;  // checkpoints after episodes 4 and 8 only
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    EpisodeHook kill_after_7([](const LogRow& row) {
      if (row.Number("episode") == 6) ::raise(SIGKILL);  // 7 rows on disk, the checkpoint holds 4
      return true;
    });
    cut.observers = {&kill_after_7};
    try {
      Train(cfg, cut);
    } catch (...) {
    }
    ::_exit(3);  // not reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << status;
  EXPECT_EQ(Rows(cut.run_dir + "/progress.csv"), 7);
  ASSERT_TRUE(HoldsCheckpoint(cut.run_dir));

  cut.resume = true;
  int first_episode = -1;
  EpisodeHook first([&](const LogRow& row) {
    if (first_episode < 0) {
      first_episode = static_cast<int>(row.Number("episode"));
      EXPECT_EQ(Rows(cut.run_dir + "/progress.csv"), 5) << "the checkpoint's 4 rows and this one";
    }
    return true;
  });
  cut.observers = {&first};
  ASSERT_TRUE(Train(cfg, cut).finished);
  EXPECT_EQ(first_episode, 4);
  EXPECT_EQ(WithoutWallTime(cut.run_dir + "/progress.csv"), WithoutWallTime(full.run_dir + "/progress.csv"));
  EXPECT_EQ(ReadFile(cut.run_dir + "/validation.csv"), ReadFile(full.run_dir + "/validation.csv"));
  EXPECT_EQ(ReadFile(cut.run_dir + "/policy.safetensors"), ReadFile(full.run_dir + "/policy.safetensors"));
}

TEST(ProgressCsv, AnObserverThatReturnsFalseStopsWithACheckpoint) {
  const Config cfg = SmallRun();
  TrainOptions full;
  full.run_dir = Dir("observer_full");
  full.progress_line = false;
  ASSERT_TRUE(Train(cfg, full).finished);

  TrainOptions opts = full;
  opts.run_dir = Dir("observer_stop");
  int seen = 0;
  EpisodeHook stop_at_2([&](const LogRow&) { return ++seen < 2; });
  opts.observers = {&stop_at_2};
  const TrainSummary s = Train(cfg, opts);
  EXPECT_FALSE(s.finished);
  EXPECT_TRUE(s.interrupted);
  EXPECT_EQ(s.episodes_done, 2);
  EXPECT_EQ(Rows(opts.run_dir + "/progress.csv"), 2);
  ASSERT_TRUE(HoldsCheckpoint(opts.run_dir));
  opts.resume = true;
  opts.observers.clear();
  ASSERT_TRUE(Train(cfg, opts).finished);
  EXPECT_EQ(WithoutWallTime(opts.run_dir + "/progress.csv"), WithoutWallTime(full.run_dir + "/progress.csv"));
}

TEST(ProgressCsv, ARemovedFileIsWrittenWholeAgain) {
  const Config cfg = SmallRun();
  TrainOptions opts;
  opts.run_dir = Dir("removed");
  opts.progress_line = false;
  EpisodeHook remove_at_3([&](const LogRow& row) {
    if (row.Number("episode") == 2) fs::remove(opts.run_dir + "/progress.csv");
    return true;
  });
  opts.observers = {&remove_at_3};
  ASSERT_TRUE(Train(cfg, opts).finished);
  EXPECT_EQ(Rows(opts.run_dir + "/progress.csv"), 10);
}

// The first `n` comma-separated cells of each line (empty cells kept).
std::vector<std::string> FirstCells(const std::string& text, std::size_t n) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::size_t end = 0;
    for (std::size_t i = 0; i < n && end != std::string::npos; ++i) end = line.find(',', end == 0 ? 0 : end + 1);
    out.push_back(line.substr(0, end));
  }
  return out;
}

// A checkpoint written before steps_per_s existed holds rows one cell
// shorter: a resume keeps them, with that cell empty, so every row has the
// header's columns.
TEST(ProgressCsv, RowsOfAnOlderCheckpointGetTheNewColumnEmpty) {
  const Config cfg = SmallRun();
  TrainOptions full;
  full.run_dir = Dir("old_full");
  full.progress_line = false;
  ASSERT_TRUE(Train(cfg, full).finished);

  TrainOptions opts = full;
  opts.run_dir = Dir("old_rows");
  opts.stop_after_episodes = 4;
  Train(cfg, opts);
  // The checkpoint's rows without their last cell, as an older version wrote them.
  const std::string file = opts.run_dir + "/checkpoint.safetensors";
  const std::string ck = ReadFile(file);
  RawTensorFile f = ParseRawSafetensors(ck, "checkpoint");
  std::string old_rows;
  for (RawTensor& t : f.tensors) {
    if (t.name != "run/progress_rows") continue;
    std::istringstream in{std::string(t.bytes)};
    for (std::string line; std::getline(in, line);) old_rows += line.substr(0, line.rfind(',')) + "\n";
    t.bytes = old_rows;
    t.shape = {static_cast<std::int64_t>(old_rows.size())};
  }
  ASSERT_FALSE(old_rows.empty());
  std::string edited = EncodeRawSafetensors(f);
  SealCheckpoint(&edited);
  WriteFileAtomic(file, edited);

  opts.resume = true;
  opts.stop_after_episodes = -1;
  ASSERT_TRUE(Train(cfg, opts).finished);
  const std::string text = ReadFile(opts.run_dir + "/progress.csv");
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  const auto columns = std::count(line.begin(), line.end(), ',');
  for (int row = 0; std::getline(in, line); ++row) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), columns) << line;
    EXPECT_EQ(line.back() == ',', row < 4) << "row " << row << ": " << line;
  }
  // Every cell before the wall-time columns as in the uninterrupted run.
  EXPECT_EQ(FirstCells(text, 20), FirstCells(ReadFile(full.run_dir + "/progress.csv"), 20));
}

}  // namespace
}  // namespace pf
