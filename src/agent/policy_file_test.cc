// What a policy file must satisfy at load time (docs/reliability.md): every
// refusal is a one-line pf::Error naming the file and the key or tensor.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "agent/ddpg_learner.h"
#include "agent/policy.h"
#include "agent/policy_file.h"
#include "common/error.h"
#include "common/io.h"
#include "env/env.h"

namespace pf {
namespace {

struct Fixture {
  std::string good;       // a valid policy file
  std::string header;     // its JSON header
  std::string data;       // its tensor bytes
  std::string settings;   // its "settings" metadata
};

const Fixture& Good() {
  static const Fixture f = [] {
    NetworkShape shape;
    shape.actor_hidden = shape.actor_head_hidden = shape.critic_hidden = 16;
    DdpgLearner learner(LearnerParams{}, shape, 5);
    PolicySettings s;
    s.actor = shape.actor_settings();
    TensorFile tf = ExportPolicy(learner.ActorTensors(), s, "# config\n");
    Fixture out;
    out.good = EncodeSafetensors(tf);
    std::uint64_t n = 0;
    for (int i = 0; i < 8; ++i) n |= static_cast<std::uint64_t>(static_cast<unsigned char>(out.good[i])) << (8 * i);
    out.header = out.good.substr(8, n);
    out.data = out.good.substr(8 + n);
    out.settings = tf.metadata.at("settings");
    return out;
  }();
  return f;
}

std::string WithHeader(const std::string& header, const std::string& data) {
  std::string out(8, '\0');
  const std::uint64_t n = header.size();
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((n >> (8 * i)) & 0xff);
  return out + header + data;
}

std::string WithSettings(const std::string& settings) {
  TensorFile tf = DecodeSafetensors(Good().good, "good");
  tf.metadata["settings"] = settings;
  return EncodeSafetensors(tf);
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

// Loading `bytes` as a policy fails with one line naming the file and `needle`.
void ExpectRefused(const std::string& bytes, const std::string& needle) {
  // One file per test and process: ctest runs the tests in parallel processes.
  const std::string file = ::testing::TempDir() + "/policy_file_" +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                           std::to_string(::getpid()) + ".safetensors";
  WriteFileAtomic(file, bytes);
  try {
    PolicyController p(file);
    ADD_FAILURE() << "accepted; expected: " << needle;
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(file, 0), 0u) << msg;
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(PolicyFileValidation, TheGoodFileLoads) {
  const std::string file = ::testing::TempDir() + "/policy_file_good.safetensors";
  WriteFileAtomic(file, Good().good);
  EXPECT_NO_THROW(PolicyController p(file));
  // The fixture's header is what the edits below assume.
  EXPECT_NE(Good().header.find("\"fc1.weight\":{\"dtype\":\"F32\",\"shape\":[16,77],\"data_offsets\":[0,4928]}"),
            std::string::npos)
      << Good().header;
  EXPECT_NE(Good().settings.find("\"hidden\":16"), std::string::npos) << Good().settings;
}

TEST(PolicyFileValidation, OverlappingOrOutOfRangeOffsetsAreRefused) {
  const Fixture& g = Good();
  // fc1.bias moved onto fc1.weight's bytes (same length, so only the overlap is wrong).
  const nlohmann::ordered_json h = nlohmann::ordered_json::parse(g.header);
  nlohmann::ordered_json overlap = h;
  const auto b0 = h["fc1.bias"]["data_offsets"][0].get<std::uint64_t>();
  const auto b1 = h["fc1.bias"]["data_offsets"][1].get<std::uint64_t>();
  overlap["fc1.bias"]["data_offsets"] = {8, 8 + (b1 - b0)};
  ExpectRefused(WithHeader(overlap.dump(), g.data), "overlap");
  // Past the end of the data.
  nlohmann::ordered_json past = h;
  past["fc1.bias"]["data_offsets"] = {g.data.size(), g.data.size() + (b1 - b0)};
  ExpectRefused(WithHeader(past.dump(), g.data), "outside the file");
  // Reversed, negative, fractional, huge.
  for (const char* bad : {"[64,0]", "[-4,60]", "[0.5,64.5]", "[18446744073709551615,3]", "[0]", "\"0,64\""}) {
    nlohmann::ordered_json o = h;
    o["fc1.bias"]["data_offsets"] = nlohmann::json::parse(bad);
    ExpectRefused(WithHeader(o.dump(), g.data), "fc1.bias");
  }
  // A fractional or huge shape.
  for (const char* bad : {"[16.5]", "[1e300]", "[-16]", "[18446744073709551615]"}) {
    nlohmann::ordered_json o = h;
    o["fc1.bias"]["shape"] = nlohmann::json::parse(bad);
    ExpectRefused(WithHeader(o.dump(), g.data), "fc1.bias");
  }
}

TEST(PolicyFileValidation, DuplicateKeysAreRefused) {
  const Fixture& g = Good();
  // A tensor listed twice (nlohmann::json would keep the second silently).
  const std::string entry = g.header.substr(g.header.find("\"fc1.weight\""),
                                            g.header.find('}', g.header.find("\"fc1.weight\"")) -
                                                g.header.find("\"fc1.weight\"") + 1);
  ExpectRefused(WithHeader(Replace(g.header, entry, entry + "," + entry), g.data), "duplicate key 'fc1.weight'");
  // A key twice inside a tensor's entry.
  ExpectRefused(WithHeader(Replace(g.header, "\"dtype\":\"F32\",", "\"dtype\":\"F32\",\"dtype\":\"F32\","), g.data),
                "duplicate key 'dtype'");
  // A metadata key twice.
  ExpectRefused(WithHeader(Replace(g.header, "\"version\":\"1\"", "\"version\":\"1\",\"version\":\"1\""), g.data),
                "duplicate key 'version'");
  // A key twice in the settings JSON.
  ExpectRefused(WithSettings(Replace(g.settings, "\"hidden\":16", "\"hidden\":16,\"hidden\":32")),
                "duplicate key 'hidden'");
}

TEST(PolicyFileValidation, IntegersMustBeIntegralAndInRange) {
  const std::string s = Good().settings;
  ExpectRefused(WithSettings(Replace(s, "\"hidden\":16", "\"hidden\":1e300")), "'actor.hidden' = 1e+300 is not in");
  ExpectRefused(WithSettings(Replace(s, "\"hidden\":16", "\"hidden\":16.5")), "'actor.hidden' = 16.5 is not an integer");
  ExpectRefused(WithSettings(Replace(s, "\"hidden\":16", "\"hidden\":-16")), "'actor.hidden' = -16 is not in");
  ExpectRefused(WithSettings(Replace(s, "\"hidden\":16", "\"hidden\":18446744073709551615")), "'actor.hidden'");
  ExpectRefused(WithSettings(Replace(s, "\"hidden\":16", "\"hidden\":\"16\"")), "'actor.hidden' = \"16\" is not an integer");
  ExpectRefused(WithSettings(Replace(s, "\"head_hidden\":16", "\"head_hidden\":1e19")), "'actor.head_hidden'");
  ExpectRefused(WithSettings(Replace(s, "\"obs_dim\":77", "\"obs_dim\":null")), "'actor.obs_dim'");
  ExpectRefused(WithSettings(Replace(s, "\"batch_norm\":true", "\"batch_norm\":1")), "'actor.batch_norm'");
  // An integral value written as a float is the same integer.
  const std::string file = ::testing::TempDir() + "/policy_file_float_int.safetensors";
  WriteFileAtomic(file, WithSettings(Replace(s, "\"hidden\":16", "\"hidden\":16.0")));
  EXPECT_NO_THROW(PolicyController p(file));
}

TEST(PolicyFileValidation, ObservationScalingsMustBePositiveFloats) {
  const std::string s = Good().settings;
  const nlohmann::json j = nlohmann::json::parse(s);
  const std::string pos = "\"position\":" + j["obs_scaling"]["position"].dump();
  for (const char* bad : {"0", "-0.1", "0.0", "1e300", "1e-300", "\"0.1\"", "null"})
    ExpectRefused(WithSettings(Replace(s, pos, std::string("\"position\":") + bad)), "'obs_scaling.position'");
  const std::string delta = "\"delta\":" + j["obs_scaling"]["delta"].dump();
  ExpectRefused(WithSettings(Replace(s, delta, "\"delta\":-1")), "'obs_scaling.delta'");
  // Vehicle numbers must be finite numbers too (their ranges: VehicleParams::Validate).
  const std::string dt = "\"dt\":" + j["vehicle"]["dt"].dump();
  ExpectRefused(WithSettings(Replace(s, dt, "\"dt\":\"fast\"")), "'vehicle.dt'");
  ExpectRefused(WithSettings(Replace(s, dt, "\"dt\":1e999")), "not JSON");  // out of double range: not parsed
}

// A small actor trained with the extended look-ahead.
struct ExtendedActor {
  NetworkShape shape = [] {
    NetworkShape n;
    n.actor_hidden = n.actor_head_hidden = n.critic_hidden = 16;
    return n;
  }();
  DdpgLearner learner{LearnerParams{}, shape, 5};
  PolicySettings settings = [this] {
    PolicySettings s;
    s.actor = shape.actor_settings();
    s.extend_lookahead = true;
    return s;
  }();
};

TEST(PolicyFileValidation, TheLookaheadModeIsRecordedAndChecked) {
  const ExtendedActor actor;
  const TensorFile tf = ExportPolicy(actor.learner.ActorTensors(), actor.settings, "# config\n");
  EXPECT_NE(tf.metadata.at("settings").find("\"env\":{\"lookahead_past_end\":\"extend\"}"), std::string::npos)
      << tf.metadata.at("settings");
  EXPECT_TRUE(PolicySettingsFrom(tf, "f").extend_lookahead);
  // The paper's layout is not recorded: such files are as before.
  EXPECT_EQ(Good().settings.find("lookahead"), std::string::npos) << Good().settings;
  EXPECT_FALSE(PolicySettingsFrom(DecodeSafetensors(Good().good, "good"), "good").extend_lookahead);
  const std::string g = Good().settings;
  const std::string vehicle = "\"vehicle\":";
  ExpectRefused(WithSettings(Replace(g, vehicle, "\"env\":{\"lookahead_past_end\":\"mirror\"}," + vehicle)),
                "'env.lookahead_past_end' = \"mirror\"");
  ExpectRefused(WithSettings(Replace(g, vehicle, "\"env\":{\"lookahead\":1}," + vehicle)),
                "unknown setting 'env.lookahead'");
}

TEST(PolicyController, AnExtendedLookaheadPolicyBuildsItsOwnObservation) {
  const ExtendedActor actor;
  // A 10 m path: the look-ahead runs past its end from the start.
  Path p;
  for (int i = 0; i < 10; ++i) {
    p.x.push_back(i);
    p.y.push_back(0.5 * i);
    p.v_ref.push_back(2.0);
  }
  p.ComputeArcLength();
  EnvParams extend;
  extend.lookahead_past_end = "extend";
  PathFollowEnv repeating(VehicleParams{}, EnvParams{}, PathGenParams{});
  PathFollowEnv extending(VehicleParams{}, extend, PathGenParams{});
  repeating.Reset(p);
  extending.Reset(p);
  ASSERT_NE(repeating.observation(), extending.observation());
  // Driven in an environment that repeats the last waypoint, the policy
  // still acts on the extended observation it was trained on.
  PolicyController policy(actor.learner.ActorTensors(), actor.settings);
  policy.Reset(repeating.control_input());
  const Action a = policy.Act(repeating.control_input());
  EXPECT_EQ(policy.acted_on(), extending.observation());
  ASSERT_NE(policy.acted_on_observation(), nullptr);
  PolicyController same(actor.learner.ActorTensors(), actor.settings);
  same.Reset(extending.control_input());
  EXPECT_EQ(a, same.ActOnObservation(extending.observation()));
}

TEST(PolicyFileValidation, NonFiniteWeightsAreRefusedNamingTheTensor) {
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                    -std::numeric_limits<float>::infinity()}) {
    TensorFile tf = DecodeSafetensors(Good().good, "good");
    ASSERT_GT(tf.tensors.size(), 2u);
    tf.tensors[2].data.back() = bad;
    ExpectRefused(EncodeSafetensors(tf), "tensor '" + tf.tensors[2].name + "' holds a non-finite value");
  }
}

// Found by fuzzing (tests/fuzz/regressions/policy_file): finite weights of
// 1e37 made the network overflow float32 and the action NaN. Values beyond
// the bound of any trained policy are refused at load time.
TEST(PolicyFileValidation, AbsurdlyLargeWeightsAreRefusedNamingTheTensor) {
  for (float bad : {1e37f, -2e4f}) {
    TensorFile tf = DecodeSafetensors(Good().good, "good");
    tf.tensors[0].data[3] = bad;
    ExpectRefused(EncodeSafetensors(tf), "tensor '" + tf.tensors[0].name + "' holds ");
  }
  TensorFile tf = DecodeSafetensors(Good().good, "good");
  tf.tensors[0].data[3] = 9999.0f;  // within the bound: loads
  const std::string file = ::testing::TempDir() + "/policy_file_large_" + std::to_string(::getpid()) + ".safetensors";
  WriteFileAtomic(file, EncodeSafetensors(tf));
  EXPECT_NO_THROW(PolicyController p(file));
}

}  // namespace
}  // namespace pf
