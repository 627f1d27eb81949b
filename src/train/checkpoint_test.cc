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

#include "train/checkpoint.h"
#include "train/trainer.h"
#include "common/checksum.h"
#include "common/error.h"
#include "common/io.h"
#include "common/run_lock.h"
#include "common/safetensors.h"
#include "support/shell_test_support.h"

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

// Where tensor `name`'s bytes start in a checkpoint.
std::size_t TensorAt(const std::string& ck, const std::string& name) {
  const RawTensorFile f = ParseRawSafetensors(ck, "checkpoint");
  const RawTensor* t = f.Find(name);
  if (t == nullptr) throw Error("no tensor " + name);
  return static_cast<std::size_t>(t->bytes.data() - ck.data());
}

// `ck` with `from` replaced by `to` in its JSON header (the header's length
// field follows), checksummed again.
std::string WithHeaderEdit(const std::string& ck, const std::string& from, const std::string& to) {
  const auto n = static_cast<std::size_t>(SafetensorsHeaderLength(ck));
  std::string header = ck.substr(8, n);
  const std::size_t at = header.find(from);
  if (at == std::string::npos) throw Error("header lacks " + from);
  header.replace(at, from.size(), to);
  const std::uint64_t m = header.size();
  std::string out(reinterpret_cast<const char*>(&m), 8);
  out += header + ck.substr(8 + n);
  SealCheckpoint(&out);
  return out;
}

TEST(Checkpoint, RandomBitFlipsAreAllRefusedAndLeaveTheFolderUntouched) {
  const Config cfg = Small();
  const std::string dir = Dir("flips");
  Train(cfg, Options(dir, 3));  // a validation after episode 2: best weights in the checkpoint
  const std::string file = dir + "/checkpoint.safetensors";
  const std::string good = ReadFile(file);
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
  const std::string file = dir + "/checkpoint.safetensors";
  const std::string good = ReadFile(file);
  for (std::size_t n : {std::size_t{0}, std::size_t{5}, std::size_t{8}, std::size_t{19}, std::size_t{200},
                        good.size() / 2, good.size() - 4, good.size() - 1}) {
    WriteFileAtomic(file, good.substr(0, n));
    ExpectRefused(cfg, dir, file, "", "truncated to " + std::to_string(n));
  }
  WriteFileAtomic(file, good + "x");
  ExpectRefused(cfg, dir, file, "CRC-32 mismatch", "one byte appended");
  // Appended behind a valid checksum: bytes that belong to no tensor.
  std::string longer = good + std::string(8, '\0');
  SealCheckpoint(&longer);
  WriteFileAtomic(file, longer);
  ExpectRefused(cfg, dir, file, "belong to no tensor", "eight bytes appended and sealed");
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
  const std::string file = dir + "/checkpoint.safetensors";
  const std::string good = ReadFile(file);
  // progress_rows claims 2^32 bytes, behind a valid checksum: only the
  // bound stands between the shape and an allocation.
  const std::string rows = "\"run/progress_rows\":{\"dtype\":\"U8\",\"shape\":[";
  const std::size_t at = good.find(rows);
  ASSERT_NE(at, std::string::npos);
  const std::string old_shape = good.substr(at, good.find(']', at) + 1 - at);
  WriteFileAtomic(file, WithHeaderEdit(good, old_shape, rows + "4294967296]"));
  const long rss = MaxRssKb();
  ExpectRefused(cfg, dir, file, "tensor 'run/progress_rows' has a bad shape [4294967296]", "absurd string length");
  EXPECT_LT(MaxRssKb() - rss, 1024L * 1024L) << "KiB of peak memory grew by more than 1 GiB";

  // An absurd header length: refused from the file size alone.
  std::string ck = good;
  const std::uint64_t absurd = 1ULL << 32;
  std::memcpy(ck.data(), &absurd, 8);
  WriteFileAtomic(file, ck);
  ExpectRefused(cfg, dir, file, "no readable checksum", "absurd header length");
}

TEST(Checkpoint, NextEpisodePastTheScheduleIsRefused) {
  const Config cfg = Small();
  const std::string dir = Dir("past_end");
  Train(cfg, Options(dir, 3));
  const std::string file = dir + "/checkpoint.safetensors";
  std::string ck = ReadFile(file);
  const std::int64_t past = 9;  // the schedule has 8
  std::memcpy(ck.data() + TensorAt(ck, "run/next_episode"), &past, 8);
  SealCheckpoint(&ck);
  WriteFileAtomic(file, ck);
  ExpectRefused(cfg, dir, file, "next episode 9 lies outside the schedule of 8 episodes", "past the end");
}

TEST(Checkpoint, OtherAlgorithmVersionOrOldFormatIsRefused) {
  const Config cfg = Small();
  const std::string dir = Dir("mismatch");
  Train(cfg, Options(dir, 3));
  const std::string file = dir + "/checkpoint.safetensors";
  const std::string good = ReadFile(file);
  WriteFileAtomic(file, WithHeaderEdit(good, "\"algorithm\":\"ddpg\"", "\"algorithm\":\"td3\""));
  ExpectRefused(cfg, dir, file, "a checkpoint of a td3 learner; this run's agent.algorithm is ddpg", "algorithm");
  WriteFileAtomic(file, WithHeaderEdit(good, "\"version\":\"4\"", "\"version\":\"5\""));
  ExpectRefused(cfg, dir, file, "checkpoint version '5'", "version");
  WriteFileAtomic(file, WithHeaderEdit(good, "\"run/best_value\"", "\"run/best_valve\""));
  ExpectRefused(cfg, dir, file, "tensor 'run/best_value' is missing", "renamed tensor");
  WriteFileAtomic(file, std::string("PFCKPT03") + std::string(64, '\0'));
  ExpectRefused(cfg, dir, file, "a checkpoint of an older pathfollow (format 03)", "format 03");
  // A run folder of an older pathfollow, with only checkpoint.bin.
  fs::rename(file, dir + "/checkpoint.bin");
  ExpectRefused(cfg, dir, dir + "/checkpoint.bin", "an older pathfollow", "old file name");
  fs::remove(dir + "/checkpoint.bin");
  WriteFileAtomic(file, good);
  TrainOptions o = Options(dir, -1);
  o.resume = true;
  EXPECT_TRUE(Train(cfg, o).finished);
}

TEST(Checkpoint, NothingIsWrittenFromADamagedCheckpoint) {
  // A finished run's checkpoint: resuming it only writes the policy files,
  // which come from the checkpoint. A damaged one must write none of them.
  const Config cfg = Small();
  const std::string dir = Dir("finished");
  ASSERT_TRUE(Train(cfg, Options(dir, -1)).finished);
  for (const char* f : {"policy.safetensors", "policy_best.safetensors", "policy_last.safetensors"})
    fs::remove(dir + "/" + f);
  const std::string file = dir + "/checkpoint.safetensors";
  std::string ck = ReadFile(file);
  const std::size_t at = TensorAt(ck, "replay/transitions") + 4;  // a stored transition
  ck[at] = static_cast<char>(ck[at] ^ 1);
  WriteFileAtomic(file, ck);
  ExpectRefused(cfg, dir, file, "damaged (CRC-32 mismatch)", "damaged buffer");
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
  WriteFileAtomic(dir + "/checkpoint.safetensors.tmp." + alive, "another live writer");
  WriteFileAtomic(dir + "/notes.tmp.txt", "not a temporary file");
  Train(cfg, Options(dir, 3));
  EXPECT_FALSE(FileExists(dir + "/progress.csv.tmp." + dead));
  EXPECT_FALSE(FileExists(dir + "/policies/episode_000002.safetensors.tmp." + dead));
  EXPECT_TRUE(FileExists(dir + "/checkpoint.safetensors.tmp." + alive));
  EXPECT_TRUE(FileExists(dir + "/notes.tmp.txt"));
  WriteFileAtomic(dir + "/checkpoint.safetensors.tmp." + dead, "half");
  TrainOptions o = Options(dir, 1);
  o.resume = true;
  Train(cfg, o);
  EXPECT_FALSE(FileExists(dir + "/checkpoint.safetensors.tmp." + dead));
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
