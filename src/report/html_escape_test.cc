#include "report/html_escape.h"

#include <gtest/gtest.h>

namespace pf {
namespace {

TEST(HtmlEscape, EscapesTheFiveSpecialCharactersAndNothingElse) {
  EXPECT_EQ(HtmlEscape("a & b < c > d \" e ' f"), "a &amp; b &lt; c &gt; d &quot; e &#39; f");
  EXPECT_EQ(HtmlEscape("&amp;"), "&amp;amp;");  // escaped once more, not taken as a reference
  EXPECT_EQ(HtmlEscape("plain text, 1.5 m/s, \xc2\xb5"), "plain text, 1.5 m/s, \xc2\xb5");
  EXPECT_EQ(HtmlEscape(""), "");
}

}  // namespace
}  // namespace pf
