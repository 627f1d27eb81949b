#include "common/range_check.h"

#include <cmath>

#include <gtest/gtest.h>

namespace pf {
namespace {

TEST(Range, BoundsAreInclusiveExclusiveOrAbsent) {
  EXPECT_TRUE(Range::Closed(0, 1).Contains(0.0));
  EXPECT_TRUE(Range::Closed(0, 1).Contains(1.0));
  EXPECT_FALSE(Range::Open(0, 1).Contains(0.0));
  EXPECT_FALSE(Range::Open(0, 1).Contains(1.0));
  EXPECT_TRUE(Range::Open(0, 1).Contains(0.5));
  EXPECT_FALSE(Range::OpenLow(0, 1).Contains(0.0));
  EXPECT_TRUE(Range::OpenLow(0, 1).Contains(1.0));
  EXPECT_TRUE(Range::OpenHigh(0, 1).Contains(0.0));
  EXPECT_FALSE(Range::OpenHigh(0, 1).Contains(1.0));
  EXPECT_TRUE(Range::AtLeast(2).Contains(1e300));
  EXPECT_FALSE(Range::AtLeast(2).Contains(std::nextafter(2.0, 0.0)));
  EXPECT_FALSE(Range::Above(0).Contains(0.0));
  EXPECT_TRUE(Range::Below(5).Contains(-1e300));
  EXPECT_FALSE(Range::Below(5).Contains(5.0));
  EXPECT_TRUE(Range::Any().Contains(-1e300));
  // Never a non-finite number, whatever the bounds.
  for (const Range& r : {Range::Any(), Range::AtLeast(0), Range::Below(0)})
    for (double v : {NAN, INFINITY, -INFINITY}) EXPECT_FALSE(r.Contains(v)) << r.Text();
}

TEST(Range, AnOffValueIsAllowedBesideTheInterval) {
  const Range r = Range::Closed(0.5, 30).OrOff(0.0);
  EXPECT_TRUE(r.Contains(0.0));
  EXPECT_FALSE(r.Contains(0.25));
  EXPECT_TRUE(r.Contains(0.5));
}

TEST(Range, UndeclaredRefusesEverything) {
  const Range r;
  EXPECT_EQ(r.kind(), Range::kUndeclared);
  EXPECT_EQ(r.Check("a.b", 1.0), "a.b = 1: no range declared");
  EXPECT_EQ(r.Check("a.b", true), "a.b = true: no range declared");
  EXPECT_EQ(r.Check("a.b", std::string("x")), "a.b = \"x\": no range declared");
  EXPECT_EQ(Range::Closed(0, 1).Check("a.b", std::string("x")),
            "a.b = \"x\": the range declared is not one of strings");
}

TEST(Range, MessagesNameTheKeyTheValueAndTheRange) {
  EXPECT_EQ(Range::Closed(1e-3, 1).Unit("s").Check("vehicle.dt", 1e-300),
            "vehicle.dt = 1e-300: must be in [0.001, 1] s");
  EXPECT_EQ(Range::Closed(1e-3, 1).Check("vehicle.dt", 0.5), "");
  EXPECT_EQ(Range::Closed(1, 200).Check("mpc.horizon", 0), "mpc.horizon = 0: must be in [1, 200]");
  EXPECT_EQ(Range::OpenLow(0, 1).Check("ddpg.tau", 0.0), "ddpg.tau = 0: must be in (0, 1]");
  EXPECT_EQ(Range::OpenHigh(0, 90).Unit("deg").Check("x.y", 90.0), "x.y = 90: must be in [0, 90) deg");
  EXPECT_EQ(Range::Below(1e6).Check("train.seed", std::uint64_t{1000000}), "train.seed = 1000000: must be < 1000000");
  EXPECT_EQ(Range::Above(0).Unit("m").Check("reward.cte_max", -1.0), "reward.cte_max = -1: must be > 0 m");
  EXPECT_EQ(Range::AtLeast(1e12).Note("test seeds").Check("eval.first_seed", std::uint64_t{5}),
            "eval.first_seed = 5: must be >= 1000000000000 (test seeds)");
  EXPECT_EQ(Range::Closed(0.5, 30).OrOff(0).Unit("m/s^2").Check("p.a", 0.1),
            "p.a = 0.1: must be 0 (off) or in [0.5, 30] m/s^2");
  EXPECT_EQ(Range::Any().Check("reward.base", NAN), "reward.base = nan: must be finite");
  EXPECT_EQ(Range::OneOf({"a", "b", "c"}).Check("k", std::string("d")), "k = \"d\": must be \"a\", \"b\" or \"c\"");
  EXPECT_EQ(Range::OneOf({"next", "last"}).Check("k", std::string("last")), "");
}

bool KnownName(const std::string& s) { return s == "ddpg" || s == "sac"; }
std::string KnownNames() { return "\"ddpg\", \"sac\""; }

TEST(Range, ARegistryIsAskedWhenAValueIsChecked) {
  const Range r = Range::Registered(KnownName, KnownNames);
  EXPECT_EQ(r.Check("agent.algorithm", std::string("sac")), "");
  EXPECT_EQ(r.Check("agent.algorithm", std::string("ppo")), "agent.algorithm = \"ppo\": must be one of \"ddpg\", \"sac\"");
  EXPECT_EQ(r.Text(), "one of \"ddpg\", \"sac\"");
}

TEST(Range, TextIsWhatAListingShows) {
  EXPECT_EQ(Range::Closed(0, 1).Unit("s").Text(), "[0, 1] s");
  EXPECT_EQ(Range::Open(0, 90).Text(), "(0, 90)");
  EXPECT_EQ(Range::AtLeast(0).Text(), ">= 0");
  EXPECT_EQ(Range::Closed(0.5, 30).OrOff(0).Text(), "0 (off) or [0.5, 30]");
  EXPECT_EQ(Range::OneOf({"kinematic", "dynamic"}).Text(), "\"kinematic\" or \"dynamic\"");
  EXPECT_EQ(Range::Any().Text(), "any");
}

struct Params {
  double gain = 1.0;
  int steps = 3;
  std::string mode = "a";
  bool flag = false;
};

TEST(Range, ATableChecksEveryFieldInOrderAndLendsItsRanges) {
  const RangeTable<Params> table = {
      {"s.gain", &Params::gain, Range::Closed(0, 2)},
      {"s.steps", &Params::steps, Range::Closed(1, 10)},
      {"s.mode", &Params::mode, Range::OneOf({"a", "b"})},
      {"s.flag", &Params::flag, Range::Any()},
  };
  Params p;
  EXPECT_EQ(CheckRanges(p, table), "");
  p.steps = 0;
  p.mode = "c";
  EXPECT_EQ(CheckRanges(p, table), "s.steps = 0: must be in [1, 10]");
  EXPECT_EQ(CheckRanges(p, table, "x."), "x.s.steps = 0: must be in [1, 10]");
  p.steps = 1;
  EXPECT_EQ(CheckRanges(p, table), "s.mode = \"c\": must be \"a\" or \"b\"");
  EXPECT_EQ(RangeOf(table, &Params::steps).Text(), "[1, 10]");
  const RangeTable<Params> partial = {{"s.gain", &Params::gain, Range::Closed(0, 2)}};
  EXPECT_THROW(RangeOf(partial, &Params::steps), std::logic_error);
}

}  // namespace
}  // namespace pf
