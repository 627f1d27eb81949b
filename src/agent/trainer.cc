#include "agent/trainer.h"

#include <unistd.h>

#include <algorithm>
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

#include "agent/ddpg_learner.h"
#include "agent/exploration.h"
#include "agent/obs_scaling.h"
#include "agent/policy.h"
#include "agent/progress_line.h"
#include "agent/replay_buffer.h"
#include "common/byte_reader.h"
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

// Checkpoint format: docs/reliability.md. Version 03 adds the checksummed
// sections; 01 and 02 are recognised only to refuse them clearly.
constexpr char kCheckpointMagic[8] = {'P', 'F', 'C', 'K', 'P', 'T', '0', '3'};
constexpr char kCheckpointMagicV1[8] = {'P', 'F', 'C', 'K', 'P', 'T', '0', '1'};
constexpr char kCheckpointMagicV2[8] = {'P', 'F', 'C', 'K', 'P', 'T', '0', '2'};
// The sections, in file order: the run's own state, the learner, the buffer.
constexpr const char* kSectionTags[3] = {"RUN ", "LRNR", "RPLB"};
constexpr const char* kSectionNames[3] = {"run state", "learner", "replay buffer"};
constexpr const char* kProgressHeader =
    "episode,epoch,steps,total_steps,return,reward_per_step,avg_cte,avg_abs_dv,cte_per_m,abs_dv_per_m,"
    "distance_m,completion_pct,end_reason,phase,noise_amplitude,actor_lr,critic_lr,critic_loss,actor_loss,"
    "mean_q,wall_s\n";
constexpr const char* kValidationHeader =
    "episode,tracks,tracks_completed,reward_per_step,table1_score,avg_cte,avg_max_cte,max_cte,avg_abs_dv,"
    "avg_max_abs_dv,best\n";


DdpgLearnerParams LearnerParams(const TrainParams& t, int action_history) {
  DdpgLearnerParams p;
  p.gamma = t.gamma;
  p.tau = t.tau;
  p.actor_lr = t.actor_lr;
  p.critic_lr = t.critic_lr;
  p.critic_weight_decay = t.critic_weight_decay;
  p.batch_size = t.batch_size;
  p.batch_norm = t.batch_norm;
  p.actor_hidden = t.hidden;
  p.actor_head_hidden = t.hidden;
  p.critic_hidden = t.hidden;
  p.obs_dim = kObsSize + 2 * action_history;
  return p;
}

ObsScaling Scaling(const Config& cfg) {
  ObsScaling s;
  s.position = static_cast<float>(cfg.train.obs_scale_position);
  s.speed = static_cast<float>(cfg.train.obs_scale_speed);
  s.v = static_cast<float>(cfg.train.obs_scale_v);
  s.delta = static_cast<float>(1.0 / cfg.vehicle.max_steer());
  return s;
}

template <typename T>
void Put(std::ostream& out, const T& v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}
void PutString(std::ostream& out, const std::string& s) {
  Put(out, static_cast<std::uint64_t>(s.size()));
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
}
// A section: 4-byte tag, u64 length, the bytes, CRC-32 of all three.
void PutSection(std::string* file, const char* tag, const std::string& bytes) {
  std::string head(tag, 4);
  const auto n = static_cast<std::uint64_t>(bytes.size());
  head.append(reinterpret_cast<const char*>(&n), sizeof n);
  const std::uint32_t crc = Crc32(bytes, Crc32(head));
  *file += head;
  *file += bytes;
  file->append(reinterpret_cast<const char*>(&crc), sizeof crc);
}

// A validation's score: more tracks completed wins, then the higher value
// (train.select_metric: the reward per step, or minus the table1 score).
struct ValidationScore {
  int completed = -1;
  double value = 0.0;
  bool BetterThan(const ValidationScore& o) const {
    return completed != o.completed ? completed > o.completed : value > o.value;
  }
};

// Everything that changes during a run, beside the learner and the buffer.
struct RunState {
  int next_episode = 0;
  long total_steps = 0;
  double wall_before = 0.0;  // wall seconds of earlier processes
  Rng rng_explore, rng_replay;
  std::string progress_rows;  // CSV rows without the header
  std::string validation_rows;  // CSV rows without the header
  int best_episode = -1;        // episodes done when the best weights were validated; -1: none yet
  ValidationScore best;
  std::string best_policy;      // those weights as a policy file (safetensors bytes)
  std::uint32_t config_crc = 0; // CRC-32 of the run's config.toml
};

// `wall_total`: wall seconds of the whole run so far (earlier processes + this one).
void SaveCheckpoint(const std::string& dir, const RunState& st, double wall_total, const DdpgLearner& learner,
                    const ReplayBuffer& buffer) {
  std::ostringstream run(std::ios::binary), lrnr(std::ios::binary), rplb(std::ios::binary);
  Put(run, static_cast<std::int64_t>(st.next_episode));
  Put(run, static_cast<std::int64_t>(st.total_steps));
  Put(run, wall_total);
  for (auto w : st.rng_explore.state()) Put(run, w);
  for (auto w : st.rng_replay.state()) Put(run, w);
  PutString(run, st.progress_rows);
  PutString(run, st.validation_rows);
  Put(run, static_cast<std::int64_t>(st.best_episode));
  Put(run, static_cast<std::int64_t>(st.best.completed));
  Put(run, st.best.value);
  PutString(run, st.best_policy);
  Put(run, st.config_crc);
  learner.Save(lrnr);
  buffer.Save(rplb);
  std::string file(kCheckpointMagic, 8);
  PutSection(&file, kSectionTags[0], run.str());
  PutSection(&file, kSectionTags[1], lrnr.str());
  PutSection(&file, kSectionTags[2], rplb.str());
  WriteFileAtomic(dir + "/checkpoint.bin", file);
  WriteFileAtomic(dir + "/progress.csv", kProgressHeader + st.progress_rows);
  WriteFileAtomic(dir + "/validation.csv", kValidationHeader + st.validation_rows);
}

// Splits a checkpoint into its three sections, checking the magic, every
// length against the bytes that remain and every CRC before returning
// anything. Throws "FILE: ..." naming what is wrong.
std::array<std::string_view, 3> CheckpointSections(const std::string& bytes, const std::string& where) {
  const std::string_view all(bytes);
  if (all.size() >= 8 && all.substr(0, 8) == std::string_view(kCheckpointMagicV1, 8))
    throw Error(where + ": a checkpoint of an older pathfollow (no validation state); it cannot be resumed, "
                        "start a new run");
  if (all.size() >= 8 && all.substr(0, 8) == std::string_view(kCheckpointMagicV2, 8))
    throw Error(where + ": a checkpoint of an older pathfollow (no checksums); it cannot be resumed, "
                        "start a new run");
  if (all.size() < 8 || all.substr(0, 8) != std::string_view(kCheckpointMagic, 8))
    throw Error(where + ": not a pathfollow checkpoint" + (all.empty() ? " (empty file)" : ""));
  ByteReader r(all.substr(8), where);
  std::array<std::string_view, 3> out;
  for (int i = 0; i < 3; ++i) {
    const std::string name = std::string("section '") + kSectionNames[i] + "'";
    if (r.remaining() < 12) r.Fail("truncated: " + name + " is missing");
    const std::string_view head = r.Bytes(12, "section header");
    if (head.substr(0, 4) != std::string_view(kSectionTags[i], 4))
      r.Fail(name + " expected, found a damaged section header");
    std::uint64_t n;
    std::memcpy(&n, head.data() + 4, sizeof n);
    if (n > r.remaining() || r.remaining() - n < 4)
      r.Fail("truncated or damaged: " + name + " has length " + std::to_string(n) + " but only " +
             std::to_string(r.remaining()) + " bytes remain");
    out[static_cast<std::size_t>(i)] = r.Bytes(n, "section");
    const auto stored = r.Get<std::uint32_t>("checksum");
    if (Crc32(out[static_cast<std::size_t>(i)], Crc32(head)) != stored)
      r.Fail(name + " is damaged (CRC-32 mismatch)");
  }
  r.ExpectEnd();
  return out;
}

// Reads and verifies the whole checkpoint into `st`, `learner` and `buffer`;
// writes nothing anywhere. `total_episodes` and `validation_tracks` are the
// run's schedule; `config_crc` the CRC-32 of the run's config.toml now.
void LoadCheckpoint(const std::string& dir, const TrainParams& tp, std::uint32_t config_crc, RunState* st,
                    DdpgLearner* learner, ReplayBuffer* buffer) {
  const std::string where = dir + "/checkpoint.bin";
  const std::string bytes = ReadFile(where);
  const std::array<std::string_view, 3> sec = CheckpointSections(bytes, where);
  const int total_episodes = tp.epochs * tp.episodes_per_epoch;

  ByteReader r(sec[0], where + ": run state");
  const auto ep = r.Get<std::int64_t>("next_episode");
  const auto steps = r.Get<std::int64_t>("total_steps");
  st->wall_before = r.Get<double>("wall_seconds");
  Rng::State a, b;
  for (auto& w : a) w = r.Get<std::uint64_t>("rng_explore");
  for (auto& w : b) w = r.Get<std::uint64_t>("rng_replay");
  st->progress_rows = r.String("progress_rows");
  st->validation_rows = r.String("validation_rows");
  const auto best_episode = r.Get<std::int64_t>("best_episode");
  const auto best_completed = r.Get<std::int64_t>("best_completed");
  st->best.value = r.Get<double>("best_value");
  st->best_policy = r.String("best_policy");
  st->config_crc = r.Get<std::uint32_t>("config_crc");
  r.ExpectEnd();

  if (ep < 0 || ep > total_episodes)
    r.Fail("next episode " + std::to_string(ep) + " lies outside the schedule of " +
           std::to_string(total_episodes) + " episodes");
  if (steps < ep || steps > static_cast<std::int64_t>(1) << 50)
    r.Fail("total_steps " + std::to_string(steps) + " is impossible after " + std::to_string(ep) + " episodes");
  if (!std::isfinite(st->wall_before) || st->wall_before < 0) r.Fail("wall_seconds is not a finite time >= 0");
  for (const Rng::State* s : {&a, &b})
    if ((*s)[0] == 0 && (*s)[1] == 0 && (*s)[2] == 0 && (*s)[3] == 0) r.Fail("a random generator state is all zero");
  if (static_cast<std::int64_t>(std::count(st->progress_rows.begin(), st->progress_rows.end(), '\n')) != ep)
    r.Fail("progress_rows does not hold one row per episode done");
  if (best_episode == -1) {
    if (best_completed != -1 || !st->best_policy.empty()) r.Fail("best weights without a best episode");
  } else {
    if (best_episode < 1 || best_episode > ep)
      r.Fail("best_episode " + std::to_string(best_episode) + " is not in [1, " + std::to_string(ep) + "]");
    if (best_completed < 0 || best_completed > tp.validation_tracks)
      r.Fail("best_completed " + std::to_string(best_completed) + " is not in [0, " +
             std::to_string(tp.validation_tracks) + "]");
    if (!std::isfinite(st->best.value)) r.Fail("best_value is not finite");
    try {  // the best weights must be a policy this run can deploy
      const TensorFile f = DecodeSafetensors(st->best_policy, "best_policy");
      PolicyController(f.tensors, PolicySettingsFrom(f, "best_policy"));
    } catch (const Error& e) {
      r.Fail(e.what());
    }
  }
  if (st->config_crc != config_crc)
    throw Error(dir + "/config.toml: changed since the checkpoint was written (a run continues with the config "
                      "it started with)");
  st->next_episode = static_cast<int>(ep);
  st->total_steps = static_cast<long>(steps);
  st->best_episode = static_cast<int>(best_episode);
  st->best.completed = static_cast<int>(best_completed);
  st->rng_explore.set_state(a);
  st->rng_replay.set_state(b);

  const std::pair<std::string_view, std::function<void(std::istream&)>> parts[2] = {
      {sec[1], [&](std::istream& in) { learner->Load(in); }}, {sec[2], [&](std::istream& in) { buffer->Load(in); }}};
  for (int i = 0; i < 2; ++i) {
    std::istringstream in(std::string(parts[i].first), std::ios::binary);
    try {
      parts[i].second(in);
    } catch (const Error& e) {
      throw Error(where + ": " + kSectionNames[i + 1] + ": " + e.what());
    }
    if (in.peek() != std::char_traits<char>::eof())
      throw Error(where + ": " + kSectionNames[i + 1] + ": unexpected bytes at the end");
  }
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

std::string Fmt(double v, int decimals) { return FormatFixed(v, decimals); }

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

std::string BestSelection(const TrainParams& tp, const RunState& st) {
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
void ValidatePolicy(const Config& cfg, const std::string& run_dir, const DdpgLearner& learner,
                    const PolicySettings& settings, PathFollowEnv& env, RunState* st, const PolicyBytes& policy_bytes) {
  const TrainParams& tp = cfg.train;
  PolicyController policy(learner.ActorTensors(), settings);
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
  st->validation_rows += std::to_string(st->next_episode) + "," + std::to_string(tp.validation_tracks) + "," +
                         std::to_string(score.completed) + "," + Fmt(a.avg_reward, 6) + "," + Fmt(table1, 6) + "," +
                         Fmt(a.avg_cte, 6) + "," + Fmt(a.max_cte, 6) + "," + Fmt(WorstMaxCte(r), 6) + "," +
                         Fmt(a.avg_abs_dv, 6) + "," + Fmt(a.max_abs_dv, 6) + "," + (best ? "1" : "0") + "\n";
}

}  // namespace

const float* BootstrapObservation(const std::string& end_bootstrap, EndReason reason, const float* obs,
                                  const float* next_obs) {
  return end_bootstrap == "last" && reason == EndReason::kPathCompleted ? obs : next_obs;
}

Config LoadRunConfig(const std::string& run_dir) {
  const std::string file = run_dir + "/config.toml";
  if (!FileExists(file)) throw Error(run_dir + ": not a training run (no config.toml)");
  // A run's config.toml lists every setting; one without any (an empty or
  // zeroed file) is damaged and must not silently become the defaults.
  // Parse errors are reported by ResolveConfig with their line.
  const std::string text = ReadFile(file);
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

TrainSummary Train(const Config& cfg, const TrainOptions& opts) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  if (const std::string err = cfg.Validate(); !err.empty()) throw Error("config: " + err);
  const TrainParams& tp = cfg.train;
  const int total_episodes = tp.epochs * tp.episodes_per_epoch;
  if (total_episodes > 1'000'000) throw Error("train: at most 1000000 episodes per run");
  MakeDirs(opts.run_dir);
  const RunLock lock(opts.run_dir);  // one writer per run folder, until Train returns
  const std::string config_toml = ConfigToToml(cfg);

  PathFollowEnv env = MakeEnv(cfg);
  std::uint64_t seed_stream = tp.seed;
  const int history_len = env.action_history_size();
  const int obs_dim = kObsSize + history_len;
  DdpgLearner learner(LearnerParams(tp, cfg.env.action_history), Rng::SplitMix64(seed_stream));
  ReplayBuffer buffer(static_cast<std::size_t>(tp.replay_capacity), obs_dim, kActionSize);
  Exploration exploration(tp);
  const ObsScaling scaling = Scaling(cfg);
  PolicySettings policy_settings;
  policy_settings.actor = LearnerParams(tp, cfg.env.action_history).actor_settings();
  policy_settings.action_history = cfg.env.action_history;
  policy_settings.scaling = scaling;
  policy_settings.vehicle = cfg.vehicle;
  // The actor's current weights as a policy file; `selection` says which.
  auto policy_bytes = [&](const std::string& selection) {
    TensorFile f = ExportPolicy(learner.ActorTensors(), policy_settings, config_toml);
    f.metadata["selection"] = selection;
    return EncodeSafetensors(f);
  };
  PathFollowEnv validation_env = MakeEnv(cfg);

  RunState st;
  st.rng_explore.Seed(Rng::SplitMix64(seed_stream));
  st.rng_replay.Seed(Rng::SplitMix64(seed_stream));
  if (opts.resume) {
    // Everything is verified before the folder is touched.
    LoadCheckpoint(opts.run_dir, tp, Crc32(ReadFile(opts.run_dir + "/config.toml")), &st, &learner, &buffer);
    RemoveStaleTempFiles(opts.run_dir);
  } else {
    if (FileExists(opts.run_dir + "/checkpoint.bin"))
      throw Error(opts.run_dir + " already holds a run; use --resume to continue it or choose another --out");
    RemoveStaleTempFiles(opts.run_dir);
    WriteFileAtomic(opts.run_dir + "/config.toml", config_toml);
    st.config_crc = Crc32(config_toml);
  }

  const bool tty = ::isatty(2);
  TrainSummary summary;
  Recent recent(50);
  AgentObservation obs{}, next_obs{};
  float act_f[kActionSize];
  int episodes_this_process = 0;
  const long steps_at_start = st.total_steps;
  auto last_print = Clock::now() - std::chrono::hours(1);
  CheckpointClock checkpoint_clock(opts.checkpoint_seconds);
  ProgressEstimator estimator(PlanOfTraining(cfg));  // the ETA (agent/progress_line.h)
  auto wall = [&] { return st.wall_before + std::chrono::duration<double>(Clock::now() - t_start).count(); };

  while (st.next_episode < total_episodes) {
    const int episode = st.next_episode;
    const int epoch = episode / tp.episodes_per_epoch;
    const double lr_scale = std::pow(tp.lr_decay, std::max(0, epoch - tp.lr_decay_start_epoch));
    learner.SetLearningRates(tp.actor_lr * lr_scale, tp.critic_lr * lr_scale);

    const std::uint64_t episode_seed = TrainEpisodeSeed(tp.seed, episode);
    if (tp.randomize.active()) env.SetPerturb(tp.randomize.Draw(cfg.perturb, cfg.vehicle.dt, episode_seed));
    env.Reset(episode_seed);
    exploration.BeginEpisode(episode, st.rng_explore);
    scaling.Apply(env.observation(), env.action_history().data(), history_len, obs.data());
    double ret = 0.0, cte_sum = 0.0, dv_sum = 0.0, progress = 0.0;
    StepResult r;
    while (!r.done()) {
      Action policy_action{0.0, 0.0};
      if (!exploration.uniform_phase()) {
        learner.Act(obs.data(), act_f);
        policy_action = {act_f[0], act_f[1]};
      }
      const Action a = exploration.Explore(policy_action, env.time(), st.rng_explore);
      r = env.Step(a);
      scaling.Apply(env.observation(), env.action_history().data(), history_len, next_obs.data());
      const float a_stored[kActionSize] = {static_cast<float>(env.last_action()[0]),
                                           static_cast<float>(env.last_action()[1])};
      buffer.Add(obs.data(), a_stored, static_cast<float>(r.reward),
                 BootstrapObservation(tp.end_bootstrap, r.info.end_reason, obs.data(), next_obs.data()),
                 r.terminated);
      obs = next_obs;
      ++st.total_steps;
      ret += r.reward;
      cte_sum += r.info.cte;
      dv_sum += std::abs(env.state().v - r.info.v_ref);
      progress = std::max(progress, r.info.progress);
      if (static_cast<long>(buffer.size()) >= tp.learning_starts && st.total_steps % tp.update_every == 0)
        for (int u = 0; u < tp.updates_per_step; ++u) learner.Update(buffer, st.rng_replay);
    }

    const int steps = env.steps();
    const double distance = std::max(r.info.s, 1e-9);
    const DdpgStats& ds = learner.stats();
    std::string row = std::to_string(episode) + "," + std::to_string(epoch) + "," + std::to_string(steps) + "," +
                      std::to_string(st.total_steps) + "," + Fmt(ret, 4) + "," + Fmt(ret / steps, 6) + "," +
                      Fmt(cte_sum / steps, 6) + "," + Fmt(dv_sum / steps, 6) + "," + Fmt(cte_sum / distance, 6) +
                      "," + Fmt(dv_sum / distance, 6) + "," + Fmt(r.info.s, 3) + "," + Fmt(100.0 * progress, 3) +
                      "," + EndReasonName(r.info.end_reason) + "," +
                      (exploration.uniform_phase() ? "uniform" : "sinusoidal") + "," +
                      Fmt(exploration.amplitude(), 6) + "," + FormatExact(tp.actor_lr * lr_scale) + "," +
                      FormatExact(tp.critic_lr * lr_scale) + "," + Fmt(ds.critic_loss, 6) + "," +
                      Fmt(ds.actor_loss, 6) + "," + Fmt(ds.mean_q, 6) + "," + Fmt(wall(), 1) + "\n";
    st.progress_rows += row;
    recent.Add(ret, cte_sum / steps, 100.0 * progress, wall());
    ++st.next_episode;
    ++episodes_this_process;

    const bool last = st.next_episode == total_episodes;
    if (tp.validate_every > 0 && st.next_episode >= tp.initial_explore_episodes &&
        (st.next_episode % tp.validate_every == 0 || last))
      ValidatePolicy(cfg, opts.run_dir, learner, policy_settings, validation_env, &st, policy_bytes);
    const bool stop_now = (opts.interrupt && opts.interrupt->load()) ||
                          (opts.stop_after_episodes >= 0 && episodes_this_process >= opts.stop_after_episodes);
    estimator.AddEpisode(st.next_episode, steps, exploration.uniform_phase(), wall());
    if (opts.progress_line) {
      const auto now = Clock::now();
      if (last || stop_now || now - last_print > std::chrono::seconds(tty ? 1 : 30)) {
        last_print = now;
        const double secs = std::chrono::duration<double>(now - t_start).count();
        ProgressLineInfo line;
        line.episodes_done = st.next_episode;
        line.total_episodes = total_episodes;
        line.epoch = epoch;
        line.uniform = exploration.uniform_phase();
        line.steps_per_second = static_cast<double>(st.total_steps - steps_at_start) / std::max(secs, 1e-9);
        line.eta_seconds = estimator.EtaSeconds();
        line.recent_count = recent.ret_.size();
        line.recent_return = Recent::Mean(recent.ret_);
        line.recent_cte = Recent::Mean(recent.cte_);
        line.recent_completed_pct = Recent::Mean(recent.compl_);
        line.validation = LastValidation(st.validation_rows);
        std::fprintf(stderr, "%s%s%s", tty ? "\r\033[K" : "", FormatProgressLine(line).c_str(), tty ? "" : "\n");
      }
    }
    const bool periodic = tp.checkpoint_every > 0 && st.next_episode % tp.checkpoint_every == 0;
    if (periodic || last || stop_now || checkpoint_clock.Due()) {
      SaveCheckpoint(opts.run_dir, st, wall(), learner, buffer);
      checkpoint_clock.Restart();
      ++summary.checkpoints_written;
    }
    if (stop_now && !last) {
      summary.interrupted = true;
      break;
    }
  }
  if (opts.progress_line && tty) std::fputc('\n', stderr);

  summary.episodes_done = st.next_episode;
  summary.total_steps = st.total_steps;
  summary.finished = st.next_episode == total_episodes;
  summary.wall_seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  if (summary.finished) {
    const std::string last_selection = "last: the weights after episode " + std::to_string(total_episodes);
    const std::string last_policy = policy_bytes(last_selection);
    WriteFileAtomic(opts.run_dir + "/policy_last.safetensors", last_policy);
    if (st.best_episode >= 0) WriteFileAtomic(opts.run_dir + "/policy_best.safetensors", st.best_policy);
    const bool use_best = tp.select_policy == "best" && st.best_episode >= 0;
    summary.selection = use_best ? BestSelection(tp, st) : last_selection;
    summary.policy_file = opts.run_dir + "/policy.safetensors";
    WriteFileAtomic(summary.policy_file, use_best ? st.best_policy : last_policy);
  }
  return summary;
}

}  // namespace pf
