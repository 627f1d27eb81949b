#include "common/console_text.h"

#include <gtest/gtest.h>

namespace pf {
namespace {

TEST(ConsoleText, TableBecomesAlignedColumnsWithoutMarkdown) {
  const std::string md =
      "Performance of `ddpg` over 2 test tracks\n\n"
      "| Track | Avg \\|Δv\\| [m/s] | End |\n"
      "|---:|---:|:---|\n"
      "| 1 | 0.218 | path_completed |\n"
      "| **Avg** | **10.5** | |\n";
  const std::string text = PlainTextOfMarkdown(md, false);
  EXPECT_EQ(text,
            "Performance of ddpg over 2 test tracks\n\n"
            "Track  Avg |Δv| [m/s]  End\n"
            "-------------------------------------\n"
            "    1           0.218  path_completed\n"
            "  Avg            10.5\n");
  EXPECT_EQ(text.find('`'), std::string::npos);
  EXPECT_EQ(text.find("**"), std::string::npos);
  EXPECT_EQ(text.find("\\|"), std::string::npos);
}

TEST(ConsoleText, BoldBecomesTheTerminalsBoldWhenAsked) {
  EXPECT_EQ(PlainTextOfMarkdown("a **b** c\n", true), "a \x1b[1mb\x1b[22m c\n");
  EXPECT_EQ(PlainTextOfMarkdown("a **b** c\n", false), "a b c\n");
  // Escapes do not count in a column's width.
  EXPECT_EQ(PlainTextOfMarkdown("| x | y |\n|:---|---:|\n| **1** | 22 |\n", true),
            "x   y\n-----\n\x1b[1m1\x1b[22m  22\n");
}

TEST(ConsoleText, HeadingsAndTextWithoutATrailingNewline) {
  EXPECT_EQ(PlainTextOfMarkdown("# Sweep s\n\n## group (2 runs)\n\ntext", false), "Sweep s\n\ngroup (2 runs)\n\ntext");
  EXPECT_EQ(PlainTextOfMarkdown("", false), "");
  EXPECT_EQ(PlainTextOfMarkdown("#hashtag\n", false), "#hashtag\n");  // not a heading
}

TEST(ConsoleText, ATableWithoutARuleRowOrWithRaggedRowsIsStillAligned) {
  EXPECT_EQ(PlainTextOfMarkdown("| a | bb |\n| ccc |\n", false), "a    bb\nccc\n");
}

}  // namespace
}  // namespace pf
