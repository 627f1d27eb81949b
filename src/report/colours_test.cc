#include "report/colours.h"

#include <set>
#include <string>

#include <gtest/gtest.h>

namespace pf {
namespace {

TEST(ControllerColours, OneNameOneColourAndThePolicyAlwaysPurple) {
  ControllerColours c;
  // A robustness study's order: classical controllers, their variants, then the policies.
  const std::string pp = c.Of("pure_pursuit"), st = c.Of("stanley"), st_dc = c.Of("stanley+dc");
  const std::string mpc_dc = c.Of("mpc+dc"), policy = c.Of("policy:default"), shielded = c.Of("policy:default+shield");
  EXPECT_EQ(pp, ControllerColours::Fixed("pure_pursuit"));
  EXPECT_EQ(st, ControllerColours::Fixed("stanley"));
  EXPECT_EQ(policy, kPolicyColour) << "the first policy is purple whatever came before it";
  EXPECT_EQ(std::set<std::string>({pp, st, st_dc, mpc_dc, policy, shielded}).size(), 6u) << "all distinct";
  EXPECT_EQ(c.Of("stanley+dc"), st_dc);
  EXPECT_EQ(c.Of("policy:default"), policy);
  // Another page: the same fixed colours, its policy purple too.
  ControllerColours other;
  EXPECT_EQ(other.Of("ddpg"), kPolicyColour);
  EXPECT_EQ(other.Of("pure_pursuit"), pp);
  EXPECT_EQ(ControllerColours::Fixed("ddpg"), "");
}

}  // namespace
}  // namespace pf
