// Replay buffer of transitions (s, a, r, s', d) for DDPG (docs/training.md).
//
// One preallocated row-major float block, one row per transition:
//   [ obs (obs_dim) | action (action_dim) | reward | next_obs (obs_dim) | done ]
// with a strided view per field. Adding past the capacity overwrites the
// oldest transition (ring). Sampling draws batch_size indices uniformly from
// the stored transitions, with replacement, by pf::Rng::Below (one draw per
// sample, in order), and gathers them into a preallocated feature-major
// ReplayBatch (column j = sample j), which is what the networks consume.
// `done` is 1 only for terminations (never for truncations).
//
// In a checkpoint (docs/reliability.md) the buffer is three tensors:
//   PREFIX + "transitions"  F32 [size, row_size], the stored rows 0 .. size-1
//   PREFIX + "capacity"     I64 [1]
//   PREFIX + "next"         I64 [1], the ring's write position
// LoadFrom requires the same capacity and row size and throws pf::Error
// otherwise, on a missing tensor, an inconsistent size / position, or a
// stored transition that Add would have refused (non-finite values) or a
// done flag other than 0 / 1; after an error the buffer is empty.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/rng.h"
#include "common/safetensors.h"
#include "nn/tensor.h"

namespace pf {

// A batch of transitions, feature-major: obs [obs_dim, n], action
// [action_dim, n], reward / done [1, n], next_obs [obs_dim, n]. Allocated
// once for max_batch columns; `size` columns are in use.
template <typename T>
struct ReplayBatchT {
  nn::Mat<T> obs, action, reward, next_obs, done;
  int size = 0;

  ReplayBatchT() = default;
  ReplayBatchT(int obs_dim, int action_dim, int max_batch) { Resize(obs_dim, action_dim, max_batch); }
  void Resize(int obs_dim, int action_dim, int max_batch) {
    obs.setZero(obs_dim, max_batch);
    action.setZero(action_dim, max_batch);
    reward.setZero(1, max_batch);
    next_obs.setZero(obs_dim, max_batch);
    done.setZero(1, max_batch);
    size = 0;
  }
  int max_batch() const { return static_cast<int>(obs.cols()); }
};
using ReplayBatch = ReplayBatchT<float>;

// `from` in another number type (the double learners of the reference tests).
template <typename T>
void CastBatch(const ReplayBatch& from, ReplayBatchT<T>* to) {
  to->obs = from.obs.template cast<T>();
  to->action = from.action.template cast<T>();
  to->reward = from.reward.template cast<T>();
  to->next_obs = from.next_obs.template cast<T>();
  to->done = from.done.template cast<T>();
  to->size = from.size;
}

class ReplayBuffer {
 public:
  static constexpr std::size_t kDefaultCapacity = 100000;
  using FieldView = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>, 0,
                               Eigen::OuterStride<>>;

  // Throws pf::Error unless capacity >= 1 and the dimensions are >= 1.
  explicit ReplayBuffer(std::size_t capacity = kDefaultCapacity, int obs_dim = 77, int action_dim = 2);

  // Stores one transition (copies). Throws pf::Error on a non-finite value.
  void Add(const float* obs, const float* action, float reward, const float* next_obs, bool done);

  // Fills batch->{obs, action, ...} columns 0..batch_size-1 and sets
  // batch->size. Throws pf::Error if the buffer is empty or batch_size is
  // not in [1, batch->max_batch()] or the batch has other dimensions.
  void Sample(Rng& rng, int batch_size, ReplayBatch* batch) const;

  void Clear() { size_ = next_ = 0; }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  bool full() const { return size_ == capacity_; }
  int obs_dim() const { return obs_dim_; }
  int action_dim() const { return action_dim_; }
  int row_size() const { return row_; }
  std::size_t next_index() const { return next_; }  // where the next Add writes

  // Views over the stored rows [0, size()), one row per transition.
  FieldView obs() const { return Field(0, obs_dim_); }
  FieldView action() const { return Field(obs_dim_, action_dim_); }
  FieldView reward() const { return Field(obs_dim_ + action_dim_, 1); }
  FieldView next_obs() const { return Field(obs_dim_ + action_dim_ + 1, obs_dim_); }
  FieldView done() const { return Field(2 * obs_dim_ + action_dim_ + 1, 1); }

  // The checkpoint tensors (above); AddTo views the storage, which must
  // outlive out->Encode().
  void AddTo(SafetensorsBuilder* out, const std::string& prefix) const;
  void LoadFrom(const RawTensorFile& f, const std::string& prefix, const std::string& where);

 private:
  FieldView Field(int col, int width) const {
    return FieldView(data_.data() + col, static_cast<Eigen::Index>(size_), width, Eigen::OuterStride<>(row_));
  }

  std::size_t capacity_;
  int obs_dim_, action_dim_, row_;
  std::vector<float> data_;  // capacity_ * row_
  std::size_t size_ = 0, next_ = 0;
};

}  // namespace pf
