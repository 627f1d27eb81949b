#include "train/trainer.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <sstream>
#include <string_view>
#include <utility>
#include <vector>

#include "train/checkpoint.h"
#include "agent/exploration.h"
#include "agent/learner.h"
#include "control/obs_stats.h"
#include "agent/obs_scaling.h"
#include "agent/policy.h"
#include "train/policy_settings.h"
#include "train/progress_line.h"
#include "train/tensorboard.h"
#include "train/train_observer.h"
#include "agent/replay_buffer.h"
#include "agent/replay_obs_stats.h"
#include "common/checksum.h"
#include "common/error.h"
#include "common/io.h"
#include "common/run_lock.h"
#include "env/env.h"
#include "eval/evaluate.h"
#include "eval/paper_table1.h"

namespace pf {

std::uint64_t TrainEpisodeSeed(std::uint64_t run_seed, int episode) {
  return run_seed * 1'000'000ULL + static_cast<std::uint64_t>(episode);
}

namespace {

// The columns of validation.csv, in order (ValidatePolicy fills them).
const char* const kValidationColumns[] = {"episode",     "tracks",     "tracks_completed", "reward_per_step",
                                          "table1_score", "avg_cte",    "avg_max_cte",      "max_cte",
                                          "avg_abs_dv",  "avg_max_abs_dv", "best"};

std::string ValidationHeader() {
  std::string out;
  for (const char* c : kValidationColumns) out += (out.empty() ? "" : ",") + std::string(c);
  return out + "\n";
}


// What one episode leaves in progress.csv.
struct EpisodeLog {
  int episode = 0, epoch = 0, steps = 0;
  long total_steps = 0;
  double ret = 0.0, cte_sum = 0.0, dv_sum = 0.0;  // sums over the episode's steps
  double progress = 0.0;                         // the largest fraction of the path reached
  double s = 0.0;                                // arc length reached [m]
  EndReason end_reason = EndReason::kNone;
  std::string phase;                             // "uniform" or the exploration in use
  double noise_amplitude = 0.0, actor_lr = 0.0, critic_lr = 0.0;
  LearnerStats stats;                            // of the episode's last update
  double wall = 0.0;                             // seconds of the whole run so far
  double seconds = 0.0;                          // wall seconds of the episode itself (acting and learning)
  double distance() const { return std::max(s, 1e-9); }
};

std::string Fmt(double v, int decimals) { return FormatFixed(v, decimals); }

// The columns of progress.csv, declared once: the header and every row.
struct ProgressColumn {
  const char* name;
  std::string (*value)(const EpisodeLog&);
};
const ProgressColumn kProgressColumns[] = {
    {"episode", [](const EpisodeLog& e) { return std::to_string(e.episode); }},
    {"epoch", [](const EpisodeLog& e) { return std::to_string(e.epoch); }},
    {"steps", [](const EpisodeLog& e) { return std::to_string(e.steps); }},
    {"total_steps", [](const EpisodeLog& e) { return std::to_string(e.total_steps); }},
    {"return", [](const EpisodeLog& e) { return Fmt(e.ret, 4); }},
    {"reward_per_step", [](const EpisodeLog& e) { return Fmt(e.ret / e.steps, 6); }},
    {"avg_cte", [](const EpisodeLog& e) { return Fmt(e.cte_sum / e.steps, 6); }},
    {"avg_abs_dv", [](const EpisodeLog& e) { return Fmt(e.dv_sum / e.steps, 6); }},
    {"cte_per_m", [](const EpisodeLog& e) { return Fmt(e.cte_sum / e.distance(), 6); }},
    {"abs_dv_per_m", [](const EpisodeLog& e) { return Fmt(e.dv_sum / e.distance(), 6); }},
    {"distance_m", [](const EpisodeLog& e) { return Fmt(e.s, 3); }},
    {"completion_pct", [](const EpisodeLog& e) { return Fmt(100.0 * e.progress, 3); }},
    {"end_reason", [](const EpisodeLog& e) { return std::string(EndReasonName(e.end_reason)); }},
    {"phase", [](const EpisodeLog& e) { return e.phase; }},
    {"noise_amplitude", [](const EpisodeLog& e) { return Fmt(e.noise_amplitude, 6); }},
    {"actor_lr", [](const EpisodeLog& e) { return FormatExact(e.actor_lr); }},
    {"critic_lr", [](const EpisodeLog& e) { return FormatExact(e.critic_lr); }},
    {"critic_loss", [](const EpisodeLog& e) { return Fmt(e.stats.critic_loss, 6); }},
    {"actor_loss", [](const EpisodeLog& e) { return Fmt(e.stats.actor_loss, 6); }},
    {"mean_q", [](const EpisodeLog& e) { return Fmt(e.stats.mean_q, 6); }},
    {"wall_s", [](const EpisodeLog& e) { return Fmt(e.wall, 1); }},
    // The episode's own pace: its steps over its wall time from its reset
    // to its end (acting and learning; not the validation or checkpoint
    // after it). Added in a later version: rows of older runs leave it empty.
    {"steps_per_s", [](const EpisodeLog& e) { return Fmt(e.steps / std::max(e.seconds, 1e-9), 1); }},
};
constexpr std::size_t kProgressColumnCount = sizeof kProgressColumns / sizeof kProgressColumns[0];

std::string ProgressHeader() {
  std::string out;
  for (const ProgressColumn& c : kProgressColumns) out += (out.empty() ? "" : ",") + std::string(c.name);
  return out + "\n";
}

LogRow ProgressRow(const EpisodeLog& e) {
  LogRow row;
  for (const ProgressColumn& c : kProgressColumns) row.Add(c.name, c.value(e));
  row.csv_columns = row.names.size();
  return row;
}

// Rows of progress.csv written before a column was added at its end get
// that cell empty, so every row has the header's columns.
std::string PadProgressRows(const std::string& rows) {
  std::string out;
  std::size_t begin = 0;
  while (begin < rows.size()) {
    std::size_t end = rows.find('\n', begin);
    if (end == std::string::npos) end = rows.size();
    std::string line = rows.substr(begin, end - begin);
    const std::size_t cells = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
    for (std::size_t c = cells; c < kProgressColumnCount; ++c) line += ',';
    out += line + "\n";
    begin = end + 1;
  }
  return out;
}

// A CSV of the run folder that grows by a row at a time (progress.csv,
// validation.csv): written whole (atomically) when the run starts or
// resumes, from the checkpoint's rows, so rows after the last checkpoint
// of an interrupted process are dropped and driven again; then each row is
// appended with one write(2) as it is made, so `tail -f` sees it at once.
// If the file has gone (removed by hand), it is written whole again.
class GrowingCsv {
 public:
  GrowingCsv(std::string file, std::string header) : file_(std::move(file)), header_(std::move(header)) {}
  void Rewrite(const std::string& rows) const { WriteFileAtomic(file_, header_ + rows); }
  // `line` is the last row of `rows` (all rows so far).
  void Append(const std::string& line, const std::string& rows) const {
    const int fd = ::open(file_.c_str(), O_WRONLY | O_APPEND | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) {
      if (errno == ENOENT) return Rewrite(rows);
      throw Error(file_ + ": cannot append a row: " + std::strerror(errno));
    }
    std::size_t done = 0;
    while (done < line.size()) {
      const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int err = errno;
        ::close(fd);
        throw Error(file_ + ": cannot append a row: " + std::strerror(err));
      }
      done += static_cast<std::size_t>(n);
    }
    ::close(fd);
  }

 private:
  std::string file_, header_;
};

// `wall_total`: wall seconds of the whole run so far (earlier processes + this one).
// (progress.csv and validation.csv are written as their rows are made:
// GrowingCsv.)
void SaveCheckpoint(const std::string& dir, const TrainingState& st, double wall_total, const std::string& algorithm,
                    Learner& learner, const ReplayBuffer& buffer) {
  WriteFileAtomic(dir + "/" + kCheckpointFileName, EncodeCheckpoint(st, wall_total, algorithm, learner, buffer));
}

// Reads and verifies the whole checkpoint into `st`, `learner` and `buffer`;
// writes nothing anywhere. `config_crc` is the CRC-32 of the run's
// config.toml now.
void LoadCheckpoint(const std::string& dir, const TrainParams& tp, std::uint32_t config_crc, TrainingState* st,
                    Learner* learner, ReplayBuffer* buffer) {
  const std::string file = dir + "/" + kCheckpointFileName;
  if (!FileExists(file) && FileExists(dir + "/" + kOldCheckpointFileName))
    throw Error(dir + "/" + kOldCheckpointFileName +
                ": a checkpoint of an older pathfollow; it cannot be resumed, start a new run");
  DecodeCheckpoint(ReadFile(file, kCheckpointFileLimit), file, tp, st, learner, buffer);
  if (st->config_crc != config_crc)
    throw Error(dir + "/config.toml: changed since the checkpoint was written (a run continues with the config "
                      "it started with)");
}

// Wall time since the last checkpoint (kCheckpointSeconds in trainer.h).
// Only decides when to write: a checkpoint reads the run's state and never
// changes it, so the numbers do not depend on when checkpoints happen.
class CheckpointClock {
 public:
  explicit CheckpointClock(double seconds) : seconds_(seconds) {}
  bool Due() const {
    return seconds_ >= 0 &&
           std::chrono::duration<double>(std::chrono::steady_clock::now() - last_).count() >= seconds_;
  }
  void Restart() { last_ = std::chrono::steady_clock::now(); }

 private:
  double seconds_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

// Running means over the last `n` episodes, for the live line.
struct Recent {
  explicit Recent(std::size_t n) : n_(n) {}
  void Add(double ret, double cte, double compl_pct, double wall_s) {
    ret_.push_back(ret);
    cte_.push_back(cte);
    compl_.push_back(compl_pct);
    wall_.push_back(wall_s);
    if (ret_.size() > n_) {
      ret_.erase(ret_.begin());
      cte_.erase(cte_.begin());
      compl_.erase(compl_.begin());
      wall_.erase(wall_.begin());
    }
  }
  // Seconds per episode over the window (episodes get longer as the agent
  // learns to drive, so the whole run's mean would underestimate).
  double SecondsPerEpisode() const {
    return wall_.size() < 2 ? 0.0 : (wall_.back() - wall_.front()) / static_cast<double>(wall_.size() - 1);
  }
  static double Mean(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  }
  std::size_t n_;
  std::vector<double> ret_, cte_, compl_, wall_;
};

std::string BestSelection(const TrainParams& tp, const TrainingState& st) {
  return "best: validated after episode " + std::to_string(st.best_episode) + " (" +
         std::to_string(st.best.completed) + " of " + std::to_string(tp.validation_tracks) +
         " validation tracks completed, " +
         (tp.select_metric == "reward" ? "reward per step " + Fmt(st.best.value, 4)
                                       : "table1 score " + Fmt(-st.best.value, 4)) +
         ")";
}

// Drives the validation tracks with the current noise-free policy (running
// BatchNorm statistics, as deployed), logs a row, and keeps the weights if
// they score best so far. Uses its own env, so training's state, paths and
// random streams are untouched.
template <typename PolicyBytes>
LogRow ValidatePolicy(const Config& cfg, const std::string& run_dir, const Learner& learner,
                    const PolicySettings& settings, PathFollowEnv& env, TrainingState* st, const PolicyBytes& policy_bytes) {
  const TrainParams& tp = cfg.train;
  // A residual policy's base is told the nominal actuator of [policy], as
  // in training; other policies drive as trained, on the raw observation.
  PolicyController policy(learner.ActorTensors(), settings, settings.residual ? cfg.policy : PolicyParams{});
  EvalParams params;
  params.tracks = tp.validation_tracks;
  params.first_seed = kValidationSeedBase;
  TrackCondition condition;
  if (tp.randomize.active() && tp.randomize.validate)
    condition = [&cfg](std::uint64_t seed) { return cfg.train.randomize.Draw(cfg.perturb, cfg.vehicle.dt, seed); };
  const EvalResult r = EvaluateOnSeeds(policy, env, params, /*keep_log=*/false, condition);
  const TrackMetrics& a = r.average;
  const PaperRow paper = PaperTable1Average();
  const double table1 = (a.avg_cte / paper.avg_cte + a.max_cte / paper.max_cte + a.avg_abs_dv / paper.avg_dv +
                         a.max_abs_dv / paper.max_dv) /
                        4.0;
  ValidationScore score;
  score.completed = CompletedTracks(r);
  score.value = tp.select_metric == "reward" ? a.avg_reward : -table1;
  const bool best = score.BetterThan(st->best);
  if (best) {
    st->best = score;
    st->best_episode = st->next_episode;
    st->best_policy = policy_bytes(BestSelection(tp, *st));
  }
  if (tp.keep_validated_policies) {
    char name[64];
    std::snprintf(name, sizeof name, "/policies/episode_%06d.safetensors", st->next_episode);
    MakeDirs(run_dir + "/policies");
    WriteFileAtomic(run_dir + name, policy_bytes("validated after episode " + std::to_string(st->next_episode)));
  }
  const std::string values[] = {std::to_string(st->next_episode), std::to_string(tp.validation_tracks),
                                std::to_string(score.completed), Fmt(a.avg_reward, 6), Fmt(table1, 6),
                                Fmt(a.avg_cte, 6), Fmt(a.max_cte, 6), Fmt(WorstMaxCte(r), 6), Fmt(a.avg_abs_dv, 6),
                                Fmt(a.max_abs_dv, 6), best ? "1" : "0"};
  LogRow row;
  for (std::size_t i = 0; i < std::size(kValidationColumns); ++i) row.Add(kValidationColumns[i], values[i]);
  row.csv_columns = row.names.size();
  st->validation_rows += row.CsvLine();
  // For the observers only: the mean return and length of an episode on
  // the validation tracks.
  double return_sum = 0.0, steps_sum = 0.0;
  for (const TrackResult& t : r.tracks) {
    return_sum += t.metrics.avg_reward * t.metrics.steps;
    steps_sum += t.metrics.steps;
  }
  const double n = std::max<double>(1.0, static_cast<double>(r.tracks.size()));
  row.Add("mean_return", Fmt(return_sum / n, 6));
  row.Add("mean_steps", Fmt(steps_sum / n, 1));
  return row;
}

}  // namespace

const float* BootstrapObservation(const std::string& end_bootstrap, EndReason reason, const float* obs,
                                  const float* next_obs) {
  return end_bootstrap == "last" && reason == EndReason::kPathCompleted ? obs : next_obs;
}

void VerifyCheckpoint(const Config& cfg, const std::string& run_dir) {
  if (const std::string err = cfg.Validate(); !err.empty()) throw Error("config: " + err);
  const TrainParams& tp = cfg.train;
  // The learner and the buffer Train builds for this config: a checkpoint
  // must fit their sizes exactly.
  std::uint64_t seed_stream = tp.seed;
  const NetworkShape shape = NetworkShape::From(
      tp.learner, kObsSize + MakeEnv(cfg).action_history_size() + (tp.residual.active() ? 2 : 0));
  std::unique_ptr<Learner> learner = MakeLearner(tp.learner, shape, Rng::SplitMix64(seed_stream));
  ReplayBuffer buffer(static_cast<std::size_t>(tp.replay_capacity), shape.obs_dim, kActionSize);
  TrainingState st;
  LoadCheckpoint(run_dir, tp, Crc32(ReadFile(run_dir + "/config.toml")), &st, learner.get(), &buffer);
}

bool HoldsCheckpoint(const std::string& run_dir) {
  return FileExists(run_dir + "/" + kCheckpointFileName) || FileExists(run_dir + "/" + kOldCheckpointFileName);
}

Config LoadRunConfig(const std::string& run_dir) {
  const std::string file = run_dir + "/config.toml";
  if (!FileExists(file)) throw Error(run_dir + ": not a training run (no config.toml)");
  // A run's config.toml lists every setting; one without any (an empty or
  // zeroed file) is damaged and must not silently become the defaults.
  // Parse errors are reported by ResolveConfig with their line.
  const std::string text = ReadFile(file, kConfigFileLimit);
  bool has_setting = false;
  std::istringstream lines(text);
  for (std::string line; !has_setting && std::getline(lines, line);) {
    const auto first = line.find_first_not_of(" \t\r");
    has_setting = first != std::string::npos && line[first] != '#' && line[first] != '[' &&
                  line.find('=') != std::string::npos;
  }
  if (!has_setting)
    throw Error(file + ": holds no settings (" + (text.empty() ? "empty file" : "damaged?") +
                "); a run's config.toml lists every setting, so the run cannot be resumed from it");
  return ResolveConfig(file, {});
}

namespace {

// One training run, its steps in the order Train() calls them (the loop at
// the top of trainer.h).
class TrainingRun {
 public:
  TrainingRun(const Config& cfg, const TrainOptions& opts)
      : cfg_(cfg),
        tp_(cfg.train),
        opts_(opts),
        total_episodes_(tp_.epochs * tp_.episodes_per_epoch),
        config_toml_(ConfigToToml(cfg)),
        env_(MakeEnv(cfg)),
        validation_env_(MakeEnv(cfg)),
        history_len_(env_.action_history_size()),
        shape_(NetworkShape::From(tp_.learner, kObsSize + history_len_ + (tp_.residual.active() ? 2 : 0))),
        seed_stream_(tp_.seed),
        learner_(MakeLearner(tp_.learner, shape_, Rng::SplitMix64(seed_stream_))),
        buffer_(static_cast<std::size_t>(tp_.replay_capacity), shape_.obs_dim, kActionSize),
        exploration_(tp_),
        scaling_(ObsScalingOf(cfg)),
        checkpoint_clock_(opts.checkpoint_seconds) {
    policy_settings_ = PolicySettingsOf(cfg, shape_.actor_settings());
    // A residual policy's base as deployed: told the nominal actuator of [policy].
    if (policy_settings_.residual) base_ = std::make_unique<ResidualBase>(*policy_settings_.residual);
    st_.rng_explore.Seed(Rng::SplitMix64(seed_stream_));
    st_.rng_replay.Seed(Rng::SplitMix64(seed_stream_));
  }

  // A new run writes its config.toml; a resumed one loads and verifies the
  // whole checkpoint before the folder is touched.
  void StartOrResume() {
    if (opts_.resume) {
      LoadCheckpoint(opts_.run_dir, tp_, Crc32(ReadFile(opts_.run_dir + "/config.toml")), &st_, learner_.get(),
                     &buffer_);
      RemoveStaleTempFiles(opts_.run_dir);
    } else {
      if (HoldsCheckpoint(opts_.run_dir))
        throw Error(opts_.run_dir + " already holds a run; use --resume to continue it or choose another --out");
      RemoveStaleTempFiles(opts_.run_dir);
      WriteFileAtomic(opts_.run_dir + "/config.toml", config_toml_);
      st_.config_crc = Crc32(config_toml_);
    }
    steps_at_start_ = st_.total_steps;
    st_.progress_rows = PadProgressRows(st_.progress_rows);
    progress_csv_.Rewrite(st_.progress_rows);
    validation_csv_.Rewrite(st_.validation_rows);
    if (tp_.tensorboard) {
      tensorboard_ = std::make_unique<TensorBoardLog>(opts_.run_dir + "/tensorboard");
      observers_.push_back(tensorboard_.get());
    }
    observers_.insert(observers_.end(), opts_.observers.begin(), opts_.observers.end());
    TrainStart start;
    start.run_dir = opts_.run_dir;
    start.resumed = opts_.resume;
    start.total_steps = st_.total_steps;
    start.next_episode = st_.next_episode;
    start.total_episodes = total_episodes_;
    for (TrainObserver* o : observers_) o->OnStart(start);
  }

  TrainSummary Run() {
    TrainSummary summary;
    while (st_.next_episode < total_episodes_) {
      EpisodeLog log = RunEpisode(st_.next_episode);
      LogEpisode(log);
      const bool last = st_.next_episode == total_episodes_;
      if (ValidationDue(last)) {
        const LogRow row = ValidatePolicy(cfg_, opts_.run_dir, *learner_, policy_settings_, validation_env_, &st_,
                                          [this](const std::string& sel) { return PolicyBytes(sel); });
        validation_csv_.Append(row.CsvLine(), st_.validation_rows);
        for (TrainObserver* o : observers_)
          if (!o->OnValidation(row)) observer_stop_ = true;
      }
      estimator_.AddEpisode(st_.next_episode, log.steps, exploration_.uniform_phase(), Wall());
      const bool stop_now = StopRequested();
      if (opts_.progress_line) PrintProgressLine(log.epoch, last || stop_now);
      if (CheckpointDue(last, stop_now)) {
        SaveCheckpoint(opts_.run_dir, st_, Wall(), tp_.learner.algorithm, *learner_, buffer_);
        checkpoint_clock_.Restart();
        ++summary.checkpoints_written;
        for (TrainObserver* o : observers_) o->OnCheckpoint();
      }
      if (stop_now && !last) {
        summary.interrupted = true;
        break;
      }
    }
    if (opts_.progress_line && tty_) std::fputc('\n', stderr);
    Finish(&summary);
    return summary;
  }

 private:
  using Clock = std::chrono::steady_clock;

  // The learning rates of episode `episode`'s epoch (trainer.h).
  double LrScale(int epoch) const { return std::pow(tp_.lr_decay, std::max(0, epoch - tp_.lr_decay_start_epoch)); }

  // Drives one training episode: act (with exploration), step, store the
  // transition, update the learner every update_every steps.
  EpisodeLog RunEpisode(int episode) {
    const Clock::time_point began = Clock::now();
    EpisodeLog log;
    log.episode = episode;
    log.epoch = episode / tp_.episodes_per_epoch;
    const double lr_scale = LrScale(log.epoch);
    log.actor_lr = tp_.learner.actor_lr * lr_scale;
    log.critic_lr = tp_.learner.critic_lr * lr_scale;
    learner_->SetLearningRates(log.actor_lr, log.critic_lr);

    const std::uint64_t episode_seed = TrainEpisodeSeed(tp_.seed, episode);
    if (tp_.randomize.active()) env_.SetPerturb(tp_.randomize.Draw(cfg_.perturb, cfg_.vehicle.dt, episode_seed));
    env_.Reset(episode_seed);
    exploration_.BeginEpisode(episode, st_.rng_explore);
    if (base_) {
      TellBase(episode_seed);
      base_->Reset(env_.control_input());
    }
    Observe(&obs_);
    StepResult r;
    while (!r.done()) {
      // The agent's action; a residual policy's is the correction of its
      // base's action, and the car gets the two combined.
      const Action action = ExploringAction();
      if (base_) {
        correction_ = {std::clamp(action[0], -1.0, 1.0), std::clamp(action[1], -1.0, 1.0)};
        const Action sent = base_->Combine(base_action_, correction_);
        base_->Sent(sent);
        r = env_.Step(sent);
      } else {
        r = env_.Step(action);
      }
      Observe(&next_obs_);
      StoreTransition(r);
      obs_ = next_obs_;
      ++st_.total_steps;
      log.ret += r.reward;
      log.cte_sum += r.info.cte;
      log.dv_sum += std::abs(env_.state().v - r.info.v_ref);
      log.progress = std::max(log.progress, r.info.progress);
      if (static_cast<long>(buffer_.size()) >= tp_.learning_starts && st_.total_steps % tp_.update_every == 0)
        for (int u = 0; u < tp_.updates_per_step; ++u) learner_->Update(buffer_, st_.rng_replay);
    }
    log.steps = env_.steps();
    log.total_steps = st_.total_steps;
    log.s = r.info.s;
    log.end_reason = r.info.end_reason;
    log.phase = PhaseName();
    log.noise_amplitude = exploration_.amplitude();
    log.stats = learner_->stats();
    log.seconds = std::chrono::duration<double>(Clock::now() - began).count();
    return log;
  }

  // Uniform in the uniform phase; else the learner's own sample (SAC) or
  // its deterministic action with the exploration noise.
  Action ExploringAction() {
    Action policy_action{0.0, 0.0};
    if (!exploration_.uniform_phase()) {
      if (learner_->SamplesItsOwnExploration()) {
        learner_->ActExploring(obs_.data(), st_.rng_explore, act_);
        return {act_[0], act_[1]};
      }
      learner_->Act(obs_.data(), act_);
      policy_action = {act_[0], act_[1]};
    }
    return exploration_.Explore(policy_action, env_.time(), st_.rng_explore);
  }

  // A residual policy's base for this episode: told the nominal actuator of
  // [policy], or with probability agent.residual_told_true the true car's
  // (its own random stream, so nothing else of the run changes).
  void TellBase(std::uint64_t episode_seed) {
    std::uint64_t x = episode_seed ^ 0x3c6ef372fe94f82bULL;
    Rng rng(Rng::SplitMix64(x));
    const bool told_true = tp_.residual.told_true > 0 && rng.Uniform01() < tp_.residual.told_true;
    if (!told_true && !base_told_true_) return;  // the nominal base as it is
    PolicyParams told = cfg_.policy;
    if (told_true) {
      told.delay_compensation = env_.perturb().action_delay;
      told.steer_lag = env_.perturb().steer_lag;
      told.accel_lag = env_.perturb().accel_lag;
    }
    base_ = std::make_unique<ResidualBase>(TellActuator(*policy_settings_.residual, told));
    base_told_true_ = told_true;
  }

  // The agent's input for the env's current state: the scaled observation,
  // the action history and, for a residual policy, its base's action for
  // this state (the base acts here, once per step, as when deployed).
  void Observe(AgentObservation* out) {
    scaling_.Apply(env_.observation(), env_.action_history().data(), history_len_, out->data());
    if (!base_) return;
    base_action_ = base_->Act(env_.control_input());
    (*out)[kObsSize + history_len_] = static_cast<float>(base_action_[0]);
    (*out)[kObsSize + history_len_ + 1] = static_cast<float>(base_action_[1]);
  }

  // The executed action as the env applied it (a residual policy's: its
  // clipped correction), and the observation the critic's target
  // bootstraps from (learner.end_bootstrap).
  void StoreTransition(const StepResult& r) {
    const Action& executed = base_ ? correction_ : env_.last_action();
    const float a_stored[kActionSize] = {static_cast<float>(executed[0]), static_cast<float>(executed[1])};
    buffer_.Add(obs_.data(), a_stored, static_cast<float>(r.reward),
                BootstrapObservation(tp_.end_bootstrap, r.info.end_reason, obs_.data(), next_obs_.data()),
                r.terminated);
  }

  std::string PhaseName() const {
    if (exploration_.uniform_phase()) return "uniform";
    if (learner_->SamplesItsOwnExploration()) return "policy";
    return tp_.exploration;
  }

  // The episode's row: into the state (the checkpoint's copy), appended to
  // progress.csv, and to every observer.
  void LogEpisode(EpisodeLog& log) {
    log.wall = Wall();
    const LogRow row = ProgressRow(log);
    const std::string line = row.CsvLine();
    st_.progress_rows += line;
    progress_csv_.Append(line, st_.progress_rows);
    recent_.Add(log.ret, log.cte_sum / log.steps, 100.0 * log.progress, Wall());
    ++st_.next_episode;
    ++episodes_this_process_;
    for (TrainObserver* o : observers_)
      if (!o->OnEpisode(row)) observer_stop_ = true;
  }

  // Every validate_every episodes after the uniform phase, and after the last.
  bool ValidationDue(bool last) const {
    return tp_.validate_every > 0 && st_.next_episode >= tp_.initial_explore_episodes &&
           (st_.next_episode % tp_.validate_every == 0 || last);
  }

  bool StopRequested() const {
    return observer_stop_ || (opts_.interrupt && opts_.interrupt->load()) ||
           (opts_.stop_after_episodes >= 0 && episodes_this_process_ >= opts_.stop_after_episodes);
  }

  bool CheckpointDue(bool last, bool stop_now) const {
    const bool periodic = tp_.checkpoint_every > 0 && st_.next_episode % tp_.checkpoint_every == 0;
    return periodic || last || stop_now || checkpoint_clock_.Due();
  }

  // The live line on stderr: every second on a terminal, every 30 s in a log.
  void PrintProgressLine(int epoch, bool force) {
    const auto now = Clock::now();
    if (!force && now - last_print_ <= std::chrono::seconds(tty_ ? 1 : 30)) return;
    last_print_ = now;
    const double secs = std::chrono::duration<double>(now - t_start_).count();
    ProgressLineInfo line;
    line.episodes_done = st_.next_episode;
    line.total_episodes = total_episodes_;
    line.epoch = epoch;
    line.uniform = exploration_.uniform_phase();
    line.steps_per_second = static_cast<double>(st_.total_steps - steps_at_start_) / std::max(secs, 1e-9);
    line.eta_seconds = estimator_.EtaSeconds();
    line.recent_count = recent_.ret_.size();
    line.recent_return = Recent::Mean(recent_.ret_);
    line.recent_cte = Recent::Mean(recent_.cte_);
    line.recent_completed_pct = Recent::Mean(recent_.compl_);
    line.validation = LastValidation(st_.validation_rows);
    // On a terminal the line is redrawn in place, so it must never wrap:
    // at most its width less one column (the cursor stays on the line).
    const std::string text =
        tty_ ? FormatProgressLine(line, std::max<std::size_t>(TerminalColumns(2), 2) - 1) : FormatProgressLine(line);
    std::fprintf(stderr, "%s%s%s", tty_ ? "\r\033[K" : "", text.c_str(), tty_ ? "" : "\n");
  }

  // After the whole schedule: policy_last, policy_best and the selected
  // policy.safetensors.
  void Finish(TrainSummary* summary) {
    summary->episodes_done = st_.next_episode;
    summary->total_steps = st_.total_steps;
    summary->finished = st_.next_episode == total_episodes_;
    summary->wall_seconds = std::chrono::duration<double>(Clock::now() - t_start_).count();
    if (!summary->finished) return;
    const std::string last_selection = "last: the weights after episode " + std::to_string(total_episodes_);
    // What the policies saw in training, for the runtime monitor
    // (control/obs_stats.h, docs/safety.md): the replay buffer at the end.
    const ObsStats stats = ObsStatsFromReplayBuffer(buffer_, scaling_);
    const std::string last_policy = WithObsStats(PolicyBytes(last_selection), stats, "policy_last");
    WriteFileAtomic(opts_.run_dir + "/policy_last.safetensors", last_policy);
    const std::string best_policy =
        st_.best_episode >= 0 ? WithObsStats(st_.best_policy, stats, "policy_best") : std::string();
    if (st_.best_episode >= 0) WriteFileAtomic(opts_.run_dir + "/policy_best.safetensors", best_policy);
    const bool use_best = tp_.select_policy == "best" && st_.best_episode >= 0;
    summary->selection = use_best ? BestSelection(tp_, st_) : last_selection;
    summary->policy_file = opts_.run_dir + "/policy.safetensors";
    WriteFileAtomic(summary->policy_file, use_best ? best_policy : last_policy);
    if (opts_.on_finished) opts_.on_finished(*summary);  // still under the lock
  }

  // A policy file's bytes with the observation statistics added (as they
  // are if the buffer held nothing).
  static std::string WithObsStats(const std::string& policy, const ObsStats& stats, const std::string& where) {
    if (stats.count == 0) return policy;
    TensorFile f = DecodeSafetensors(policy, where);
    f.metadata["obs_stats"] = ObsStatsToJson(stats);
    return EncodeSafetensors(f);
  }

  // The actor's current weights as a policy file; `selection` says which.
  std::string PolicyBytes(const std::string& selection) const {
    TensorFile f = ExportPolicy(learner_->ActorTensors(), policy_settings_, config_toml_);
    f.metadata["selection"] = selection;
    return EncodeSafetensors(f);
  }

  // Wall seconds of the whole run so far (earlier processes + this one).
  double Wall() const { return st_.wall_before + std::chrono::duration<double>(Clock::now() - t_start_).count(); }

  const Config& cfg_;
  const TrainParams& tp_;
  const TrainOptions& opts_;
  const Clock::time_point t_start_ = Clock::now();
  const int total_episodes_;
  const std::string config_toml_;
  PathFollowEnv env_, validation_env_;
  const int history_len_;
  const NetworkShape shape_;
  std::uint64_t seed_stream_;
  std::unique_ptr<Learner> learner_;
  ReplayBuffer buffer_;
  Exploration exploration_;
  const ObsScaling scaling_;
  PolicySettings policy_settings_;
  std::unique_ptr<ResidualBase> base_;  // a residual policy's base (agent.residual_base)
  Action base_action_{0.0, 0.0}, correction_{0.0, 0.0};
  bool base_told_true_ = false;
  TrainingState st_;
  AgentObservation obs_{}, next_obs_{};
  float act_[kActionSize] = {0.0f, 0.0f};
  int episodes_this_process_ = 0;
  long steps_at_start_ = 0;
  const bool tty_ = ::isatty(2);
  Recent recent_{50};
  Clock::time_point last_print_ = Clock::now() - std::chrono::hours(1);
  CheckpointClock checkpoint_clock_;
  ProgressEstimator estimator_{PlanOfTraining(cfg_)};  // the ETA (train/progress_line.h)
  GrowingCsv progress_csv_{opts_.run_dir + "/progress.csv", ProgressHeader()};
  GrowingCsv validation_csv_{opts_.run_dir + "/validation.csv", ValidationHeader()};
  std::unique_ptr<TensorBoardLog> tensorboard_;  // train.tensorboard
  std::vector<TrainObserver*> observers_;        // the TensorBoard log, then opts_.observers
  bool observer_stop_ = false;                   // an observer asked to stop
};

}  // namespace

TrainSummary Train(const Config& cfg, const TrainOptions& opts) {
  if (const std::string err = cfg.Validate(); !err.empty()) throw Error("config: " + err);
  const int total_episodes = cfg.train.epochs * cfg.train.episodes_per_epoch;
  if (total_episodes > 1'000'000) throw Error("train: at most 1000000 episodes per run");
  MakeDirs(opts.run_dir);
  const RunLock lock(opts.run_dir);  // one writer per run folder, until Train returns
  TrainingRun run(cfg, opts);
  run.StartOrResume();
  return run.Run();
}

}  // namespace pf
