#include "agent/replay_buffer.h"

#include <cmath>
#include <cstring>
#include <cstdint>
#include <string>
#include <vector>

#include "common/error.h"

namespace pf {

namespace {

bool AllFinite(const float* p, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(p[i])) return false;
  return true;
}

}  // namespace

ReplayBuffer::ReplayBuffer(std::size_t capacity, int obs_dim, int action_dim)
    : capacity_(capacity), obs_dim_(obs_dim), action_dim_(action_dim), row_(2 * obs_dim + action_dim + 2) {
  if (capacity < 1) throw Error("replay buffer: capacity must be >= 1");
  if (obs_dim < 1 || action_dim < 1) throw Error("replay buffer: obs_dim and action_dim must be >= 1");
  data_.assign(capacity_ * static_cast<std::size_t>(row_), 0.0f);
}

void ReplayBuffer::Add(const float* obs, const float* action, float reward, const float* next_obs, bool done) {
  if (!AllFinite(obs, obs_dim_) || !AllFinite(action, action_dim_) || !std::isfinite(reward) ||
      !AllFinite(next_obs, obs_dim_))
    throw Error("replay buffer: transition contains a NaN or infinite value");
  float* row = data_.data() + next_ * static_cast<std::size_t>(row_);
  std::memcpy(row, obs, sizeof(float) * obs_dim_);
  std::memcpy(row + obs_dim_, action, sizeof(float) * action_dim_);
  row[obs_dim_ + action_dim_] = reward;
  std::memcpy(row + obs_dim_ + action_dim_ + 1, next_obs, sizeof(float) * obs_dim_);
  row[row_ - 1] = done ? 1.0f : 0.0f;
  next_ = (next_ + 1) % capacity_;
  if (size_ < capacity_) ++size_;
}

void ReplayBuffer::Sample(Rng& rng, int batch_size, ReplayBatch* batch) const {
  if (size_ == 0) throw Error("replay buffer: cannot sample from an empty buffer");
  if (batch_size < 1 || batch_size > batch->max_batch())
    throw Error("replay buffer: batch size " + std::to_string(batch_size) + " not in [1, " +
                std::to_string(batch->max_batch()) + "]");
  if (batch->obs.rows() != obs_dim_ || batch->action.rows() != action_dim_)
    throw Error("replay buffer: batch dimensions do not match the buffer");
  for (int j = 0; j < batch_size; ++j) {
    const std::size_t i = static_cast<std::size_t>(rng.Below(size_));
    const float* row = data_.data() + i * static_cast<std::size_t>(row_);
    std::memcpy(&batch->obs(0, j), row, sizeof(float) * obs_dim_);
    std::memcpy(&batch->action(0, j), row + obs_dim_, sizeof(float) * action_dim_);
    batch->reward(0, j) = row[obs_dim_ + action_dim_];
    std::memcpy(&batch->next_obs(0, j), row + obs_dim_ + action_dim_ + 1, sizeof(float) * obs_dim_);
    batch->done(0, j) = row[row_ - 1];
  }
  batch->size = batch_size;
}

void ReplayBuffer::AddTo(SafetensorsBuilder* out, const std::string& prefix) const {
  out->View(prefix + "transitions", {static_cast<std::int64_t>(size_), row_}, data_.data());
  out->Values(prefix + "capacity", std::vector<std::int64_t>{static_cast<std::int64_t>(capacity_)});
  out->Values(prefix + "next", std::vector<std::int64_t>{static_cast<std::int64_t>(next_)});
}

void ReplayBuffer::LoadFrom(const RawTensorFile& f, const std::string& prefix, const std::string& where) {
  Clear();
  const auto capacity = ExpectValues<std::int64_t>(f, prefix + "capacity", 1, where)[0];
  const auto next = ExpectValues<std::int64_t>(f, prefix + "next", 1, where)[0];
  if (capacity != static_cast<std::int64_t>(capacity_))
    throw Error(where + ": tensor '" + prefix + "capacity' is " + std::to_string(capacity) + "; this run's buffer has " +
                std::to_string(capacity_));
  const RawTensor* rows = f.Find(prefix + "transitions");
  if (rows == nullptr) throw Error(where + ": tensor '" + prefix + "transitions' is missing");
  if (rows->dtype != Dtype::kF32 || rows->shape.size() != 2 || rows->shape[1] != row_)
    throw Error(where + ": tensor '" + prefix + "transitions' is not F32 [size, " + std::to_string(row_) + "]");
  const auto size = static_cast<std::uint64_t>(rows->shape[0]);
  if (size > capacity_ || next < 0 || static_cast<std::uint64_t>(next) >= capacity_ ||
      (size < capacity_ && static_cast<std::uint64_t>(next) != size))
    throw Error(where + ": the replay buffer's size " + std::to_string(size) + " and position " +
                std::to_string(next) + " are inconsistent");
  std::memcpy(data_.data(), rows->bytes.data(), rows->bytes.size());
  // What Add would have refused to store is refused here too.
  for (std::size_t i = 0; i < size; ++i) {
    const float* row = data_.data() + i * static_cast<std::size_t>(row_);
    if (!AllFinite(row, row_ - 1) || (row[row_ - 1] != 0.0f && row[row_ - 1] != 1.0f))
      throw Error(where + ": replay buffer transition " + std::to_string(i) +
                  " holds a non-finite value or a done flag other than 0 / 1");
  }
  size_ = static_cast<std::size_t>(size);
  next_ = static_cast<std::size_t>(next);
}

}  // namespace pf
