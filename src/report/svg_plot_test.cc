#include "report/svg_plot.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "support/text_test_support.h"

namespace pf {
namespace {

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
  EXPECT_EQ(CountOf(svg, "class=\"cell\""), 12u);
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

// A scatter: one dot per point, every dot whole inside the frame (also the
// points on the data's ends), and no line.
TEST(SvgPlot, DotsAreWholeInsideTheFrame) {
  PlotSpec p;
  Series s{"episodes", {3, 10, 20, 20}, {0, 15, 30, 0}, "#c62828", 3.0};
  s.dots = true;
  p.series.push_back(s);
  p.legend = false;
  const std::string svg = RenderSvg(p);
  EXPECT_EQ(svg.find("<polyline"), std::string::npos);
  const std::size_t frame = svg.find("<rect x=\"");
  const double fx = std::stod(svg.substr(svg.find("x=\"", frame) + 3));
  const double fy = std::stod(svg.substr(svg.find("y=\"", frame) + 3));
  const double fw = std::stod(svg.substr(svg.find("width=\"", frame) + 7));
  const double fh = std::stod(svg.substr(svg.find("height=\"", frame) + 8));
  int dots = 0;
  for (std::size_t at = svg.find("<circle cx=\""); at != std::string::npos; at = svg.find("<circle cx=\"", at + 1)) {
    const double cx = std::stod(svg.substr(at + 12)), cy = std::stod(svg.substr(svg.find("cy=\"", at) + 4));
    EXPECT_GE(cx - 3.0, fx) << cx;
    EXPECT_LE(cx + 3.0, fx + fw) << cx;
    EXPECT_GE(cy - 3.0, fy) << cy;
    EXPECT_LE(cy + 3.0, fy + fh) << cy;
    ++dots;
  }
  EXPECT_EQ(dots, 4);
}

}  // namespace
}  // namespace pf
