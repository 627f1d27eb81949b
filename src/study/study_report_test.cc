// `pathfollow report` on the folders of `domain` and `falsify`: a page with
// its verdict, tables and figures (here, beside the studies, because a test
// in report/ may not include study/). A folder without its completion file
// is refused as incomplete.
#include <sys/wait.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "support/shell_test_support.h"

#include "support/text_test_support.h"

#include "common/error.h"
#include "common/io.h"
#include "config/controller_factory.h"
#include "report/report.h"
#include "study/domain.h"
#include "study/falsify.h"

namespace pf {
namespace {

TEST(StudyReport, DomainFolderGetsAPageWithTheWidestDomainAndTheMaps) {
  const std::string dir = testing::TempDir() + "/study_report_domain";
  std::filesystem::remove_all(dir);
  const Config base;
  DomainParams p;
  p.v_avg = {6, 22};
  p.steer_deg = {5, 45};
  p.magnitudes = {0.0, 0.3};
  p.tracks_per_cell = 1;
  const DomainResult r = RunDomain(base, DomainEntrants({"pure_pursuit", "stanley"}, {}, false), p);
  WriteDomain(r, "stanley", dir);
  WriteFileAtomic(dir + "/config.toml", ConfigToToml(base));
  // The verdict as computed from the cells here.
  int full[2] = {0, 0};
  for (const DomainCell& c : r.cells) full[c.entrant] += CompletedTracks(c.result) == 1;
  const std::size_t widest = full[1] > full[0] ? 1 : 0;
  ReportOptions o;
  o.run_dir = dir;
  const std::string html = ReadFile(WriteReport(o));
  EXPECT_NE(html.find("<h1>Operating domain</h1>"), std::string::npos);
  EXPECT_NE(html.find("Widest domain: " + r.entrants[widest] + ", " + std::to_string(full[widest]) + "/8 cells fully "
                      "completed"),
            std::string::npos)
      << html.substr(html.find("verdict"), 400);
  EXPECT_NE(html.find("<th>cells fully completed</th>"), std::string::npos) << "domain.md's table";
  EXPECT_EQ(CountOf(html, "<svg"), 4u) << "completion and cte maps for each of the 2 magnitudes";
  EXPECT_NE(html.find("Every setting has its default value."), std::string::npos);

  // Without domain.md (written last) the folder is incomplete.
  RemoveRegularFile(dir + "/domain.md");
  try {
    WriteReport(o);
    FAIL() << "an incomplete domain folder must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("incomplete"), std::string::npos) << e.what();
  }
}

TEST(StudyReport, FalsifyFolderGetsAPageWithWhatTheSearchFound) {
  const std::string dir = testing::TempDir() + "/study_report_falsify";
  std::filesystem::remove_all(dir);
  const Config cfg;
  FalsifyParams p;
  SetBoxFromGenerator(cfg.path, &p);
  p.budget = 12;
  p.local_evaluations = 5;
  p.keep = 2;
  const DriverFactory make = [&cfg] { return MakeController("stanley", cfg); };
  const FalsifyResult r = Falsify(cfg, make, p);
  WriteFalsify(r, cfg, make, dir);
  ReportOptions o;
  o.run_dir = dir;
  const std::string html = ReadFile(WriteReport(o));
  const EpisodeStats s = SummariseEpisodes(r.search);
  EXPECT_NE(html.find("<h1>Falsification of stanley</h1>"), std::string::npos);
  EXPECT_NE(html.find(s.failures == 0 ? "✓</span> the search found no failing track"
                                      : "✗</span> the search found failing tracks"),
            std::string::npos);
  EXPECT_NE(html.find(std::to_string(s.failures) + " failures in " + std::to_string(s.episodes) + " episodes"),
            std::string::npos);
  EXPECT_TRUE(FileExists(dir + "/figures/falsify_episodes.svg"));
  EXPECT_TRUE(FileExists(dir + "/figures/falsify_rank_01_path.svg")) << "the worst track driven";
  const std::string scatter = ReadFile(dir + "/figures/falsify_episodes.svg");
  EXPECT_EQ(CountOf(scatter, "<circle "), r.search.size() + r.baseline.size() + r.ranked.size() + 3)
      << "a dot per episode and per ranked track, and one per legend entry";
  EXPECT_NE(html.find("<th>rank</th>"), std::string::npos) << "falsify.md's ranking";
  RemoveRegularFile(dir + "/falsify.json");
  EXPECT_THROW(WriteReport(o), Error);
}

// Both pages in headless Chromium: every figure is drawn (no broken SVG),
// the verdict comes first.
TEST(StudyReport, DomainAndFalsifyPagesRenderInHeadlessChromium) {
  if (!FileExists("/usr/bin/chromium")) GTEST_SKIP() << "chromium is not installed";
  const std::string dir = testing::TempDir() + "/study_report_chromium";
  std::filesystem::remove_all(dir);
  const Config cfg;
  DomainParams d;
  d.v_avg = {6};
  d.steer_deg = {5, 45};
  d.magnitudes = {0.0};
  d.tracks_per_cell = 1;
  WriteDomain(RunDomain(cfg, DomainEntrants({"stanley"}, {}, false), d), "stanley", dir + "/domain");
  FalsifyParams p;
  SetBoxFromGenerator(cfg.path, &p);
  p.budget = 12;
  p.local_evaluations = 5;
  p.keep = 1;
  const DriverFactory make = [&cfg] { return MakeController("stanley", cfg); };
  WriteFalsify(Falsify(cfg, make, p), cfg, make, dir + "/falsify");
  for (const char* which : {"domain", "falsify"}) {
    ReportOptions o;
    o.run_dir = dir + "/" + which;
    std::string page = ReadFile(WriteReport(o));
    page.insert(page.rfind("</body>"),
                "<script>const v = document.getElementById('verdict'); const vb = v.getBoundingClientRect().bottom;"
                "let drawn = 0, early = 0; for (const s of document.querySelectorAll('svg')) {"
                "  const r = s.getBoundingClientRect(); if (r.width > 100 && r.height > 50) ++drawn;"
                "  if (r.top < vb) ++early; }"
                "document.body.setAttribute('data-svgs', document.querySelectorAll('svg').length + ' ' + drawn + ' ' +"
                "  early);</script>");
    const std::string file = std::filesystem::absolute(o.run_dir + "/check.html").string();
    WriteFileAtomic(file, page);
    const std::string dom = o.run_dir + "/dom.html";
    ASSERT_EQ(ShellStatus("timeout 120 /usr/bin/chromium --headless --no-sandbox --disable-gpu --no-first-run "
                    "--disable-background-networking --disable-component-update --disable-sync "
                    "--window-size=1200,3000 --user-data-dir=" + o.run_dir + "/profile --dump-dom file://" + file +
                    " > " + dom + " 2>/dev/null"),
              0);
    const std::string rendered = ReadFile(dom);
    const std::size_t at = rendered.find("data-svgs=\"");
    ASSERT_NE(at, std::string::npos) << which;
    const std::string counts = rendered.substr(at + 11, rendered.find('"', at + 11) - at - 11);
    const std::string n = counts.substr(0, counts.find(' '));
    EXPECT_NE(n, "0") << which;
    EXPECT_EQ(counts, n + " " + n + " 0") << which << ": svgs, drawn, above the verdict";
  }
}

}  // namespace
}  // namespace pf
