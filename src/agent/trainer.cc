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

#include "agent/exploration.h"
#include "agent/learner.h"
#include "agent/obs_stats.h"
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
constexpr const char* kValidationHeader =
    "episode,tracks,tracks_completed,reward_per_step,table1_score,avg_cte,avg_max_cte,max_cte,avg_abs_dv,"
    "avg_max_abs_dv,best\n";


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
};

std::string ProgressHeader() {
  std::string out;
  for (const ProgressColumn& c : kProgressColumns) out += (out.empty() ? "" : ",") + std::string(c.name);
  return out + "\n";
}

std::string ProgressRow(const EpisodeLog& e) {
  std::string out;
  for (const ProgressColumn& c : kProgressColumns) {
    if (!out.empty()) out += ",";
    out += c.value(e);
  }
  return out + "\n";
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
void SaveCheckpoint(const std::string& dir, const RunState& st, double wall_total, const Learner& learner,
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
  WriteFileAtomic(dir + "/checkpoint.bin", FrameCheckpoint({run.str(), lrnr.str(), rplb.str()}));
  WriteFileAtomic(dir + "/progress.csv", ProgressHeader() + st.progress_rows);
  WriteFileAtomic(dir + "/validation.csv", kValidationHeader + st.validation_rows);
}

// Splits a checkpoint into its three sections, checking the magic, every
// length against the bytes that remain and every CRC before returning
// anything. Throws "FILE: ..." naming what is wrong.
std::array<std::string_view, 3> SplitCheckpoint(const std::string& bytes, const std::string& where) {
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
                    Learner* learner, ReplayBuffer* buffer) {
  const std::string where = dir + "/checkpoint.bin";
  const std::string bytes = ReadFile(where);
  const std::array<std::string_view, 3> sec = SplitCheckpoint(bytes, where);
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
void ValidatePolicy(const Config& cfg, const std::string& run_dir, const Learner& learner,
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

std::string FrameCheckpoint(const std::vector<std::string>& sections) {
  if (sections.size() != 3) throw Error("a checkpoint has 3 sections, not " + std::to_string(sections.size()));
  std::string file(kCheckpointMagic, 8);
  for (std::size_t i = 0; i < 3; ++i) PutSection(&file, kSectionTags[i], sections[i]);
  return file;
}

std::vector<std::string> CheckpointSections(const std::string& bytes, const std::string& where) {
  const std::array<std::string_view, 3> sec = SplitCheckpoint(bytes, where);
  return {sec.begin(), sec.end()};
}

void VerifyCheckpoint(const Config& cfg, const std::string& run_dir) {
  if (const std::string err = cfg.Validate(); !err.empty()) throw Error("config: " + err);
  const TrainParams& tp = cfg.train;
  // The learner and the buffer Train builds for this config: a checkpoint
  // must fit their sizes exactly.
  std::uint64_t seed_stream = tp.seed;
  const NetworkShape shape = NetworkShape::From(tp.learner, kObsSize + MakeEnv(cfg).action_history_size());
  std::unique_ptr<Learner> learner = MakeLearner(tp.learner, shape, Rng::SplitMix64(seed_stream));
  ReplayBuffer buffer(static_cast<std::size_t>(tp.replay_capacity), shape.obs_dim, kActionSize);
  RunState st;
  LoadCheckpoint(run_dir, tp, Crc32(ReadFile(run_dir + "/config.toml")), &st, learner.get(), &buffer);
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
        shape_(NetworkShape::From(tp_.learner, kObsSize + history_len_)),
        seed_stream_(tp_.seed),
        learner_(MakeLearner(tp_.learner, shape_, Rng::SplitMix64(seed_stream_))),
        buffer_(static_cast<std::size_t>(tp_.replay_capacity), shape_.obs_dim, kActionSize),
        exploration_(tp_),
        scaling_(Scaling(cfg)),
        checkpoint_clock_(opts.checkpoint_seconds) {
    policy_settings_.actor = shape_.actor_settings();
    policy_settings_.action_history = cfg.env.action_history;
    policy_settings_.scaling = scaling_;
    policy_settings_.vehicle = cfg.vehicle;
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
      if (FileExists(opts_.run_dir + "/checkpoint.bin"))
        throw Error(opts_.run_dir + " already holds a run; use --resume to continue it or choose another --out");
      RemoveStaleTempFiles(opts_.run_dir);
      WriteFileAtomic(opts_.run_dir + "/config.toml", config_toml_);
      st_.config_crc = Crc32(config_toml_);
    }
    steps_at_start_ = st_.total_steps;
  }

  TrainSummary Run() {
    TrainSummary summary;
    while (st_.next_episode < total_episodes_) {
      EpisodeLog log = RunEpisode(st_.next_episode);
      LogEpisode(log);
      const bool last = st_.next_episode == total_episodes_;
      if (ValidationDue(last)) ValidatePolicy(cfg_, opts_.run_dir, *learner_, policy_settings_, validation_env_, &st_,
                                              [this](const std::string& sel) { return PolicyBytes(sel); });
      estimator_.AddEpisode(st_.next_episode, log.steps, exploration_.uniform_phase(), Wall());
      const bool stop_now = StopRequested();
      if (opts_.progress_line) PrintProgressLine(log.epoch, last || stop_now);
      if (CheckpointDue(last, stop_now)) {
        SaveCheckpoint(opts_.run_dir, st_, Wall(), *learner_, buffer_);
        checkpoint_clock_.Restart();
        ++summary.checkpoints_written;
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
    scaling_.Apply(env_.observation(), env_.action_history().data(), history_len_, obs_.data());
    StepResult r;
    while (!r.done()) {
      r = env_.Step(ExploringAction());
      scaling_.Apply(env_.observation(), env_.action_history().data(), history_len_, next_obs_.data());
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

  // The executed action as the env applied it, and the observation the
  // critic's target bootstraps from (ddpg.end_bootstrap).
  void StoreTransition(const StepResult& r) {
    const float a_stored[kActionSize] = {static_cast<float>(env_.last_action()[0]),
                                         static_cast<float>(env_.last_action()[1])};
    buffer_.Add(obs_.data(), a_stored, static_cast<float>(r.reward),
                BootstrapObservation(tp_.end_bootstrap, r.info.end_reason, obs_.data(), next_obs_.data()),
                r.terminated);
  }

  std::string PhaseName() const {
    if (exploration_.uniform_phase()) return "uniform";
    if (learner_->SamplesItsOwnExploration()) return "policy";
    return tp_.exploration;
  }

  void LogEpisode(EpisodeLog& log) {
    log.wall = Wall();
    st_.progress_rows += ProgressRow(log);
    recent_.Add(log.ret, log.cte_sum / log.steps, 100.0 * log.progress, Wall());
    ++st_.next_episode;
    ++episodes_this_process_;
  }

  // Every validate_every episodes after the uniform phase, and after the last.
  bool ValidationDue(bool last) const {
    return tp_.validate_every > 0 && st_.next_episode >= tp_.initial_explore_episodes &&
           (st_.next_episode % tp_.validate_every == 0 || last);
  }

  bool StopRequested() const {
    return (opts_.interrupt && opts_.interrupt->load()) ||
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
    std::fprintf(stderr, "%s%s%s", tty_ ? "\r\033[K" : "", FormatProgressLine(line).c_str(), tty_ ? "" : "\n");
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
    // (agent/obs_stats.h, docs/safety.md): the replay buffer at the end.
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
  RunState st_;
  AgentObservation obs_{}, next_obs_{};
  float act_[kActionSize] = {0.0f, 0.0f};
  int episodes_this_process_ = 0;
  long steps_at_start_ = 0;
  const bool tty_ = ::isatty(2);
  Recent recent_{50};
  Clock::time_point last_print_ = Clock::now() - std::chrono::hours(1);
  CheckpointClock checkpoint_clock_;
  ProgressEstimator estimator_{PlanOfTraining(cfg_)};  // the ETA (agent/progress_line.h)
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
