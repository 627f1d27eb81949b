// TensorBoard event files of a training run (train.tensorboard,
// `pathfollow train --tensorboard`; docs/training.md, "TensorBoard").
//
// An event file is a sequence of TFRecord records, each
//   uint64 length (little-endian)
//   uint32 masked CRC-32C of those 8 length bytes
//   length bytes of data: one serialised tensorflow.Event protobuf message
//   uint32 masked CRC-32C of the data
// with masked(crc) = ((crc >> 15) | (crc << 17)) + 0xa282ead8. The first
// record is the Event {wall_time, file_version = "brain.Event:2"}; every
// later one an Event {wall_time, step, summary = Summary {value = [Value
// {tag, simple_value}, ...]}}. The protobuf wire format is written here
// directly (the field numbers are TensorFlow's event.proto and
// summary.proto): no protobuf library is needed.
//
// The file is a log that grows: every record is written with one write(2)
// as it is added, so a running `tensorboard --logdir` sees it within its
// reload interval; a record cut short by a crash is the last one, and
// TensorBoard's reader stops there. A file is created new (O_EXCL,
// O_NOFOLLOW) and never rewritten: a resumed run adds its own file beside
// the earlier ones, and TensorBoard merges every events.out.tfevents.* of a
// folder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <deque>
#include <memory>

#include "train/train_observer.h"

namespace pf {

// CRC-32C (Castagnoli, reflected polynomial 0x82f63b78) of `bytes`,
// continuing from `crc` (0 to start). Crc32c("123456789") == 0xe3069283.
std::uint32_t Crc32c(std::string_view bytes, std::uint32_t crc = 0);

// The TFRecord mask of a CRC (see above).
std::uint32_t MaskCrc(std::uint32_t crc);

// `data` framed as one TFRecord record.
std::string TfRecord(std::string_view data);

// A scalar: a tag (e.g. "rollout/ep_rew_mean") and its value.
using Scalar = std::pair<std::string, float>;

// The serialised Event messages.
std::string FileVersionEvent(double wall_time);
std::string ScalarsEvent(double wall_time, std::int64_t step, const std::vector<Scalar>& scalars);

// Writes one event file. Throws pf::Error naming the file on any failure.
class EventFileWriter {
 public:
  // Creates `dir` if needed and in it a new file
  // events.out.tfevents.<unix seconds>.<host name>.<pid>[.N] (N: the first
  // number that gives a name not taken), and writes the file_version record.
  explicit EventFileWriter(const std::string& dir);
  ~EventFileWriter();
  EventFileWriter(const EventFileWriter&) = delete;
  EventFileWriter& operator=(const EventFileWriter&) = delete;

  // One Event at `step` holding every scalar, written at once.
  void Add(std::int64_t step, const std::vector<Scalar>& scalars);

  const std::string& file() const { return file_; }

 private:
  void Write(const std::string& record);
  std::string file_;
  int fd_ = -1;
};

// The TensorBoard log of a run (train.tensorboard): an observer writing one
// event file into `dir` (RUN/tensorboard). The x-axis of every scalar is
// the run's total environment steps. Per episode:
//   rollout/ep_rew_mean, rollout/ep_len_mean   mean return and length of the
//                                              last 100 episodes (Stable-
//                                              Baselines3's window), this
//                                              process's episodes
//   time/fps                                   steps per wall second of this
//                                              process since it started
//   time/total_timesteps, time/episodes
//   train/actor_loss, train/critic_loss, train/mean_q   of the last update
//   train/learning_rate (the actor's), train/critic_learning_rate,
//   train/noise_amplitude
//   episode/return, episode/length, episode/avg_cte, episode/avg_abs_dv,
//   episode/completion_pct, episode/steps_per_s    progress.csv's row
// Per validation (validation.csv's row, at the steps of its episode):
//   eval/mean_reward (mean return per validation track), eval/mean_ep_length,
//   eval/reward_per_step, eval/completed (tracks), eval/completed_share,
//   eval/table1_score, eval/avg_cte, eval/avg_max_cte, eval/max_cte,
//   eval/avg_abs_dv, eval/avg_max_abs_dv, eval/best (1: the best so far)
class TensorBoardLog : public TrainObserver {
 public:
  explicit TensorBoardLog(std::string dir) : dir_(std::move(dir)) {}
  void OnStart(const TrainStart& start) override;
  bool OnEpisode(const LogRow& row) override;
  bool OnValidation(const LogRow& row) override;
  // The event file being written (empty before OnStart).
  std::string file() const { return writer_ ? writer_->file() : std::string(); }

 private:
  std::string dir_;
  std::unique_ptr<EventFileWriter> writer_;
  long steps_at_start_ = 0, last_total_steps_ = 0;
  double start_seconds_ = 0.0;
  std::deque<double> returns_, lengths_;
};

}  // namespace pf
