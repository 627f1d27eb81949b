#include "common/suggest.h"

#include <gtest/gtest.h>

namespace pf {
namespace {

TEST(Suggest, NearestWithinTwoEditsOrAnAbbreviation) {
  const std::vector<std::string> keys = {"ddpg.gamma", "ddpg.tau", "train.seed"};
  EXPECT_EQ(DidYouMean("ddpg.gama", keys), " (did you mean ddpg.gamma?)");
  EXPECT_EQ(DidYouMean("train.sed", keys), " (did you mean train.seed?)");
  EXPECT_EQ(DidYouMean("ddpg.ta", keys), " (did you mean ddpg.tau?)");
  EXPECT_EQ(DidYouMean("stanly", {"pure_pursuit", "stanley", "mpc"}), " (did you mean stanley?)");
  EXPECT_EQ(DidYouMean("pure", {"pure_pursuit", "stanley", "mpc"}), " (did you mean pure_pursuit?)");
  EXPECT_EQ(DidYouMean("lqr", {"pure_pursuit", "stanley", "mpc"}), "");  // three edits from mpc
  EXPECT_EQ(DidYouMean("", keys), "");
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
}

}  // namespace
}  // namespace pf
