// A standalone inference actor built from named tensors (a policy file), for
// `pathfollow eval --policy` and anything else that only needs to act.
#pragma once

#include <memory>
#include <vector>

#include "nn/networks.h"
#include "nn/tensor.h"

namespace pf::nn {

// Float copies of a network's tensors (parameters, then BN buffers).
template <typename T>
std::vector<Tensor> ToTensors(const Network<T>& net);

// Copies `tensors` into `net`: every tensor of net must be present by name
// with the same shape, and no other tensor may be given. Throws pf::Error
// naming the first missing, unknown or mis-shaped tensor.
template <typename T>
void LoadTensors(const std::vector<Tensor>& tensors, Network<T>* net);

// Reads the actor architecture from tensor shapes: obs_dim and hidden from
// fc1.weight [hidden, obs_dim], head_hidden from steer.fc.weight, batch_norm
// from the presence of bn1.weight. Throws pf::Error if fc1.weight or
// steer.fc.weight is missing or not 2-D.
ActorSettings InferActorSettings(const std::vector<Tensor>& tensors);

class Policy {
 public:
  // Throws pf::Error (see LoadTensors / InferActorSettings).
  explicit Policy(const std::vector<Tensor>& tensors);

  // One observation (settings().obs_dim floats) -> 2 actions in [-1, 1];
  // BatchNorm uses the running statistics. Allocates nothing.
  void Act(const float* obs, float* action);

  const ActorSettings& settings() const { return actor_->settings(); }
  std::vector<Tensor> Tensors() const { return ToTensors(*actor_); }

 private:
  std::unique_ptr<Actor<float>> actor_;
};

}  // namespace pf::nn
