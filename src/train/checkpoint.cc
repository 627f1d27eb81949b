#include "train/checkpoint.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "agent/learner_state.h"
#include "agent/policy.h"
#include "agent/policy_file.h"
#include "common/checksum.h"
#include "common/error.h"
#include "common/safetensors.h"

namespace pf {

namespace {

constexpr const char* kFormat = "pathfollow-checkpoint";
constexpr const char* kVersion = "4";
constexpr const char* kChecksumKey = "\"checksum\":\"";
constexpr std::size_t kChecksumDigits = 8;
constexpr const char* kUnsealed = "00000000";

// Where the checksum's digits lie in a checkpoint's bytes, found without
// trusting anything else of the file; npos if there are none to be found.
std::size_t ChecksumDigitsAt(std::string_view bytes) {
  const std::int64_t n = SafetensorsHeaderLength(bytes);
  if (n < 0) return std::string_view::npos;
  const std::string_view header = bytes.substr(8, static_cast<std::size_t>(n));
  const std::size_t at = header.find(kChecksumKey);
  if (at == std::string_view::npos || header.find(kChecksumKey, at + 1) != std::string_view::npos)
    return std::string_view::npos;
  const std::size_t digits = at + std::char_traits<char>::length(kChecksumKey);
  if (digits + kChecksumDigits + 1 > header.size() || header[digits + kChecksumDigits] != '"')
    return std::string_view::npos;
  return 8 + digits;
}

// CRC-32 of `bytes` with the checksum's digits (at `at`) read as zeros.
std::uint32_t UnsealedCrc(std::string_view bytes, std::size_t at) {
  std::uint32_t crc = Crc32(bytes.substr(0, at));
  crc = Crc32(kUnsealed, crc);
  return Crc32(bytes.substr(at + kChecksumDigits), crc);
}

std::string Hex8(std::uint32_t v) {
  char s[9];
  std::snprintf(s, sizeof s, "%08x", v);
  return s;
}

constexpr std::size_t kRunTensors = 12;    // AddRunState
constexpr std::size_t kReplayTensors = 3;  // ReplayBuffer::AddTo

bool HasPrefix(const std::string& name, const char* prefix) {
  return name.compare(0, std::char_traits<char>::length(prefix), prefix) == 0;
}

// The single value of a one-element tensor of `f`.
template <typename V>
V Scalar(const RawTensorFile& f, const std::string& name, const std::string& where) {
  return ExpectValues<V>(f, name, 1, where)[0];
}

std::string Text(const RawTensorFile& f, const std::string& name, const std::string& where) {
  const RawTensor* t = f.Find(name);
  if (t == nullptr) throw Error(where + ": tensor '" + name + "' is missing");
  if (t->dtype != Dtype::kU8 || t->shape.size() != 1)
    throw Error(where + ": tensor '" + name + "' is not a U8 string");
  return std::string(t->bytes);
}

Rng::State GeneratorState(const RawTensorFile& f, const std::string& name, const std::string& where) {
  const std::vector<std::uint64_t> v = ExpectValues<std::uint64_t>(f, name, 4, where);
  Rng::State s{v[0], v[1], v[2], v[3]};
  if (s[0] == 0 && s[1] == 0 && s[2] == 0 && s[3] == 0)
    throw Error(where + ": tensor '" + name + "': a random generator state is all zero");
  return s;
}

void AddRunState(const TrainingState& st, double wall_total, SafetensorsBuilder* b) {
  b->Values("run/next_episode", std::vector<std::int64_t>{st.next_episode});
  b->Values("run/total_steps", std::vector<std::int64_t>{st.total_steps});
  b->Values("run/wall_seconds", std::vector<double>{wall_total});
  b->Values("run/rng_explore",
            std::vector<std::uint64_t>(st.rng_explore.state().begin(), st.rng_explore.state().end()));
  b->Values("run/rng_replay",
            std::vector<std::uint64_t>(st.rng_replay.state().begin(), st.rng_replay.state().end()));
  b->Bytes("run/progress_rows", st.progress_rows);
  b->Bytes("run/validation_rows", st.validation_rows);
  b->Values("run/best_episode", std::vector<std::int64_t>{st.best_episode});
  b->Values("run/best_completed", std::vector<std::int64_t>{st.best.completed});
  b->Values("run/best_value", std::vector<double>{st.best.value});
  b->Bytes("run/best_policy", st.best_policy);
  b->Values("run/config_crc32", std::vector<std::uint32_t>{st.config_crc});
}

// Reads and range-checks the run's own state into `st` (all or nothing).
void LoadRunState(const RawTensorFile& f, const std::string& where, const TrainParams& tp, TrainingState* st) {
  const int total_episodes = tp.epochs * tp.episodes_per_epoch;
  auto fail = [&](const std::string& why) -> void { throw Error(where + ": " + why); };
  TrainingState s;
  const auto ep = Scalar<std::int64_t>(f, "run/next_episode", where);
  const auto steps = Scalar<std::int64_t>(f, "run/total_steps", where);
  s.wall_before = Scalar<double>(f, "run/wall_seconds", where);
  s.rng_explore.set_state(GeneratorState(f, "run/rng_explore", where));
  s.rng_replay.set_state(GeneratorState(f, "run/rng_replay", where));
  s.progress_rows = Text(f, "run/progress_rows", where);
  s.validation_rows = Text(f, "run/validation_rows", where);
  const auto best_episode = Scalar<std::int64_t>(f, "run/best_episode", where);
  const auto best_completed = Scalar<std::int64_t>(f, "run/best_completed", where);
  s.best.value = Scalar<double>(f, "run/best_value", where);
  s.best_policy = Text(f, "run/best_policy", where);
  s.config_crc = Scalar<std::uint32_t>(f, "run/config_crc32", where);

  if (ep < 0 || ep > total_episodes)
    fail("next episode " + std::to_string(ep) + " lies outside the schedule of " + std::to_string(total_episodes) +
         " episodes");
  if (steps < ep || steps > static_cast<std::int64_t>(1) << 50)
    fail("total_steps " + std::to_string(steps) + " is impossible after " + std::to_string(ep) + " episodes");
  if (!std::isfinite(s.wall_before) || s.wall_before < 0) fail("wall_seconds is not a finite time >= 0");
  if (static_cast<std::int64_t>(std::count(s.progress_rows.begin(), s.progress_rows.end(), '\n')) != ep)
    fail("progress_rows does not hold one row per episode done");
  if (best_episode == -1) {
    if (best_completed != -1 || !s.best_policy.empty()) fail("best weights without a best episode");
  } else {
    if (best_episode < 1 || best_episode > ep)
      fail("best_episode " + std::to_string(best_episode) + " is not in [1, " + std::to_string(ep) + "]");
    if (best_completed < 0 || best_completed > tp.validation_tracks)
      fail("best_completed " + std::to_string(best_completed) + " is not in [0, " +
           std::to_string(tp.validation_tracks) + "]");
    if (!std::isfinite(s.best.value)) fail("best_value is not finite");
    try {  // the best weights must be a policy this run can deploy
      const TensorFile p = DecodeSafetensors(s.best_policy, "best_policy");
      PolicyController(p.tensors, PolicySettingsFrom(p, "best_policy"));
    } catch (const Error& e) {
      fail(e.what());
    }
  }
  s.next_episode = static_cast<int>(ep);
  s.total_steps = static_cast<long>(steps);
  s.best_episode = static_cast<int>(best_episode);
  s.best.completed = static_cast<int>(best_completed);
  *st = std::move(s);
}

}  // namespace

std::string EncodeCheckpoint(const TrainingState& st, double wall_total, const std::string& algorithm, Learner& learner,
                             const ReplayBuffer& buffer) {
  SafetensorsBuilder b;
  b.metadata()["format"] = kFormat;
  b.metadata()["version"] = kVersion;
  b.metadata()["algorithm"] = algorithm;
  b.metadata()["checksum"] = kUnsealed;
  AddRunState(st, wall_total, &b);
  AddLearnerState(learner, "learner/", &b);
  buffer.AddTo(&b, "replay/");
  std::string bytes = b.Encode();
  SealCheckpoint(&bytes);
  return bytes;
}

void SealCheckpoint(std::string* bytes) {
  const std::size_t at = ChecksumDigitsAt(*bytes);
  if (at == std::string_view::npos) throw Error("checkpoint: no checksum entry to fill");
  bytes->replace(at, kChecksumDigits, Hex8(UnsealedCrc(*bytes, at)));
}

void DecodeCheckpoint(const std::string& bytes, const std::string& where, const TrainParams& tp, TrainingState* st,
                      Learner* learner, ReplayBuffer* buffer) {
  if (bytes.compare(0, 7, "PFCKPT0") == 0)
    throw Error(where + ": a checkpoint of an older pathfollow (format " + bytes.substr(6, 2) +
                "); it cannot be resumed, start a new run");
  if (bytes.empty()) throw Error(where + ": not a pathfollow checkpoint (empty file)");
  // The checksum first: nothing of a damaged file is interpreted.
  const std::size_t at = ChecksumDigitsAt(bytes);
  if (at == std::string_view::npos)
    throw Error(where + ": not a pathfollow checkpoint, or damaged (no readable checksum in its header)");
  if (bytes.compare(at, kChecksumDigits, Hex8(UnsealedCrc(bytes, at))) != 0)
    throw Error(where + ": damaged (CRC-32 mismatch)");
  const RawTensorFile f = ParseRawSafetensors(bytes, where + ": not a valid checkpoint", {true});
  const auto meta = [&](const char* key) { return f.metadata.count(key) ? f.metadata.at(key) : std::string(); };
  if (meta("format") != kFormat) throw Error(where + ": not a pathfollow checkpoint (metadata 'format')");
  if (meta("version") != kVersion)
    throw Error(where + ": checkpoint version '" + meta("version") + "', this pathfollow reads " + kVersion);
  if (meta("algorithm") != tp.learner.algorithm)
    throw Error(where + ": a checkpoint of a " + meta("algorithm") + " learner; this run's agent.algorithm is " +
                tp.learner.algorithm);
  // Exactly the tensors this pathfollow writes: run/ and replay/ here, and
  // learner/ counted by LoadLearnerState.
  std::size_t run = 0, replay = 0, learner_tensors = 0;
  for (const RawTensor& t : f.tensors) {
    run += HasPrefix(t.name, "run/");
    replay += HasPrefix(t.name, "replay/");
    learner_tensors += HasPrefix(t.name, "learner/");
  }
  if (run != kRunTensors || replay != kReplayTensors || run + replay + learner_tensors != f.tensors.size())
    throw Error(where + ": holds other tensors than a checkpoint of this pathfollow (run/, learner/, replay/)");
  TrainingState loaded;
  LoadRunState(f, where, tp, &loaded);
  LoadLearnerState(f, "learner/", learner, where);
  buffer->LoadFrom(f, "replay/", where);
  *st = std::move(loaded);
}

}  // namespace pf
