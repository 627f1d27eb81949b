#include "report/report.h"

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "support/shell_test_support.h"

#include "agent/policy.h"
#include "train/trainer.h"
#include "config/controller_factory.h"
#include "common/error.h"
#include "common/io.h"
#include "eval/results_io.h"
#include "report/svg_plot.h"

namespace pf {
namespace {

// A folder per test: ctest runs the tests of this file in parallel
// processes, which must not share (and delete) one run folder.
std::string SmallRunWithEval() {
  const std::string dir =
      ::testing::TempDir() + "/report_run_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::remove_all(dir);
  Config cfg;
  cfg.train.epochs = 1;
  cfg.train.episodes_per_epoch = 8;
  cfg.train.initial_explore_episodes = 4;
  cfg.train.learning_starts = 64;
  cfg.train.validate_every = 2;  // validations after episodes 4, 6, 8
  cfg.train.validation_tracks = 3;
  TrainOptions o;
  o.run_dir = dir;
  o.progress_line = false;
  const TrainSummary s = Train(cfg, o);
  PolicyController policy(s.policy_file);
  PathFollowEnv env(cfg.vehicle, cfg.env, cfg.path);
  WriteEvalResults(EvaluateOnSeeds(policy, env, cfg.eval, true), dir + "/eval");
  return dir;
}

TEST(SvgPlot, MovingAverage) {
  const std::vector<double> v = {0, 0, 3, 0, 0};
  const std::vector<double> m = MovingAverage(v, 3);
  EXPECT_DOUBLE_EQ(m[0], 0.0);
  EXPECT_DOUBLE_EQ(m[1], 1.0);
  EXPECT_DOUBLE_EQ(m[2], 1.0);
  EXPECT_DOUBLE_EQ(m[4], 0.0);
}

TEST(SvgPlot, RendersSeriesAndMarkers) {
  PlotSpec p;
  p.title = "t";
  p.series.push_back({"a", {0, 1, 2}, {0, 1, 4}});
  p.markers.push_back({1.0, "m"});
  const std::string svg = RenderSvg(p);
  EXPECT_NE(svg.find("<polyline class=\"series\""), std::string::npos);
  EXPECT_NE(svg.find(">m</text>"), std::string::npos);
  EXPECT_EQ(svg, RenderSvg(p));
}

// The y pixel coordinates of the n-th polyline of an SVG.
std::vector<double> PolylineYs(const std::string& svg, int n) {
  std::size_t at = 0;
  for (int i = 0; i <= n; ++i) at = svg.find("points=\"", at + 1);
  std::vector<double> ys;
  if (at == std::string::npos) return ys;
  const std::string pts = svg.substr(at + 8, svg.find('"', at + 8) - at - 8);
  std::istringstream in(pts);
  for (std::string xy; in >> xy;) ys.push_back(std::stod(xy.substr(xy.find(',') + 1)));
  return ys;
}

TEST(SvgPlot, MarkerLabelOnTheLastPointStaysInside) {
  PlotSpec p;
  p.series.push_back({"", {0, 1, 2}, {0, 1, 4}});
  p.markers.push_back({2.0, "selected policy"});
  const std::string svg = RenderSvg(p);
  const std::size_t label = svg.find(">selected policy</text>");
  ASSERT_NE(label, std::string::npos);
  const std::size_t text = svg.rfind("<text", label);
  EXPECT_NE(svg.substr(text, label - text).find("text-anchor=\"end\""), std::string::npos) << svg.substr(text);
}

// Spikes of the per-episode series leave the plot; its moving average
// spans most of the plot's height instead of lying flat at the bottom.
TEST(SvgPlot, RobustLimitsKeepTheMovingAverageVisible) {
  std::vector<double> x, y;
  for (int i = 0; i < 500; ++i) {
    x.push_back(i);
    y.push_back(1.0 - i / 1000.0 + (i % 97 == 0 ? 200.0 : 0.0));
  }
  PlotSpec p;
  p.height = 240;
  p.series.push_back({"per episode", x, y, "#999", 1, 1, false, true});
  p.series.push_back({"moving average", x, MovingAverage(y, 50), "#000", 2});
  const std::vector<double> avg = PolylineYs(RenderSvg(p), 1);
  ASSERT_EQ(avg.size(), 500u);
  const auto [lo, hi] = std::minmax_element(avg.begin(), avg.end());
  EXPECT_GT(*hi - *lo, 0.3 * (240 - 30 - 42)) << "moving average spans " << *hi - *lo << " px";
  p.series[0].robust = false;
  const std::vector<double> flat = PolylineYs(RenderSvg(p), 1);
  const auto [flo, fhi] = std::minmax_element(flat.begin(), flat.end());
  EXPECT_LT(*fhi - *flo, 0.1 * (240 - 30 - 42)) << "without robust limits it lies flat";
}

TEST(SvgPlot, LegendIsBesideThePlot) {
  PlotSpec p;
  p.series.push_back({"a long label for the legend", {0, 1}, {0, 1}});
  const std::string svg = RenderSvg(p);
  const std::size_t label = svg.find(">a long label for the legend</text>");
  const std::size_t x = svg.rfind("<text x=\"", label) + 9;
  const std::size_t frame = svg.find("fill=\"none\" stroke=\"#333\"");
  const std::size_t fx = svg.rfind("x=\"", frame) + 3;
  const std::size_t fw = svg.find("width=\"", fx) + 7;
  EXPECT_GT(std::stod(svg.substr(x)), std::stod(svg.substr(fx)) + std::stod(svg.substr(fw)));
}

TEST(Report, WritesHtmlAndFigures) {
  const std::string run = SmallRunWithEval();
  ReportOptions o;
  o.run_dir = run;
  const std::string html_file = WriteReport(o);
  const std::string html = ReadFile(html_file);
  EXPECT_NE(html.find("id=\"table1\""), std::string::npos);
  EXPECT_NE(html.find("0.115"), std::string::npos) << "the paper's average cte is shown";
  EXPECT_NE(html.find("[learner]"), std::string::npos) << "the config is shown";
  for (const char* f : {"training_cte_per_m", "training_dv_per_m", "training_reward_per_step", "training_completion",
                        "track_06_path", "track_06_cte", "track_06_dv", "validation_reward", "validation_abs_dv",
                        "validation_cte"})
    EXPECT_TRUE(FileExists(run + "/figures/" + f + ".svg")) << f;
  std::size_t svgs = 0;
  for (std::size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) ++svgs;
  EXPECT_EQ(svgs, 10u);
  // Which weights the policy file holds, from its metadata.
  EXPECT_NE(html.find("id=\"selection\">Policy: best: validated after episode "), std::string::npos);
}

TEST(Report, MissingInputsAreClearErrors) {
  ReportOptions o;
  o.run_dir = ::testing::TempDir() + "/no_such_run";
  try {
    WriteReport(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("progress.csv"), std::string::npos) << e.what();
  }
}

std::vector<std::string> FilesUnder(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

// A training run whose validation.csv is damaged: the report fails and the
// folder is as before (no figures from the part that was fine).
TEST(Report, WritesNothingOnFailure) {
  const std::string run = SmallRunWithEval();
  WriteFileAtomic(run + "/validation.csv", "episode,tracks\n4,3\n");
  const std::vector<std::string> before = FilesUnder(run);
  ReportOptions o;
  o.run_dir = run;
  try {
    WriteReport(o);
    FAIL() << "a validation.csv without the best column must fail";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("validation.csv"), std::string::npos) << e.what();
  }
  EXPECT_EQ(FilesUnder(run), before);
}

// The shipped model's folder holds results without track logs: the report
// says so instead of failing.
TEST(Report, WorksOnTheShippedModelFolder) {
  const std::string dir = ::testing::TempDir() + "/report_shipped";
  std::filesystem::remove_all(dir);
  std::filesystem::copy(std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default", dir,
                        std::filesystem::copy_options::recursive);
  ReportOptions o;
  o.run_dir = dir;
  const std::string html = ReadFile(WriteReport(o));
  EXPECT_NE(html.find("id=\"table1\""), std::string::npos);
  EXPECT_NE(html.find("holds no track logs"), std::string::npos);
  EXPECT_NE(html.find("<td>pure_pursuit</td>"), std::string::npos) << "its comparison.json";
  EXPECT_TRUE(FileExists(dir + "/figures/training_dv_per_m.svg"));
}

TEST(Report, WorksOnEvalAndCompareFolders) {
  const std::string dir = ::testing::TempDir() + "/report_compare";
  std::filesystem::remove_all(dir);
  Config cfg;
  cfg.eval.tracks = 2;
  PathFollowEnv env(cfg.vehicle, cfg.env, cfg.path);
  std::vector<EvalResult> results;
  for (const char* name : {"pure_pursuit", "stanley"}) {
    std::unique_ptr<Controller> c = MakeController(name, cfg);
    results.push_back(EvaluateOnSeeds(*c, env, cfg.eval, true));
    WriteEvalResults(results.back(), dir + "/" + name);
  }
  WriteFileAtomic(dir + "/comparison.md", ComparisonMarkdown(results));
  WriteFileAtomic(dir + "/comparison.json", ComparisonJson(results));

  ReportOptions o;
  o.run_dir = dir + "/stanley";
  const std::string eval_html = ReadFile(WriteReport(o));
  EXPECT_NE(eval_html.find("Evaluation of stanley"), std::string::npos);
  EXPECT_NE(eval_html.find("Avg cte [m]"), std::string::npos) << "Table I headers carry units";
  EXPECT_TRUE(FileExists(dir + "/stanley/figures/track_02_path.svg")) << "--track 6 is clamped to the 2 tracks";

  o.run_dir = dir;
  o.figure_track = 1;
  const std::string html = ReadFile(WriteReport(o));
  EXPECT_NE(html.find("All controllers on track 1"), std::string::npos);
  // The comparison table is the one comparison.md holds, built from the rows
  // comparison.json keeps: every row's cells, in the Markdown's order.
  for (const EvalResult& r : results) {
    const std::string md_row = MarkdownTable(ComparisonTable({ComparisonRowOf(r)}));
    std::string cells = md_row.substr(md_row.rfind("\n", md_row.size() - 2) + 1);
    EXPECT_NE(ComparisonMarkdown(results).find(cells), std::string::npos);
    const TextTable table = ComparisonTable({ComparisonRowOf(r)});
    std::string html_row = "<tr>";
    for (const std::string& c : table.rows.front()) html_row += "<td>" + c + "</td>";
    EXPECT_NE(html.find(html_row + "</tr>"), std::string::npos) << html_row;
  }
  const std::string path_svg = ReadFile(dir + "/figures/compare_track_01_path.svg");
  EXPECT_NE(path_svg.find(">pure_pursuit</text>"), std::string::npos);
  EXPECT_NE(path_svg.find(">stanley</text>"), std::string::npos);
  EXPECT_NE(path_svg.find("class=\"inset\""), std::string::npos) << "the zoomed inset";
  const std::string cte_svg = ReadFile(dir + "/figures/compare_track_01_cte.svg");
  EXPECT_NE(cte_svg.find("signed cte [m]"), std::string::npos);
  EXPECT_NE(cte_svg.find("distance along the path s [m]"), std::string::npos);

  o.run_dir = ::testing::TempDir() + "/report_not_an_output";
  std::filesystem::create_directories(o.run_dir);
  EXPECT_THROW(WriteReport(o), Error);
  EXPECT_FALSE(FileExists(o.run_dir + "/report.html"));
}

// Opens the report in headless Chromium: the table and all figures must be in
// the rendered DOM, and the screenshot must not be blank.
TEST(Report, RendersInHeadlessChromium) {
  if (!FileExists("/usr/bin/chromium")) GTEST_SKIP() << "chromium is not installed (scripts/install_deps.sh installs it)";
  const std::string run = SmallRunWithEval();
  ReportOptions o;
  o.run_dir = run;
  // The selected policy is the last validation's: its marker sits on the
  // plots' right edge, where an unclipped label needs care.
  std::string validation = ReadFile(run + "/validation.csv");
  validation = std::regex_replace(validation, std::regex(",1\n"), ",0\n");
  validation.replace(validation.size() - 2, 1, "1");
  WriteFileAtomic(run + "/validation.csv", validation);
  // A compare folder too: its figures share titles and axis labels with
  // Figure 4, and a shared clip-path id once cut Figure 4's curves short.
  {
    Config cfg;
    PathFollowEnv env(cfg.vehicle, cfg.env, cfg.path);
    std::vector<EvalResult> results;
    for (const char* name : {"pure_pursuit", "stanley"}) {
      std::unique_ptr<Controller> c = MakeController(name, cfg);
      results.push_back(EvaluateOnSeeds(*c, env, cfg.eval, true));
      WriteEvalResults(results.back(), run + "/compare/" + name);
    }
    WriteFileAtomic(run + "/compare/comparison.json", ComparisonJson(results));
  }
  const std::string report_file = WriteReport(o);
  // A copy of the page that lists every text of every figure whose box
  // leaves its figure (clipped), into the DOM that Chromium dumps.
  const std::string html_file = std::filesystem::absolute(run + "/report_check.html").string();
  std::string page = ReadFile(report_file);
  page.insert(page.rfind("</body>"),
              "<script>const bad = [];"
              "for (const svg of document.querySelectorAll('svg')) { const r = svg.getBoundingClientRect();"
              "  for (const t of svg.querySelectorAll('text')) { const b = t.getBoundingClientRect();"
              "    if (b.width > 0 && (b.left < r.left - 0.5 || b.right > r.right + 0.5 || b.top < r.top - 0.5 ||"
              "        b.bottom > r.bottom + 0.5)) bad.push(t.textContent); } }"
              "document.body.setAttribute('data-clipped', bad.length ? bad.join('|') : 'none');"
              // Every series reaches its last point: the clip rectangle the
              // browser resolves for it (the first element of its id in the
              // page) holds the last point's x. Insets clip by design.
              "const cut = [];"
              "for (const pl of document.querySelectorAll('polyline.series')) {"
              "  const m = /url\\(#([^)]+)\\)/.exec(pl.getAttribute('clip-path') || '');"
              "  if (!m || m[1].endsWith('i')) continue;"
              "  const rect = document.getElementById(m[1]).querySelector('rect');"
              "  const pts = pl.getAttribute('points').trim().split(/\\s+/);"
              "  const x = Number(pts[pts.length - 1].split(',')[0]);"
              "  const x0 = Number(rect.getAttribute('x')), w = Number(rect.getAttribute('width'));"
              "  if (x < x0 - 0.5 || x > x0 + w + 0.5)"
              "    cut.push(pl.closest('svg').querySelector('text').textContent + ' ' + x + ' > ' + (x0 + w)); }"
              "document.body.setAttribute('data-cut', cut.length ? cut.join('|') : 'none');</script>");
  WriteFileAtomic(html_file, page);
  const std::string flags =
      "--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking "
      "--disable-component-update --disable-sync --hide-scrollbars --window-size=1200,3000 --user-data-dir=" +
      run + "/chromium-profile";
  const std::string dom = run + "/dom.html";
  ASSERT_EQ(ShellStatus("timeout 120 /usr/bin/chromium " + flags + " --dump-dom file://" + html_file + " > " + dom +
                " 2>/dev/null"), 0);
  const std::string rendered = ReadFile(dom);
  EXPECT_NE(rendered.find("id=\"table1\""), std::string::npos);
  std::size_t polylines = 0;
  for (std::size_t at = rendered.find("class=\"series\""); at != std::string::npos;
       at = rendered.find("class=\"series\"", at + 1))
    ++polylines;
  EXPECT_GE(polylines, 14u) << "4 training figures x 2 series + 3 validation + path (2) + cte + dv";
  EXPECT_NE(rendered.find("data-clipped=\"none\""), std::string::npos)
      << "texts leaving their figure: " << rendered.substr(rendered.find("data-clipped"), 300);
  EXPECT_NE(rendered.find(">selected policy</text>"), std::string::npos);
  EXPECT_NE(rendered.find("data-cut=\"none\""), std::string::npos)
      << "series cut short by another figure's clip path: " << rendered.substr(rendered.find("data-cut"), 300);
  EXPECT_NE(rendered.find("All controllers on track"), std::string::npos) << "the compare figures are on the page";

  // A screenshot of the report against one of an empty page of the same size:
  // a blank PNG compresses to a few kilobytes.
  const std::string shot = run + "/report.png", blank = run + "/blank.png";
  const std::string empty_html = run + "/empty.html";
  WriteFileAtomic(empty_html, "<!DOCTYPE html><html><body></body></html>");
  ASSERT_EQ(ShellStatus("timeout 120 /usr/bin/chromium " + flags + " --screenshot=" + shot + " file://" + html_file +
                " >/dev/null 2>&1"), 0);
  ASSERT_EQ(ShellStatus("timeout 120 /usr/bin/chromium " + flags + " --screenshot=" + blank + " file://" +
                std::filesystem::absolute(empty_html).string() + " >/dev/null 2>&1"), 0);
  const std::size_t shot_size = ReadFile(shot).size(), blank_size = ReadFile(blank).size();
  EXPECT_GT(shot_size, 10 * blank_size) << "report screenshot " << shot_size << " B, blank page " << blank_size << " B";
}

}  // namespace
}  // namespace pf
