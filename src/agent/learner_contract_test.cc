// What every learner in the registry (agent/learner_registry.cc) promises
// through the Learner interface, each case run once per registered
// algorithm: invalid settings are refused, target networks start as copies
// of their online networks, the exported policy acts as the learner does,
// Update and Act allocate nothing, a saved state resumes bit-identically,
// another algorithm's state is refused, and a bandit is learned end to end.
// What only one algorithm does (its whole step against a PyTorch reference
// above all) is tested in its own file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "agent/learner.h"
#include "agent/learner_state.h"
#include "support/reference_test_support.h"
#include "common/error.h"
#include "support/alloc_counter.h"
#include "nn/policy.h"
#include "support/error_of.h"

namespace pf {
namespace {

using test::ErrorOf;
using testing::FilledBuffer;

class LearnerContract : public ::testing::TestWithParam<std::string> {
 protected:
  LearnerParams Params() const {
    LearnerParams p;
    p.algorithm = GetParam();
    return p;
  }
  std::unique_ptr<Learner> Make(std::uint64_t seed, const LearnerParams* params = nullptr,
                                const NetworkShape& shape = NetworkShape{}) const {
    return MakeLearner(params ? *params : Params(), shape, seed);
  }
};

// The range checks themselves (LearnerParams::Validate, the same for every
// algorithm) name the field and the bound.
TEST(LearnerParams, ValidationNamesTheField) {
  LearnerParams p;
  EXPECT_EQ(p.Validate(), "");
  p.tau = 0;
  EXPECT_EQ(p.Validate(), "learner.tau = 0: must be in (0, 1]");
  p = LearnerParams{};
  p.batch_size = 1;  // BatchNorm needs two samples
  EXPECT_EQ(p.Validate().rfind("learner.batch_size", 0), 0u);
  p.batch_norm = false;
  EXPECT_EQ(p.Validate(), "");
  p.gamma = 1.5;
  EXPECT_EQ(p.Validate(), "learner.gamma = 1.5: must be in [0, 1]");
  p = LearnerParams{};
  p.algorithm = "ppo";
  EXPECT_EQ(p.Validate().rfind("agent.algorithm = \"ppo\": must be one of \"ddpg\"", 0), 0u) << p.Validate();
  NetworkShape shape;
  EXPECT_EQ(shape.Validate(), "");
  shape.actor_hidden = 0;
  EXPECT_EQ(shape.Validate().rfind("network.actor_hidden", 0), 0u) << shape.Validate();
}

TEST_P(LearnerContract, RefusesInvalidSettingsNamingTheField) {
  NetworkShape shape;
  shape.actor_hidden = 0;
  EXPECT_EQ(ErrorOf([&] { Make(1, nullptr, shape); }).rfind("network.actor_hidden", 0), 0u);
  LearnerParams p = Params();
  p.tau = 0;
  EXPECT_EQ(ErrorOf([&] { Make(1, &p); }), "learner.tau = 0: must be in (0, 1]");
  p = Params();
  p.batch_norm = false;
  p.batch_size = 1;  // valid for the parameters, but the shape has BatchNorm
  EXPECT_EQ(ErrorOf([&] { Make(1, &p); }).rfind("learner.batch_size", 0), 0u);
  EXPECT_EQ(ErrorOf([&] { Make(1); }), "(no error)");
}

// Every "<net>_target/<tensor>" equals "<net>/<tensor>" at the start; the
// seed decides the networks.
TEST_P(LearnerContract, TargetsStartAsCopiesOfTheirNetworks) {
  std::unique_ptr<Learner> learner = Make(3);
  std::map<std::string, std::vector<float>> tensors;
  for (const auto& t : learner->StateTensors()) tensors[t.name].assign(t.data, t.data + t.size);
  int targets = 0;
  for (const auto& [name, values] : tensors) {
    const auto slash = name.find('/');
    const std::string net = name.substr(0, slash);
    if (net.size() < 7 || net.compare(net.size() - 7, 7, "_target") != 0) continue;
    const std::string online = net.substr(0, net.size() - 7) + name.substr(slash);
    ASSERT_EQ(tensors.count(online), 1u) << name << " has no online network";
    EXPECT_EQ(values, tensors.at(online)) << name;
    ++targets;
  }
  EXPECT_GT(targets, 0) << "no target network among the state tensors";
  std::unique_ptr<Learner> same = Make(3), other = Make(4);
  EXPECT_EQ(std::memcmp(same->StateTensors()[0].data, learner->StateTensors()[0].data,
                        sizeof(float) * learner->StateTensors()[0].size),
            0);
  EXPECT_NE(std::memcmp(other->StateTensors()[0].data, learner->StateTensors()[0].data,
                        sizeof(float) * learner->StateTensors()[0].size),
            0);
}

// The policy file's actor (built from ActorTensors) acts exactly as the
// learner's deterministic policy, running BatchNorm statistics included.
TEST_P(LearnerContract, ExportedPolicyActsAsTheLearner) {
  std::unique_ptr<Learner> learner = Make(5);
  ReplayBuffer rb = FilledBuffer(500, 500, 6);
  Rng rng(7);
  for (int i = 0; i < 20; ++i) learner->Update(rb, rng);  // non-trivial BatchNorm statistics
  nn::Policy policy(learner->ActorTensors());
  for (int row : {0, 3, 17}) {
    float a1[2], a2[2];
    learner->Act(rb.obs().row(row).data(), a1);
    policy.Act(rb.obs().row(row).data(), a2);
    EXPECT_EQ(a1[0], a2[0]) << "observation " << row;
    EXPECT_EQ(a1[1], a2[1]) << "observation " << row;
    EXPECT_LE(std::abs(a1[0]), 1.0f);
    EXPECT_LE(std::abs(a1[1]), 1.0f);
  }
}

// (Only the float learners are promised allocation-free: in double,
// Eigen's GEMM packing buffer for the stacked 256-row head layer exceeds its
// 128 KB stack limit and is taken from the heap.)
TEST_P(LearnerContract, UpdateAndActAllocateNothing) {
  std::unique_ptr<Learner> learner = Make(8);
  ReplayBuffer rb = FilledBuffer(1000, 1000, 9);
  Rng rng(10);
  float action[2];
  // Warm-up (e.g. Eigen's one-time cache-size query); two updates, so that
  // TD3's delayed actor step has run too.
  learner->Update(rb, rng);
  learner->Update(rb, rng);
  learner->Act(rb.obs().row(0).data(), action);
  learner->ActExploring(rb.obs().row(0).data(), rng, action);
  const long long before = testing::HeapAllocations();
  for (int i = 0; i < 5; ++i) {
    learner->Update(rb, rng);
    learner->Act(rb.obs().row(i).data(), action);
    learner->ActExploring(rb.obs().row(i).data(), rng, action);
  }
  EXPECT_EQ(testing::HeapAllocations() - before, 0);
}

TEST_P(LearnerContract, SaveLoadResumesBitIdentically) {
  LearnerParams p = Params();
  p.batch_size = 32;
  ReplayBuffer rb = FilledBuffer(2000, 2000, 11);
  std::unique_ptr<Learner> a = Make(12, &p);
  Rng rng_a(13);
  for (int i = 0; i < 3; ++i) a->Update(rb, rng_a);  // odd: TD3's next update steps its actor
  a->SetLearningRates(5e-5, 7e-4);
  const std::string saved = LearnerStateBytes(*a);
  const Rng::State rng_state = rng_a.state();
  for (int i = 0; i < 4; ++i) a->Update(rb, rng_a);

  std::unique_ptr<Learner> b = Make(999, &p);  // another initialisation, all overwritten by the load
  LoadLearnerStateBytes(saved, b.get(), "saved");
  Rng rng_b(0);
  rng_b.set_state(rng_state);
  for (int i = 0; i < 4; ++i) b->Update(rb, rng_b);
  const auto ta = a->StateTensors(), tb = b->StateTensors();
  ASSERT_EQ(ta.size(), tb.size());
  for (std::size_t i = 0; i < ta.size(); ++i) {
    ASSERT_EQ(ta[i].name, tb[i].name);
    EXPECT_EQ(std::memcmp(ta[i].data, tb[i].data, sizeof(float) * ta[i].size), 0) << ta[i].name;
  }
  EXPECT_EQ(a->stats().critic_loss, b->stats().critic_loss);
  EXPECT_EQ(a->stats().actor_loss, b->stats().actor_loss);
  EXPECT_EQ(a->stats().mean_q, b->stats().mean_q);
  const auto oa = a->Optimizers(), ob = b->Optimizers();
  ASSERT_EQ(oa.size(), ob.size());
  for (std::size_t i = 0; i < oa.size(); ++i) {
    ASSERT_EQ(oa[i].name, ob[i].name);
    EXPECT_EQ(oa[i].adam->step_count(), ob[i].adam->step_count()) << oa[i].name;
    // The actor's rate is the actor's, every other optimiser follows the critics'.
    EXPECT_EQ(ob[i].adam->params().lr, oa[i].name == "actor_adam" ? 5e-5 : 7e-4) << oa[i].name;
    if (oa[i].name.find("critic") != std::string::npos) {
      EXPECT_EQ(ob[i].adam->step_count(), 7) << oa[i].name << ": a critic steps on every update";
    }
  }

  NetworkShape other;
  other.critic_hidden = 64;
  std::unique_ptr<Learner> c = Make(1, &p, other);
  EXPECT_THROW(LoadLearnerStateBytes(saved, c.get(), "saved"), Error);
  EXPECT_THROW(LoadLearnerStateBytes("junk", b.get(), "saved"), Error);
  EXPECT_THROW(LoadLearnerStateBytes(saved.substr(0, saved.size() - 1), b.get(), "saved"), Error);
}

TEST_P(LearnerContract, RefusesAnotherAlgorithmsState) {
  std::unique_ptr<Learner> learner = Make(1);
  for (const std::string& name : LearnerAlgorithms()) {
    if (name == GetParam()) continue;
    LearnerParams p;
    p.algorithm = name;
    std::unique_ptr<Learner> other = MakeLearner(p, NetworkShape{}, 2);
    EXPECT_EQ(ErrorOf([&] { LoadLearnerStateBytes(LearnerStateBytes(*other), learner.get(), name + " state"); })
                  .rfind(name + " state: ", 0),
              0u)
        << GetParam() << " loaded a " << name << " state";
  }
}

// End to end: a contextual bandit (gamma = 0). The observation carries one
// number c in [-1, 1] (the rest is 0) and the reward -(a0 - 0.5 c)^2 -
// (a1 + 0.3)^2 peaks at a = (0.5 c, -0.3): the critics must fit it and the
// actor must learn the state-dependent best action.
TEST_P(LearnerContract, LearnsTheBestActionOfABandit) {
  LearnerParams p = Params();
  p.gamma = 0.0;
  p.actor_lr = 3e-4;
  p.critic_lr = 1e-3;
  std::unique_ptr<Learner> learner = Make(21, &p);
  ReplayBuffer rb(5000, 77, 2);
  Rng rng(22);
  std::vector<float> obs(77, 0.0f);
  for (int k = 0; k < 5000; ++k) {
    obs[0] = float(rng.Uniform(-1, 1));
    const float a[2] = {float(rng.Uniform(-1, 1)), float(rng.Uniform(-1, 1))};
    const float r = -(a[0] - 0.5f * obs[0]) * (a[0] - 0.5f * obs[0]) - (a[1] + 0.3f) * (a[1] + 0.3f);
    rb.Add(obs.data(), a, r, obs.data(), false);
  }
  double first_loss = 0;
  auto mean_error = [&] {
    double err = 0;
    float action[2];
    for (int k = 0; k <= 20; ++k) {
      obs[0] = -1.0f + 0.1f * k;
      learner->Act(obs.data(), action);
      err += std::abs(action[0] - 0.5 * obs[0]) + std::abs(action[1] + 0.3);
    }
    return err / 42;
  };
  const double initial_error = mean_error();
  for (int i = 0; i < 1000; ++i) {
    learner->Update(rb, rng);
    if (i == 0) first_loss = learner->stats().critic_loss;
    if (i % 250 == 0 && std::getenv("PF_VERBOSE"))
      std::cout << i << " critic loss " << learner->stats().critic_loss << " error " << mean_error() << "\n";
  }
  std::cout << GetParam() << ": critic loss " << first_loss << " -> " << learner->stats().critic_loss << ", error "
            << initial_error << " -> " << mean_error() << "\n";
  EXPECT_LT(learner->stats().critic_loss, 0.1 * first_loss);
  EXPECT_GT(initial_error, 0.2);
  EXPECT_LT(mean_error(), 0.08);
}

INSTANTIATE_TEST_SUITE_P(Registry, LearnerContract, ::testing::ValuesIn(LearnerAlgorithms()),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

}  // namespace
}  // namespace pf
