// The interface every learning algorithm implements (docs/algorithms.md),
// and the registry that picks one by name (agent.algorithm).
//
// A learner owns its networks, target networks and optimisers. The trainer
// (train/trainer.cc) only acts through it, stores transitions in the replay
// buffer, calls Update, sets the learning rates of the schedule, exports the
// actor for the policy file and saves / loads the learner's state (its
// named tensors and optimisers) in the checkpoint. Adding an algorithm is
// one file (its learner) and one line in
// agent/learner_registry.cc.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agent/learner_params.h"
#include "agent/replay_buffer.h"
#include "common/rng.h"
#include "nn/adam.h"
#include "nn/tensor.h"

namespace pf {

// Values of the last Update, for logging (progress.csv).
struct LearnerStats {
  double critic_loss = 0.0;  // mean_batch (Q(s, a) - y)^2 before the critic step (sum over twin critics)
  double actor_loss = 0.0;   // the actor's loss before its last step
  double mean_q = 0.0;       // mean_batch Q(s, a) before the critic step (the first critic)
};

template <typename T>
struct NamedAdam {
  std::string name;
  nn::Adam<T>* adam;
};

// T is the arithmetic type of the networks: float to train, double for the
// PyTorch reference tests. The replay buffer always holds floats.
template <typename T>
class LearnerT {
 public:
  virtual ~LearnerT() = default;

  // The deterministic policy (the deployed one) on one observation
  // (obs_dim floats), running BatchNorm statistics; writes 2 actions in
  // [-1, 1]. Allocates nothing.
  virtual void Act(const float* obs, float* action) = 0;
  // True if the learner explores by sampling its own policy (SAC); the
  // trainer then calls ActExploring instead of adding its exploration noise
  // to Act.
  virtual bool SamplesItsOwnExploration() const { return false; }
  // An exploring action drawn with `rng` (only if SamplesItsOwnExploration).
  virtual void ActExploring(const float* obs, Rng& rng, float* action) {
    (void)rng;
    Act(obs, action);
  }

  // One training step on a batch sampled from `buffer` with `rng` (which also
  // draws any noise the step needs). Allocates nothing. Throws pf::Error if
  // the buffer is empty or its dimensions differ.
  virtual void Update(const ReplayBuffer& buffer, Rng& rng) = 0;

  // Learning rates of the schedule (trainer.h): the actor's, and the
  // critics' (SAC's temperature follows the critics').
  virtual void SetLearningRates(double actor_lr, double critic_lr) = 0;
  virtual const LearnerStats& stats() const = 0;

  // The deterministic actor's tensors (float copies, state_dict names) for a
  // policy file; nn::Policy builds a standalone actor from them.
  virtual std::vector<nn::Tensor> ActorTensors() const = 0;
  // Views of every state tensor, named "<network>/<tensor>" and
  // "<network>_adam/exp_avg/<tensor>", ... (the names of the PyTorch
  // reference tests).
  virtual std::vector<nn::TensorView<T>> StateTensors() = 0;
  // The optimisers, named as the prefixes of their moments in StateTensors
  // ("actor_adam", ...). With StateTensors they are the learner's whole
  // state: a checkpoint saves both (agent/learner_state.h).
  virtual std::vector<NamedAdam<T>> Optimizers() = 0;
};

using Learner = LearnerT<float>;

// Builds the learner named params.algorithm; its networks are initialised
// from `seed`. Throws pf::Error on invalid params or an unknown name.
std::unique_ptr<Learner> MakeLearner(const LearnerParams& params, const NetworkShape& shape, std::uint64_t seed);

// Whether `name` is a registered algorithm, and all names ("\"ddpg\", ...").
bool IsLearnerName(const std::string& name);
std::string LearnerNames();
// The registered algorithms' names, in the registry's order.
std::vector<std::string> LearnerAlgorithms();

extern template class LearnerT<float>;
extern template class LearnerT<double>;

}  // namespace pf
