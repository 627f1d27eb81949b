// A learned policy is named by the algorithm that trained it.
#include <string>

#include <gtest/gtest.h>

#include "agent/policy.h"
#include "common/error.h"
#include "common/io.h"

namespace pf {
namespace {

TEST(PolicyName, ReadFromTheRecordedConfig) {
  EXPECT_EQ(AlgorithmOfConfig("[train]\nseed = 1\n\n[agent]\n# the learner\nalgorithm = \"td3\"\n[ddpg]\n", "f"),
            "td3");
  EXPECT_EQ(AlgorithmOfConfig("[agent]\n  algorithm   =   \"sac\"  \r\n", "f"), "sac");
  // Another section's key of that name, or none: the learner before TD3 and SAC.
  EXPECT_EQ(AlgorithmOfConfig("[other]\nalgorithm = \"sac\"\n", "f"), "ddpg");
  EXPECT_EQ(AlgorithmOfConfig("", "f"), "ddpg");
  for (const char* bad : {"algorithm = td3", "algorithm = \"\"", "algorithm = \"T D3\"", "algorithm = \"../x\""}) {
    try {
      AlgorithmOfConfig(std::string("[agent]\n") + bad + "\n", "p.safetensors: metadata 'config'");
      ADD_FAILURE() << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("p.safetensors: metadata 'config': agent.algorithm"), std::string::npos)
          << e.what();
    }
  }
}

// The shipped policies were trained with DDPG (their config.toml says so).
TEST(PolicyName, ShippedPoliciesAreDdpg) {
  for (const char* m : {"default", "extended", "robust"}) {
    const std::string file = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/" + m + "/policy.safetensors";
    if (!FileExists(file)) continue;
    EXPECT_EQ(PolicyController(file).name(), "ddpg") << file;
  }
}

}  // namespace
}  // namespace pf
