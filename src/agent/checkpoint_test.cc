// Checkpoints that detect damage, the run-folder lock and the clean-up of
// stale temporary files (docs/reliability.md).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "agent/trainer.h"
#include "common/checksum.h"
#include "common/error.h"
#include "common/io.h"
#include "common/run_lock.h"
#include "common/shell_test_support.h"

namespace pf {
namespace {

namespace fs = std::filesystem;

Config Small() {
  Config c;
  c.train.epochs = 2;
  c.train.episodes_per_epoch = 4;
  c.train.initial_explore_episodes = 2;
  c.train.learning_starts = 64;
  c.train.checkpoint_every = 100;
  c.train.seed = 3;
  c.train.validate_every = 2;
  c.train.validation_tracks = 2;
  c.train.replay_capacity = 3000;
  return c;
}

std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/checkpoint_" + name;
  fs::remove_all(d);
  return d;
}

TrainOptions Options(const std::string& dir, int stop_after) {
  TrainOptions o;
  o.run_dir = dir;
  o.progress_line = false;
  o.stop_after_episodes = stop_after;
  return o;
}

// Every file of a folder (relative name -> bytes), except the lock file.
std::map<std::string, std::string> Snapshot(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != ".lock")
      out[fs::relative(e.path(), dir).string()] = ReadFile(e.path().string());
  return out;
}

// Resuming must fail with a one-line error naming `file` (and `needle`).
void ExpectRefused(const Config& cfg, const std::string& dir, const std::string& file, const std::string& needle,
                   const std::string& what) {
  TrainOptions o = Options(dir, -1);
  o.resume = true;
  try {
    Train(cfg, o);
    ADD_FAILURE() << what << ": resumed from a damaged checkpoint";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file), std::string::npos) << what << ": " << msg;
    EXPECT_NE(msg.find(needle), std::string::npos) << what << ": " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << what << ": " << msg;
  }
}

// Section layout (docs/reliability.md): magic, then per section tag(4),
// u64 length, bytes, u32 CRC-32 of tag + length + bytes.
struct Section {
  std::size_t head, data, size;
};
std::vector<Section> Sections(const std::string& ck) {
  std::vector<Section> out;
  std::size_t at = 8;
  while (at + 12 <= ck.size()) {
    std::uint64_t n;
    std::memcpy(&n, ck.data() + at + 4, 8);
    out.push_back({at, at + 12, static_cast<std::size_t>(n)});
    at += 12 + n + 4;
  }
  return out;
}
void Reseal(std::string* ck, const Section& s) {
  const std::uint32_t crc = Crc32(std::string_view(*ck).substr(s.head, 12 + s.size));
  std::memcpy(ck->data() + s.data + s.size, &crc, 4);
}

TEST(Checkpoint, RandomBitFlipsAreAllRefusedAndLeaveTheFolderUntouched) {
  const Config cfg = Small();
  const std::string dir = Dir("flips");
  Train(cfg, Options(dir, 3));  // a validation after episode 2: best weights in the checkpoint
  const std::string file = dir + "/checkpoint.bin";
  const std::string good = ReadFile(file);
  ASSERT_EQ(Sections(good).size(), 3u);
  const auto before = Snapshot(dir);
  std::mt19937_64 rng(20240601);  // fixed: the same 40 offsets on every run
  for (int i = 0; i < 40; ++i) {
    std::string bad = good;
    const std::size_t at = static_cast<std::size_t>(rng() % bad.size());
    const int bit = static_cast<int>(rng() % 8);
    bad[at] = static_cast<char>(bad[at] ^ (1 << bit));
    WriteFileAtomic(file, bad);
    ExpectRefused(cfg, dir, file, "", "flip at byte " + std::to_string(at) + " bit " + std::to_string(bit));
  }
  WriteFileAtomic(file, good);
  EXPECT_TRUE(Snapshot(dir) == before) << "a refused resume changed the run folder";
  // The intact checkpoint still resumes.
  TrainOptions o = Options(dir, -1);
  o.resume = true;
  EXPECT_TRUE(Train(cfg, o).finished);
}

TEST(Checkpoint, TruncatedOrEmptyFilesAreRefused) {
  const Config cfg = Small();
  const std::string dir = Dir("truncated");
  Train(cfg, Options(dir, 3));
  const std::string file = dir + "/checkpoint.bin";
  const std::string good = ReadFile(file);
  for (std::size_t n : {std::size_t{0}, std::size_t{5}, std::size_t{8}, std::size_t{19}, std::size_t{200},
                        good.size() / 2, good.size() - 4, good.size() - 1}) {
    WriteFileAtomic(file, good.substr(0, n));
    ExpectRefused(cfg, dir, file, "", "truncated to " + std::to_string(n));
  }
  WriteFileAtomic(file, good + "x");
  ExpectRefused(cfg, dir, file, "unexpected bytes", "one byte appended");
}

long MaxRssKb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

TEST(Checkpoint, AbsurdLengthIsRefusedWithoutAllocatingIt) {
  const Config cfg = Small();
  const std::string dir = Dir("length");
  Train(cfg, Options(dir, 3));
  const std::string file = dir + "/checkpoint.bin";
  std::string ck = ReadFile(file);
  const Section run = Sections(ck)[0];
  // progress_rows' length: after next_episode, total_steps, wall (3 x 8) and
  // two generator states (2 x 32). The section's CRC is made valid again, so
  // only the bound stands between the length and an allocation.
  const std::uint64_t absurd = 1ULL << 32;
  std::memcpy(ck.data() + run.data + 88, &absurd, 8);
  Reseal(&ck, run);
  WriteFileAtomic(file, ck);
  const long rss = MaxRssKb();
  ExpectRefused(cfg, dir, file, "progress_rows has length 4294967296 but only", "absurd string length");
  EXPECT_LT(MaxRssKb() - rss, 1024L * 1024L) << "KiB of peak memory grew by more than 1 GiB";

  // An absurd section length (without a valid CRC, since that would need
  // the 4 GiB): refused from the file size alone.
  ck = ReadFile(file);
  std::memcpy(ck.data() + 8 + 4, &absurd, 8);
  WriteFileAtomic(file, ck);
  ExpectRefused(cfg, dir, file, "has length 4294967296", "absurd section length");
}

TEST(Checkpoint, NextEpisodePastTheScheduleIsRefused) {
  const Config cfg = Small();
  const std::string dir = Dir("past_end");
  Train(cfg, Options(dir, 3));
  const std::string file = dir + "/checkpoint.bin";
  std::string ck = ReadFile(file);
  const Section run = Sections(ck)[0];
  const std::int64_t past = 9;  // the schedule has 8
  std::memcpy(ck.data() + run.data, &past, 8);
  Reseal(&ck, run);
  WriteFileAtomic(file, ck);
  ExpectRefused(cfg, dir, file, "next episode 9 lies outside the schedule of 8 episodes", "past the end");
}

TEST(Checkpoint, NothingIsWrittenFromADamagedCheckpoint) {
  // A finished run's checkpoint: resuming it only writes the policy files,
  // which come from the checkpoint. A damaged one must write none of them.
  const Config cfg = Small();
  const std::string dir = Dir("finished");
  ASSERT_TRUE(Train(cfg, Options(dir, -1)).finished);
  for (const char* f : {"policy.safetensors", "policy_best.safetensors", "policy_last.safetensors"})
    fs::remove(dir + "/" + f);
  const std::string file = dir + "/checkpoint.bin";
  std::string ck = ReadFile(file);
  ck[ck.size() - 10] = static_cast<char>(ck[ck.size() - 10] ^ 1);  // in the replay buffer, last section
  WriteFileAtomic(file, ck);
  ExpectRefused(cfg, dir, file, "replay buffer' is damaged (CRC-32 mismatch)", "damaged buffer");
  EXPECT_FALSE(FileExists(dir + "/policy_best.safetensors"));
  EXPECT_FALSE(FileExists(dir + "/policy.safetensors"));
}

TEST(Checkpoint, EmptyUnparsableOrChangedRunConfigIsRefused) {
  const Config cfg = Small();
  const std::string dir = Dir("config");
  Train(cfg, Options(dir, 3));
  const std::string config = dir + "/config.toml";
  const std::string good = ReadFile(config);
  for (const std::string& bad : {std::string(), std::string("\n# nothing\n"), std::string(100, '\0'),
                                 std::string("[train\nepochs = 2\n")}) {
    WriteFileAtomic(config, bad);
    try {
      LoadRunConfig(dir);
      ADD_FAILURE() << "accepted config.toml of " << bad.size() << " bytes";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(config), std::string::npos) << e.what();
    }
  }
  // Valid TOML, but not the file the run started with.
  WriteFileAtomic(config, good + "\n# edited\n");
  const Config edited = LoadRunConfig(dir);
  TrainOptions o = Options(dir, -1);
  o.resume = true;
  try {
    Train(edited, o);
    ADD_FAILURE() << "resumed with a changed config.toml";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("config.toml: changed since the checkpoint"), std::string::npos)
        << e.what();
  }
  WriteFileAtomic(config, good);
  EXPECT_TRUE(Train(LoadRunConfig(dir), o).finished);
}

TEST(RunFolder, StaleTemporaryFilesAreRemovedOnStartAndResume) {
  const Config cfg = Small();
  const std::string dir = Dir("stale");
  MakeDirs(dir + "/policies");
  const std::string dead = std::to_string(999'999'999);  // above any pid_max
  const std::string alive = std::to_string(::getppid());
  WriteFileAtomic(dir + "/progress.csv.tmp." + dead, "half");
  WriteFileAtomic(dir + "/policies/episode_000002.safetensors.tmp." + dead, "half");
  WriteFileAtomic(dir + "/checkpoint.bin.tmp." + alive, "another live writer");
  WriteFileAtomic(dir + "/notes.tmp.txt", "not a temporary file");
  Train(cfg, Options(dir, 3));
  EXPECT_FALSE(FileExists(dir + "/progress.csv.tmp." + dead));
  EXPECT_FALSE(FileExists(dir + "/policies/episode_000002.safetensors.tmp." + dead));
  EXPECT_TRUE(FileExists(dir + "/checkpoint.bin.tmp." + alive));
  EXPECT_TRUE(FileExists(dir + "/notes.tmp.txt"));
  WriteFileAtomic(dir + "/checkpoint.bin.tmp." + dead, "half");
  TrainOptions o = Options(dir, 1);
  o.resume = true;
  Train(cfg, o);
  EXPECT_FALSE(FileExists(dir + "/checkpoint.bin.tmp." + dead));
}

TEST(Checkpoint, WallTimeCheckpointsDoNotChangeTheRun) {
  // checkpoint_seconds = 0: a checkpoint after every episode, as a run that
  // is slow enough to checkpoint by time would do.
  const Config cfg = Small();
  TrainOptions quiet = Options(Dir("by_time_off"), -1);
  quiet.checkpoint_seconds = -1;
  TrainOptions often = Options(Dir("by_time_every"), -1);
  often.checkpoint_seconds = 0;
  const TrainSummary a = Train(cfg, quiet), b = Train(cfg, often);
  ASSERT_TRUE(a.finished && b.finished);
  EXPECT_EQ(a.checkpoints_written, 1);  // the last episode only (checkpoint_every = 100)
  EXPECT_EQ(b.checkpoints_written, 8);
  EXPECT_EQ(ReadFile(quiet.run_dir + "/policy.safetensors"), ReadFile(often.run_dir + "/policy.safetensors"));
  EXPECT_EQ(ReadFile(quiet.run_dir + "/validation.csv"), ReadFile(often.run_dir + "/validation.csv"));
  EXPECT_EQ(a.total_steps, b.total_steps);
  // The default waits a minute: none in a run this short, beside the last.
  EXPECT_EQ(Train(cfg, Options(Dir("by_time_default"), -1)).checkpoints_written, 1);
}

ShellRun Cli(const std::string& args) { return RunShell(std::string(PATHFOLLOW_CLI) + " " + args + " 2>&1"); }

TEST(RunFolder, OneWriterPerFolder) {
  const Config cfg = Small();
  const std::string dir = Dir("lock");
  Train(cfg, Options(dir, 2));
  const std::string in_use = dir + " is in use by process " + std::to_string(::getpid());
  {
    const RunLock held(dir);
    // In this process.
    try {
      RunLock second(dir);
      ADD_FAILURE() << "locked twice";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), in_use);
    }
    // Another process: the CLI, both ways of writing to a run folder.
    for (const std::string& args : {"train --resume " + dir + " --quiet --no-eval", "train --out " + dir + " --quiet"}) {
      const ShellRun r = Cli(args);
      EXPECT_EQ(r.status, 1) << args << ": " << r.out;
      EXPECT_EQ(r.out, "pathfollow: " + in_use + "\n") << args;
    }
    EXPECT_EQ(ReadFile(dir + "/.lock"), std::to_string(::getpid()) + "\n");
  }
  // A forked child holds the lock while this process tries to train.
  int to_parent[2], to_child[2];
  ASSERT_EQ(pipe(to_parent), 0);
  ASSERT_EQ(pipe(to_child), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    char c = 0;
    try {
      const RunLock held(dir);
      c = 'L';
      if (write(to_parent[1], &c, 1) != 1) _exit(2);
      if (read(to_child[0], &c, 1) != 1) _exit(3);  // hold until told
    } catch (...) {
      _exit(4);
    }
    _exit(0);
  }
  char c = 0;
  ASSERT_EQ(read(to_parent[0], &c, 1), 1);
  ASSERT_EQ(c, 'L');
  TrainOptions o = Options(dir, 1);
  o.resume = true;
  try {
    Train(cfg, o);
    ADD_FAILURE() << "trained in a folder locked by another process";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), dir + " is in use by process " + std::to_string(child));
  }
  c = 'x';
  ASSERT_EQ(write(to_child[1], &c, 1), 1);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  for (int fd : {to_parent[0], to_parent[1], to_child[0], to_child[1]}) close(fd);
  // Released when its holder ends: training goes on.
  EXPECT_EQ(Train(cfg, o).episodes_done, 3);
}

// What the caller writes into the run after training (the CLI's evaluation
// into RUN/eval) happens while Train still holds the lock; it is not called
// for a run that stops early.
TEST(RunFolder, FinishHookRunsUnderTheLock) {
  const Config cfg = Small();
  const std::string dir = Dir("finish_hook");
  int calls = 0;
  TrainOptions o = Options(dir, 3);
  o.on_finished = [&](const TrainSummary&) { ++calls; };
  EXPECT_FALSE(Train(cfg, o).finished);
  EXPECT_EQ(calls, 0);
  o = Options(dir, -1);
  o.resume = true;
  std::string second_lock;
  o.on_finished = [&](const TrainSummary& s) {
    ++calls;
    EXPECT_TRUE(s.finished);
    EXPECT_TRUE(FileExists(s.policy_file));
    try {
      const RunLock again(dir);
    } catch (const Error& e) {
      second_lock = e.what();
    }
  };
  EXPECT_TRUE(Train(cfg, o).finished);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(second_lock, dir + " is in use by process " + std::to_string(::getpid()));
  const RunLock after(dir);  // released when Train returned
}

}  // namespace
}  // namespace pf
