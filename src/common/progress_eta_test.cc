#include "common/progress_eta.h"

#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include <thread>

namespace pf {
namespace {

// What a ProgressEta wrote to a temporary file.
std::string Contents(std::FILE* f) {
  std::string out;
  std::rewind(f);
  for (int c; (c = std::fgetc(f)) != EOF;) out += static_cast<char>(c);
  return out;
}

TEST(ProgressEta, LineSaysStepsElapsedAndEta) {
  EXPECT_EQ(ProgressEta::Line("render: frame", 12, 300, 3.0), "render: frame 12/300, 3 s, ETA 1 min 12 s");
  EXPECT_EQ(ProgressEta::Line("render: frame", 300, 300, 75.0), "render: frame 300/300, 1 min 15 s");
  EXPECT_EQ(ProgressEta::Line("x", 1, 2, 4000.0), "x 1/2, 1 h 06 min, ETA 1 h 06 min");
}

// Not a terminal: a plain line at every tenth and at the end, no "\r".
TEST(ProgressEta, PlainLinesEveryTenthOffATerminal) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  double now = 0.0;
  {
    ProgressEta p("render: frame", 20, f, false, [&now] { return now; });
    for (int k = 1; k <= 20; ++k) {
      now += 0.5;
      p.Step(k);
    }
    p.Step(20);  // again: nothing more
  }
  const std::string out = Contents(f);
  std::fclose(f);
  EXPECT_EQ(out.find('\r'), std::string::npos);
  int lines = 0;
  for (char c : out) lines += c == '\n';
  EXPECT_EQ(lines, 10) << out;
  EXPECT_EQ(out.substr(0, out.find('\n')), "render: frame 2/20, 1 s, ETA 9 s");
  EXPECT_NE(out.find("render: frame 20/20, 10 s\n"), std::string::npos) << out;
}

// A terminal: one line redrawn after every step, ended by a newline.
TEST(ProgressEta, OneRedrawnLineOnATerminal) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  double now = 0.0;
  {
    ProgressEta p("render: frame", 4, f, true, [&now] { return now; });
    for (int k = 1; k <= 4; ++k) {
      now += 1.0;
      p.Step(k);
    }
  }
  const std::string out = Contents(f);
  std::fclose(f);
  EXPECT_EQ(out, "\rrender: frame 1/4, 1 s, ETA 3 s\033[K\rrender: frame 2/4, 2 s, ETA 2 s\033[K"
                 "\rrender: frame 3/4, 3 s, ETA 1 s\033[K\rrender: frame 4/4, 4 s\033[K\n");
}

}  // namespace

TEST(ProgressMeter, FormatsDurationsAUserReads) {
  EXPECT_EQ(DurationText(0.42), "0 s");
  EXPECT_EQ(DurationText(42.7), "43 s");
  EXPECT_EQ(DurationText(185.0), "3 min 05 s");
  EXPECT_EQ(DurationText(7620.0), "2 h 07 min");
  EXPECT_EQ(DurationText(-1.0), "0 s");
}

TEST(ProgressMeter, EstimatesTheRestFromTheAveragePace) {
  ProgressMeter m(4);
  EXPECT_LT(m.RemainingSeconds(), 0.0);  // nothing done: no estimate
  EXPECT_EQ(m.TimeText().find("ETA"), std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  m.Set(1);
  const double elapsed = m.ElapsedSeconds();
  EXPECT_NEAR(m.RemainingSeconds(), 3.0 * elapsed, 0.05);
  EXPECT_NE(m.TimeText().find(", ETA "), std::string::npos) << m.TimeText();
  m.Set(0);  // monotone
  EXPECT_EQ(m.done(), 1u);
  m.Set(9);  // clamped
  EXPECT_EQ(m.done(), 4u);
  EXPECT_EQ(m.TimeText().find("ETA"), std::string::npos);
}

}  // namespace pf
