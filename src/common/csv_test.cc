#include "common/csv.h"

#include <gtest/gtest.h>

namespace pf {
namespace {

TEST(CsvField, PlainNamesStayAsTheyAre) {
  EXPECT_EQ(CsvField("policy:default+shield"), "policy:default+shield");
  EXPECT_EQ(CsvField(""), "");
}

TEST(CsvField, QuotesCellsWithSeparatorsAndDoublesInnerQuotes) {
  EXPECT_EQ(CsvField("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvField("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(CsvField("two\nlines"), "\"two\nlines\"");
}

}  // namespace
}  // namespace pf
