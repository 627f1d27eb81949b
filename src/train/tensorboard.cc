#include "train/tensorboard.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <algorithm>

#include "common/error.h"
#include "common/io.h"

namespace pf {

namespace {

std::array<std::uint32_t, 256> MakeCrc32cTable() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0x82f63b78u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

// Protobuf wire format: varints, tags, fixed-width and length-delimited fields.
void Varint(std::uint64_t v, std::string* out) {
  while (v >= 0x80) {
    out->push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<char>(v));
}

void Tag(int field, int wire_type, std::string* out) { Varint(static_cast<std::uint64_t>(field) << 3 | wire_type, out); }

template <typename T>
void LittleEndian(T bits, std::string* out) {
  for (std::size_t i = 0; i < sizeof(T); ++i) out->push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
}

void DoubleField(int field, double v, std::string* out) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  Tag(field, 1, out);
  LittleEndian(bits, out);
}

void FloatField(int field, float v, std::string* out) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  Tag(field, 5, out);
  LittleEndian(bits, out);
}

void BytesField(int field, std::string_view v, std::string* out) {
  Tag(field, 2, out);
  Varint(v.size(), out);
  out->append(v.data(), v.size());
}

// Event: wall_time = 1 (double), step = 2 (int64), file_version = 3
// (string), summary = 5 (Summary). Summary: value = 1 (repeated Value).
// Value: tag = 1 (string), simple_value = 2 (float).
constexpr int kEventWallTime = 1, kEventStep = 2, kEventFileVersion = 3, kEventSummary = 5;
constexpr int kSummaryValue = 1;
constexpr int kValueTag = 1, kValueSimpleValue = 2;

double UnixSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// The host name as a file-name part: anything but [A-Za-z0-9._-] becomes '_'.
std::string HostPart() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') return "localhost";
  std::string out = host;
  for (char& c : out)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) c = '_';
  return out;
}

}  // namespace

std::uint32_t Crc32c(std::string_view bytes, std::uint32_t crc) {
  static const std::array<std::uint32_t, 256> table = MakeCrc32cTable();
  crc = ~crc;
  for (unsigned char b : bytes) crc = table[(crc ^ b) & 0xff] ^ (crc >> 8);
  return ~crc;
}

std::uint32_t MaskCrc(std::uint32_t crc) { return ((crc >> 15) | (crc << 17)) + 0xa282ead8u; }

std::string TfRecord(std::string_view data) {
  std::string len;
  LittleEndian(static_cast<std::uint64_t>(data.size()), &len);
  std::string out = len;
  LittleEndian(MaskCrc(Crc32c(len)), &out);
  out.append(data.data(), data.size());
  LittleEndian(MaskCrc(Crc32c(data)), &out);
  return out;
}

std::string FileVersionEvent(double wall_time) {
  std::string e;
  DoubleField(kEventWallTime, wall_time, &e);
  BytesField(kEventFileVersion, "brain.Event:2", &e);
  return e;
}

std::string ScalarsEvent(double wall_time, std::int64_t step, const std::vector<Scalar>& scalars) {
  std::string summary;
  for (const Scalar& s : scalars) {
    std::string value;
    BytesField(kValueTag, s.first, &value);
    FloatField(kValueSimpleValue, s.second, &value);
    BytesField(kSummaryValue, value, &summary);
  }
  std::string e;
  DoubleField(kEventWallTime, wall_time, &e);
  if (step != 0) {  // proto3: a zero is not written (as protobuf's own serialiser does)
    Tag(kEventStep, 0, &e);
    Varint(static_cast<std::uint64_t>(step), &e);  // int64: two's complement as a 64-bit varint
  }
  BytesField(kEventSummary, summary, &e);
  return e;
}

EventFileWriter::EventFileWriter(const std::string& dir) {
  MakeDirs(dir);
  const double now = UnixSeconds();
  const std::string base = dir + "/events.out.tfevents." + std::to_string(static_cast<long long>(now)) + "." +
                           HostPart() + "." + std::to_string(static_cast<long>(::getpid()));
  for (int n = 0; fd_ < 0; ++n) {
    file_ = n == 0 ? base : base + "." + std::to_string(n);
    fd_ = ::open(file_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC | O_APPEND, 0644);
    if (fd_ < 0 && (errno != EEXIST || n >= 1000))
      throw Error(file_ + ": cannot create the TensorBoard event file: " + std::strerror(errno));
  }
  Write(TfRecord(FileVersionEvent(now)));
}

EventFileWriter::~EventFileWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void EventFileWriter::Add(std::int64_t step, const std::vector<Scalar>& scalars) {
  Write(TfRecord(ScalarsEvent(UnixSeconds(), step, scalars)));
}

void EventFileWriter::Write(const std::string& record) {
  std::size_t done = 0;
  while (done < record.size()) {
    const ssize_t n = ::write(fd_, record.data() + done, record.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw Error(file_ + ": cannot write the TensorBoard event file: " + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
}

namespace {

constexpr std::size_t kRolloutWindow = 100;  // Stable-Baselines3's stats_window_size

double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double Mean(const std::deque<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

// Adds `tag` = row[column] if the row holds a number there.
void AddColumn(const LogRow& row, const char* column, const char* tag, std::vector<Scalar>* out) {
  const double v = row.Number(column);
  if (std::isfinite(v)) out->emplace_back(tag, static_cast<float>(v));
}

}  // namespace

void TensorBoardLog::OnStart(const TrainStart& start) {
  writer_ = std::make_unique<EventFileWriter>(dir_);
  steps_at_start_ = last_total_steps_ = start.total_steps;
  start_seconds_ = SteadySeconds();
}

bool TensorBoardLog::OnEpisode(const LogRow& row) {
  const double total = row.Number("total_steps");
  if (std::isfinite(total)) last_total_steps_ = static_cast<long>(total);
  returns_.push_back(row.Number("return"));
  lengths_.push_back(row.Number("steps"));
  if (returns_.size() > kRolloutWindow) {
    returns_.pop_front();
    lengths_.pop_front();
  }
  const double elapsed = std::max(SteadySeconds() - start_seconds_, 1e-9);
  std::vector<Scalar> s = {
      {"rollout/ep_rew_mean", static_cast<float>(Mean(returns_))},
      {"rollout/ep_len_mean", static_cast<float>(Mean(lengths_))},
      {"time/fps", static_cast<float>(static_cast<double>(last_total_steps_ - steps_at_start_) / elapsed)},
      {"time/total_timesteps", static_cast<float>(last_total_steps_)},
  };
  const double episode = row.Number("episode");
  if (std::isfinite(episode)) s.emplace_back("time/episodes", static_cast<float>(episode + 1));
  AddColumn(row, "actor_loss", "train/actor_loss", &s);
  AddColumn(row, "critic_loss", "train/critic_loss", &s);
  AddColumn(row, "mean_q", "train/mean_q", &s);
  AddColumn(row, "actor_lr", "train/learning_rate", &s);
  AddColumn(row, "critic_lr", "train/critic_learning_rate", &s);
  AddColumn(row, "noise_amplitude", "train/noise_amplitude", &s);
  AddColumn(row, "return", "episode/return", &s);
  AddColumn(row, "steps", "episode/length", &s);
  AddColumn(row, "avg_cte", "episode/avg_cte", &s);
  AddColumn(row, "avg_abs_dv", "episode/avg_abs_dv", &s);
  AddColumn(row, "completion_pct", "episode/completion_pct", &s);
  AddColumn(row, "steps_per_s", "episode/steps_per_s", &s);
  writer_->Add(last_total_steps_, s);
  return true;
}

bool TensorBoardLog::OnValidation(const LogRow& row) {
  std::vector<Scalar> s;
  AddColumn(row, "mean_return", "eval/mean_reward", &s);
  AddColumn(row, "mean_steps", "eval/mean_ep_length", &s);
  AddColumn(row, "reward_per_step", "eval/reward_per_step", &s);
  AddColumn(row, "tracks_completed", "eval/completed", &s);
  const double tracks = row.Number("tracks"), completed = row.Number("tracks_completed");
  if (std::isfinite(tracks) && std::isfinite(completed) && tracks > 0)
    s.emplace_back("eval/completed_share", static_cast<float>(completed / tracks));
  AddColumn(row, "table1_score", "eval/table1_score", &s);
  AddColumn(row, "avg_cte", "eval/avg_cte", &s);
  AddColumn(row, "avg_max_cte", "eval/avg_max_cte", &s);
  AddColumn(row, "max_cte", "eval/max_cte", &s);
  AddColumn(row, "avg_abs_dv", "eval/avg_abs_dv", &s);
  AddColumn(row, "avg_max_abs_dv", "eval/avg_max_abs_dv", &s);
  AddColumn(row, "best", "eval/best", &s);
  writer_->Add(last_total_steps_, s);
  return true;
}

}  // namespace pf
