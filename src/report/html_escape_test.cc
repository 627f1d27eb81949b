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

TEST(HtmlEscape, ReplacesWhatXmlCannotHoldSoTheFileStaysWellFormed) {
  EXPECT_EQ(HtmlEscape("a\x01" "b"), "a\xEF\xBF\xBD" "b");      // a control character
  EXPECT_EQ(HtmlEscape("tab\tnl\n"), "tab\tnl\n");          // tab and newline stay
  EXPECT_EQ(HtmlEscape("\xff\xfe"), "\xEF\xBF\xBD\xEF\xBF\xBD");  // not UTF-8
  EXPECT_EQ(HtmlEscape("\xc3"), "\xEF\xBF\xBD");              // a sequence cut short
  EXPECT_EQ(HtmlEscape("\xc0\xbc"), "\xEF\xBF\xBD\xEF\xBF\xBD");  // an overlong '<'
  EXPECT_EQ(HtmlEscape("\xed\xa0\x80"), "\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD");  // a surrogate
  EXPECT_EQ(HtmlEscape("\xe2\x82\xac \xf0\x9f\x9a\x97"), "\xe2\x82\xac \xf0\x9f\x9a\x97");  // € and a car
}

}  // namespace
}  // namespace pf
