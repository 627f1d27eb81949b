#include "train/trainer.h"

#include <filesystem>
#include <sstream>

#include <gtest/gtest.h>

#include "agent/policy.h"
#include "common/error.h"
#include "common/io.h"
#include "eval/evaluate.h"

namespace pf {
namespace {

Config SmallRun() {
  Config c;
  c.train.epochs = 2;
  c.train.episodes_per_epoch = 6;
  c.train.initial_explore_episodes = 4;
  c.train.learning_starts = 64;
  c.train.checkpoint_every = 3;
  c.train.seed = 11;
  c.train.validate_every = 4;  // validations after episodes 4, 8, 12
  c.train.validation_tracks = 3;
  return c;
}

std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/trainer_" + name;
  std::filesystem::remove_all(d);
  return d;
}

// progress.csv without the wall-time columns (the last two: wall_s and
// steps_per_s).
std::string ProgressWithoutWall(const std::string& dir) {
  std::istringstream in(ReadFile(dir + "/progress.csv"));
  std::string line, out;
  while (std::getline(in, line)) {
    line = line.substr(0, line.rfind(','));
    out += line.substr(0, line.rfind(',')) + "\n";
  }
  return out;
}

TEST(Trainer, EpisodeSeedsNeverReachTestSeeds) {
  EXPECT_LT(TrainEpisodeSeed(999'999, 999'999), kTestSeedBase);
  EXPECT_NE(TrainEpisodeSeed(1, 0), TrainEpisodeSeed(2, 0));
  EXPECT_NE(TrainEpisodeSeed(1, 0), TrainEpisodeSeed(1, 1));
  // Validation tracks lie above every training seed and every test track.
  EXPECT_GT(kValidationSeedBase, kTestSeedBase + 10000);
}

TEST(Trainer, EndBootstrapChangesOnlyThePathCompletingStep) {
  const float obs[1] = {1.0f}, next_obs[1] = {2.0f};
  for (EndReason r : {EndReason::kNone, EndReason::kCteExceeded, EndReason::kStopped, EndReason::kTimeLimit}) {
    EXPECT_EQ(BootstrapObservation("last", r, obs, next_obs), next_obs) << EndReasonName(r);
    EXPECT_EQ(BootstrapObservation("next", r, obs, next_obs), next_obs) << EndReasonName(r);
  }
  EXPECT_EQ(BootstrapObservation("last", EndReason::kPathCompleted, obs, next_obs), obs);
  EXPECT_EQ(BootstrapObservation("next", EndReason::kPathCompleted, obs, next_obs), next_obs);
}

class TrainerResume : public ::testing::TestWithParam<const char*> {};

// For every learner: its state, the buffer and the run's state all resume.
TEST_P(TrainerResume, ResumeIsBitIdenticalToAnUninterruptedRun) {
  Config cfg = SmallRun();
  cfg.train.learner.algorithm = GetParam();
  TrainOptions a;
  a.run_dir = Dir(std::string("full_") + GetParam());
  a.progress_line = false;
  const TrainSummary sa = Train(cfg, a);
  ASSERT_TRUE(sa.finished);
  EXPECT_EQ(sa.episodes_done, 12);

  TrainOptions b = a;
  b.run_dir = Dir(std::string("resumed_") + GetParam());
  b.stop_after_episodes = 5;  // stops between two periodic checkpoints
  const TrainSummary first = Train(cfg, b);
  EXPECT_FALSE(first.finished);
  EXPECT_TRUE(first.interrupted);
  EXPECT_EQ(first.episodes_done, 5);
  EXPECT_FALSE(FileExists(b.run_dir + "/policy.safetensors"));
  b.resume = true;
  b.stop_after_episodes = -1;
  const TrainSummary second = Train(LoadRunConfig(b.run_dir), b);
  ASSERT_TRUE(second.finished);
  EXPECT_EQ(second.total_steps, sa.total_steps);
  EXPECT_EQ(ReadFile(a.run_dir + "/policy.safetensors"), ReadFile(b.run_dir + "/policy.safetensors"));
  EXPECT_EQ(ProgressWithoutWall(a.run_dir), ProgressWithoutWall(b.run_dir));
  EXPECT_EQ(ReadFile(a.run_dir + "/validation.csv"), ReadFile(b.run_dir + "/validation.csv"));
  EXPECT_EQ(ReadFile(a.run_dir + "/policy_best.safetensors"), ReadFile(b.run_dir + "/policy_best.safetensors"));
  EXPECT_EQ(ReadFile(a.run_dir + "/config.toml"), ReadFile(b.run_dir + "/config.toml"));
}

INSTANTIATE_TEST_SUITE_P(Learners, TrainerResume, ::testing::Values("ddpg", "td3", "sac"),
                         [](const auto& info) { return std::string(info.param); });

// validation.csv rows: {episode, reward_per_step, best}.
struct ValidationRow {
  int episode;
  int completed;
  double reward_per_step;
  double table1;
  bool best;
};
std::vector<ValidationRow> ReadValidation(const std::string& dir) {
  std::istringstream in(ReadFile(dir + "/validation.csv"));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "episode,tracks,tracks_completed,reward_per_step,table1_score,avg_cte,avg_max_cte,max_cte,avg_abs_dv,"
            "avg_max_abs_dv,best");
  std::vector<ValidationRow> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::istringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    EXPECT_EQ(f.size(), 11u) << line;
    if (f.size() != 11) break;
    rows.push_back({std::stoi(f[0]), std::stoi(f[2]), std::stod(f[3]), std::stod(f[4]), f[10] == "1"});
  }
  return rows;
}

// Checks that "best" marks exactly the rows that beat every earlier row
// (more tracks completed, then a better `better(row, best)` metric), and
// returns the last of them: the selected validation.
template <typename Better>
const ValidationRow* CheckBestMarks(const std::vector<ValidationRow>& rows, Better better) {
  const ValidationRow* best = nullptr;
  for (const ValidationRow& r : rows) {
    const bool beats = !best || r.completed > best->completed || (r.completed == best->completed && better(r, *best));
    EXPECT_EQ(r.best, beats) << "episode " << r.episode;
    if (beats) best = &r;
  }
  return best;
}

TEST(Trainer, PolicyIsTheBestValidatedWeights) {
  Config cfg = SmallRun();
  cfg.train.validate_every = 2;
  TrainOptions o;
  o.run_dir = Dir("select_best");
  o.progress_line = false;
  const TrainSummary s = Train(cfg, o);
  ASSERT_TRUE(s.finished);
  const std::vector<ValidationRow> rows = ReadValidation(o.run_dir);
  // After the uniform phase (4 episodes), every 2 episodes.
  ASSERT_EQ(rows.size(), 5u);
  for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].episode, 4 + 2 * static_cast<int>(i));
  const ValidationRow* best = CheckBestMarks(
      rows, [](const ValidationRow& r, const ValidationRow& b) { return r.reward_per_step > b.reward_per_step; });
  ASSERT_NE(best, nullptr);
  EXPECT_NE(s.selection.find("after episode " + std::to_string(best->episode)), std::string::npos) << s.selection;
  EXPECT_EQ(ReadFile(o.run_dir + "/policy.safetensors"), ReadFile(o.run_dir + "/policy_best.safetensors"));
  EXPECT_TRUE(FileExists(o.run_dir + "/policy_last.safetensors"));

  // The stored weights are the validated ones: driving the validation tracks
  // again gives the logged score.
  PolicyController p(o.run_dir + "/policy.safetensors");
  // Both saved policies carry what training saw, the replay buffer at the
  // end, for the runtime monitor (control/obs_stats.h).
  for (const char* file : {"/policy.safetensors", "/policy_last.safetensors"}) {
    const std::optional<ObsStats> stats = PolicyController(o.run_dir + file).settings().obs_stats;
    ASSERT_TRUE(stats.has_value()) << file;
    EXPECT_EQ(stats->count, s.total_steps) << file;  // the buffer holds every transition of this short run
    EXPECT_NE(stats->source.find("replay buffer"), std::string::npos) << file;
  }
  PathFollowEnv env(cfg.vehicle, cfg.env, cfg.path);
  EvalParams ep;
  ep.tracks = cfg.train.validation_tracks;
  ep.first_seed = kValidationSeedBase;
  const EvalResult r = EvaluateOnSeeds(p, env, ep, false);
  EXPECT_NEAR(r.average.avg_reward, best->reward_per_step, 1e-6);
}

TEST(Trainer, Table1MetricSelectsTheLowestScoreAndKeepsEveryValidatedPolicy) {
  Config cfg = SmallRun();
  cfg.train.validate_every = 2;
  cfg.train.select_metric = "table1";
  cfg.train.keep_validated_policies = true;
  TrainOptions o;
  o.run_dir = Dir("select_table1");
  o.progress_line = false;
  const TrainSummary s = Train(cfg, o);
  ASSERT_TRUE(s.finished);
  const std::vector<ValidationRow> rows = ReadValidation(o.run_dir);
  ASSERT_EQ(rows.size(), 5u);
  const ValidationRow* best =
      CheckBestMarks(rows, [](const ValidationRow& r, const ValidationRow& b) { return r.table1 < b.table1; });
  for (const ValidationRow& r : rows) {
    char name[64];
    std::snprintf(name, sizeof name, "/policies/episode_%06d.safetensors", r.episode);
    EXPECT_TRUE(FileExists(o.run_dir + name)) << name;
  }
  ASSERT_NE(best, nullptr);
  EXPECT_NE(s.selection.find("table1 score"), std::string::npos) << s.selection;
  // policy.safetensors drives exactly like the kept policy of the best validation.
  char name[64];
  std::snprintf(name, sizeof name, "/policies/episode_%06d.safetensors", best->episode);
  PolicyController selected(s.policy_file), kept(o.run_dir + name);
  PathFollowEnv env(cfg.vehicle, cfg.env, cfg.path);
  EvalParams ep;
  ep.tracks = 2;
  ep.first_seed = kValidationSeedBase;
  EXPECT_EQ(EvaluateOnSeeds(selected, env, ep, false).average.avg_cte,
            EvaluateOnSeeds(kept, env, ep, false).average.avg_cte);
}

TEST(Trainer, SelectLastKeepsTheFinalWeights) {
  Config cfg = SmallRun();
  cfg.train.select_policy = "last";
  TrainOptions o;
  o.run_dir = Dir("select_last");
  o.progress_line = false;
  const TrainSummary s = Train(cfg, o);
  ASSERT_TRUE(s.finished);
  EXPECT_EQ(ReadFile(o.run_dir + "/policy.safetensors"), ReadFile(o.run_dir + "/policy_last.safetensors"));
  EXPECT_EQ(s.selection.rfind("last", 0), 0u) << s.selection;
  EXPECT_EQ(ReadValidation(o.run_dir).size(), 3u);  // still validated (and policy_best written)
  EXPECT_TRUE(FileExists(o.run_dir + "/policy_best.safetensors"));
}

TEST(Trainer, SelectionSettingsAreValidated) {
  TrainParams t;
  EXPECT_EQ(t.Validate(), "");
  t.select_policy = "median";
  EXPECT_NE(t.Validate().find("train.select_policy"), std::string::npos);
  t.select_policy = "best";
  t.select_metric = "cte";
  EXPECT_NE(t.Validate().find("train.select_metric"), std::string::npos);
  t.select_metric = "table1";
  EXPECT_EQ(t.Validate(), "");
  t.select_policy = "best";
  t.validate_every = 0;
  EXPECT_NE(t.Validate().find("train.validate_every"), std::string::npos);
  t.select_policy = "last";
  EXPECT_EQ(t.Validate(), "");
}

TEST(Trainer, LearningRatesDecayPerEpochFromTheStartEpoch) {
  Config cfg = SmallRun();
  cfg.train.epochs = 4;
  cfg.train.episodes_per_epoch = 2;
  cfg.train.lr_decay = 0.5;
  cfg.train.lr_decay_start_epoch = 2;
  TrainOptions o;
  o.run_dir = Dir("lr_schedule");
  o.progress_line = false;
  ASSERT_TRUE(Train(cfg, o).finished);
  std::istringstream in(ReadFile(o.run_dir + "/progress.csv"));
  std::string line;
  std::getline(in, line);
  const double expected[] = {1, 1, 1, 0.5};  // epochs 0..3
  int rows = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::istringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    ASSERT_GE(f.size(), 17u);
    const int epoch = std::stoi(f[1]);
    EXPECT_DOUBLE_EQ(std::stod(f[15]), cfg.train.learner.actor_lr * expected[epoch]) << line;
    EXPECT_DOUBLE_EQ(std::stod(f[16]), cfg.train.learner.critic_lr * expected[epoch]) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 8);
}

TEST(Trainer, RefusesToOverwriteARun) {
  const Config cfg = SmallRun();
  TrainOptions o;
  o.run_dir = Dir("twice");
  o.progress_line = false;
  o.stop_after_episodes = 1;
  Train(cfg, o);
  EXPECT_THROW(Train(cfg, o), Error);
}

TEST(Trainer, CorruptCheckpointIsAClearError) {
  const Config cfg = SmallRun();
  TrainOptions o;
  o.run_dir = Dir("corrupt");
  o.progress_line = false;
  o.stop_after_episodes = 1;
  Train(cfg, o);
  const std::string ck = ReadFile(o.run_dir + "/checkpoint.safetensors");
  WriteFileAtomic(o.run_dir + "/checkpoint.safetensors", ck.substr(0, ck.size() / 2));
  o.resume = true;
  try {
    Train(cfg, o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("checkpoint.safetensors"), std::string::npos) << e.what();
  }
}

TEST(Trainer, PolicyFileRoundTripsAndActsLikeTheLearner) {
  const Config cfg = SmallRun();
  TrainOptions o;
  o.run_dir = Dir("policy");
  o.progress_line = false;
  const TrainSummary s = Train(cfg, o);
  ASSERT_TRUE(s.finished);
  PolicyController p(s.policy_file);
  EXPECT_EQ(p.settings().actor.hidden, 128);
  EXPECT_TRUE(p.settings().actor.batch_norm);
  // The policy acts deterministically on the test tracks.
  PathFollowEnv env(cfg.vehicle, cfg.env, cfg.path);
  EvalParams ep;
  ep.tracks = 2;
  const EvalResult r1 = EvaluateOnSeeds(p, env, ep, false);
  const EvalResult r2 = EvaluateOnSeeds(p, env, ep, false);
  EXPECT_EQ(r1.average.avg_cte, r2.average.avg_cte);
  for (const TrackResult& t : r1.tracks) EXPECT_GT(t.metrics.steps, 0);
}

TEST(PolicyFile, CorruptOrMismatchedFilesAreClearErrors) {
  const Config cfg = SmallRun();
  TrainOptions o;
  o.run_dir = Dir("policy_bad");
  o.progress_line = false;
  const TrainSummary s = Train(cfg, o);
  const std::string good = ReadFile(s.policy_file);
  auto expect_error = [&](const std::string& bytes, const std::string& needle) {
    const std::string f = o.run_dir + "/bad.safetensors";
    WriteFileAtomic(f, bytes);
    try {
      PolicyController p(f);
      FAIL() << "expected: " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
    }
  };
  expect_error(good.substr(0, 4), "shorter than");
  expect_error(good.substr(0, good.size() - 100), "outside the file");
  std::string bad_len = good;
  bad_len[7] = '\x7f';
  expect_error(bad_len, "exceeds the file size");
  std::string bad_json = good;
  bad_json[8] = '#';
  expect_error(bad_json, "not JSON");
  // A tensor removed from an otherwise valid file.
  TensorFile tf = DecodeSafetensors(good, "x");
  tf.tensors.erase(tf.tensors.begin());
  expect_error(EncodeSafetensors(tf), "missing");
  // Not a policy (no metadata).
  TensorFile nometa = DecodeSafetensors(good, "x");
  nometa.metadata.clear();
  expect_error(EncodeSafetensors(nometa), "not a pathfollow policy");
  // A NaN weight.
  TensorFile nan = DecodeSafetensors(good, "x");
  nan.tensors[0].data[0] = std::nanf("");
  expect_error(EncodeSafetensors(nan), "non-finite");
  try {
    PolicyController p("/no/such/policy.safetensors");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/policy.safetensors"), std::string::npos);
  }
}

TEST(PolicyFile, ReadableAsPlainSafetensors) {
  TensorFile f;
  f.tensors.push_back({"w", {2, 3}, {1, 2, 3, 4, 5, 6}});
  f.tensors.push_back({"b", {3}, {-1, 0.5f, 7}});
  f.metadata["k"] = "v";
  const std::string bytes = EncodeSafetensors(f);
  std::uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[i])) << (8 * i);
  EXPECT_EQ((8 + n) % 8, 0u);
  EXPECT_EQ(bytes.size(), 8 + n + 9 * 4);
  const TensorFile g = DecodeSafetensors(bytes, "mem");
  ASSERT_NE(g.Find("w"), nullptr);
  EXPECT_EQ(g.Find("w")->data, f.tensors[0].data);
  EXPECT_EQ(g.Find("b")->shape, (std::vector<std::int64_t>{3}));
  EXPECT_EQ(g.metadata.at("k"), "v");
}

}  // namespace
}  // namespace pf
