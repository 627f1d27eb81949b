// Residual learning (agent/residual.h): the combination rule, the base's
// settings in the policy file, and a residual policy that drives exactly as
// its base when its correction is zero.
#include "agent/residual.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "agent/policy.h"
#include "common/error.h"
#include "env/env.h"
#include "nn/networks.h"
#include "nn/policy.h"
#include "common/rng.h"
#include "support/error_of.h"

namespace pf {
namespace {

using test::ErrorOf;

ResidualSettings Settings(const std::string& base) {
  ResidualSettings s;
  s.params.base = base;
  s.params.steer = 0.25;
  s.params.accel = 0.4;
  s.mpc.delay_compensation = 0.2;
  s.mpc.steer_lag = 0.27;
  s.mpc.horizon = 25;
  s.stanley.k = 0.9;
  s.stanley.speed.kp = 1.5;
  s.pure_pursuit.lfc = 1.5;
  return s;
}

// An initialised actor's tensors.
std::vector<nn::Tensor> RandomActor(const nn::ActorSettings& as, std::uint64_t seed) {
  nn::Actor<float> actor(as, 1);
  Rng rng(seed);
  actor.Init(rng);
  return nn::ToTensors(actor);
}

TEST(Residual, CombineAddsTheScaledCorrectionAndClips) {
  const ResidualBase base(Settings("stanley"));
  const Action a = base.Combine({0.5, -0.2}, {1.0, -0.5});
  EXPECT_DOUBLE_EQ(a[0], 0.75);
  EXPECT_DOUBLE_EQ(a[1], -0.4);
  // The correction is clipped to [-1, 1] first, the sum to [-1, 1].
  const Action b = base.Combine({0.9, -0.9}, {7.0, -7.0});
  EXPECT_DOUBLE_EQ(b[0], 1.0);
  EXPECT_DOUBLE_EQ(b[1], -1.0);
  const Action c = base.Combine({0.0, 0.0}, {3.0, 0.0});
  EXPECT_DOUBLE_EQ(c[0], 0.25);
}

TEST(Residual, SettingsRoundTripThroughJson) {
  for (const char* name : {"stanley", "pure_pursuit", "mpc"}) {
    const ResidualSettings s = Settings(name);
    const ResidualSettings back = ResidualFromJson(nlohmann::json::parse(ResidualToJson(s).dump()), "f");
    EXPECT_EQ(back.params.base, name);
    EXPECT_EQ(back.params.steer, 0.25);
    EXPECT_EQ(back.params.accel, 0.4);
    if (std::string(name) == "mpc") {
      EXPECT_EQ(back.mpc.horizon, 25);
      EXPECT_EQ(back.mpc.steer_lag, 0.27);
      EXPECT_EQ(back.mpc.model, "kinematic");
    }
    if (std::string(name) == "stanley") {
      EXPECT_EQ(back.stanley.k, 0.9);
      EXPECT_EQ(back.stanley.speed.kp, 1.5);
    }
    if (std::string(name) == "pure_pursuit") {
      EXPECT_EQ(back.pure_pursuit.lfc, 1.5);
    }
  }
}

TEST(Residual, BadSettingsAreOneLineErrorsNamingTheKey) {
  const nlohmann::json good = nlohmann::json::parse(ResidualToJson(Settings("mpc")).dump());
  auto error = [](const nlohmann::json& j) { return ErrorOf([&] { ResidualFromJson(j, "p.safetensors"); }); };
  nlohmann::json j = good;
  j["mpc"].erase("horizon");
  EXPECT_NE(error(j).find("'horizon' is missing"), std::string::npos) << error(j);
  j = good;
  j["mpc"]["horizon"] = 0;
  EXPECT_NE(error(j).find("mpc.horizon = 0"), std::string::npos) << error(j);
  j = good;
  j["mpc"]["nonsense"] = 1;
  EXPECT_NE(error(j).find("unknown setting 'nonsense'"), std::string::npos) << error(j);
  j = good;
  j["base"] = "lqr";
  EXPECT_NE(error(j).find("agent.residual_base = \"lqr\""), std::string::npos) << error(j);
  j = good;
  j["steer"] = -1;
  EXPECT_NE(error(j).find("agent.residual_steer"), std::string::npos) << error(j);
  j = good;
  j.erase("mpc");
  EXPECT_NE(error(j).find("settings of its base 'mpc' are missing"), std::string::npos) << error(j);
  j = good;
  j["stanley"] = good["mpc"];
  EXPECT_NE(error(j).find("unknown setting 'stanley'"), std::string::npos) << error(j);
  for (const nlohmann::json& bad : {j, good}) EXPECT_EQ(error(bad).find('\n'), std::string::npos);
}

// An actor whose output layers are zero corrects nothing: the residual
// policy's commands are its base's, step by step, in a world with dead time
// and lags that the base is told (through policy.*, TellActuator).
class ZeroCorrection : public ::testing::TestWithParam<const char*> {};

TEST_P(ZeroCorrection, DrivesExactlyAsItsBase) {
  PolicySettings ps;
  ps.residual = Settings(GetParam());
  ps.action_history = 2;
  ps.actor.obs_dim = ps.input_size();
  ps.actor.hidden = 16;
  ps.actor.head_hidden = 8;
  ps.actor.batch_norm = true;
  ps.scaling.delta = static_cast<float>(1.0 / ps.vehicle.max_steer());
  std::vector<nn::Tensor> tensors = RandomActor(ps.actor, 3);
  for (nn::Tensor& t : tensors)
    if (t.name.find(".out.") != std::string::npos)
      for (float& v : t.data) v = 0.0f;
  PolicyParams told;
  told.delay_compensation = 0.2;
  told.steer_lag = 0.27;
  told.accel_lag = 0.1;
  PolicyController policy(tensors, ps, told);
  ResidualBase reference(TellActuator(*ps.residual, told));

  PerturbParams world;
  world.action_delay = 0.2;
  world.steer_lag = 0.27;
  world.accel_lag = 0.1;
  PathFollowEnv env(VehicleParams{}, EnvParams{}, PathGenParams{}, world);
  env.Reset(std::uint64_t{1000000000003});
  policy.Reset(env.control_input());
  reference.Reset(env.control_input());
  int steps = 0;
  for (; !env.done() && steps < 200; ++steps) {
    const Action got = policy.Act(env.control_input());
    const Action want = reference.Act(env.control_input());
    ASSERT_EQ(got[0], want[0]) << GetParam() << " step " << steps;
    ASSERT_EQ(got[1], want[1]) << GetParam() << " step " << steps;
    EXPECT_EQ(policy.base_action()[0], want[0]);
    EXPECT_EQ(policy.correction()[0], 0.0);
    env.Step(got);
  }
  EXPECT_GT(steps, 50);
}

INSTANTIATE_TEST_SUITE_P(Residual, ZeroCorrection, ::testing::Values("stanley", "pure_pursuit", "mpc"));

// A residual policy's file carries its base: written and read back, the
// settings are the same, and a file without the base's settings is refused.
TEST(Residual, PolicyFileCarriesTheBase) {
  PolicySettings ps;
  ps.residual = Settings("mpc");
  ps.actor.obs_dim = ps.input_size();
  ps.actor.hidden = 8;
  ps.actor.head_hidden = 4;
  ps.actor.batch_norm = false;
  const TensorFile f = ExportPolicy(RandomActor(ps.actor, 1), ps, "");
  const PolicySettings back = PolicySettingsFrom(f, "p.safetensors");
  ASSERT_TRUE(back.residual.has_value());
  EXPECT_EQ(back.residual->params.base, "mpc");
  EXPECT_EQ(back.residual->mpc.horizon, 25);
  EXPECT_EQ(back.input_size(), kObsSize + 2);
  // The same file with its "residual" removed expects 2 inputs too many.
  TensorFile plain = f;
  nlohmann::json j = nlohmann::json::parse(plain.metadata["settings"]);
  j.erase("residual");
  plain.metadata["settings"] = j.dump();
  EXPECT_NE(ErrorOf([&] { PolicySettingsFrom(plain, "p.safetensors"); }).find("expects 79 inputs"),
            std::string::npos);
}

}  // namespace
}  // namespace pf
