// Whole-network gradient checks (double): every parameter and the input
// gradients of the actor (train mode, with and without BatchNorm) and the
// critic; plus initialisation and the named-tensor layout.
#include "nn/networks.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "support/grad_check.h"
#include "nn/policy.h"

namespace pf::nn {
namespace {

using testing::ExpectGradient;
using M = Mat<double>;

M RandomMat(Rng& rng, int r, int c, double lo = -1, double hi = 1) {
  M m(r, c);
  for (int i = 0; i < m.size(); ++i) m(i) = rng.Uniform(lo, hi);
  return m;
}

// Gives every parameter and buffer a random value (the default last-layer
// init of 1e-6 would make most gradients vanish).
template <typename T>
void Randomise(Network<T>& net, Rng& rng) {
  for (auto& t : net.Tensors()) {
    const bool var = t.name.find("running_var") != std::string::npos;
    const bool gamma = t.name.find("bn") != std::string::npos && t.name.find(".weight") != std::string::npos;
    for (std::size_t i = 0; i < t.size; ++i)
      t.data[i] = static_cast<T>(var || gamma ? rng.Uniform(0.5, 1.5) : rng.Uniform(-0.6, 0.6));
  }
}

// Checks d loss / d every parameter tensor, tensor by tensor.
template <typename F>
void CheckParams(Network<double>& net, F&& loss, std::size_t stride = 1) {
  const auto& layout = net.param_layout();
  for (const auto& t : layout.tensors())
    ExpectGradient(loss, net.params() + t.offset, net.grads() + t.offset, t.size, t.name, 1e-6,
                   t.size > 64 ? stride : 1);
}

class ActorGrad : public ::testing::TestWithParam<bool> {};

TEST_P(ActorGrad, ParamsAndInput) {
  ActorSettings s;
  s.obs_dim = 5, s.hidden = 6, s.head_hidden = 7, s.batch_norm = GetParam();
  const int n = 4;
  Actor<double> actor(s, n);
  Rng rng(11);
  Randomise(actor, rng);
  M obs = RandomMat(rng, s.obs_dim, n, -2, 2), R = RandomMat(rng, 2, n);
  auto loss = [&] {
    actor.Forward(obs, BnMode::kTrain);
    return (R.array() * actor.output(n).array()).sum();
  };
  loss();
  actor.Backward(R, /*want_obs_grad=*/true);
  const M d_obs = actor.d_obs(n);
  CheckParams(actor, loss);
  ExpectGradient(loss, obs.data(), d_obs.data(), obs.size(), "d_obs");
}

INSTANTIATE_TEST_SUITE_P(BatchNorm, ActorGrad, ::testing::Bool());

// SAC's actor: the log sigma heads beside the mean heads (4 outputs, none squashed).
TEST_P(ActorGrad, GaussianHeadsParamsAndInput) {
  ActorSettings s;
  s.obs_dim = 5, s.hidden = 6, s.head_hidden = 7, s.batch_norm = GetParam(), s.gaussian = true;
  const int n = 4;
  Actor<double> actor(s, n);
  Rng rng(13);
  Randomise(actor, rng);
  M obs = RandomMat(rng, s.obs_dim, n, -2, 2), R = RandomMat(rng, 4, n);
  auto loss = [&] {
    actor.Forward(obs, BnMode::kTrain);
    return (R.array() * actor.output(n).array()).sum();
  };
  loss();
  actor.Backward(R, /*want_obs_grad=*/true);
  const M d_obs = actor.d_obs(n);
  CheckParams(actor, loss);
  ExpectGradient(loss, obs.data(), d_obs.data(), obs.size(), "d_obs");
  EXPECT_GE(actor.param_layout().Find("accel.log_std.weight"), 0);
}

TEST(NetworkGrad, ActorDefaultSizesSampled) {
  ActorSettings s;  // 77 -> 128 ..., BN on
  const int n = 8;
  Actor<double> actor(s, n);
  Rng rng(12);
  actor.Init(rng);
  Randomise(actor, rng);
  M obs = RandomMat(rng, s.obs_dim, n, -2, 2), R = RandomMat(rng, 2, n);
  auto loss = [&] {
    actor.Forward(obs, BnMode::kTrain);
    return (R.array() * actor.output(n).array()).sum();
  };
  loss();
  actor.Backward(R, true);
  const M d_obs = actor.d_obs(n);
  CheckParams(actor, loss, /*stride=*/97);
  ExpectGradient(loss, obs.data(), d_obs.data(), obs.size(), "d_obs", 1e-6, 7);
}

TEST(NetworkGrad, CriticParamsAndInputs) {
  CriticSettings s;
  s.obs_dim = 5, s.action_dim = 2, s.hidden = 6;
  const int n = 5;
  Critic<double> critic(s, n);
  Rng rng(13);
  Randomise(critic, rng);
  M obs = RandomMat(rng, 5, n, -2, 2), act = RandomMat(rng, 2, n), R = RandomMat(rng, 1, n);
  auto loss = [&] {
    critic.Forward(obs, act);
    return (R.array() * critic.q(n).array()).sum();
  };
  loss();
  critic.Backward(R, {true, true, true});
  const M d_obs = critic.d_obs(n), d_act = critic.d_action(n);
  CheckParams(critic, loss);
  ExpectGradient(loss, obs.data(), d_obs.data(), obs.size(), "d_obs");
  ExpectGradient(loss, act.data(), d_act.data(), act.size(), "d_action");
  // The action-only path (used by the actor update) gives the same numbers.
  loss();
  critic.Backward(R, {false, true, false});
  EXPECT_NEAR((critic.d_action(n) - d_act).norm(), 0.0, 1e-14);
}

TEST(NetworkGrad, CriticDefaultSizesSampled) {
  CriticSettings s;
  const int n = 8;
  Critic<double> critic(s, n);
  Rng rng(14);
  Randomise(critic, rng);
  for (auto& t : critic.Tensors())  // keep pre-activations O(1) at width 128
    for (std::size_t i = 0; i < t.size; ++i) t.data[i] *= 0.3;
  M obs = RandomMat(rng, s.obs_dim, n, -1, 1), act = RandomMat(rng, 2, n), R = RandomMat(rng, 1, n);
  auto loss = [&] {
    critic.Forward(obs, act);
    return (R.array() * critic.q(n).array()).sum();
  };
  loss();
  critic.Backward(R, {true, true, false});
  const M d_act = critic.d_action(n);
  CheckParams(critic, loss, 89);
  ExpectGradient(loss, act.data(), d_act.data(), act.size(), "d_action");
}

TEST(Networks, InitFollowsTorchDefaults) {
  ActorSettings as;
  Actor<float> actor(as, 2);
  CriticSettings cs;
  Critic<float> critic(cs, 2);
  Rng rng(15);
  actor.Init(rng);
  critic.Init(rng);
  auto check = [](const auto& tensors, const std::string& name, double bound) {
    for (const auto& t : tensors) {
      if (t.name != name) continue;
      double max_abs = 0;
      for (std::size_t i = 0; i < t.size; ++i) max_abs = std::max(max_abs, std::abs(double(t.data[i])));
      EXPECT_LE(max_abs, bound) << name;
      if (t.size > 50) {
        EXPECT_GT(max_abs, 0.9 * bound) << name;  // uses the whole range
      }
      return;
    }
    ADD_FAILURE() << "no tensor " << name;
  };
  const auto at = static_cast<const Actor<float>&>(actor).Tensors();
  const auto ct = static_cast<const Critic<float>&>(critic).Tensors();
  check(at, "fc1.weight", 1 / std::sqrt(77.0));
  check(at, "fc2.bias", 1 / std::sqrt(128.0));
  check(at, "accel.fc.weight", 1 / std::sqrt(128.0));
  check(at, "steer.out.weight", 1e-6);
  check(at, "accel.out.bias", 1e-6);
  check(at, "bn1.running_var", 1.0);
  check(ct, "fc1.weight", 1 / std::sqrt(79.0));
  check(ct, "fc3.weight", 1 / std::sqrt(128.0));
  check(ct, "out.weight", 1e-6);
  check(ct, "out.bias", 1e-6);
}

TEST(Networks, TensorNamesAndShapes) {
  ActorSettings as;
  as.head_hidden = 100;  // not a multiple of 16: the stacked heads must still be adjacent
  Actor<float> actor(as, 2);
  std::vector<std::string> names;
  for (const auto& t : actor.Tensors()) names.push_back(t.name + ShapeString(t.shape));
  const std::vector<std::string> expected = {
      "fc1.weight[128, 77]", "fc1.bias[128]", "bn1.weight[128]", "bn1.bias[128]", "fc2.weight[128, 128]",
      "fc2.bias[128]", "bn2.weight[128]", "bn2.bias[128]", "steer.fc.weight[100, 128]",
      "accel.fc.weight[100, 128]", "steer.fc.bias[100]", "accel.fc.bias[100]", "steer.bn.weight[100]",
      "accel.bn.weight[100]", "steer.bn.bias[100]", "accel.bn.bias[100]", "steer.out.weight[1, 100]",
      "steer.out.bias[1]", "accel.out.weight[1, 100]", "accel.out.bias[1]", "bn1.running_mean[128]",
      "bn1.running_var[128]", "bn2.running_mean[128]", "bn2.running_var[128]", "steer.bn.running_mean[100]",
      "accel.bn.running_mean[100]", "steer.bn.running_var[100]", "accel.bn.running_var[100]"};
  EXPECT_EQ(names, expected);
  ActorSettings no_bn;
  no_bn.batch_norm = false;
  Actor<float> plain(no_bn, 1);
  for (const auto& t : plain.Tensors()) EXPECT_EQ(t.name.find("bn"), std::string::npos) << t.name;
}

TEST(Networks, HeadsAreIndependent) {
  // Changing the accel head's tensors must not change the steering output.
  ActorSettings s;
  s.obs_dim = 6, s.hidden = 8, s.head_hidden = 5;
  Actor<double> actor(s, 3);
  Rng rng(16);
  Randomise(actor, rng);
  M obs = RandomMat(rng, 6, 3);
  actor.Forward(obs, BnMode::kEval);
  const M before = actor.output(3);
  for (auto& t : actor.Tensors())
    if (t.name.rfind("accel.", 0) == 0)
      for (std::size_t i = 0; i < t.size; ++i) t.data[i] += 0.3;
  actor.Forward(obs, BnMode::kEval);
  EXPECT_NEAR((actor.output(3).row(0) - before.row(0)).norm(), 0.0, 1e-15);
  EXPECT_GT((actor.output(3).row(1) - before.row(1)).norm(), 1e-3);
}

TEST(Networks, EvalModeIsPerSampleTrainModeIsNot) {
  ActorSettings s;
  s.obs_dim = 4, s.hidden = 6, s.head_hidden = 6;
  Actor<double> actor(s, 4);
  Rng rng(17);
  Randomise(actor, rng);
  M obs = RandomMat(rng, 4, 4);
  actor.Forward(obs, BnMode::kEval);
  const M batch = actor.output(4);
  actor.Forward(obs.col(2), BnMode::kEval);
  EXPECT_NEAR((actor.output(1).col(0) - batch.col(2)).norm(), 0.0, 1e-14);
  actor.Forward(obs, BnMode::kTrain);
  EXPECT_GT((actor.output(4) - batch).norm(), 1e-6);
  EXPECT_THROW(actor.Forward(obs.col(0), BnMode::kTrain), Error);  // BN needs 2 samples
  EXPECT_THROW(actor.Forward(RandomMat(rng, 4, 5), BnMode::kEval), Error);  // over max_batch
}

TEST(Networks, PolyakIncludesBatchNormStats) {
  ActorSettings s;
  s.obs_dim = 4, s.hidden = 6, s.head_hidden = 6;
  Actor<double> a(s, 2), b(s, 2);
  Rng rng(18);
  Randomise(a, rng);
  Randomise(b, rng);
  const double pa = a.params()[3], pb = b.params()[3], ba = a.buffers()[2], bb = b.buffers()[2];
  a.PolyakFrom(b, 0.25);
  EXPECT_NEAR(a.params()[3], 0.75 * pa + 0.25 * pb, 1e-15);
  EXPECT_NEAR(a.buffers()[2], 0.75 * ba + 0.25 * bb, 1e-15);
}

TEST(Networks, SettingsValidation) {
  ActorSettings s;
  s.hidden = 0;
  EXPECT_EQ(s.Validate("ddpg.actor_"), "ddpg.actor_hidden must be in [1, 65536], got 0");
  EXPECT_THROW(Actor<float>(s, 1), Error);
  CriticSettings c;
  c.hidden = -3;
  EXPECT_NE(c.Validate().find("critic.hidden"), std::string::npos);
}

TEST(Policy, FromTensorsActsLikeTheActor) {
  ActorSettings s;
  s.head_hidden = 64;
  Actor<float> actor(s, 1);
  Rng rng(19);
  actor.Init(rng);
  Randomise(actor, rng);
  const auto tensors = ToTensors(actor);
  Policy policy(tensors);
  EXPECT_EQ(policy.settings().hidden, 128);
  EXPECT_EQ(policy.settings().head_hidden, 64);
  EXPECT_TRUE(policy.settings().batch_norm);
  std::vector<float> obs(77);
  for (auto& o : obs) o = static_cast<float>(rng.Uniform(-1, 1));
  actor.Forward(Eigen::Map<const Mat<float>>(obs.data(), 77, 1), BnMode::kEval);
  float act[2];
  policy.Act(obs.data(), act);
  EXPECT_EQ(act[0], actor.output(1)(0, 0));
  EXPECT_EQ(act[1], actor.output(1)(1, 0));

  auto missing = tensors;
  missing.pop_back();
  EXPECT_THROW(Policy{missing}, Error);
  auto bad = tensors;
  bad[1].shape = {3};
  bad[1].data.resize(3);
  try {
    Policy p(bad);
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fc1.bias"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pf::nn
