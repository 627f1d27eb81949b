// Pieces of an update step split over two threads (train.threads = 2;
// docs/algorithms.md, "Two cores") that DDPG and TD3 share.
#pragma once

#include "nn/adam.h"
#include "nn/networks.h"
#include "nn/parallel.h"
#include "nn/tensor.h"

namespace pf {

// The deterministic actor's step through `critic`: minimise -mean_batch
// Q(s, mu(s)) with the actor in train mode, only the actor steps (Adam).
// `dq` is a [1, >= n] workspace. Returns the actor's loss before the step.
template <typename T>
double DeterministicActorStepSplit(nn::Actor<T>& actor, nn::Adam<T>& adam, nn::Critic<T>& critic,
                                   const nn::CMatRef<T>& s, nn::Mat<T>& dq, nn::TwoParts& parts) {
  const Eigen::Index n = s.cols();
  actor.Forward(s, nn::BnMode::kTrain, parts);
  dq.leftCols(n).setConstant(T(-1) / T(n));
  parts.Run([&](int part) {
    const nn::PartRange c = nn::SplitRange(n, part);
    critic.ForwardCols(s, actor.output(n), c);
    critic.BackwardActionCols(dq.leftCols(n), c);
  });
  const double loss = -static_cast<double>(critic.q(n).sum()) / n;
  actor.Backward(critic.d_action(n), parts);
  adam.Step(actor.params(), actor.grads(), parts);
  return loss;
}

}  // namespace pf
