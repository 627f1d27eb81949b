#include "common/progress_meter.h"

#include <gtest/gtest.h>

#include <thread>

namespace pf {
namespace {

TEST(ProgressMeter, FormatsDurationsAUserReads) {
  EXPECT_EQ(DurationText(0.42), "0.4 s");
  EXPECT_EQ(DurationText(42.7), "42 s");
  EXPECT_EQ(DurationText(185.0), "3 min 05 s");
  EXPECT_EQ(DurationText(7620.0), "2 h 07 min");
  EXPECT_EQ(DurationText(-1.0), "?");
}

TEST(ProgressMeter, EstimatesTheRestFromTheAveragePace) {
  ProgressMeter m(4);
  EXPECT_LT(m.RemainingSeconds(), 0.0);  // nothing done: no estimate
  EXPECT_EQ(m.TimeText().find("left"), std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  m.Set(1);
  const double elapsed = m.ElapsedSeconds();
  EXPECT_NEAR(m.RemainingSeconds(), 3.0 * elapsed, 0.05);
  EXPECT_NE(m.TimeText().find(", about "), std::string::npos) << m.TimeText();
  m.Set(0);  // monotone
  EXPECT_EQ(m.done(), 1u);
  m.Set(9);  // clamped
  EXPECT_EQ(m.done(), 4u);
  EXPECT_EQ(m.TimeText().find("left"), std::string::npos);
}

}  // namespace
}  // namespace pf
