// One save / load of a learner's state, shared by the learners that are
// described completely by their named state tensors (TD3, SAC; DDPG keeps
// its own PFDDPG01 layout, so existing checkpoints still resume):
//   8-byte magic, u32 sizeof(T), i32 x 5 of the network shape (obs_dim,
//   actor_hidden, actor_head_hidden, critic_hidden, batch_norm), u32 number
//   of tensors, then per tensor: u32 name length, name, u64 element count,
//   the values; then per optimiser its i64 step count and f64 learning rate.
// Native byte order. Load checks every name, count and value (finite; Adam
// second moments >= 0; step counts >= 0; learning rates > 0) and throws
// pf::Error "<what>: ..." on the first mismatch.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "agent/learner_params.h"
#include "nn/adam.h"
#include "nn/tensor.h"

namespace pf {

template <typename T>
void SaveLearnerState(std::ostream& out, const char (&magic)[9], const NetworkShape& shape,
                      const std::vector<nn::TensorView<T>>& tensors, const std::vector<const nn::Adam<T>*>& adams);

template <typename T>
void LoadLearnerState(std::istream& in, const char (&magic)[9], const NetworkShape& shape,
                      const std::vector<nn::TensorView<T>>& tensors, const std::vector<nn::Adam<T>*>& adams,
                      const std::string& what);

}  // namespace pf
