// The adaptive MPC (agent/adaptive_mpc.h): without an estimator it is the
// MPC told the nominal, step for step; its file round-trips; the features
// are the commands and the measured response.
#include "agent/adaptive_mpc.h"

#include <gtest/gtest.h>

#include "common/rng.h"
#include "env/env.h"
#include "nn/networks.h"
#include "support/error_of.h"

namespace pf {
namespace {

using test::ErrorOf;

struct Told {
  double delay, steer_lag, accel_lag;
};

class NoEstimator : public ::testing::TestWithParam<Told> {};

// Retell with the told values every step changes nothing: the commands are
// the MPC's told them from the start (its ring remembers more commands than
// it predicts through).
TEST_P(NoEstimator, DrivesExactlyAsTheMpcToldTheNominal) {
  const Told t = GetParam();
  PolicyParams told;
  told.delay_compensation = t.delay;
  told.steer_lag = t.steer_lag;
  told.accel_lag = t.accel_lag;
  MpcParams nominal;
  nominal.delay_compensation = t.delay;
  nominal.steer_lag = t.steer_lag;
  nominal.accel_lag = t.accel_lag;
  AdaptiveMpcController adaptive(MpcParams{}, EstimatorSettings{}, nullptr, told);
  MpcController mpc(nominal);
  PerturbParams world;
  world.action_delay = 0.3;
  world.steer_lag = 0.4;
  world.accel_lag = 0.2;
  PathFollowEnv env(VehicleParams{}, EnvParams{}, PathGenParams{}, world);
  env.Reset(std::uint64_t{2000000000101});
  adaptive.Reset(env.control_input());
  mpc.Reset(env.control_input());
  int steps = 0;
  for (; !env.done() && steps < 150; ++steps) {
    const Action a = adaptive.Act(env.control_input());
    const Action b = mpc.Act(env.control_input());
    ASSERT_EQ(a[0], b[0]) << "step " << steps;
    ASSERT_EQ(a[1], b[1]) << "step " << steps;
    env.Step(a);
  }
  EXPECT_GT(steps, 20);
}

INSTANTIATE_TEST_SUITE_P(Adaptive, NoEstimator,
                         ::testing::Values(Told{0.2, 0.27, 0.1}, Told{0.0, 0.27, 0.1}, Told{0.3, 0.15, 0.0}));

TEST(AdaptiveMpc, RefusesAnotherPredictionModel) {
  MpcParams dynamic;
  dynamic.model = "dynamic";
  const std::string err = ErrorOf([&] { AdaptiveMpcController(dynamic, EstimatorSettings{}, nullptr, PolicyParams{}); });
  EXPECT_NE(err.find("mpc.model = \"dynamic\""), std::string::npos) << err;
}

TEST(AdaptiveMpc, HistoryHoldsCommandsAndResponse) {
  VehicleParams vp;
  ActuatorHistory h(3);
  VehicleState s{};
  s.v = 10.0;
  h.Reset(s);
  VehicleState n = s;
  n.v = 10.0 + 0.5 * vp.max_accel * vp.dt;
  n.delta = 0.25 * vp.max_steer();
  h.Push({0.5, -0.25}, n, vp);
  const float* d = h.data();
  for (int i = 0; i < 8; ++i) EXPECT_EQ(d[i], 0.0f) << i;  // the two older steps: none yet
  EXPECT_FLOAT_EQ(d[8], 0.5f);
  EXPECT_FLOAT_EQ(d[9], 0.25f);
  EXPECT_FLOAT_EQ(d[10], -0.25f);
  EXPECT_NEAR(d[11], 0.5f, 1e-6);
}

TEST(AdaptiveMpc, FileRoundTripsAndBadFilesAreOneLineErrors) {
  EstimatorSettings es;
  es.window = 4;
  nn::ActorSettings as;
  as.obs_dim = es.inputs();
  as.hidden = 8;
  as.head_hidden = 4;
  as.batch_norm = false;
  nn::Actor<float> net(as, 1);
  Rng rng(5);
  net.Init(rng);
  MpcParams mpc;
  mpc.horizon = 20;
  const TensorFile f = ExportAdaptiveMpc(nn::ToTensors(net), es, mpc, "");
  const AdaptiveMpcFile back = ReadAdaptiveMpc(f, "a.safetensors");
  EXPECT_EQ(back.estimator.window, 4);
  EXPECT_EQ(back.mpc.horizon, 20);
  float window[16] = {0};
  const std::array<double, 2> e = back.net->Estimate(window);
  EXPECT_GE(e[0], 0.0);
  EXPECT_LE(e[0], es.max_delay);
  TensorFile bad = f;
  bad.metadata["settings"] = R"({"estimator": {"window": 5, "warmup": 5, "max_delay": 0.5, "max_steer_lag": 0.6}, "mpc": {}})";
  const std::string err = ErrorOf([&] { ReadAdaptiveMpc(bad, "a.safetensors"); });
  EXPECT_NE(err.find("a.safetensors"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
}

}  // namespace
}  // namespace pf
