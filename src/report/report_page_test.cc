// The report page's verdict, its config section, the controllers' colours,
// the compare inset, the titles of user paths and --out: on real eval and
// compare folders, and in headless Chromium.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/shell_test_support.h"
#include <nlohmann/json.hpp>

#include "agent/policy.h"
#include "common/csv.h"
#include "common/error.h"
#include "common/io.h"
#include "config/controller_factory.h"
#include "eval/paper_table1.h"
#include "eval/results_io.h"
#include "report/colours.h"
#include "report/report.h"
#include "train/trainer.h"

namespace pf {
namespace {

std::string TestDir(const std::string& what) {
  const std::string dir = ::testing::TempDir() + "/report_page_" + what + "_" +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::remove_all(dir);
  return dir;
}

// A compare folder as `pathfollow compare` writes it: every controller's
// eval folder (with track logs) and comparison.json.
std::vector<EvalResult> WriteCompare(const std::string& dir, std::vector<std::unique_ptr<Controller>> controllers,
                                     const Config& cfg) {
  PathFollowEnv env = MakeEnv(cfg);
  std::vector<EvalResult> results;
  for (auto& c : controllers) {
    results.push_back(EvaluateOnSeeds(*c, env, cfg.eval, true));
    WriteEvalResults(results.back(), dir + "/" + results.back().controller);
  }
  WriteFileAtomic(dir + "/comparison.json", ComparisonJson(results));
  return results;
}

// A small training run (its config differs from the defaults in train.*)
// with its evaluation and a compare folder of the policy and two classical
// controllers on `tracks` test tracks.
std::string RunWithCompare(const std::string& dir, int tracks) {
  Config cfg;
  cfg.train.epochs = 1;
  cfg.train.episodes_per_epoch = 6;
  cfg.train.initial_explore_episodes = 4;
  cfg.train.learning_starts = 64;
  cfg.train.validate_every = 2;
  cfg.train.validation_tracks = 2;
  cfg.eval.tracks = tracks;
  TrainOptions o;
  o.run_dir = dir;
  o.progress_line = false;
  const TrainSummary s = Train(cfg, o);
  PolicyController policy(s.policy_file);
  PathFollowEnv env = MakeEnv(cfg);
  WriteEvalResults(EvaluateOnSeeds(policy, env, cfg.eval, true), dir + "/eval");
  std::vector<std::unique_ptr<Controller>> cs;
  cs.push_back(MakeController("pure_pursuit", cfg));
  cs.push_back(MakeController("stanley", cfg));
  cs.push_back(std::make_unique<PolicyController>(s.policy_file));
  WriteCompare(dir + "/compare", std::move(cs), cfg);
  return dir;
}

std::string Attr(const std::string& element, const std::string& name) {
  const std::size_t at = element.find(" " + name + "=\"");
  if (at == std::string::npos) return "";
  const std::size_t from = at + name.size() + 3;
  return element.substr(from, element.find('"', from) - from);
}

// Every element <TAG ...> of an SVG, as its opening tag's text.
std::vector<std::string> Elements(const std::string& svg, const std::string& tag) {
  std::vector<std::string> out;
  for (std::size_t at = svg.find("<" + tag + " "); at != std::string::npos; at = svg.find("<" + tag + " ", at + 1))
    out.push_back(svg.substr(at, svg.find('>', at) - at + 1));
  return out;
}

struct Point {
  double x, y;
};
std::vector<Point> Points(const std::string& polyline) {
  std::vector<Point> out;
  std::istringstream in(Attr(polyline, "points"));
  for (std::string xy; in >> xy;) out.push_back({std::stod(xy), std::stod(xy.substr(xy.find(',') + 1))});
  return out;
}

// Whether the segment a-b meets the rectangle (sampled finely: the test's
// own check, independent of the plot's).
bool SegmentInBox(Point a, Point b, double x0, double y0, double x1, double y1) {
  for (int k = 0; k <= 200; ++k) {
    const double t = k / 200.0, x = a.x + t * (b.x - a.x), y = a.y + t * (b.y - a.y);
    if (x >= x0 && x <= x1 && y >= y0 && y <= y1) return true;
  }
  return false;
}

// The figures of a page: every SVG in the HTML.
std::vector<std::string> Svgs(const std::string& html) {
  std::vector<std::string> out;
  for (std::size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1))
    out.push_back(html.substr(at, html.find("</svg>", at) - at));
  return out;
}

TEST(ReportPage, VerdictOnTheTestTracksAgainstThePaperAndTheBestClassical) {
  const std::string dir = TestDir("verdict");
  Config cfg;
  cfg.eval.tracks = 2;
  std::vector<std::unique_ptr<Controller>> cs;
  for (const char* n : {"pure_pursuit", "stanley", "mpc"}) cs.push_back(MakeController(n, cfg));
  const std::vector<EvalResult> r = WriteCompare(dir, std::move(cs), cfg);
  ReportOptions o;
  o.run_dir = dir + "/stanley";
  const std::string html = ReadFile(WriteReport(o));
  const std::size_t at = html.find("id=\"verdict\"");
  ASSERT_NE(at, std::string::npos);
  EXPECT_LT(at, html.find("id=\"table1\"")) << "the verdict is above the tables";
  const std::string verdict = html.substr(at, html.find("</div>", at) - at);
  // Stanley on test tracks 1-2 against the paper's rows 1-2 and the best of
  // pure pursuit and the MPC, each mark as computed here.
  const EvalResult& st = r[1];
  int completed = 0;
  for (const TrackResult& t : st.tracks) completed += t.metrics.end_reason == EndReason::kPathCompleted;
  EXPECT_NE(verdict.find(std::to_string(completed) + "/2 tracks completed"), std::string::npos) << verdict;
  const double paper_cte = (PaperTable1()[0].avg_cte + PaperTable1()[1].avg_cte) / 2;
  const double cte = std::stod(FormatFixed(st.average.avg_cte, 6));
  const std::string mark_paper = cte <= paper_cte ? "✓" : "✗";
  EXPECT_NE(verdict.find("avg cte " + FormatFixed(cte, 3) + " m (paper, its tracks 1–2 " + FormatFixed(paper_cte, 3) +
                         " <span class=\"" + (cte <= paper_cte ? "pass\">" : "fail\">") + mark_paper),
            std::string::npos)
      << verdict;
  const EvalResult& best = std::stod(FormatFixed(r[0].average.avg_abs_dv, 6)) <=
                                   std::stod(FormatFixed(r[2].average.avg_abs_dv, 6))
                               ? r[0]
                               : r[2];
  const double dv = std::stod(FormatFixed(st.average.avg_abs_dv, 6));
  const double best_dv = std::stod(FormatFixed(best.average.avg_abs_dv, 6));
  EXPECT_NE(verdict.find("best classical: " + best.controller + " " + FormatFixed(best_dv, 3) + " <span class=\"" +
                         (dv <= best_dv ? "pass\">✓" : "fail\">✗")),
            std::string::npos)
      << verdict;
  EXPECT_NE(verdict.find("lower is better"), std::string::npos) << "the rule is on the page";
}

// An eval of a user path (`eval --path FILE`): titled by the file, never
// beside the paper's numbers, in the table, the figures or the verdict.
TEST(ReportPage, UserPathIsTitledByItsFileWithoutPaperNumbers) {
  const std::string dir = TestDir("path");
  Config cfg;
  cfg.eval.tracks = 1;
  PathFollowEnv env = MakeEnv(cfg);
  std::unique_ptr<Controller> c = MakeController("stanley", cfg);
  WriteEvalResults(EvaluateOnSeeds(*c, env, cfg.eval, true), dir + "/tracks");
  const std::string path_file = dir + "/my_road.csv";
  std::filesystem::copy_file(dir + "/tracks/track_01_path.csv", path_file);
  EvalResult r = EvaluateOnPath(*c, env, LoadPathCsv(path_file), true);
  r.provenance.controller = "stanley";
  r.provenance.path_file = path_file;
  r.provenance.path_sha256 = "0";
  WriteEvalResults(r, dir + "/eval");
  ReportOptions o;
  o.run_dir = dir + "/eval";
  const std::string html = ReadFile(WriteReport(o));
  EXPECT_EQ(html.find("Test track 1"), std::string::npos);
  EXPECT_NE(html.find("<h2>Path my_road (Figure 4)</h2>"), std::string::npos);
  EXPECT_EQ(html.find("paper (Table I)"), std::string::npos) << "no paper columns";
  EXPECT_EQ(html.find(FormatFixed(PaperTable1()[0].avg_cte, 3)), std::string::npos) << "no paper number";
  EXPECT_NE(html.find("No comparison with the paper: the run drove user paths"), std::string::npos);
}

// Every figure of a page with a compare folder: one name, one colour; the
// policy purple, pure pursuit red, in every figure it is drawn in. The
// compare inset magnifies the policy's worst spot and covers no point of
// the reference path (nor any segment between two).
TEST(ReportPage, ColoursAndInsetOnAPageWithACompareFolder) {
  const std::string run = RunWithCompare(TestDir("colours"), 6);
  ReportOptions o;
  o.run_dir = run;
  const std::string html = ReadFile(WriteReport(o));
  std::map<std::string, std::set<std::string>> colours;
  std::map<std::string, int> figures_with;
  for (const std::string& svg : Svgs(html)) {
    std::set<std::string> here;
    for (const std::string& pl : Elements(svg, "polyline")) {
      const std::string name = Attr(pl, "data-name");
      if (name.empty()) continue;
      colours[name].insert(Attr(pl, "stroke"));
      here.insert(name);
    }
    for (const std::string& n : here) ++figures_with[n];
  }
  for (const auto& [name, set] : colours) EXPECT_EQ(set.size(), 1u) << name << " has " << set.size() << " colours";
  EXPECT_GE(figures_with["ddpg"], 6) << "the policy: Figure 4 (3) and the compare figures (3)";
  EXPECT_GE(figures_with["pure_pursuit"], 3);
  EXPECT_EQ(*colours["ddpg"].begin(), kPolicyColour);
  EXPECT_EQ(*colours["pure_pursuit"].begin(), ControllerColours::Fixed("pure_pursuit"));
  EXPECT_NE(*colours["stanley"].begin(), *colours["ddpg"].begin());

  for (const char* fig : {"compare_track_06_path", "track_06_path"}) {
    const std::string svg = ReadFile(run + "/figures/" + fig + ".svg");
    const std::vector<std::string> insets = Elements(svg, "rect class=\"inset\"");
    ASSERT_EQ(insets.size(), 1u) << fig;
    const double x0 = std::stod(Attr(insets[0], "x")), y0 = std::stod(Attr(insets[0], "y"));
    const double x1 = x0 + std::stod(Attr(insets[0], "width")), y1 = y0 + std::stod(Attr(insets[0], "height"));
    std::vector<Point> ref;
    for (const std::string& pl : Elements(svg, "polyline"))
      if (Attr(pl, "data-name") == "reference") {
        ref = Points(pl);  // the main plot's line comes first
        break;
      }
    ASSERT_GT(ref.size(), 10u);
    for (std::size_t i = 0; i + 1 < ref.size(); ++i)
      ASSERT_FALSE(SegmentInBox(ref[i], ref[i + 1], x0, y0, x1, y1))
          << fig << ": the inset [" << x0 << ", " << x1 << "] x [" << y0 << ", " << y1 << "] covers the path at "
          << ref[i].x << "," << ref[i].y;
  }
  // The compare inset zooms on the policy's largest cte, not on another's.
  const std::string svg = ReadFile(run + "/figures/compare_track_06_path.svg");
  const Csv log = ReadCsv(run + "/compare/ddpg/track_06.csv");
  const std::vector<double> cte = log.Column("cte", "ddpg");
  const double worst = *std::max_element(cte.begin(), cte.end());
  EXPECT_NE(svg.find("zoom: ddpg&#39;s largest cte, " + FormatFixed(worst, 3) + " m"), std::string::npos);
}

// `report` of a folder with files tracked by git is refused (it would write
// into the repository); --out writes the page and its figures elsewhere and
// leaves the folder as it was.
TEST(ReportPage, TrackedFolderNeedsOut) {
  if (ShellStatus("git --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "git is not installed";
  const std::string repo = TestDir("git");
  Config cfg;
  cfg.eval.tracks = 1;
  PathFollowEnv env = MakeEnv(cfg);
  std::unique_ptr<Controller> c = MakeController("stanley", cfg);
  WriteEvalResults(EvaluateOnSeeds(*c, env, cfg.eval, true), repo + "/models/shipped");
  ASSERT_EQ(ShellStatus("git init -q " + repo + " && git -C " + repo + " add models"), 0);
  ReportOptions o;
  o.run_dir = repo + "/models/shipped";
  try {
    WriteReport(o);
    FAIL() << "a tracked folder must be refused";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("tracked by git"), std::string::npos) << msg;
    EXPECT_NE(msg.find("--out"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line";
  }
  EXPECT_FALSE(FileExists(o.run_dir + "/report.html"));
  o.out_file = repo + "/../report_page_git_out/page.html";
  std::filesystem::remove_all(repo + "/../report_page_git_out");
  EXPECT_EQ(WriteReport(o), o.out_file);
  EXPECT_NE(ReadFile(o.out_file).find("Evaluation of stanley"), std::string::npos);
  EXPECT_TRUE(FileExists(repo + "/../report_page_git_out/figures/track_01_path.svg"));
  EXPECT_FALSE(FileExists(o.run_dir + "/figures"));
  EXPECT_FALSE(FileExists(o.run_dir + "/report.html"));
  // An untracked folder of the same repository is reported in place.
  std::filesystem::create_directories(repo + "/runs");
  std::filesystem::copy(o.run_dir, repo + "/runs/mine", std::filesystem::copy_options::recursive);
  o.run_dir = repo + "/runs/mine";
  o.out_file.clear();
  EXPECT_EQ(WriteReport(o), repo + "/runs/mine/report.html");
}

// The page in headless Chromium: the verdict is the first thing under the
// heading, with computed marks; the settings that differ from the defaults
// are shown and the whole config is folded (not displayed until opened).
TEST(ReportPage, VerdictAndFoldedConfigInHeadlessChromium) {
  if (!FileExists("/usr/bin/chromium")) GTEST_SKIP() << "chromium is not installed (scripts/install_deps.sh installs it)";
  const std::string run = RunWithCompare(TestDir("chromium"), 10);
  ReportOptions o;
  o.run_dir = run;
  std::string page = ReadFile(WriteReport(o));
  page.insert(page.rfind("</body>"),
              "<script>const v = document.getElementById('verdict');"
              "const vr = v ? v.getBoundingClientRect() : null; const late = [];"
              "for (const e of document.querySelectorAll('svg, table')) {"
              "  if (vr && e.getBoundingClientRect().top < vr.bottom) late.push(e.id || e.tagName); }"
              "document.body.setAttribute('data-verdict-first', v && !late.length ? 'yes' : 'no ' + late.join(','));"
              "document.body.setAttribute('data-verdict-text', v ? v.innerText.replace(/\\s+/g, ' ') : '');"
              "const cfg = document.getElementById('config'), diff = document.getElementById('config-diff');"
              "const shown = (e) => e && (e.checkVisibility ? e.checkVisibility() : e.getClientRects().length > 0);"
              "document.body.setAttribute('data-config-shown', shown(cfg) ? 'yes' : 'no');"
              "const fold = cfg ? cfg.closest('details') : null;"
              "if (fold) fold.open = true;"
              "document.body.setAttribute('data-config-opened', shown(cfg) ? 'yes' : 'no');"
              "document.body.setAttribute('data-diff-shown', shown(diff) ? 'yes' : 'no');"
              "document.body.setAttribute('data-diff-text', diff ? diff.innerText.replace(/\\s+/g, ' ') : '');"
              "</script>");
  const std::string html_file = std::filesystem::absolute(run + "/report_check.html").string();
  WriteFileAtomic(html_file, page);
  const std::string dom = run + "/dom.html";
  ASSERT_EQ(ShellStatus("timeout 120 /usr/bin/chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
                  "--disable-background-networking --disable-component-update --disable-sync --window-size=1200,3000 "
                  "--user-data-dir=" + run + "/chromium-profile --dump-dom file://" + html_file + " > " + dom +
                  " 2>/dev/null"),
            0);
  const std::string rendered = ReadFile(dom);
  auto attr = [&](const std::string& name) {
    const std::size_t at = rendered.find(name + "=\"");
    return at == std::string::npos ? std::string("(missing)")
                                   : rendered.substr(at + name.size() + 2,
                                                     rendered.find('"', at + name.size() + 2) - at - name.size() - 2);
  };
  EXPECT_EQ(attr("data-verdict-first"), "yes");
  const std::string verdict = attr("data-verdict-text");
  EXPECT_NE(verdict.find("ddpg: "), std::string::npos) << verdict;
  EXPECT_NE(verdict.find("/10 tracks completed"), std::string::npos) << verdict;
  EXPECT_NE(verdict.find("(paper " + FormatFixed(PaperTable1Average().avg_cte, 3)), std::string::npos) << verdict;
  EXPECT_NE(verdict.find("(paper " + FormatFixed(PaperTable1Average().avg_dv, 3)), std::string::npos) << verdict;
  EXPECT_NE(verdict.find("best classical: "), std::string::npos) << verdict;
  EXPECT_NE(verdict.find("lower is better"), std::string::npos) << verdict;
  // The paper's marks, from the run's own averages.
  const double cte =
      nlohmann::json::parse(ReadFile(run + "/eval/results.json")).at("average").at("avg_cte").get<double>();
  EXPECT_NE(verdict.find("paper " + FormatFixed(PaperTable1Average().avg_cte, 3) + (cte <= 0.115 ? " ✓" : " ✗")),
            std::string::npos)
      << verdict;
  EXPECT_EQ(attr("data-config-shown"), "no") << "the whole config is folded";
  EXPECT_EQ(attr("data-config-opened"), "yes") << "and shown when its fold is opened";
  EXPECT_EQ(attr("data-diff-shown"), "yes");
  const std::string diff = attr("data-diff-text");
  EXPECT_NE(diff.find("train.episodes_per_epoch 6"), std::string::npos) << diff;
  EXPECT_EQ(diff.find("vehicle.dt"), std::string::npos) << "a default setting is not listed: " << diff;
}

}  // namespace
}  // namespace pf
