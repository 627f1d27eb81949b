// What every registered controller promises, checked for each one: its
// actions are finite and inside [-1, 1]^2 even where the path asks for more
// steering than the car has, and it saturates rather than leaving the range.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "config/config.h"
#include "config/controller_factory.h"
#include "support/closed_loop.h"

namespace pf {
namespace {

class ControllerContract : public ::testing::TestWithParam<std::string> {};

TEST_P(ControllerContract, ActionsStayInRange) {
  // A 3 m radius circle needs 42 deg of steering: the command saturates.
  const Config cfg;
  PathFollowEnv env(cfg.vehicle, cfg.env, cfg.path);
  env.Reset(testpaths::Circle(1.0 / 3.0, 60.0, 4.0, 0.5));
  const std::unique_ptr<Controller> c = MakeController(GetParam(), cfg);
  const testpaths::Drive d = testpaths::Run(env, *c);
  ASSERT_FALSE(d.actions.empty());
  bool saturated = false;
  for (const Action& a : d.actions) {
    ASSERT_TRUE(std::isfinite(a[0]) && std::isfinite(a[1]));
    ASSERT_LE(std::abs(a[0]), 1.0);
    ASSERT_LE(std::abs(a[1]), 1.0);
    saturated |= std::abs(a[0]) == 1.0;
  }
  EXPECT_TRUE(saturated) << GetParam() << " never asked for full steering on a circle it cannot follow";
}

INSTANTIATE_TEST_SUITE_P(EveryRegistered, ControllerContract, ::testing::ValuesIn(ControllerNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

}  // namespace
}  // namespace pf
