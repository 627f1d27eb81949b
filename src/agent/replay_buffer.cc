#include "agent/replay_buffer.h"

#include <cmath>
#include <cstring>
#include <istream>
#include <ostream>
#include <string>

#include "common/error.h"

namespace pf {

namespace {

constexpr char kMagic[8] = {'P', 'F', 'R', 'B', '0', '0', '0', '1'};

template <typename V>
void Put(std::ostream& out, V v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(v));
}
template <typename V>
V Get(std::istream& in) {
  V v{};
  in.read(reinterpret_cast<char*>(&v), sizeof(v));
  if (!in) throw Error("replay buffer: truncated checkpoint stream");
  return v;
}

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

void ReplayBuffer::Save(std::ostream& out) const {
  out.write(kMagic, sizeof(kMagic));
  Put<std::uint64_t>(out, capacity_);
  Put<std::uint32_t>(out, static_cast<std::uint32_t>(obs_dim_));
  Put<std::uint32_t>(out, static_cast<std::uint32_t>(action_dim_));
  Put<std::uint64_t>(out, size_);
  Put<std::uint64_t>(out, next_);
  out.write(reinterpret_cast<const char*>(data_.data()),
            static_cast<std::streamsize>(sizeof(float) * size_ * static_cast<std::size_t>(row_)));
  if (!out) throw Error("replay buffer: writing the checkpoint stream failed");
}

void ReplayBuffer::Load(std::istream& in) {
  char magic[sizeof(kMagic)];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0)
    throw Error("replay buffer: not a replay buffer checkpoint (bad magic)");
  const auto capacity = Get<std::uint64_t>(in);
  const auto obs_dim = Get<std::uint32_t>(in);
  const auto action_dim = Get<std::uint32_t>(in);
  if (capacity != capacity_ || obs_dim != static_cast<std::uint32_t>(obs_dim_) ||
      action_dim != static_cast<std::uint32_t>(action_dim_))
    throw Error("replay buffer: checkpoint has capacity " + std::to_string(capacity) + ", obs_dim " +
                std::to_string(obs_dim) + ", action_dim " + std::to_string(action_dim) + "; this buffer has " +
                std::to_string(capacity_) + ", " + std::to_string(obs_dim_) + ", " + std::to_string(action_dim_));
  const auto size = Get<std::uint64_t>(in);
  const auto next = Get<std::uint64_t>(in);
  if (size > capacity_ || next >= capacity_ || (size < capacity_ && next != size))
    throw Error("replay buffer: checkpoint has an inconsistent size / position");
  in.read(reinterpret_cast<char*>(data_.data()),
          static_cast<std::streamsize>(sizeof(float) * size * static_cast<std::size_t>(row_)));
  if (!in) throw Error("replay buffer: truncated checkpoint stream");
  // What Add would have refused to store is refused here too.
  for (std::size_t i = 0; i < size; ++i) {
    const float* row = data_.data() + i * static_cast<std::size_t>(row_);
    if (!AllFinite(row, row_ - 1) || (row[row_ - 1] != 0.0f && row[row_ - 1] != 1.0f)) {
      Clear();
      throw Error("replay buffer: transition " + std::to_string(i) +
                  " in the checkpoint holds a non-finite value or a done flag other than 0 / 1");
    }
  }
  size_ = size;
  next_ = next;
}

}  // namespace pf
