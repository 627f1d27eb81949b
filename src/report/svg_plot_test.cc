#include "report/svg_plot.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace pf {
namespace {

std::size_t Count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

TEST(HeatmapSvg, DrawsEveryCellOfEveryPanelWithItsLabelAndColour) {
  HeatmapSpec h;
  h.title = "completed";
  h.x_label = "v_avg [m/s]";
  h.y_label = "steering [deg]";
  h.x_ticks = {"4", "8", "12"};
  h.y_ticks = {"10", "20"};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  h.panels.push_back({"mpc", {{5, 5, 4}, {5, 0, nan}}, {{"5", "5", "4"}, {"5", "0", ""}}});
  h.panels.push_back({"policy <a&b>", {{5, 5, 5}, {5, 5, 5}}, {}});
  h.lo = 0;
  h.hi = 5;
  const std::string svg = HeatmapSvgFile(h);
  EXPECT_EQ(Count(svg, "class=\"cell\""), 12u);
  EXPECT_NE(svg.find("policy &lt;a&amp;b&gt;"), std::string::npos);  // escaped
  EXPECT_NE(svg.find("#cccccc"), std::string::npos);                  // the NaN cell
  EXPECT_NE(svg.find("#1a9850"), std::string::npos);                  // hi: green
  EXPECT_NE(svg.find("#d73027"), std::string::npos);                  // lo: red
  EXPECT_NE(svg.find(">4</text>"), std::string::npos);
  EXPECT_EQ(svg, HeatmapSvgFile(h));  // deterministic
  h.high_is_good = false;             // an error: lo is green
  const std::string reversed = HeatmapSvgFile(h);
  EXPECT_NE(reversed, svg);
  EXPECT_EQ(reversed.rfind("</svg>\n"), reversed.size() - 7);
}

}  // namespace
}  // namespace pf
